//! Torus around the y axis: F(p) = (x² + y² + z² + R² − r²)² − 4R²(x² + z²) = 0, major
//! radius R (axis to tube centre), minor radius r (tube); the solid is F ≤ 0.
//!
//! Ring (R > r), horn (R = r) and spindle (R < r) tori are all this one quartic. For a
//! spindle the surface is the outer "apple" and the inner "lemon" where the tube overlaps
//! itself, and the solid is the apple minus the lemon (F factors as (d₁² − r²)(d₂² − r²),
//! d₁ ≤ d₂ the distances to the two core-circle points in p's meridian plane, negative
//! only where d₁ < r < d₂). The horn's centre and the spindle's lemon tips, on the y axis
//! at y² = r² − R², are singular: ∇F = 0 there.
//!
//! Intersection (the method of Hanrahan, "Ray tracing algebraic surfaces", SIGGRAPH 1983,
//! with the origin moved for conditioning): the ray is clipped to the bounding box and
//! the bounding sphere; with a unit direction û, its origin moves to the point ō closest
//! to the torus centre and lengths are divided by R + r, so p(σ) = ō + σû with |ō| ≤ 1 for
//! any ray that can hit, ō·û ≈ 0, and the quartic in σ is monic, nearly depressed, with
//! coefficients of order one and roots in [−1, 1]:
//!
//! σ⁴ + 4kσ³ + (4k² + 2m − 4a²h)σ² + (4km − 8a²g)σ + F(ō),
//!
//! a = R/(R+r), b = r/(R+r), k = ō·û, m = |ō|² + a² − b², h = ûx² + ûz², g = ōxûx + ōzûz,
//! and F(ō) = (d₁² − b²)(d₂² − b²) computed as that product (d₁,₂ the distances to the two
//! core points in ō's meridian plane), so a grazing ray's tiny constant term keeps its
//! relative accuracy. These are F's Taylor coefficients at ō, and near a singular point
//! the roots hang on values of F of the order of (distance)²: so for a spindle whose ray
//! passes nearer to a lemon tip than to the centre, ō is instead the closest approach to
//! that tip (the horn's singular point is the centre itself). t = (σ(R + r) + s)/|d|, s
//! the distance of ō along û. The roots in the σ interval of the box are found by the
//! selected [`PolySolver`] (tests: the solver stress test in `torus/stress.rs`).
//!
//! The normal is ∇F/|∇F| with ∇F = 4(|p|² + R² − r²)p − 8R²(x, 0, z), which points out of
//! the solid everywhere. Where ∇F is degenerate (`fp::GRADIENT_DEGENERATE_REL`, the
//! singular points) it is the gradient a little way back along the ray
//! (`fp::SINGULAR_BACKOFF_REL`) — the normal of the surface the ray arrives along —
//! and, if that too vanishes (a ray along the axis), −d̂. uv: u = angle around the y
//! axis, v = angle around the tube, both in [0, 1).
//!
//! ```toml
//! [[object]]
//! shape = "torus"
//! major_radius = 1.0     # R, scene units, > 0
//! minor_radius = 0.25    # r, scene units, > 0 (r > R: spindle, r = R: horn)
//! solver = "sturm"       # or "closed_form", "laguerre"
//! ```

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::{GRADIENT_DEGENERATE_REL, ROOT_PARAM_SLACK, SINGULAR_BACKOFF_REL, T_HIT_MIN};
use crate::math::roots::{Poly, PolySolver, Roots};
use crate::math::{Ray, Vec3};

#[cfg(test)]
mod stress;

/// A torus around the y axis, centred at the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Torus {
    /// Major radius R: distance from the axis to the centre of the tube (> 0).
    pub major: f64,
    /// Minor radius r: radius of the tube (> 0).
    pub minor: f64,
    /// Root finder for the quartic.
    pub solver: PolySolver,
}

impl Torus {
    /// A torus with the default solver.
    pub fn new(major: f64, minor: f64) -> Self {
        debug_assert!(major > 0.0 && minor > 0.0);
        Torus { major, minor, solver: PolySolver::default() }
    }

