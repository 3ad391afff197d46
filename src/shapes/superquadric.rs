//! Superquadrics (Barr, "Superquadrics and angle-preserving transformations", IEEE CG&A
//! 1(1), 1981): the super-ellipsoid, the super-hyperboloid of one sheet and the
//! super-toroid, with z as the polar axis. With X = |x/a₁|, Y = |y/a₂|, Z = |z/a₃| and
//! S = X^(2/e₂) + Y^(2/e₂):
//!
//! - super-ellipsoid:   S^(e₂/e₁) + Z^(2/e₁) = 1
//! - super-hyperboloid: S^(e₂/e₁) − Z^(2/e₁) = 1, clipped to |z| ≤ `half_height` (open)
//! - super-toroid:      |S^(e₂/2) − a₄|^(2/e₁) + Z^(2/e₁) = 1, a₄ the ring offset
//!
//! e₁ (north–south) and e₂ (east–west) shape the profile: 1 is round, → 0 square, 2 a
//! flat-faced octahedral profile, above 2 concave faces pinched into thin arms along the
//! axes. "Inside" is where the left side is below 1 (for the hyperboloid: around the z
//! axis); the normal is the analytic gradient, pointing out.
//!
//! The ray is intersected by the interval march of `shapes::march` inside the bounding
//! box, on a field with the same zero set but better conditioning: both sides are raised
//! to the power e₁/2, which makes the ellipsoid's and toroid's field homogeneous of degree
//! one (a gauge, about the relative distance to the surface) instead of degree 2/e₁ — at
//! e₁ = 0.1 the plain form rises like distance²⁰. The closed kinds touch their box from
//! inside, so a box face the ray enters or leaves by at a point that evaluates on or
//! inside the solid (a near-box shape's flat face, to rounding) is where it meets the
//! surface. The gradient's singular terms |x|^(2/e₂ − 1) at x = 0 (e₂ > 2) never meet a
//! NaN: products 0·∞ count as 0, and on a coordinate plane, where the field is even in
//! that coordinate, its component is the mean of the two one-sided slopes, 0, so a crease
//! or cusp gets the symmetric normal. Exponents above 2 pinch the shapes into arms and
//! sheets that thin down to 1e-14 of the size and below, where whether a ray meets them
//! depends on how its points round.
//!
//! The power law is a type parameter: `Superquadric<Power>` is Barr's, and
//! `shapes::ratioquadric` swaps in Blanc and Schlick's rational pseudo-power.
//!
//! Exponents from 0.05 to 20 are supported (tests use 0.05, 0.1, 0.3 to 3, 10 and 20);
//! beyond, powers of ratios near 2 overflow and the march degrades to sampling.
//!
//! ```toml
//! [[object]]
//! shape = "superellipsoid"
//! radii = [1.0, 1.0, 1.0]   # a1, a2, a3 > 0, scene units
//! e1 = 1.0                  # north-south exponent in [0.05, 20]
//! e2 = 1.0                  # east-west exponent in [0.05, 20]
//!
//! [[object]]
//! shape = "superhyperboloid"
//! radii = [1.0, 1.0, 1.0]
//! e1 = 1.0
//! e2 = 1.0
//! half_height = 1.0         # the sheet is kept for |z| <= half_height (> 0)
//!
//! [[object]]
//! shape = "supertoroid"
//! radii = [1.0, 1.0, 1.0]   # tube scale a1, a2 (in the ring's plane), a3 (along z)
//! e1 = 1.0
//! e2 = 1.0
//! ring = 2.0                # a4 > 0: ring radius in units of a1, a2 (> 1 leaves a hole)
//! ```

use super::march::{self, Field};
use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::T_HIT_MIN;
use crate::math::num::Num;
use crate::math::{Ray, Vec3};
use std::marker::PhantomData;

/// A power law L_p(t) for t ≥ 0 that a superquadric raises its terms with: increasing,
/// L_p(0) = 0, L_p(1) = 1, with a monotone derivative (increasing when p ≥ 1, decreasing
/// when p ≤ 1), as the interval march needs.
pub trait Law: Copy + Clone + std::fmt::Debug + Default + PartialEq + Send + Sync + 'static {
    /// (L_p(t), L_p′(t)) for t ≥ 0.
    fn eval(t: f64, p: f64) -> (f64, f64);
    /// The inverse of t ↦ L_p(t) on [0, ∞).
    fn inverse(y: f64, p: f64) -> f64;
    /// The true power c to which both sides of the equation are raised for conditioning.
    fn conditioning(e1: f64) -> f64;
}

