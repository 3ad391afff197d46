//! Quadric surfaces: infinite cylinder, cone, paraboloid, hyperboloids of one and two
//! sheets, and the general quadric with ten coefficients, each optionally clipped to a
//! height range and/or a box.
//!
//! Every kind is the zero set of
//! F(p) = Ax² + By² + Cz² + Dxy + Exz + Fyz + Gx + Hy + Iz + J
//! (POV-Ray `quadric`, whose coefficient order this follows; the lecture). The named kinds
//! have the y axis as their axis and are scaled so that F < 0 on the side that contains
//! the axis, which is their "inside"; the unit normal ∇F/|∇F| points to F > 0, "outside":
//!
//! | kind            | F                          | inside (F < 0)                    |
//! |-----------------|----------------------------|-----------------------------------|
//! | cylinder        | x² + z² − r²               | within radius r of the axis       |
//! | cone            | x² + z² − k²y², k = tan α  | the two nappes around the axis    |
//! | paraboloid      | x² + z² − 4fy              | the concave side (holds the focus (0, f, 0)) |
//! | hyperboloid 1   | (x² + z²)/a² − y²/c² − 1   | the waist around the axis         |
//! | hyperboloid 2   | (x² + z²)/a² − y²/c² + 1   | inside the sheets (vertices y = ±c) |
//!
//! For the general quadric "outside" is wherever the given coefficients make F > 0 (negate
//! all ten to turn it inside out).
//!
//! The ray o + t·d (d not unit) gives a s² + b s + c = 0 in s = t − t_s, with a = F₂(d)
//! (the quadratic part of F at d), b = ∇F(o′)·d, c = F(o′), solved by the
//! cancellation-free quadratic. The origin is first moved along the ray to o′ = o + t_s·d,
//! its closest approach to the clip box's centre (or the object origin on unclipped axes),
//! so a ray from 1e5 units away does not lose the small c to cancellation. When |a| is
//! rounding noise (`QUADRIC_LINEAR_EPS`), the ray is parallel to an asymptotic direction
//! (a cone's side, a paraboloid's axis) and the equation is solved as linear; b = 0 then
//! means no crossing, never NaN. Clipping keeps the nearest root whose t lies in the clip
//! box's slab interval and otherwise tries the other root. A gradient that vanishes (a
//! cone's apex) gives the normal −d/|d|, facing the ray.
//!
//! ```toml
//! [[object]]
//! shape = "cylinder"        # x² + z² = r²
//! radius = 1.0              # > 0
//!
//! [[object]]
//! shape = "cone"            # x² + z² = (k·y)², apex at the origin, both nappes
//! half_angle = 45.0         # degrees in (0, 90); or `slope = k` (k = tan half_angle)
//!
//! [[object]]
//! shape = "paraboloid"      # x² + z² = 4·f·y, vertex at the origin
//! focal_length = 0.25       # f ≠ 0; negative opens towards −y
//!
//! [[object]]
//! shape = "hyperboloid"     # (x² + z²)/a² − y²/c² = 1 (one sheet) or = −1 (two)
//! sheets = 1                # 1 or 2
//! a = 1.0                   # radial scale > 0 (waist radius for one sheet)
//! c = 1.0                   # axial scale > 0 (vertex height for two sheets)
//!
//! [[object]]
//! shape = "quadric"         # A x² + B y² + C z² + D xy + E xz + F yz + G x + H y + I z + J
//! coefficients = [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]   # a unit sphere
//!
//! # Every kind above also takes (all optional, the defaults clip nothing):
//! y_min = -inf              # height range, scene units
//! y_max = inf
//! clip_min = [-inf, -inf, -inf]   # clip box, intersected with the height range
//! clip_max = [inf, inf, inf]
//! ```

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::{QUADRIC_LINEAR_EPS, T_HIT_MIN};
use crate::math::roots::quadratic;
use crate::math::{Ray, Vec3};
use glam::DMat3;