    /// The same torus with another solver.
    pub fn with_solver(self, solver: PolySolver) -> Self {
        Torus { solver, ..self }
    }

    /// R + r: the radius of the bounding sphere, the length unit of the quartic.
    #[inline]
    fn size(&self) -> f64 {
        self.major + self.minor
    }

    /// F(p) (negative inside the solid).
    #[inline]
    pub fn implicit(&self, p: Vec3) -> f64 {
        let (r2, rr2) = (self.major * self.major, self.minor * self.minor);
        let s = p.length_squared() + r2 - rr2;
        s * s - 4.0 * r2 * (p.x * p.x + p.z * p.z)
    }

    /// ∇F(p).
    #[inline]
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let (r2, rr2) = (self.major * self.major, self.minor * self.minor);
        let s = p.length_squared() + r2 - rr2;
        4.0 * s * p - 8.0 * r2 * Vec3::new(p.x, 0.0, p.z)
    }

    /// Every root t of the ray's quartic inside the bounding box and `[0, t_max]` (with
    /// a rounding slack), ascending.
    pub fn roots(&self, ray: &Ray, t_max: f64) -> Roots {
        let mut out = Roots::EMPTY;
        let len = ray.dir.length();
        if !(len > 0.0 && len.is_finite()) {
            return out;
        }
        let Some((t0, t1)) = self.bounds().slab(ray, ray.dir.recip(), t_max) else {
            return out;
        };
        let l = self.size();
        let u = ray.dir / len;
        // Distances along û: s_c to the closest approach to the centre, s_e to the
        // expansion point of the quartic.
        let s_c = -ray.origin.dot(u);
        let w2 = ((ray.origin + u * s_c) / l).length_squared();
        let reach = 1.0 + ROOT_PARAM_SLACK;
        if w2 > reach * reach {
            return out; // misses the bounding sphere
        }
        let half = (reach * reach - w2).max(0.0).sqrt(); // half chord, in units of l
        let (a, b) = (self.major / l, self.minor / l);
        // The quartic's coefficients are F's Taylor coefficients at the expansion point;
        // near a singular point the roots hang on |F| ≈ (distance)², so expand there: a
        // spindle's lemon tips take the ray's closest approach to them when it passes
        // nearer to a tip than to the centre (the horn's singular point is the centre).
        let mut s_e = s_c;
        if b > a {
            let y0 = ((b - a) * (b + a)).sqrt();
            let mut best = w2;
            for tip in [y0, -y0] {
                let rel = ray.origin / l - Vec3::new(0.0, tip, 0.0);
                let s_t = -rel.dot(u);
                let d2 = (rel + u * s_t).length_squared();
                if d2 < best {
                    (best, s_e) = (d2, s_t * l);
                }
            }
        }
        let o = (ray.origin + u * s_e) / l;
        let k = o.dot(u);
        let w = o.x * o.x + o.z * o.z;
        let m = w + o.y * o.y + (a - b) * (a + b);
        let h = u.x * u.x + u.z * u.z;
        let g = o.x * u.x + o.z * u.z;
        let a4 = 4.0 * a * a;
        // F(ō) = (d₁² − b²)(d₂² − b²), d₁,₂ the distances to the two core points of ō's
        // meridian plane: free of the cancellation of m² − 4a²w near the surface and
        // near the singular points (a tangent or grazing ray's double root hangs on it).
        let rho = w.sqrt();
        let near = (rho - a - b) * (rho - a + b) + o.y * o.y;
        let far = (rho + a - b) * (rho + a + b) + o.y * o.y;
        let poly = Poly::new(&[near * far, 4.0 * k * m - 2.0 * a4 * g, 4.0 * k * k + 2.0 * m - a4 * h, 4.0 * k, 1.0]);
        let to_sigma = |t: f64| (t * len - s_e) / l;
        let centre = (s_c - s_e) / l;
        let lo = to_sigma(t0).max(centre - half) - ROOT_PARAM_SLACK;
        let hi = to_sigma(t1).min(centre + half) + ROOT_PARAM_SLACK;
        if lo.is_nan() || hi.is_nan() || lo >= hi {
            return out;
        }
        for &s in self.solver.solve(&poly, lo, hi).iter() {
            out.push((s * l + s_e) / len);
        }
        out
    }

    /// Nearest hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        self.roots(ray, t_max).iter().find(|&&t| t > T_HIT_MIN && t < t_max).map(|&t| Hit::at(t))
    }

    /// Whether anything is hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.intersect(ray, t_max).is_some()
    }

    /// Unit outward normal at a surface point `p` reached along `dir`.
    pub fn normal(&self, p: Vec3, dir: Vec3) -> Vec3 {
        let l = self.size();
        let tiny = GRADIENT_DEGENERATE_REL * l * l * l;
        let g = self.gradient(p);
        if g.length() > tiny {
            return g.normalize();
        }
        let back = dir.normalize_or_zero();
        let g = self.gradient(p - back * (SINGULAR_BACKOFF_REL * l));
        if g.length() > tiny {
            g.normalize()
        } else if back != Vec3::ZERO {
            -back
        } else {
            Vec3::Y
        }
    }

    /// Surface at a hit.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let mut s = self.surface_without_uv(ray, hit);
        let (p, tau) = (s.p, std::f64::consts::TAU);
        let rho = p.x.hypot(p.z);
        let u = (p.z.atan2(p.x) / tau).rem_euclid(1.0);
        let v = (p.y.atan2(rho - self.major) / tau).rem_euclid(1.0);
        s.uv = [u, v];
        s
    }

    /// `surface` without texture coordinates (`uv` = [0, 0]), for untextured materials
    /// (their two `atan2` and the `hypot` are not paid).
    #[inline]
    pub fn surface_without_uv(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        LocalSurface::flat(p, self.normal(p, ray.dir), [0.0; 2])
    }

    /// Bounds: |x|, |z| ≤ R + r, |y| ≤ r.
    pub fn bounds(&self) -> Aabb {
        let l = self.size();
        Aabb::new(Vec3::new(-l, -self.minor, -l), Vec3::new(l, self.minor, l))
    }
}