/// Barr's |t|^p.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Power;

impl Law for Power {
    #[inline]
    fn eval(t: f64, p: f64) -> (f64, f64) {
        let f = crate::math::num::pow(t, p);
        let df = if t > 0.0 {
            p * f / t
        } else if p < 1.0 {
            f64::INFINITY
        } else if p == 1.0 {
            1.0
        } else {
            0.0
        };
        (f, df)
    }
    #[inline]
    fn inverse(y: f64, p: f64) -> f64 {
        y.powf(1.0 / p)
    }
    #[inline]
    fn conditioning(e1: f64) -> f64 {
        0.5 * e1
    }
}

/// Which member of the family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SuperKind {
    /// The closed super-ellipsoid.
    Ellipsoid,
    /// The super-hyperboloid of one sheet, kept for |z| ≤ `half_height`.
    Hyperboloid {
        /// Half-height of the kept part (scene units, > 0).
        half_height: f64,
    },
    /// The super-toroid with ring offset a₄ (> 0, in units of a₁, a₂).
    Toroid {
        /// a₄.
        ring: f64,
    },
}

/// A superquadric (56 bytes) with power law `L`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Superquadric<L: Law = Power> {
    /// Family member.
    pub kind: SuperKind,
    /// a₁, a₂, a₃ (> 0).
    pub radii: Vec3,
    /// North–south exponent e₁ (> 0).
    pub e1: f64,
    /// East–west exponent e₂ (> 0).
    pub e2: f64,
    law: PhantomData<L>,
}

/// The conditioned field of one superquadric, with its exponents precomputed.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Equation<L> {
    inv: Vec3,
    /// 2/e₂.
    p_xy: f64,
    /// e₂/e₁.
    p_s: f64,
    /// 2/e₁.
    p_z: f64,
    /// e₂/2 (toroid's ring radius).
    p_r: f64,
    /// Conditioning power.
    c: f64,
    kind: SuperKind,
    law: PhantomData<L>,
}

impl<L: Law> Field for Equation<L> {
    #[inline]
    fn eval<N: Num>(&self, q: [N; 3]) -> N {
        let law = |x: N, p: f64| x.mono(|t| L::eval(t, p), p >= 1.0);
        let cond = |x: N| {
            if self.c == 1.0 {
                x
            } else {
                x.mono(|t| Power::eval(t, self.c), self.c >= 1.0)
            }
        };
        let s = law(q[0] * self.inv.x, self.p_xy) + law(q[1] * self.inv.y, self.p_xy);
        let z = law(q[2] * self.inv.z, self.p_z);
        let one = N::cst(1.0);
        match self.kind {
            SuperKind::Ellipsoid => cond(law(s, self.p_s) + z) - one,
            SuperKind::Hyperboloid { .. } => cond(law(s, self.p_s)) - cond(z + one),
            SuperKind::Toroid { ring } => {
                let r = law(s, self.p_r) - N::cst(ring);
                cond(law(r.abs(), self.p_z) + z) - one
            }
        }
    }
}

impl Superquadric<Power> {
    /// Whether the solid is convex: a super-ellipsoid whose exponents are both at most 2
    /// (Barr 1981: its sections |x|^(2/e) + |y|^(2/e) ≤ 1 are convex for e ≤ 2, in both
    /// the east–west and the north–south profile), so a ray leaving it outwards never
    /// meets it again (`Scene::never_returns`). Barr's power law only: the ratioquadrics'
    /// pseudo-power is not claimed.
    pub fn is_convex(&self) -> bool {
        matches!(self.kind, SuperKind::Ellipsoid) && self.e1 <= 2.0 && self.e2 <= 2.0
    }
}

impl<L: Law> Superquadric<L> {
    /// A super-ellipsoid with semi-axes `radii`.
    pub fn ellipsoid(radii: Vec3, e1: f64, e2: f64) -> Self {
        Self::new(SuperKind::Ellipsoid, radii, e1, e2)
    }

    /// A super-hyperboloid of one sheet, kept for |z| ≤ `half_height`.
    pub fn hyperboloid(radii: Vec3, e1: f64, e2: f64, half_height: f64) -> Self {
        Self::new(SuperKind::Hyperboloid { half_height }, radii, e1, e2)
    }