/// A quadric surface F(p) = 0, clipped to a box (80 bytes of coefficients plus the box:
/// store it boxed in an enum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quadric {
    /// A, B, C, D, E, F, G, H, I, J of
    /// Ax² + By² + Cz² + Dxy + Exz + Fyz + Gx + Hy + Iz + J.
    pub coef: [f64; 10],
    /// Only the part of the surface inside this box exists (`Aabb::infinite()` for none).
    pub clip: Aabb,
}

impl Quadric {
    /// The general quadric with the given coefficients, unclipped.
    pub fn general(coef: [f64; 10]) -> Self {
        Quadric { coef, clip: Aabb::infinite() }
    }

    /// Infinite cylinder x² + z² = r² around the y axis.
    pub fn cylinder(radius: f64) -> Self {
        let r2 = radius * radius;
        Self::general([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -r2])
    }

    /// Double cone x² + z² = (k·y)² with apex at the origin; `slope` k = tan(half-angle).
    pub fn cone(slope: f64) -> Self {
        Self::general([1.0, -slope * slope, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    }

    /// Double cone with the given half-angle (radians, in (0, π/2)).
    pub fn cone_half_angle(half_angle: f64) -> Self {
        Self::cone(half_angle.tan())
    }

    /// Paraboloid x² + z² = 4·f·y with its vertex at the origin and focus at (0, f, 0).
    pub fn paraboloid(focal_length: f64) -> Self {
        let h = -4.0 * focal_length;
        Self::general([1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, h, 0.0, 0.0])
    }

    /// Hyperboloid of one sheet (x² + z²)/a² − y²/c² = 1 (waist radius a).
    pub fn hyperboloid_one_sheet(a: f64, c: f64) -> Self {
        let (ia, ic) = (1.0 / (a * a), 1.0 / (c * c));
        Self::general([ia, -ic, ia, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0])
    }

    /// Hyperboloid of two sheets y²/c² − (x² + z²)/a² = 1 (vertices at y = ±c).
    pub fn hyperboloid_two_sheets(a: f64, c: f64) -> Self {
        let (ia, ic) = (1.0 / (a * a), 1.0 / (c * c));
        Self::general([ia, -ic, ia, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    }

    /// The same surface restricted to `y_min ≤ y ≤ y_max` (in addition to any clip).
    pub fn clip_y(self, y_min: f64, y_max: f64) -> Self {
        let inf = f64::INFINITY;
        self.clip_box(Aabb { min: Vec3::new(-inf, y_min, -inf), max: Vec3::new(inf, y_max, inf) })
    }

    /// The same surface restricted to the box `b` (in addition to any clip).
    pub fn clip_box(self, b: Aabb) -> Self {
        Quadric { clip: intersection(&self.clip, &b), ..self }
    }

    /// F(p).
    #[inline]
    pub fn value(&self, p: Vec3) -> f64 {
        let [a, b, c, d, e, f, g, h, i, j] = self.coef;
        p.x * (a * p.x + d * p.y + e * p.z + g) + p.y * (b * p.y + f * p.z + h) + p.z * (c * p.z + i) + j
    }

    /// ∇F(p) (not normalised).
    #[inline]
    pub fn gradient(&self, p: Vec3) -> Vec3 {
        let [a, b, c, d, e, f, g, h, i, _] = self.coef;
        Vec3::new(
            2.0 * a * p.x + d * p.y + e * p.z + g,
            2.0 * b * p.y + d * p.x + f * p.z + h,
            2.0 * c * p.z + e * p.x + f * p.y + i,
        )
    }

    /// The quadratic part F₂(d) and the sum of the magnitudes of its six terms.
    #[inline]
    fn quadratic_part(&self, d: Vec3) -> (f64, f64) {
        let [a, b, c, dd, e, f, ..] = self.coef;
        let terms = [a * d.x * d.x, b * d.y * d.y, c * d.z * d.z, dd * d.x * d.y, e * d.x * d.z, f * d.y * d.z];
        (terms.iter().sum(), terms.iter().map(|t| t.abs()).sum())
    }

    /// The point the origin is moved towards before solving: the clip box's centre on
    /// axes where the box is finite, the object origin elsewhere.
    #[inline]
    fn anchor(&self) -> Vec3 {
        let mid = (self.clip.min + self.clip.max) * 0.5;
        Vec3::select(mid.is_finite_mask(), mid, Vec3::ZERO)
    }

    /// Nearest hit in `(T_HIT_MIN, t_max)` inside the clip box.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        if self.clip.min.cmpgt(self.clip.max).any() {
            return None; // clipped away entirely (the slab test takes boxes as non-empty)
        }
        let (tb0, tb1) = self.clip.slab(ray, Vec3::ONE / ray.dir, t_max)?;
        let dd = ray.dir.length_squared();
        let ts = (self.anchor() - ray.origin).dot(ray.dir) / dd;
        let o = ray.at(ts);
        let (a, a_abs) = self.quadratic_part(ray.dir);
        let b = self.gradient(o).dot(ray.dir);
        let c = self.value(o);
        let (s0, s1) = if a.abs() <= QUADRIC_LINEAR_EPS * a_abs {
            if b == 0.0 {
                return None; // parallel to the surface: no crossing, or lying in it
            }
            let s = -c / b;
            (s, s)
        } else {
            quadratic(a, b, c)?
        };
        [s0, s1].into_iter().map(|s| ts + s).find(|&t| t > T_HIT_MIN && t < t_max && t >= tb0 && t <= tb1).map(Hit::at)
    }

    /// Whether anything is hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        self.intersect(ray, t_max).is_some()
    }

    /// Surface record: normal ∇F/|∇F| towards F > 0 (−d/|d| where ∇F vanishes), uv =
    /// (angle around the y axis in [0, 1), y).
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let mut s = self.surface_without_uv(ray, hit);
        let p = s.p;
        s.uv = [0.5 + p.z.atan2(p.x) / std::f64::consts::TAU, p.y];
        s
    }

