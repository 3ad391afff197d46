//! Sphere: |p − c|² = r².
//!
//! Two tests, selectable:
//! - `geometric` (the lecture; Haines, "Essential ray tracing algorithms", in Glassner
//!   (ed.), *An Introduction to Ray Tracing*, 1989, §2.3): project the centre on the ray,
//!   reject early when the sphere is behind and the origin outside, or when the squared
//!   distance of closest approach exceeds r²;
//! - `algebraic`: substitute the ray into the implicit form and solve
//!   (d·d)t² + 2(d·(o − c))t + |o − c|² − r² = 0 with the cancellation-free quadratic.
//!
//! Both compute the discriminant from the perpendicular offset `|f − (f·d̂)d̂|²` rather than
//! `b² − c` (Haines et al., "Precision improvements for ray/sphere intersection", Ray
//! Tracing Gems 2019, ch. 7), so far-away and small spheres stay exact.
//!
//! ```toml
//! [[object]]
//! shape = "sphere"
//! center = [0.0, 0.0, 0.0]   # scene units
//! radius = 1.0               # > 0
//! algorithm = "geometric"    # or "algebraic"
//! ```

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::{SPHERE_REJECT_REL, T_HIT_MIN};
use crate::math::{Ray, Vec3};

/// Which ray–sphere test to use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SphereAlgorithm {
    /// The geometric test with early exits.
    #[default]
    Geometric,
    /// The quadratic in t.
    Algebraic,
}

/// A sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Centre.
    pub center: Vec3,
    /// Radius (> 0).
    pub radius: f64,
    /// Intersection routine.
    pub algorithm: SphereAlgorithm,
}

impl Sphere {
    /// A sphere with the default (geometric) test.
    pub fn new(center: Vec3, radius: f64) -> Self {
        Sphere { center, radius, algorithm: SphereAlgorithm::Geometric }
    }