    /// A super-toroid with tube scales `radii` and ring offset `ring` (a₄).
    pub fn toroid(radii: Vec3, e1: f64, e2: f64, ring: f64) -> Self {
        Self::new(SuperKind::Toroid { ring }, radii, e1, e2)
    }

    /// Any member.
    pub fn new(kind: SuperKind, radii: Vec3, e1: f64, e2: f64) -> Self {
        debug_assert!(radii.min_element() > 0.0 && e1 > 0.0 && e2 > 0.0);
        Superquadric { kind, radii, e1, e2, law: PhantomData }
    }

    /// The field h (negative inside) whose zero set is the surface.
    pub(crate) fn equation(&self) -> Equation<L> {
        Equation {
            inv: Vec3::ONE / self.radii,
            p_xy: 2.0 / self.e2,
            p_s: self.e2 / self.e1,
            p_z: 2.0 / self.e1,
            p_r: 0.5 * self.e2,
            c: L::conditioning(self.e1),
            kind: self.kind,
            law: PhantomData,
        }
    }

    /// Nearest hit in `(T_HIT_MIN, t_max)`.
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let (t0, t1) = self.bounds().slab(ray, Vec3::ONE / ray.dir, t_max)?;
        let eq = self.equation();
        // The closed kinds touch their box from inside, so where a box face the ray enters
        // (or leaves, in `first_root`) by evaluates on or inside the solid (to rounding: a
        // near-box shape's flat face), the surface is met there.
        let closed = self.is_closed();
        if closed && t0 > T_HIT_MIN && eq.eval(ray.at(t0).abs().to_array()) <= 0.0 {
            return Some(Hit::at(t0));
        }
        march::first_root(&eq, ray, t0.max(T_HIT_MIN), t1, closed && t1 < t_max)
            .filter(|&t| t > T_HIT_MIN && t < t_max)
            .map(Hit::at)
    }

    /// Whether anything is hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.intersect(ray, t_max).is_some()
    }

    /// Surface record: normal from the analytic gradient, uv = (angle around z in [0, 1),
    /// height in [0, 1] across the bounds).
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let mut s = self.surface_without_uv(ray, hit);
        let p = s.p;
        let zmax = self.bounds().max.z;
        let u = 0.5 + p.y.atan2(p.x) / std::f64::consts::TAU;
        let v = (0.5 + 0.5 * p.z / zmax).clamp(0.0, 1.0);
        s.uv = [u, v];
        s
    }

    /// `surface` without texture coordinates (`uv` = [0, 0]), for untextured materials
    /// (their `atan2` and the bounds' powers are not paid).
    pub fn surface_without_uv(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        let g = march::gradient(&self.equation(), p).g;
        // An infinite component (|x|^(p − 1), p < 1, overflowing just off a coordinate
        // plane) alone is the limit direction of the normal there.
        let g = if g.is_finite() { g } else { Vec3::select(g.abs().cmpeq(Vec3::INFINITY), g.signum(), Vec3::ZERO) };
        let n = g.normalize_or_zero();
        let n = if n == Vec3::ZERO { -ray.dir.normalize() } else { n };
        LocalSurface::flat(p, n, [0.0; 2])
    }

    /// Bounds: where the surface reaches its extremes, from the inverse power law.
    pub fn bounds(&self) -> Aabb {
        let (p_xy, p_s, p_z) = (2.0 / self.e2, self.e2 / self.e1, 2.0 / self.e1);
        let (xy, z) = match self.kind {
            SuperKind::Ellipsoid => (1.0, self.radii.z),
            SuperKind::Hyperboloid { half_height } => {
                let s = L::inverse(1.0 + L::eval(half_height / self.radii.z, p_z).0, p_s);
                (L::inverse(s, p_xy), half_height)
            }
            SuperKind::Toroid { ring } => {
                let s = L::inverse(ring + 1.0, 0.5 * self.e2);
                (L::inverse(s, p_xy), self.radii.z)
            }
        };
        let h = Vec3::new(self.radii.x * xy, self.radii.y * xy, z);
        Aabb::new(-h, h)
    }

    /// Whether the surface encloses a volume (the ellipsoid and toroid do).
    pub fn is_closed(&self) -> bool {
        !matches!(self.kind, SuperKind::Hyperboloid { .. })
    }
}