    /// `surface` without texture coordinates (`uv` = [0, 0]), for untextured materials.
    #[inline]
    pub fn surface_without_uv(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        let n = self.gradient(p).normalize_or_zero();
        let n = if n == Vec3::ZERO { -ray.dir.normalize() } else { n };
        LocalSurface::flat(p, n, [0.0; 2])
    }

    /// Bounds: the clip box, tightened to the surface's own extent for ellipsoids and
    /// surfaces of revolution about y (every named kind). Infinite along unclipped axes
    /// where the surface is unbounded.
    pub fn bounds(&self) -> Aabb {
        intersection(&self.clip, &self.own_bounds())
    }

    /// Whether the surface encloses a volume: an ellipsoid that the clip does not cut.
    pub fn is_closed(&self) -> bool {
        match self.ellipsoid_bounds() {
            Some(e) => self.clip.contains(e.min, 0.0) && self.clip.contains(e.max, 0.0),
            None => false,
        }
    }

    /// The symmetric matrix M of the quadratic part, F = pᵀMp + gᵀp + J.
    fn matrix(&self) -> DMat3 {
        let [a, b, c, d, e, f, ..] = self.coef;
        DMat3::from_cols(Vec3::new(a, 0.5 * d, 0.5 * e), Vec3::new(0.5 * d, b, 0.5 * f), Vec3::new(0.5 * e, 0.5 * f, c))
    }

    /// Bounds of an ellipsoid (M positive definite): with centre m = −½M⁻¹g and
    /// k = mᵀMm − J, the surface is (p − m)ᵀM(p − m) = k and reaches √(k·(M⁻¹)ᵢᵢ) along
    /// axis i.
    fn ellipsoid_bounds(&self) -> Option<Aabb> {
        let m = self.matrix();
        let [a, b, ..] = self.coef;
        let minor2 = a * b - m.x_axis.y * m.x_axis.y;
        if !(a > 0.0 && minor2 > 0.0 && m.determinant() > 0.0) {
            return None;
        }
        let inv = m.inverse();
        let g = Vec3::new(self.coef[6], self.coef[7], self.coef[8]);
        let centre = -0.5 * (inv * g);
        let k = centre.dot(m * centre) - self.coef[9];
        if k <= 0.0 {
            return Some(Aabb::EMPTY);
        }
        let half = Vec3::new(inv.x_axis.x, inv.y_axis.y, inv.z_axis.z) * k;
        let half = half.max(Vec3::ZERO).powf(0.5);
        Some(Aabb::new(centre - half, centre + half))
    }