#[cfg(test)]
mod tests {
    use super::super::{testing, Shape};
    use super::*;
    use crate::math::fp::offset_origin;

    const SOLVERS: [PolySolver; 3] = [PolySolver::ClosedForm, PolySolver::Laguerre, PolySolver::Sturm];

    fn all(major: f64, minor: f64) -> [Torus; 3] {
        SOLVERS.map(|s| Torus::new(major, minor).with_solver(s))
    }

    #[test]
    fn hits_along_the_x_axis() {
        for t in all(2.0, 0.5) {
            let ray = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
            let r = t.roots(&ray, f64::INFINITY);
            assert_eq!(r.len(), 4, "{:?}", t.solver);
            for (g, e) in r.iter().zip([2.5, 3.5, 6.5, 7.5]) {
                assert!((g - e).abs() < 1e-13, "{:?}: {g} vs {e}", t.solver);
            }
            let h = t.intersect(&ray, f64::INFINITY).unwrap();
            let s = t.surface(&ray, &h);
            assert!((s.n - (-Vec3::X)).length() < 1e-12);
            // Non-unit direction: t scales, the point does not.
            let h2 = t.intersect(&Ray::new(ray.origin, Vec3::X * 4.0), f64::INFINITY).unwrap();
            assert!((h2.t - 2.5 / 4.0).abs() < 1e-14);
            assert!(t.intersect(&ray, 2.4).is_none(), "t_max respected");
        }
    }

    #[test]
    fn through_the_hole_and_miss() {
        for t in all(2.0, 0.5) {
            // Straight down the axis: through the hole.
            let down = Ray::new(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y);
            assert!(t.intersect(&down, f64::INFINITY).is_none());
            // Above the tube.
            let above = Ray::new(Vec3::new(-5.0, 0.5001, 0.0), Vec3::X);
            assert!(t.intersect(&above, f64::INFINITY).is_none());
            // Outside the outer equator.
            let outside = Ray::new(Vec3::new(2.5001, 0.0, -5.0), Vec3::Z);
            assert!(t.intersect(&outside, f64::INFINITY).is_none());
            // Pointing away.
            let away = Ray::new(Vec3::new(-5.0, 0.0, 0.0), -Vec3::X);
            assert!(t.intersect(&away, f64::INFINITY).is_none());
        }
    }