/// Shared checks of the superquadric and ratioquadric families (tests only).
#[cfg(test)]
pub(crate) mod checks {
    use super::*;
    use crate::shapes::{stress, testing};

    /// The field and its gradient's magnitude at p (infinite where a slope is).
    pub fn field<L: Law>(s: &Superquadric<L>, p: Vec3) -> (f64, f64) {
        let j = march::jet(&s.equation(), p.abs());
        (j.v, j.g.length())
    }

    /// The distance estimate |h|/|∇h| at p (0 where a slope is infinite).
    pub fn distance<L: Law>(s: &Superquadric<L>, p: Vec3) -> f64 {
        let (h, g) = field(s, p);
        h.abs() / g
    }

    /// Hit parameter of a ray, asserting a unit outward normal at the hit.
    pub fn hit<L: Law>(s: &Superquadric<L>, o: Vec3, d: Vec3) -> Option<f64> {
        let r = Ray::new(o, d);
        let h = s.intersect(&r, f64::INFINITY)?;
        let n = s.surface(&r, &h).n;
        assert!(n.is_finite() && (n.length() - 1.0).abs() < 1e-12, "{n}");
        Some(h.t)
    }

    /// The DESIGN.md list on one shape: random rays stay in the bounds with unit normals,
    /// hits are on the surface, a reflected ray from the offset hit point does not hit it
    /// again, and the same shape 1e5 units away (a translated ray) gives the same point.
    ///
    /// Exponents above 2 pinch the shapes into arms that can be hollow, two sheets 1e-8
    /// apart, where a genuine second hit comes closer than `testing`'s 1e-6 limit; there a
    /// close second hit must have the outside between it and the first.
    pub fn common<L: Law>(s: &Superquadric<L>, wrap: fn(Superquadric<L>) -> crate::shapes::Shape) {
        if s.e1 <= 2.0 && s.e2 <= 2.0 {
            let hits = testing::random_rays_stay_in_bounds(&wrap(*s), 17, 1500);
            assert!(hits > 100, "{s:?}: {hits}");
        }
        let b = s.bounds();
        let size = (b.max - b.min).length();
        let eq = s.equation();
        let off = Vec3::new(1e5, -7e4, 3e4);
        for i in 0..400 {
            let r = stress::ray(&b, 3, i);
            let Some(h) = s.intersect(&r, f64::INFINITY) else {
                continue;
            };
            let p = r.at(h.t);
            assert!(distance(s, p) < 1e-10 * size, "{s:?}: {p} at {}", distance(s, p));
            assert!(b.contains(p, 1e-12 * size), "{s:?}: {p} outside {b:?}");
            let n = s.surface(&r, &h).n;
            assert!((n.length() - 1.0).abs() < 1e-12);
            // Leaving along the reflection from the offset hit point misses the point.
            let refl = r.dir - 2.0 * r.dir.dot(n) * n;
            let o2 = crate::math::fp::offset_origin(p, n, refl);
            let back = Ray::new(o2, refl);
            if let Some(h2) = s.intersect(&back, f64::INFINITY) {
                let gap = eq.eval(back.at(0.5 * h2.t).abs().to_array());
                assert!(h2.t > 1e-6 * size || gap > 0.0, "{s:?}: self-hit at {}", h2.t);
            }
            // World origin 1e5 away: the object-space ray starts at o − off.
            // Its points carry an error of an ulp of 1e5 (1.5e-11), so t can be off by that
            // over the cosine of incidence, and features thinner than 1e-4 of the size
            // (|∇h| above 1e4/size: the pinched arms of exponents 10) can be missed: skip
            // grazing incidence and such features.
            let far = Ray::new(r.origin - off, (p - (r.origin - off)).normalize());
            if far.dir.dot(n).abs() < 0.1 || field(s, p).1 * size > 1e4 {
                continue;
            }
            let hf = s.intersect(&far, f64::INFINITY).expect("far ray towards a hit point");
            let pf = far.at(hf.t);
            // Either the same point or an earlier one on the surface along the new ray.
            assert!(distance(s, pf) < 1e-9 * size, "{s:?}: far hit {pf} off the surface");
            let dt = hf.t - (p - far.origin).length();
            assert!(dt < 1e-9 * size, "{s:?}: far ray skipped {p} by {dt}");
        }
    }