    /// The surface's own extent, before clipping.
    fn own_bounds(&self) -> Aabb {
        if let Some(b) = self.ellipsoid_bounds() {
            return b;
        }
        let [a, b, c, d, e, f, g, h, i, j] = self.coef;
        let revolution = d == 0.0 && e == 0.0 && f == 0.0 && g == 0.0 && i == 0.0;
        if !(revolution && a == c && a > 0.0) {
            return Aabb::infinite();
        }
        // Radius² at height y: −(By² + Hy + J)/A, largest at an end of the y range or at
        // the vertex of that parabola in y.
        let r2 = |y: f64| -> f64 {
            if y.is_finite() {
                -(b * y * y + h * y + j) / a
            } else if b != 0.0 {
                -b.signum() * f64::INFINITY
            } else if h != 0.0 {
                -(h * y).signum() * f64::INFINITY
            } else {
                -j / a
            }
        };
        let (y0, y1) = (self.clip.min.y, self.clip.max.y);
        let mut best = r2(y0).max(r2(y1));
        if b != 0.0 {
            let yv = -h / (2.0 * b);
            if yv > y0 && yv < y1 {
                best = best.max(r2(yv));
            }
        }
        if best.is_nan() || best < 0.0 {
            return Aabb::EMPTY;
        }
        let r = best.sqrt();
        let inf = f64::INFINITY;
        Aabb { min: Vec3::new(-r, -inf, -r), max: Vec3::new(r, inf, r) }
    }
}

/// The common part of two boxes (`Aabb::EMPTY` when they are disjoint).
fn intersection(p: &Aabb, q: &Aabb) -> Aabb {
    let b = Aabb { min: p.min.max(q.min), max: p.max.min(q.max) };
    if b.min.cmple(b.max).all() {
        b
    } else {
        Aabb::EMPTY
    }
}

#[cfg(test)]
mod tests {
    use super::super::{stress, testing, Shape};
    use super::*;

    fn hit_t(q: &Quadric, o: Vec3, d: Vec3) -> Option<f64> {
        q.intersect(&Ray::new(o, d), f64::INFINITY).map(|h| h.t)
    }