    #[test]
    fn tangent_rays() {
        for t in all(2.0, 0.5) {
            // Along the top of the tube, y = r: double roots at x = ±2.
            let top = Ray::new(Vec3::new(-5.0, 0.5, 0.0), Vec3::X);
            let h = t.intersect(&top, f64::INFINITY).unwrap();
            assert!((h.t - 3.0).abs() < 1e-7, "{:?}: {}", t.solver, h.t);
            let n = t.surface(&top, &h).n;
            assert!((n - Vec3::Y).length() < 1e-6);
            // Along z, touching the outer equator x = R + r at σ = 0.
            let side = Ray::new(Vec3::new(2.5, 0.0, -5.0), Vec3::Z);
            let h = t.intersect(&side, f64::INFINITY).unwrap();
            assert!((h.t - 5.0).abs() < 1e-7, "{:?}: {}", t.solver, h.t);
            // Along z touching the inner equator x = R − r from inside the hole.
            let inner = Ray::new(Vec3::new(1.5, 0.0, -5.0), Vec3::Z);
            let r = t.roots(&inner, f64::INFINITY);
            assert!(r.iter().any(|x| (x - 5.0).abs() < 1e-7), "{:?} {:?}", t.solver, &*r);
        }
    }

    #[test]
    fn origin_inside_the_tube() {
        for t in all(2.0, 0.5) {
            let ray = Ray::new(Vec3::new(2.0, 0.0, 0.0), Vec3::X);
            let h = t.intersect(&ray, f64::INFINITY).unwrap();
            assert!((h.t - 0.5).abs() < 1e-14);
            assert!((t.surface(&ray, &h).n - Vec3::X).length() < 1e-12);
            let up = Ray::new(Vec3::new(0.0, 0.0, -2.0), Vec3::Y);
            let h = t.intersect(&up, f64::INFINITY).unwrap();
            assert!((h.t - 0.5).abs() < 1e-14);
            assert!((t.surface(&up, &h).n - Vec3::Y).length() < 1e-12);
        }
    }

    #[test]
    fn reintersection_from_the_hit_point_misses() {
        for t in all(2.0, 0.5) {
            let ray = Ray::new(Vec3::new(-5.0, 0.2, 0.3), Vec3::new(1.0, 0.01, 0.02));
            let h = t.intersect(&ray, f64::INFINITY).unwrap();
            let s = t.surface(&ray, &h);
            let refl = ray.dir - 2.0 * ray.dir.dot(s.n) * s.n;
            let o = offset_origin(s.p, s.n, refl);
            if let Some(h2) = t.intersect(&Ray::new(o, refl), f64::INFINITY) {
                assert!(h2.t > 1e-6, "{:?}: {}", t.solver, h2.t);
            }
            // Continuing through: the next hit is the exit, not the entry point again.
            let o = offset_origin(s.p, s.n, ray.dir);
            let h3 = t.intersect(&Ray::new(o, ray.dir), f64::INFINITY).unwrap();
            assert!(h3.t > 0.5, "{:?}: {}", t.solver, h3.t);
        }
    }