    /// Shapes for the stress tests: moderate exponents first, then 0.1, 10 and mixtures.
    pub fn stress_set<L: Law>() -> Vec<Superquadric<L>> {
        let r = Vec3::new(1.0, 0.8, 0.6);
        let pairs = [(0.5, 0.8), (0.1, 0.1), (10.0, 10.0), (0.1, 10.0), (3.0, 0.3)];
        pairs
            .into_iter()
            .flat_map(|(e1, e2)| {
                [
                    Superquadric::ellipsoid(r, e1, e2),
                    Superquadric::hyperboloid(r, e1, e2, 1.0),
                    Superquadric::toroid(r * 0.5, e1, e2, 2.5),
                ]
            })
            .collect()
    }

    /// `stress::run` on every shape of `stress_set` against the exact field `exact`: the
    /// quick run casts 20 000 rays at the three moderate shapes and 2 000 at the others
    /// (grid of 512 cells), the full one 10⁶ at each (1024 cells). Prints the tallies
    /// (every one in the full run, the wrong ones in the quick run) and returns the
    /// number of wrong answers.
    pub fn stress_family<L: Law>(family: &str, exact: fn(&Superquadric<L>, Vec3) -> f64, full: bool) -> usize {
        let mut wrong = 0;
        for (i, s) in stress_set::<L>().into_iter().enumerate() {
            let (rays, grid) = match (full, i < 3) {
                (true, _) => (1_000_000, 1024),
                (false, true) => (20_000, 512),
                (false, false) => (2_000, 512),
            };
            let hit = |r: &Ray| s.intersect(r, f64::INFINITY).map(|h| h.t);
            let t = stress::run(&s.bounds(), |p| exact(&s, p), hit, 41, rays, grid);
            if full || t.wrong > 0 {
                println!("{family} {:?} e1 = {} e2 = {}: {t:?}", s.kind, s.e1, s.e2);
            }
            wrong += t.wrong;
        }
        wrong
    }
}

#[cfg(test)]
mod tests {
    use super::checks::{self, common, hit};
    use super::*;
    use crate::shapes::Shape;

    type Sq = Superquadric<Power>;