    /// Outward unit normal at the hit of `o + t·d`, asserting the hit exists.
    fn normal(q: &Quadric, o: Vec3, d: Vec3) -> Vec3 {
        let r = Ray::new(o, d);
        let h = q.intersect(&r, f64::INFINITY).expect("hit");
        q.surface(&r, &h).n
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    #[test]
    fn cylinder_distances_and_normals() {
        let q = Quadric::cylinder(1.0);
        assert_eq!(hit_t(&q, Vec3::new(-5.0, 0.3, 0.0), Vec3::X), Some(4.0));
        assert_eq!(normal(&q, Vec3::new(-5.0, 0.3, 0.0), Vec3::X), -Vec3::X);
        // Off-centre chord: z = 0.6 meets x = −0.8.
        let t = hit_t(&q, Vec3::new(-5.0, 0.0, 0.6), Vec3::X).unwrap();
        assert!(close(t, 4.2, 1e-15), "{t}");
        // Non-unit direction keeps t in units of d.
        assert!(close(hit_t(&q, Vec3::new(-5.0, 0.0, 0.0), Vec3::X * 2.0).unwrap(), 2.0, 1e-15));
        // Miss, tangent, inside (outward normal from inside), behind.
        assert_eq!(hit_t(&q, Vec3::new(-5.0, 0.0, 1.0001), Vec3::X), None);
        assert!(close(hit_t(&q, Vec3::new(-5.0, 0.0, 1.0), Vec3::X).unwrap(), 5.0, 1e-7));
        assert_eq!(hit_t(&q, Vec3::ZERO, Vec3::Z), Some(1.0));
        assert_eq!(normal(&q, Vec3::ZERO, Vec3::Z), Vec3::Z);
        assert_eq!(hit_t(&q, Vec3::new(-5.0, 0.0, 0.0), -Vec3::X), None);
        // Along the axis: parallel to the surface, a = 0 and b = 0: no hit, no NaN.
        assert_eq!(hit_t(&q, Vec3::new(0.0, -5.0, 0.0), Vec3::Y), None);
        assert_eq!(hit_t(&q, Vec3::new(1.0, -5.0, 0.0), Vec3::Y), None);
    }

    #[test]
    fn clipping_tries_the_other_root() {
        // A ray descending through the cylinder meets x = −1 at t = 2 (y = 1) and x = +1
        // at t = 4 (y = −1). With y in [0, 1] the near root lies on the clip plane: kept.
        let q = Quadric::cylinder(1.0).clip_y(0.0, 1.0);
        let o = Vec3::new(-3.0, 3.0, 0.0);
        let d = Vec3::new(1.0, -1.0, 0.0);
        assert_eq!(hit_t(&q, o, d), Some(2.0));
        let q = Quadric::cylinder(1.0).clip_y(-1.5, 0.5);
        assert_eq!(hit_t(&q, o, d), Some(4.0), "near root clipped, far root kept");
        let q = Quadric::cylinder(1.0).clip_y(1.5, 2.0);
        assert_eq!(hit_t(&q, o, d), None);
        // Disjoint clips leave nothing.
        let q = Quadric::cylinder(1.0).clip_y(1.0, 2.0).clip_y(-2.0, -1.0);
        assert_eq!(hit_t(&q, o, d), None);
        assert_eq!(q.bounds(), Aabb::EMPTY);
        // Clip box on x: only the far wall x = +1 is kept.
        let q = Quadric::cylinder(1.0).clip_box(Aabb::new(Vec3::new(0.0, -9.0, -9.0), Vec3::splat(9.0)));
        assert_eq!(hit_t(&q, Vec3::new(-5.0, 0.0, 0.0), Vec3::X), Some(6.0));
        assert_eq!(normal(&q, Vec3::new(-5.0, 0.0, 0.0), Vec3::X), Vec3::X, "inner side: +x");
    }

    #[test]
    fn cone_parallel_rays_apex_and_axis() {
        let q = Quadric::cone(1.0);
        // From (−5, 1, 0) along +x: |x| = |y| = 1 at x = −1.
        assert_eq!(hit_t(&q, Vec3::new(-5.0, 1.0, 0.0), Vec3::X), Some(4.0));
        let n = normal(&q, Vec3::new(-5.0, 1.0, 0.0), Vec3::X);
        assert!((n - Vec3::new(-1.0, -1.0, 0.0).normalize()).length() < 1e-15);
        // Parallel to the side y = x (a = 0): a single linear root, never NaN.
        let d = Vec3::new(1.0, 1.0, 0.0).normalize();
        let t = hit_t(&q, Vec3::new(0.0, -1.0, 0.0), d).unwrap();
        // o + t·d on x = −y: t/√2 = 1 − t/√2 → t = 1/√2.
        assert!(close(t, 0.5f64.sqrt(), 1e-15), "{t}");
        // 30° half-angle, parallel to a side where a is rounding noise, not exactly 0.
        let k = (30f64).to_radians().tan();
        let q30 = Quadric::cone(k);
        let d = Vec3::new(k, 1.0, 0.0).normalize();
        let t = hit_t(&q30, Vec3::new(0.0, -1.0, 0.0), d).unwrap();
        let p = Ray::new(Vec3::new(0.0, -1.0, 0.0), d).at(t);
        assert!(q30.value(p).abs() < 1e-14 && t < 2.0, "t = {t}, p = {p}");
        // A ray along the side through the apex lies in the surface: no hit.
        assert_eq!(hit_t(&q, Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0)), None);
        // Along the axis: touches the apex only (double root at t = 5); normal finite.
        let r = Ray::new(Vec3::new(0.0, -5.0, 0.0), Vec3::Y);
        let h = q.intersect(&r, f64::INFINITY).unwrap();
        assert_eq!(h.t, 5.0);
        let s = q.surface(&r, &h);
        assert!(s.n.is_finite() && (s.n.length() - 1.0).abs() < 1e-15);
        // Across the apex sideways: a double root there too, never NaN.
        let r = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        let h = q.intersect(&r, f64::INFINITY).unwrap();
        assert_eq!(h.t, 5.0);
        assert!(q.surface(&r, &h).n.is_finite());
        // By half-angle: 45° is slope 1 (to rounding).
        let qa = Quadric::cone_half_angle(std::f64::consts::FRAC_PI_4);
        assert!(close(hit_t(&qa, Vec3::new(-5.0, 1.0, 0.0), Vec3::X).unwrap(), 4.0, 1e-15));
    }