    #[test]
    fn horn_torus_singular_point() {
        for t in all(1.0, 1.0) {
            // From the tube's centre circle through the origin, where ∇F = 0.
            let ray = Ray::new(Vec3::new(-1.0, 0.0, 0.0), Vec3::X);
            let h = t.intersect(&ray, f64::INFINITY).unwrap();
            assert!(h.t > 1.0 - 1e-7 && h.t < 1.0 + 1e-7, "{:?}: {}", t.solver, h.t);
            let s = t.surface(&ray, &h);
            assert!(s.n.is_finite() && (s.n.length() - 1.0).abs() < 1e-12);
            assert!(s.n.dot(ray.dir) > 0.99, "leaving the tube: {:?}", s.n);
            // Straight down the axis: a quadruple root at the origin; the fallback normal
            // faces the ray.
            // Every solver must find it, to within about ε^¼ (a quadruple root).
            let down = Ray::new(Vec3::new(0.0, 3.0, 0.0), -Vec3::Y);
            let h = t.intersect(&down, f64::INFINITY).unwrap_or_else(|| panic!("{:?} misses the axis", t.solver));
            assert!((h.t - 3.0).abs() < 1e-3, "{:?}: {}", t.solver, h.t);
            let n = t.surface(&down, &h).n;
            assert!(n.is_finite() && (n - Vec3::Y).length() < 1e-9);
            // The normal right at the origin, from any direction, is finite and unit.
            for d in [Vec3::X, Vec3::new(1.0, 1.0, 0.0), -Vec3::Y, Vec3::ZERO] {
                let n = t.normal(Vec3::ZERO, d);
                assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-12, "{d:?}");
            }
        }
    }

    #[test]
    fn spindle_lemon_and_apple() {
        // R = 1, r = 2: apple out to |x| = 3, lemon inside to |x| = 1, tips at y = ±√3.
        for t in all(1.0, 2.0) {
            let ray = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
            let r = t.roots(&ray, f64::INFINITY);
            assert_eq!(r.len(), 4, "{:?}", t.solver);
            for (g, e) in r.iter().zip([2.0, 4.0, 6.0, 8.0]) {
                assert!((g - e).abs() < 1e-13, "{:?}: {g} vs {e}", t.solver);
            }
            // Entering the lemon (x = −1) the normal points into it (out of the solid).
            let s = t.surface(&ray, &Hit::at(4.0));
            assert!((s.n - Vec3::X).length() < 1e-12);
            // Down the axis: the two lemon tips (singular) and the apple dimples coincide.
            let down = Ray::new(Vec3::new(0.0, 5.0, 0.0), -Vec3::Y);
            let h = t.intersect(&down, f64::INFINITY).unwrap();
            assert!((h.t - (5.0 - 3f64.sqrt())).abs() < 1e-6, "{:?}: {}", t.solver, h.t);
            assert!(t.surface(&down, &h).n.is_finite());
        }
    }

    #[test]
    fn normals_are_unit_and_outward() {
        for t in all(2.0, 0.5) {
            for (o, d) in [
                (Vec3::new(0.0, 5.0, 2.0), -Vec3::Y),
                (Vec3::new(3.0, 3.0, 3.0), Vec3::new(-1.0, -3.0, -3.0)),
                (Vec3::new(0.0, 0.1, 0.0), Vec3::new(1.0, 0.05, 0.3)),
            ] {
                let ray = Ray::new(o, d);
                let h = t.intersect(&ray, f64::INFINITY).unwrap();
                let s = t.surface(&ray, &h);
                assert!((s.n.length() - 1.0).abs() < 1e-12);
                // Stepping out along n makes F positive, in along −n negative.
                let e = 1e-6;
                assert!(t.implicit(s.p + s.n * e) > 0.0 && t.implicit(s.p - s.n * e) < 0.0);
                assert!(t.implicit(s.p).abs() / t.gradient(s.p).length() < 1e-12);
            }
        }
    }

    #[test]
    fn random_rays() {
        for (big, small) in [(2.0, 0.5), (1.0, 1.0), (1.0, 1.5), (100.0, 1.0)] {
            for t in all(big, small) {
                let n = testing::random_rays_stay_in_bounds(&Shape::Torus(t), 11, 3000);
                assert!(n > 100, "{:?} {big} {small}: {n}", t.solver);
                let b = t.bounds();
                let mut rng = testing::Rng(5);
                for _ in 0..2000 {
                    let o = b.center() + rng.dir() * 3.0 * (big + small);
                    let target = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
                    let ray = Ray::new(o, target - o);
                    if let Some(h) = t.intersect(&ray, f64::INFINITY) {
                        let p = ray.at(h.t);
                        let res = t.implicit(p).abs() / t.gradient(p).length();
                        assert!(res < 1e-9 * (big + small), "{:?}: residual {res}", t.solver);
                    }
                }
            }
        }
    }
}