    fn wrap(s: Sq) -> Shape {
        Shape::Superquadric(s)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// Barr's implicit function minus 1, straight from the equations (the reference).
    fn barr(s: &Sq, p: Vec3) -> f64 {
        let (e1, e2) = (s.e1, s.e2);
        let q = (p / s.radii).abs();
        let sum = q.x.powf(2.0 / e2) + q.y.powf(2.0 / e2);
        let z = q.z.powf(2.0 / e1);
        match s.kind {
            SuperKind::Ellipsoid => sum.powf(e2 / e1) + z - 1.0,
            SuperKind::Hyperboloid { .. } => sum.powf(e2 / e1) - z - 1.0,
            SuperKind::Toroid { ring } => (sum.powf(e2 / 2.0) - ring).abs().powf(2.0 / e1) + z - 1.0,
        }
    }

    /// Where an x-parallel ray at height (y, z) meets the super-ellipsoid, from solving
    /// the equation for X by hand: X = ((1 − Z^(2/e₁))^(e₁/e₂) − Y^(2/e₂))^(e₂/2).
    fn ellipsoid_x(e1: f64, e2: f64, y: f64, z: f64) -> f64 {
        ((1.0 - z.powf(2.0 / e1)).powf(e1 / e2) - y.powf(2.0 / e2)).powf(e2 / 2.0)
    }

    #[test]
    fn sphere_and_ellipsoid_distances() {
        let s = Sq::ellipsoid(Vec3::ONE, 1.0, 1.0);
        assert!(close(hit(&s, Vec3::new(-5.0, 0.0, 0.0), Vec3::X).unwrap(), 4.0, 1e-15));
        assert!(close(hit(&s, Vec3::new(-5.0, 0.6, 0.0), Vec3::X).unwrap(), 4.2, 1e-14));
        // Non-unit direction: t in units of d.
        assert!(close(hit(&s, Vec3::new(-5.0, 0.6, 0.0), Vec3::X * 2.0).unwrap(), 2.1, 1e-14));
        // An ellipsoid (2, 1, 0.5) from a diagonal: solve (o + t·d)ᵀ diag(1/a²) (o + t·d) = 1.
        let e = Sq::ellipsoid(Vec3::new(2.0, 1.0, 0.5), 1.0, 1.0);
        let o = Vec3::new(-4.0, -3.0, 1.0);
        let d = Vec3::new(1.0, 0.8, -0.3).normalize();
        let ia = Vec3::new(0.25, 1.0, 4.0);
        let (qa, qb, qc) =
            ((d * d * ia).element_sum(), 2.0 * (o * d * ia).element_sum(), (o * o * ia).element_sum() - 1.0);
        let t_ref = (-qb - (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa);
        assert!(close(hit(&e, o, d).unwrap(), t_ref, 1e-13), "{t_ref}");
        // Outward normal of the sphere at the hit is the hit point.
        let r = Ray::new(Vec3::new(-5.0, 0.6, 0.0), Vec3::X);
        let h = s.intersect(&r, f64::INFINITY).unwrap();
        assert!((s.surface(&r, &h).n - Vec3::new(-0.8, 0.6, 0.0)).length() < 1e-14);
    }

    #[test]
    fn miss_tangent_inside_behind() {
        let s = Sq::ellipsoid(Vec3::ONE, 1.0, 1.0);
        assert_eq!(hit(&s, Vec3::new(-5.0, 0.75, 0.7), Vec3::X), None, "inside the box, outside the ball");
        let t = hit(&s, Vec3::new(-5.0, 1.0, 0.0), Vec3::X).unwrap();
        assert!(close(t, 5.0, 1e-7), "tangent {t}");
        let r = Ray::new(Vec3::new(0.1, 0.0, 0.0), Vec3::X);
        let h = s.intersect(&r, f64::INFINITY).unwrap();
        assert!(close(h.t, 0.9, 1e-15));
        assert!((s.surface(&r, &h).n - Vec3::X).length() < 1e-15, "outward from inside");
        assert_eq!(hit(&s, Vec3::new(-5.0, 0.0, 0.0), -Vec3::X), None);
        assert!(s.intersect(&Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X), 3.9).is_none(), "t_max");
    }

    #[test]
    fn small_exponents_approach_a_box() {
        for (e1, e2) in [(0.1, 0.1), (0.1, 1.0), (1.0, 0.1), (0.05, 0.05)] {
            let s = Sq::ellipsoid(Vec3::new(1.0, 2.0, 0.5), e1, e2);
            let (y, z) = (0.3, 0.2);
            let x = ellipsoid_x(e1, e2, y / 2.0, z / 0.5);
            let t = hit(&s, Vec3::new(-5.0, y, z), Vec3::X).unwrap();
            assert!(close(t, 5.0 - x, 1e-13), "{e1} {e2}: {t} vs {}", 5.0 - x);
            // Far from edges the face is the box's to within 1e-3.
            if e1 <= 0.1 && e2 <= 0.1 {
                assert!(close(t, 4.0, 1e-3));
                let tz = hit(&s, Vec3::new(0.2, -0.4, 5.0), -Vec3::Z).unwrap();
                assert!(close(tz, 4.5, 1e-3), "{tz}");
            }
        }
    }

    #[test]
    fn large_exponents_thin_arms_and_axes() {
        for (e1, e2) in [(10.0, 10.0), (10.0, 1.0), (1.0, 10.0), (0.1, 10.0), (10.0, 0.1)] {
            let s = Sq::ellipsoid(Vec3::ONE, e1, e2);
            // Along each axis the tip is at distance 1 whatever the exponents.
            for a in [Vec3::X, Vec3::Y, Vec3::Z] {
                assert!(close(hit(&s, -a * 5.0, a).unwrap(), 4.0, 1e-14), "{e1} {e2} {a}");
                assert!(close(hit(&s, a * 5.0, -a).unwrap(), 4.0, 1e-14));
            }
            // Just off the x axis, inside the thin arm: the analytic X.
            for (y, z) in [(1e-6, 0.0), (1e-7, 2e-7), (0.0, 1e-6)] {
                let x = ellipsoid_x(e1, e2, y, z);
                if x.is_nan() {
                    continue;
                }
                let t = hit(&s, Vec3::new(-5.0, y, z), Vec3::X).unwrap();
                assert!(close(t, 5.0 - x, 1e-12), "{e1} {e2} ({y}, {z}): {t} vs {}", 5.0 - x);
            }
            common(&s, wrap);
        }
    }

    #[test]
    fn hyperboloid_of_one_sheet() {
        for (e1, e2) in [(1.0, 1.0), (0.1, 0.1), (10.0, 10.0), (0.5, 2.0)] {
            let s = Sq::hyperboloid(Vec3::ONE, e1, e2, 2.0);
            // Along x at height z: X = (1 + Z^(2/e₁))^(e₁/2).
            for z in [0.0f64, 0.5, 1.5] {
                let x = (1.0 + z.powf(2.0 / e1)).powf(e1 / 2.0);
                let t = hit(&s, Vec3::new(-100.0, 0.0, z), Vec3::X).unwrap();
                assert!(close(t, 100.0 - x, 1e-12), "{e1} {e2} {z}: {t}");
                let r = Ray::new(Vec3::new(-100.0, 0.0, z), Vec3::X);
                assert!(s.surface(&r, &s.intersect(&r, f64::INFINITY).unwrap()).n.x < 0.0);
            }
            // Up the axis: inside the waist all the way, out through the open top.
            assert_eq!(hit(&s, Vec3::new(0.0, 0.0, -5.0), Vec3::Z), None);
            // From the axis outwards: the normal points away from the axis.
            let r = Ray::new(Vec3::ZERO, Vec3::Y);
            let h = s.intersect(&r, f64::INFINITY).unwrap();
            assert!(close(h.t, 1.0, 1e-14) && s.surface(&r, &h).n.y > 0.99);
            common(&s, wrap);
        }
    }

    #[test]
    fn toroid() {
        for (e1, e2) in [(1.0, 1.0), (0.1, 0.1), (10.0, 10.0), (0.3, 3.0)] {
            let s = Sq::toroid(Vec3::new(1.0, 1.0, 0.5), e1, e2, 2.0);
            // In the equatorial plane along x: outer rim at a₄ + 1, inner at a₄ − 1.
            assert!(close(hit(&s, Vec3::new(-5.0, 0.0, 0.0), Vec3::X).unwrap(), 2.0, 1e-13));
            assert!(close(hit(&s, Vec3::new(0.0, 0.0, 0.0), Vec3::X).unwrap(), 1.0, 1e-13));
            // Down through the tube's core circle: z = a₃. For e₁ > 2 the tube's section
            // is a star whose arm along z ends in a needle |r − a₄| = (1 − Z^(2/e₁))^(e₁/2):
            // the ulps by which the computed r misses a₄ let the ray through the needle's
            // tip, to depth a₃·(1 − (1 − (8ε·a₄)^(2/e₁))^(e₁/2)).
            let needle = 0.5 * (1.0 - (1.0 - (8.0 * f64::EPSILON * 2.0).powf(2.0 / e1)).powf(e1 / 2.0));
            let t = hit(&s, Vec3::new(2.0, 0.0, 5.0), -Vec3::Z).unwrap();
            assert!(t >= 4.5 - 1e-13 && t <= 4.5 + needle + 1e-13, "{e1} {e2}: {t}");
            // Through the hole: miss.
            assert_eq!(hit(&s, Vec3::new(0.0, 0.0, 5.0), -Vec3::Z), None);
            // From inside the tube, on its core circle, outwards: the outer rim.
            let r = Ray::new(Vec3::new(2.0, 0.0, 0.0), Vec3::X);
            let h = s.intersect(&r, f64::INFINITY).unwrap();
            assert!(close(h.t, 1.0, 1e-13) && (s.surface(&r, &h).n - Vec3::X).length() < 1e-12);
            common(&s, wrap);
        }
    }

    #[test]
    fn moderate_shapes() {
        common(&Sq::ellipsoid(Vec3::new(1.0, 0.7, 1.3), 0.5, 0.8), wrap);
        common(&Sq::ellipsoid(Vec3::ONE, 2.0, 2.0), wrap);
    }

    #[test]
    fn stress_against_reference() {
        assert_eq!(checks::stress_family("superquadric", barr, false), 0);
    }

    /// 10⁶ rays on each shape of the stress set (about 45 minutes on two cores):
    /// `cargo test --release --lib -- --ignored superquadric::tests::stress`.
    #[test]
    #[ignore]
    fn stress_against_reference_1e6() {
        assert_eq!(checks::stress_family("superquadric", barr, true), 0);
    }
}