    #[test]
    fn paraboloid_axis_ray_is_linear() {
        let f = 0.25;
        // y = x² + z². Along the axis from below: a = 0, a single root at the vertex.
        let q = Quadric::paraboloid(f);
        assert_eq!(hit_t(&q, Vec3::new(0.0, -3.0, 0.0), Vec3::Y), Some(3.0));
        assert_eq!(normal(&q, Vec3::new(0.0, -3.0, 0.0), Vec3::Y), -Vec3::Y, "outside is below");
        // Parallel to the axis off-centre: x = 0.5 meets y = 0.25.
        assert_eq!(hit_t(&q, Vec3::new(0.5, 3.0, 0.0), -Vec3::Y), Some(2.75));
        // From inside (focus) along the axis upwards: never hits.
        assert_eq!(hit_t(&q, Vec3::new(0.0, f, 0.0), Vec3::Y), None);
        // Horizontal at height 1: x² = 1, enters from outside at x = −1.
        assert_eq!(hit_t(&q, Vec3::new(-3.0, 1.0, 0.0), Vec3::X), Some(2.0));
        // Focal property: a vertical ray reflects through the focus.
        let r = Ray::new(Vec3::new(0.7, 5.0, 0.0), -Vec3::Y);
        let h = q.intersect(&r, f64::INFINITY).unwrap();
        let s = q.surface(&r, &h);
        let refl = r.dir - 2.0 * r.dir.dot(s.n) * s.n;
        let to_focus = (Vec3::new(0.0, f, 0.0) - s.p).normalize();
        assert!((refl.normalize() - to_focus).length() < 1e-14);
    }

    #[test]
    fn hyperboloids() {
        let q1 = Quadric::hyperboloid_one_sheet(1.0, 2.0);
        // Waist radius 1 at y = 0; at y = 2 the radius is √2.
        assert_eq!(hit_t(&q1, Vec3::new(-5.0, 0.0, 0.0), Vec3::X), Some(4.0));
        let t = hit_t(&q1, Vec3::new(-5.0, 2.0, 0.0), Vec3::X).unwrap();
        assert!(close(t, 5.0 - 2f64.sqrt(), 1e-15));
        // From the axis outwards: inside, normal points away from the axis.
        assert_eq!(normal(&q1, Vec3::new(0.0, 0.0, 0.0), Vec3::Z), Vec3::Z);
        // Along an asymptote direction (a = 0): one linear root. From the centre F stays
        // −1 (b = 0 too: it never arrives); from (0.3, 0, 0), F = 0.3t − 0.91.
        let d = Vec3::new(0.5, 1.0, 0.0); // slope a/c
        assert_eq!(hit_t(&q1, Vec3::ZERO, d), None);
        let t = hit_t(&q1, Vec3::new(0.3, 0.0, 0.0), d).unwrap();
        assert!(close(t, 0.91 / 0.3, 1e-14), "{t}");
        // Along the axis: never meets the sheet.
        assert_eq!(hit_t(&q1, Vec3::new(0.0, -9.0, 0.0), Vec3::Y), None);

        let q2 = Quadric::hyperboloid_two_sheets(1.0, 2.0);
        // Up the axis from inside the lower sheet: its vertex y = −2; outside (F > 0) is
        // the gap between the sheets, so the outward normal there is +y.
        assert_eq!(hit_t(&q2, Vec3::new(0.0, -5.0, 0.0), Vec3::Y), Some(3.0));
        assert_eq!(normal(&q2, Vec3::new(0.0, -5.0, 0.0), Vec3::Y), Vec3::Y);
        // From the gap, down and up: the vertices, normals facing the ray.
        assert_eq!(hit_t(&q2, Vec3::ZERO, -Vec3::Y), Some(2.0));
        assert_eq!(normal(&q2, Vec3::ZERO, -Vec3::Y), Vec3::Y);
        assert_eq!(normal(&q2, Vec3::ZERO, Vec3::Y), -Vec3::Y);
        // Between the sheets, horizontally: misses.
        assert_eq!(hit_t(&q2, Vec3::new(-5.0, 1.9, 0.0), Vec3::X), None);
        // At y = 4: x² = y²/4 − 1 = 3.
        let t = hit_t(&q2, Vec3::new(-5.0, 4.0, 0.0), Vec3::X).unwrap();
        assert!(close(t, 5.0 - 3f64.sqrt(), 1e-15));
    }