    /// Nearest hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let (t0, t1) = match self.algorithm {
            SphereAlgorithm::Geometric => self.geometric(ray)?,
            SphereAlgorithm::Algebraic => self.algebraic(ray)?,
        };
        if t0 > T_HIT_MIN && t0 < t_max {
            Some(Hit::at(t0))
        } else if t1 > T_HIT_MIN && t1 < t_max {
            Some(Hit::at(t1))
        } else {
            None
        }
    }

    /// The geometric test: both roots, or `None` on an early exit. Most rays that reach a
    /// sphere's test miss it, so a miss is first decided without a square root or a
    /// division where that is certain: the sphere behind an outside origin (o→c·d < 0),
    /// or b² − |d|²(|c − o|² − r²) below its rounding bound (`fp::SPHERE_REJECT_REL`).
    /// Rays it cannot decide go to `geometric_precise`, whose answer it never changes.
    #[inline]
    fn geometric(&self, ray: &Ray) -> Option<(f64, f64)> {
        if self.certain_miss(ray) {
            return None;
        }
        self.geometric_precise(ray)
    }

    /// Whether the ray certainly misses, decided without a square root or a division.
    #[inline]
    pub(crate) fn certain_miss(&self, ray: &Ray) -> bool {
        let oc = self.center - ray.origin;
        let r2 = self.radius * self.radius;
        let l2 = oc.length_squared();
        let b = oc.dot(ray.dir);
        if b < 0.0 && l2 > r2 {
            return true;
        }
        let dd = ray.dir.length_squared();
        b * b - dd * (l2 - r2) < -SPHERE_REJECT_REL * dd * (l2 + r2)
    }

    /// The geometric test without the cheap rejection.
    #[inline]
    fn geometric_precise(&self, ray: &Ray) -> Option<(f64, f64)> {
        let dd = ray.dir.length_squared();
        let inv_len = 1.0 / dd.sqrt();
        let dn = ray.dir * inv_len;
        let oc = self.center - ray.origin;
        let r2 = self.radius * self.radius;
        let l2 = oc.length_squared();
        let tca = oc.dot(dn); // distance along the unit ray to the closest approach
        let outside = l2 > r2;
        if tca < 0.0 && outside {
            return None; // sphere behind an outside origin
        }
        let perp = oc - dn * tca;
        let d2 = perp.length_squared();
        if d2 > r2 {
            return None; // closest approach outside the sphere
        }
        let thc = (r2 - d2).sqrt();
        // Cancellation-free pair: the far root directly, the near one as c/q.
        let q = tca + thc.copysign(tca);
        let (a, b) = if q != 0.0 { (q, (l2 - r2) / q) } else { (thc, -thc) };
        let (t0, t1) = if a < b { (a, b) } else { (b, a) };
        Some((t0 * inv_len, t1 * inv_len))
    }

    /// The algebraic test.
    #[inline]
    fn algebraic(&self, ray: &Ray) -> Option<(f64, f64)> {
        let f = ray.origin - self.center;
        let a = ray.dir.length_squared();
        let b = f.dot(ray.dir); // half of the linear coefficient
        let c = f.length_squared() - self.radius * self.radius;
        // b² − ac = a(r² − |f − (f·d)d/a|²): no cancellation of two large terms.
        let perp = f - ray.dir * (b / a);
        let disc = a * (self.radius * self.radius - perp.length_squared());
        if disc < 0.0 {
            return None;
        }
        let q = -(b + disc.sqrt().copysign(b));
        if q == 0.0 {
            return Some((0.0, 0.0));
        }
        let (t0, t1) = (q / a, c / q);
        Some(if t0 < t1 { (t0, t1) } else { (t1, t0) })
    }

    /// Surface at a hit: outward normal (p − c)/r.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let mut s = self.surface_without_uv(ray, hit);
        let n = s.n;
        s.uv = [0.5 + n.z.atan2(n.x) / std::f64::consts::TAU, n.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI];
        s
    }

    /// `surface` without texture coordinates (`uv` = [0, 0]).
    #[inline]
    pub fn surface_without_uv(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        LocalSurface::flat(p, ((p - self.center) / self.radius).normalize(), [0.0; 2])
    }

    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(self.center - Vec3::splat(self.radius), self.center + Vec3::splat(self.radius))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{testing, Shape};
    use super::*;

    #[test]
    fn the_cheap_rejection_never_changes_the_answer() {
        let mut rng = crate::shapes::testing::Rng(11);
        let (mut rejected, mut cheap) = (0, 0);
        for i in 0..200_000 {
            let scale = 10f64.powi(i % 9 - 4);
            let s =
                Sphere::new(Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 * scale, (0.05 + rng.next()) * scale);
            let o = Vec3::new(rng.next(), rng.next(), rng.next()) * 8.0 * scale - Vec3::splat(2.0 * scale);
            // Aim near the sphere's rim so that many rays graze it.
            let rim = s.center + Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5).normalize() * s.radius;
            let off = Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5) * s.radius;
            let off = if i % 2 == 0 { off * 1e-9 } else { off };
            let dir = (rim + off - o) * (0.5 + 2.0 * rng.next());
            let ray = Ray::new(o, dir);
            let (fast, precise) = (s.geometric(&ray), s.geometric_precise(&ray));
            assert_eq!(fast, precise, "{s:?} {ray:?}");
            assert!(!s.certain_miss(&ray) || precise.is_none(), "{s:?} {ray:?}");
            rejected += (precise.is_none()) as u32;
            cheap += s.certain_miss(&ray) as u32;
        }
        // The rays test both answers, half of them within 1e-9 of the rim, and the cheap
        // test decides most of the misses.
        assert!(rejected > 20_000 && rejected < 180_000, "{rejected}");
        assert!(cheap > rejected / 2, "{cheap} of {rejected}");
    }

    fn both(c: Vec3, r: f64) -> [Sphere; 2] {
        [
            Sphere { center: c, radius: r, algorithm: SphereAlgorithm::Geometric },
            Sphere { center: c, radius: r, algorithm: SphereAlgorithm::Algebraic },
        ]
    }

    #[test]
    fn hit_distance_and_normal() {
        for s in both(Vec3::new(0.0, 0.0, 5.0), 2.0) {
            let r = Ray::new(Vec3::ZERO, Vec3::Z);
            let h = s.intersect(&r, f64::INFINITY).unwrap();
            assert_eq!(h.t, 3.0);
            assert_eq!(s.surface(&r, &h).n, -Vec3::Z);
            // Off-axis: x = 1 gives t = 5 − √3.
            let r = Ray::new(Vec3::new(1.0, 0.0, 0.0), Vec3::Z);
            let h = s.intersect(&r, f64::INFINITY).unwrap();
            assert!((h.t - (5.0 - 3f64.sqrt())).abs() < 1e-14);
            assert!(s.intersect(&r, 1.0).is_none(), "t_max respected");
        }
    }

    #[test]
    fn miss_tangent_inside_behind() {
        for s in both(Vec3::new(0.0, 0.0, 5.0), 2.0) {
            assert!(s.intersect(&Ray::new(Vec3::new(2.0001, 0.0, 0.0), Vec3::Z), f64::INFINITY).is_none());
            let tangent = s.intersect(&Ray::new(Vec3::new(2.0, 0.0, 0.0), Vec3::Z), f64::INFINITY).unwrap();
            assert!((tangent.t - 5.0).abs() < 1e-7);
            let inside = s.intersect(&Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::X), f64::INFINITY).unwrap();
            assert!((inside.t - 2.0).abs() < 1e-15);
            let r = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::X);
            assert!((s.surface(&r, &inside).n - Vec3::X).length() < 1e-15, "outward from inside");
            assert!(s.intersect(&Ray::new(Vec3::ZERO, -Vec3::Z), f64::INFINITY).is_none());
        }
    }

    #[test]
    fn non_unit_direction_keeps_t() {
        for s in both(Vec3::new(0.0, 0.0, 5.0), 2.0) {
            let h = s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z * 2.0), f64::INFINITY).unwrap();
            assert!((h.t - 1.5).abs() < 1e-15);
        }
    }

    #[test]
    fn far_and_tiny_spheres() {
        // A unit sphere 1e5 away and a 1e-4 sphere: the precise discriminant keeps t exact.
        for s in both(Vec3::new(1e5, 0.0, 0.0), 1.0) {
            let h = s.intersect(&Ray::new(Vec3::ZERO, Vec3::X), f64::INFINITY).unwrap();
            assert!((h.t - (1e5 - 1.0)).abs() < 1e-9);
            let r = Ray::new(Vec3::new(0.0, 0.5, 0.0), Vec3::X);
            let h = s.intersect(&r, f64::INFINITY).unwrap();
            assert!((h.t - (1e5 - 0.75f64.sqrt())).abs() < 1e-9, "{}", h.t);
        }
        for s in both(Vec3::new(0.0, 0.0, 1.0), 1e-4) {
            let h = s.intersect(&Ray::new(Vec3::ZERO, Vec3::Z), f64::INFINITY).unwrap();
            assert!((h.t - (1.0 - 1e-4)).abs() < 1e-15);
        }
    }

    #[test]
    fn random_rays() {
        for s in both(Vec3::new(0.3, -1.0, 2.0), 1.7) {
            assert!(testing::random_rays_stay_in_bounds(&Shape::Sphere(s), 7, 2000) > 500);
        }
    }

    /// The careful reference: the sign of F(t) = |o + t·d − c|² − r², a convex quadratic,
    /// bisected to adjacent floats on each side of its minimum.
    fn reference(s: &Sphere, ray: &Ray) -> Option<f64> {
        let dd = ray.dir.length_squared();
        // o − c first: exact for nearby origins (Sterbenz), so F is not rounded at the
        // scale of a far-away centre.
        let oc = ray.origin - s.center;
        let f = |t: f64| (oc + ray.dir * t).length_squared() - s.radius * s.radius;
        let tc = (s.center - ray.origin).dot(ray.dir) / dd;
        if f(tc) >= 0.0 {
            return None;
        }
        let reach = 4.0 * s.radius / dd.sqrt();
        let bisect = |mut a: f64, mut b: f64| {
            let neg_a = f(a) < 0.0;
            loop {
                let m = 0.5 * (a + b);
                if m <= a || m >= b {
                    return m;
                }
                if (f(m) < 0.0) == neg_a {
                    a = m;
                } else {
                    b = m;
                }
            }
        };
        let t0 = bisect(tc - reach, tc);
        let t1 = bisect(tc, tc + reach);
        [t0, t1].into_iter().find(|&t| t > crate::math::fp::T_HIT_MIN)
    }

    /// Seeded hard rays: from a shell, grazing at 10^[−10, −2]·r, from inside, and from
    /// 10² to 10⁵ radii away.
    fn hard_ray(s: &Sphere, rng: &mut testing::Rng) -> Ray {
        let r = s.radius;
        let k = rng.next();
        if k < 0.4 {
            let o = s.center + rng.dir() * r * (1.2 + 3.0 * rng.next());
            let target = s.center + rng.dir() * r * rng.next();
            Ray::new(o, (target - o).normalize() * (0.3 + 3.0 * rng.next()))
        } else if k < 0.7 {
            let n = rng.dir();
            let w = (rng.dir() - n * rng.dir().dot(n)).normalize();
            let w = (w - n * w.dot(n)).normalize();
            let delta = if rng.next() < 0.5 { -1.0 } else { 1.0 } * r * 10f64.powf(-10.0 + 8.0 * rng.next());
            let p = s.center + n * (r + delta);
            Ray::new(p - w * r * (1.0 + 3.0 * rng.next()), w)
        } else if k < 0.85 {
            Ray::new(s.center + rng.dir() * r * 0.999 * rng.next(), rng.dir())
        } else {
            let o = s.center + rng.dir() * r * 10f64.powf(2.0 + 3.0 * rng.next());
            let target = s.center + rng.dir() * r * rng.next();
            Ray::new(o, (target - o).normalize())
        }
    }

    /// Wrong answers of (geometric, algebraic) against the reference over `n` rays: a
    /// hit/miss disagreement or |Δt|·|d|/r above `ROOT_CHECK_REL`.
    pub(crate) fn stress(n: u64, seed: u64) -> [u64; 2] {
        let mut wrong = [0u64; 2];
        let mut rng = testing::Rng(seed);
        for i in 0..n {
            // Centres from the origin out to 1e5, radii from 1e-3 to 1e3.
            let c = if i % 4 == 0 { Vec3::new(1e5, -3e4, 2e4) } else { rng.dir() * 10.0 * rng.next() };
            let r = 10f64.powf(-3.0 + 6.0 * rng.next());
            let spheres = both(c, r);
            let ray = hard_ray(&spheres[0], &mut rng);
            let want = reference(&spheres[0], &ray);
            for (j, s) in spheres.iter().enumerate() {
                let got = s.intersect(&ray, f64::INFINITY).map(|h| h.t);
                let bad = match (want, got) {
                    (Some(a), Some(b)) => (a - b).abs() * ray.dir.length() / r > crate::math::fp::ROOT_CHECK_REL,
                    (None, None) => false,
                    _ => true,
                };
                if bad && j == 0 && std::env::var("PRISM_DEBUG").is_ok() {
                    eprintln!("c {c} r {r} ray {ray:?} want {want:?} got {got:?}");
                }
                wrong[j] += bad as u64;
            }
        }
        wrong
    }

    #[test]
    fn both_tests_agree_with_the_careful_reference() {
        assert_eq!(stress(20_000, 11), [0, 0]);
    }

    /// `cargo test --release --lib -- --ignored --nocapture sphere_million`
    #[test]
    #[ignore]
    fn sphere_million_rays() {
        let w = stress(1_000_000, 0x5EED);
        println!("sphere, 10^6 hard rays: geometric {} wrong, algebraic {} wrong", w[0], w[1]);
        assert_eq!(w[0], 0, "the default (geometric) test");
    }
}