    #[test]
    fn general_quadric_sphere_and_ellipsoid_bounds() {
        // Unit sphere centred at (1, 2, 3): x² + y² + z² − 2x − 4y − 6z + 13 = 0.
        let q = Quadric::general([1.0, 1.0, 1.0, 0.0, 0.0, 0.0, -2.0, -4.0, -6.0, 13.0]);
        assert_eq!(hit_t(&q, Vec3::new(1.0, 2.0, -5.0), Vec3::Z), Some(7.0));
        let b = q.bounds();
        assert!((b.min - Vec3::new(0.0, 1.0, 2.0)).length() < 1e-14);
        assert!((b.max - Vec3::new(2.0, 3.0, 4.0)).length() < 1e-14);
        assert!(q.is_closed());
        assert!(!q.clip_y(0.0, 2.5).is_closed());
        // A tilted ellipsoid x² + y² + z² + xy = 1: extent along x is √(k·(M⁻¹)ₓₓ) = √(4/3).
        let e = Quadric::general([1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
        let t = hit_t(&e, Vec3::new(-5.0, 0.0, 0.0), Vec3::X).unwrap();
        assert!(close(t, 4.0, 1e-15));
        assert!(close(e.bounds().max.x, (4.0f64 / 3.0).sqrt(), 1e-14));
        // Negated coefficients turn it inside out: the normal flips.
        let mut neg = q;
        neg.coef.iter_mut().for_each(|c| *c = -*c);
        let o = Vec3::new(1.0, 2.0, -5.0);
        assert_eq!(normal(&q, o, Vec3::Z), -Vec3::Z);
        assert_eq!(normal(&neg, o, Vec3::Z), Vec3::Z);
        // A plane (all quadratic terms 0): always linear.
        let plane = Quadric::general([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -2.0]);
        assert_eq!(hit_t(&plane, Vec3::ZERO, Vec3::Y), Some(2.0));
        assert_eq!(hit_t(&plane, Vec3::ZERO, Vec3::X), None);
    }

    #[test]
    fn bounds_of_clipped_kinds() {
        let b = Quadric::cylinder(2.0).clip_y(-1.0, 3.0).bounds();
        assert_eq!((b.min, b.max), (Vec3::new(-2.0, -1.0, -2.0), Vec3::new(2.0, 3.0, 2.0)));
        let b = Quadric::cone(0.5).clip_y(-4.0, 2.0).bounds();
        assert_eq!(b.max.x, 2.0);
        let b = Quadric::paraboloid(0.25).clip_y(-1.0, 4.0).bounds();
        assert_eq!(b.max.x, 2.0);
        let b = Quadric::hyperboloid_one_sheet(1.0, 1.0).clip_y(-1.0, 0.5).bounds();
        assert!(close(b.max.x, 2f64.sqrt(), 1e-15));
        assert!(!Quadric::cylinder(1.0).bounds().is_finite());
        assert_eq!(Quadric::cylinder(1.0).bounds().max.x, 1.0, "finite radially");
        // Two sheets clipped between the vertices: nothing there.
        let b = Quadric::hyperboloid_two_sheets(1.0, 2.0).clip_y(-1.0, 1.0).bounds();
        assert_eq!(b, Aabb::EMPTY);
    }

    #[test]
    fn far_from_the_origin() {
        // The shape 1e5 units away, seen through a translated ray as an instance would.
        let off = Vec3::new(1e5, -3e4, 2e4);
        let cases = [
            (Quadric::cylinder(1.0), Vec3::new(-5.0, 0.3, 0.0), Vec3::X, 4.0),
            (Quadric::cone(1.0), Vec3::new(-5.0, 1.0, 0.0), Vec3::X, 4.0),
            (Quadric::paraboloid(0.25), Vec3::new(-3.0, 1.0, 0.0), Vec3::X, 2.0),
            (Quadric::hyperboloid_one_sheet(1.0, 2.0), Vec3::new(-5.0, 0.0, 0.0), Vec3::X, 4.0),
        ];
        for (q, o, d, t) in cases {
            // World ray from the world origin towards the object at `off`; object-space
            // origin = world origin − off.
            let start = -off;
            let dir = (o + d * t - start).normalize();
            let rt = q.intersect(&Ray::new(start, dir), f64::INFINITY).unwrap().t;
            let p = Ray::new(start, dir).at(rt);
            assert!((p - (o + d * t)).length() < 1e-9, "{q:?}: {p} vs {}", o + d * t);
        }
    }

    fn clipped_kinds() -> Vec<(&'static str, Quadric)> {
        vec![
            ("cylinder", Quadric::cylinder(1.0).clip_y(-1.0, 1.0)),
            ("cone", Quadric::cone(0.7).clip_y(-1.0, 1.5)),
            ("paraboloid", Quadric::paraboloid(0.25).clip_y(-0.5, 1.0)),
            ("hyperboloid1", Quadric::hyperboloid_one_sheet(0.6, 0.8).clip_y(-1.0, 1.0)),
            ("hyperboloid2", Quadric::hyperboloid_two_sheets(0.6, 0.5).clip_y(-1.5, 1.5)),
            (
                "general",
                Quadric::general([1.0, -0.5, 2.0, 0.3, -0.4, 0.2, 0.1, 0.0, -0.2, -0.5])
                    .clip_box(Aabb::new(Vec3::splat(-1.2), Vec3::splat(1.2))),
            ),
        ]
    }

    #[test]
    fn random_rays_and_residuals() {
        for (name, q) in clipped_kinds() {
            let shape = Shape::Quadric(Box::new(q));
            assert!(testing::random_rays_stay_in_bounds(&shape, 11, 3000) > 300, "{name}");
            // Hits lie on the surface: |F| / |∇F| is a distance.
            let mut rng = testing::Rng(5);
            let b = q.bounds();
            for _ in 0..3000 {
                let o = b.center() + rng.dir() * 4.0;
                let ray = Ray::new(o, (b.center() + rng.dir() * rng.next() - o).normalize());
                if let Some(h) = q.intersect(&ray, f64::INFINITY) {
                    let p = ray.at(h.t);
                    let dist = q.value(p).abs() / q.gradient(p).length().max(1e-300);
                    assert!(dist < 1e-12 || q.gradient(p).length() < 1e-6, "{name}: {dist}");
                }
            }
        }
    }

    /// `stress::run` on every clipped kind (seed, rays, grid cells); prints the tallies
    /// (all with `print_all`, else the wrong ones) and returns the wrong answers.
    fn stress_kinds(seed: u64, rays: usize, grid: usize, print_all: bool) -> usize {
        let mut wrong = 0;
        for (name, q) in clipped_kinds() {
            let hit = |r: &Ray| q.intersect(r, f64::INFINITY).map(|h| h.t);
            let t = stress::run(&q.bounds(), |p| q.value(p), hit, seed, rays, grid);
            if print_all || t.wrong > 0 {
                println!("quadric {name}: {t:?}");
            }
            wrong += t.wrong;
        }
        wrong
    }

    #[test]
    fn stress_against_reference() {
        assert_eq!(stress_kinds(91, 20_000, 512, false), 0);
    }

    /// 10⁶ rays on each kind (about 20 minutes on two cores):
    /// `cargo test --release --lib -- --ignored quadric::tests::stress`.
    #[test]
    #[ignore]
    fn stress_against_reference_1e6() {
        assert_eq!(stress_kinds(92, 1_000_000, 4096, true), 0);
    }
}
