//! Triangle (v0, v1, v2), counter-clockwise seen from the side its normal points to:
//! n = (v1 − v0) × (v2 − v0) / |…|; points are o + t·d = (1 − u − v)·v0 + u·v1 + v·v2.
//!
//! Four tests, selectable, all two-sided, all returning the same `t` and barycentrics
//! `(u, v)` (weights of v1 and v2):
//! - `moller_trumbore`: Möller & Trumbore 1997, "Fast, minimum storage ray-triangle
//!   intersection" (JGT 2(1)): Cramer's rule on the edge vectors, early exits on u, v;
//! - `badouel`: Badouel 1990, "An efficient ray-polygon intersection" (Graphics Gems I):
//!   t from the plane n·p = n·v0, then the hit point projected on the coordinate plane
//!   that drops n's dominant axis, and the 2×2 barycentric system solved there;
//! - `segura_feito`: Segura & Feito 2001, "Algorithms to test ray-triangle intersection.
//!   Comparative study" (WSCG): signs of the triple products d·((a−o)×(b−o)) of the three
//!   edges and of the tetrahedra [o, v0, v1, v2], [o + t_max·d, v0, v1, v2]; no hit point is
//!   needed, which suits shadow feelers. As a nearest-hit test it recovers t from the plane
//!   and (u, v) from the triple products;
//! - `watertight` (default): Woop, Benthin & Wald 2013, "Watertight ray/triangle
//!   intersection" (JCGT 2(1)): translate to the ray origin, permute so the ray's dominant
//!   axis is z, shear so the ray is +z, and decide the hit by 2D edge functions of the
//!   sheared vertices. Each vertex is sheared once per ray and each edge function is
//!   antisymmetric bit for bit, with its sign made exact by `fp::diff_of_products` (the
//!   paper's "recompute in double" fallback, here: recompute exactly), so an edge or vertex
//!   shared by two triangles is claimed by at least one of them: closed meshes never leak.
//!
//! Segura-Feito's edge products are antisymmetric bit for bit too, so it never leaks
//! through an edge, but their rounding is not tied to one planar configuration: a ray
//! through a vertex can be refused by every triangle of the fan. Möller-Trumbore and
//! Badouel leak at edges and vertices (see `mesh/watertight.rs` for counts).
//!
//! Points exactly on an edge or vertex are hits for every algorithm (closed triangles).
//! Degenerate (zero-area) triangles never hit: the first three reject them by their
//! parallel threshold; `watertight` rejects `det = 0` only, so `Triangle` checks the area
//! and meshes leave degenerate triangles out of their BVH.
//!
//! ```toml
//! [[object]]
//! shape = "triangle"
//! vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]   # scene units, counter-clockwise
//! algorithm = "watertight"   # or "moller_trumbore", "badouel", "segura_feito"
//! ```

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::{diff_of_products, PARALLEL_EPS, T_HIT_MIN};
use crate::math::{max_axis, Ray, Vec3};

/// Which ray–triangle test to use.
///
/// The default is `Watertight`: it is the only one of the four that is proven not to let a
/// ray slip between two triangles sharing an edge, which refraction through closed meshes
/// needs (a leaked ray exits glass it never entered). It costs about as much as the others
/// (a quick timing on random rays, on a loaded machine, put all four within about 30 % of
/// each other; `benches/` should settle it), with the ray's shear computed once per mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum TriangleAlgorithm {
    /// Möller & Trumbore 1997.
    MollerTrumbore,
    /// Badouel 1990, plane then projected barycentrics.
    Badouel,
    /// Segura & Feito 2001, signs of triple products.
    SeguraFeito,
    /// Woop, Benthin & Wald 2013.
    #[default]
    Watertight,
}

impl TriangleAlgorithm {
    /// All algorithms, for tests and benchmarks.
    pub const ALL: [TriangleAlgorithm; 4] = [
        TriangleAlgorithm::MollerTrumbore,
        TriangleAlgorithm::Badouel,
        TriangleAlgorithm::SeguraFeito,
        TriangleAlgorithm::Watertight,
    ];
}

/// Per-ray data of the watertight test (axis permutation and shear), computed once per ray
/// and reused for every triangle of a mesh.
#[derive(Clone, Copy, Debug)]
pub struct ShearedRay {
    origin: Vec3,
    /// The permutation (kx, ky, kz) as 2·kz + (1 if kx and ky are swapped): the test is
    /// compiled once per permutation (`watertight_in`), so each vertex is permuted by
    /// register moves instead of a store and three indexed loads.
    perm: u8,
    s: [f64; 3],
}

impl ShearedRay {
    /// The permutation and shear of `ray` (its direction must be non-zero).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let d = ray.dir;
        debug_assert!(d != Vec3::ZERO);
        let kz = max_axis(d).min(2);
        let mut kx = (kz + 1) % 3;
        let mut ky = (kx + 1) % 3;
        // An array: a `DVec3` indexed at run time is a chain of branches per read.
        let d = d.to_array();
        let swapped = d[kz] < 0.0;
        if swapped {
            // Keep the winding, so the sign of det still tells front from back.
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        let perm = (2 * kz + swapped as usize) as u8;
        ShearedRay { origin: ray.origin, perm, s: [d[kx] * sz, d[ky] * sz, sz] }
    }

    /// Vertex in the sheared frame of the permutation (KX, KY, KZ): (x, y) and the
    /// unscaled z (scaled by `s[2]` later).
    #[inline(always)]
    fn shear<const KX: usize, const KY: usize, const KZ: usize>(&self, v: Vec3) -> (f64, f64, f64) {
        let a = (v - self.origin).to_array();
        (a[KX] - self.s[0] * a[KZ], a[KY] - self.s[1] * a[KZ], a[KZ])
    }
}

/// Whether `det = d·(e1 × e2)` (up to sign) is too small for a hit: the ray is parallel
/// to the plane or the triangle is degenerate, |det| < ε·|e1|·|e2|·|d| with
/// ε = `PARALLEL_EPS`. Compared squared, so no square root; NaN counts as parallel.
#[inline]
fn is_parallel(det: f64, e1: Vec3, e2: Vec3, d: Vec3) -> bool {
    let bound = PARALLEL_EPS * PARALLEL_EPS * e1.length_squared() * e2.length_squared();
    det * det < bound * d.length_squared() || det.is_nan()
}

/// Möller-Trumbore: `(t, [u, v])` in `(T_HIT_MIN, t_max)`.
#[inline]
pub fn moller_trumbore(ray: &Ray, v: &[Vec3; 3], t_max: f64) -> Option<(f64, [f64; 2])> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let p = ray.dir.cross(e2);
    let det = e1.dot(p);
    if is_parallel(det, e1, e2, ray.dir) {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - v[0];
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let w = ray.dir.dot(q) * inv;
    if w < 0.0 || u + w > 1.0 {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > T_HIT_MIN && t < t_max).then_some((t, [u, w]))
}

/// Badouel: plane, dominant-axis projection, 2D barycentrics.
#[inline]
pub fn badouel(ray: &Ray, v: &[Vec3; 3], t_max: f64) -> Option<(f64, [f64; 2])> {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let n = e1.cross(e2);
    let denom = n.dot(ray.dir);
    if denom.abs() < PARALLEL_EPS * e1.length() * e2.length() * ray.dir.length() || denom.is_nan() {
        return None;
    }
    let t = n.dot(v[0] - ray.origin) / denom;
    if !(t > T_HIT_MIN && t < t_max) {
        return None;
    }
    // Drop the dominant axis of n: the projected triangle then has the largest area.
    let k = max_axis(n).min(2);
    let (i1, i2) = ((k + 1) % 3, (k + 2) % 3);
    // Arrays: a `DVec3` indexed at run time is a chain of branches per read.
    let (n, e1, e2) = (n.to_array(), e1.to_array(), e2.to_array());
    let p = (ray.at(t) - v[0]).to_array();
    let (u0, w0) = (p[i1], p[i2]);
    let (u1, w1, u2, w2) = (e1[i1], e1[i2], e2[i1], e2[i2]);
    // [u1 u2; w1 w2]·(α, β) = (u0, w0); the determinant is n[k], the largest component.
    let inv = 1.0 / n[k];
    let alpha = (u0 * w2 - u2 * w0) * inv;
    let beta = (u1 * w0 - u0 * w1) * inv;
    (alpha >= 0.0 && beta >= 0.0 && alpha + beta <= 1.0).then_some((t, [alpha, beta]))
}

/// The three edge triple products d·((a−o)×(b−o)) of Segura-Feito (weights of v2, v0, v1
/// up to the common factor d·n), or `None` when the ray's line misses the triangle or is
/// parallel to it.
#[inline]
fn segura_feito_edges(ray: &Ray, v: &[Vec3; 3]) -> Option<(Vec3, [f64; 3], f64)> {
    let a = v[0] - ray.origin;
    let b = v[1] - ray.origin;
    let c = v[2] - ray.origin;
    let d = ray.dir;
    let w2 = d.dot(a.cross(b)); // edge v0 v1, opposite v2
    let w0 = d.dot(b.cross(c)); // edge v1 v2, opposite v0
    let w1 = d.dot(c.cross(a)); // edge v2 v0, opposite v1
    if (w0 < 0.0 || w1 < 0.0 || w2 < 0.0) && (w0 > 0.0 || w1 > 0.0 || w2 > 0.0) {
        return None;
    }
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    let n = e1.cross(e2);
    let dn = d.dot(n);
    if is_parallel(dn, e1, e2, d) {
        return None;
    }
    Some((n, [w0, w1, w2], dn))
}

/// Segura-Feito as a nearest-hit test: the sign test, then t from the plane and (u, v)
/// from the triple products.
#[inline]
pub fn segura_feito(ray: &Ray, v: &[Vec3; 3], t_max: f64) -> Option<(f64, [f64; 2])> {
    let (n, [w0, w1, w2], dn) = segura_feito_edges(ray, v)?;
    let t = n.dot(v[0] - ray.origin) / dn;
    if !(t > T_HIT_MIN && t < t_max) {
        return None;
    }
    let inv = 1.0 / (w0 + w1 + w2);
    Some((t, [w1 * inv, w2 * inv]))
}

/// Segura-Feito as an any-hit test on the segment from `o` to `o + t_max·d` (to infinity
/// when `t_max` is infinite): the origin and the segment's end lie strictly on opposite
/// sides of the plane. Decided from signs only; no t is formed.
#[inline]
pub fn segura_feito_occluded(ray: &Ray, v: &[Vec3; 3], t_max: f64) -> bool {
    let Some((n, _, dn)) = segura_feito_edges(ray, v) else {
        return false;
    };
    // Signed volumes [q, v0, v1, v2] ∝ n·(q − v0) for q = o and q = o + t_max·d.
    let side_o = n.dot(ray.origin - v[0]);
    let end = ray.at(t_max);
    let side_end = if end.is_finite() {
        n.dot(end - v[0])
    } else {
        dn // the segment reaches infinity: only the direction's side counts
    };
    (side_o < 0.0 && side_end > 0.0) || (side_o > 0.0 && side_end < 0.0)
}

/// Woop-Benthin-Wald watertight test with the ray's shear precomputed.
#[inline]
pub fn watertight(sr: &ShearedRay, v: &[Vec3; 3], t_max: f64) -> Option<(f64, [f64; 2])> {
    // (kx, ky, kz) by `ShearedRay::perm`: kz = perm / 2, kx and ky follow it cyclically,
    // swapped when perm is odd.
    match sr.perm {
        0 => watertight_in::<1, 2, 0>(sr, v, t_max),
        1 => watertight_in::<2, 1, 0>(sr, v, t_max),
        2 => watertight_in::<2, 0, 1>(sr, v, t_max),
        3 => watertight_in::<0, 2, 1>(sr, v, t_max),
        4 => watertight_in::<0, 1, 2>(sr, v, t_max),
        _ => watertight_in::<1, 0, 2>(sr, v, t_max),
    }
}

/// `watertight` for the permutation (KX, KY, KZ).
#[inline(always)]
fn watertight_in<const KX: usize, const KY: usize, const KZ: usize>(
    sr: &ShearedRay,
    v: &[Vec3; 3],
    t_max: f64,
) -> Option<(f64, [f64; 2])> {
    let (ax, ay, az) = sr.shear::<KX, KY, KZ>(v[0]);
    let (bx, by, bz) = sr.shear::<KX, KY, KZ>(v[1]);
    let (cx, cy, cz) = sr.shear::<KX, KY, KZ>(v[2]);
    // Edge functions: twice the signed areas of (O, B, C), (O, C, A), (O, A, B). The ray
    // misses when two of them have strictly opposite signs, so a pair that already does
    // decides without the third (the full test below would reject it the same way).
    let u = diff_of_products(cx, by, cy, bx);
    let w = diff_of_products(ax, cy, ay, cx);
    if (u < 0.0 && w > 0.0) || (u > 0.0 && w < 0.0) {
        return None;
    }
    let x = diff_of_products(bx, ay, by, ax);
    if (u < 0.0 || w < 0.0 || x < 0.0) && (u > 0.0 || w > 0.0 || x > 0.0) {
        return None;
    }
    let det = u + w + x;
    if det == 0.0 {
        return None; // edge-on, or all three zero
    }
    let tt = sr.s[2] * (u * az + w * bz + x * cz);
    let inv = 1.0 / det;
    let t = tt * inv;
    (t > T_HIT_MIN && t < t_max).then_some((t, [w * inv, x * inv]))
}

/// Dispatch to the selected test. `sr` must be `ShearedRay::new(ray)`.
#[inline]
pub fn intersect_with(
    alg: TriangleAlgorithm,
    ray: &Ray,
    sr: &ShearedRay,
    v: &[Vec3; 3],
    t_max: f64,
) -> Option<(f64, [f64; 2])> {
    match alg {
        TriangleAlgorithm::MollerTrumbore => moller_trumbore(ray, v, t_max),
        TriangleAlgorithm::Badouel => badouel(ray, v, t_max),
        TriangleAlgorithm::SeguraFeito => segura_feito(ray, v, t_max),
        TriangleAlgorithm::Watertight => watertight(sr, v, t_max),
    }
}

/// Any hit in `(T_HIT_MIN, t_max)` with the selected test (Segura-Feito uses its
/// point-free segment form).
#[inline]
pub fn occluded_with(alg: TriangleAlgorithm, ray: &Ray, sr: &ShearedRay, v: &[Vec3; 3], t_max: f64) -> bool {
    match alg {
        TriangleAlgorithm::SeguraFeito => segura_feito_occluded(ray, v, t_max),
        _ => intersect_with(alg, ray, sr, v, t_max).is_some(),
    }
}

/// Whether a triangle has (numerically) zero area, relative to its edge lengths.
#[inline]
pub fn is_degenerate(v: &[Vec3; 3]) -> bool {
    let e1 = v[1] - v[0];
    let e2 = v[2] - v[0];
    // Squared, so no square root: |e1 × e2| ≤ ε·|e1|·|e2| (the sine of the angle at v0).
    let area2 = e1.cross(e2).length_squared();
    area2 <= PARALLEL_EPS * PARALLEL_EPS * e1.length_squared() * e2.length_squared() || area2.is_nan()
}

/// A triangle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Triangle {
    /// Vertices, counter-clockwise around the normal.
    pub v: [Vec3; 3],
    /// Intersection routine.
    pub algorithm: TriangleAlgorithm,
}

impl Triangle {
    /// A triangle from three points, with the default (watertight) test.
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> Self {
        Triangle { v: [a, b, c], algorithm: TriangleAlgorithm::default() }
    }

    /// The same triangle with another test.
    pub fn with_algorithm(self, algorithm: TriangleAlgorithm) -> Self {
        Triangle { algorithm, ..self }
    }

    /// The unnormalised normal (twice the area).
    pub fn raw_normal(&self) -> Vec3 {
        (self.v[1] - self.v[0]).cross(self.v[2] - self.v[0])
    }

    /// Nearest hit; `uv` are the barycentrics (u, v) of v1 and v2.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        if self.algorithm == TriangleAlgorithm::Watertight && self.is_degenerate() {
            return None;
        }
        let sr = ShearedRay::new(ray);
        intersect_with(self.algorithm, ray, &sr, &self.v, t_max).map(|(t, uv)| Hit { t, uv, prim: 0 })
    }

    /// Any hit (shadow feelers).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        if self.algorithm == TriangleAlgorithm::Watertight && self.is_degenerate() {
            return false;
        }
        let sr = ShearedRay::new(ray);
        occluded_with(self.algorithm, ray, &sr, &self.v, t_max)
    }

    /// Surface record: the face normal, barycentric uv.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &Hit) -> LocalSurface {
        let [u, v] = hit.uv;
        let p = self.v[0] * (1.0 - u - v) + self.v[1] * u + self.v[2] * v;
        LocalSurface::flat(p, self.raw_normal().normalize(), hit.uv)
    }

    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(self.v[0], self.v[1]).grow(self.v[2])
    }

    /// Whether the triangle has (numerically) zero area.
    pub fn is_degenerate(&self) -> bool {
        is_degenerate(&self.v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::testing::{random_rays_stay_in_bounds, Rng};
    use crate::shapes::Shape;

    const INF: f64 = f64::INFINITY;

    /// The watertight test as it was written before the per-permutation copies: the
    /// permutation picked at run time from an array, and all three edge functions computed
    /// before the sign test.
    fn watertight_reference(ray: &Ray, v: &[Vec3; 3], t_max: f64) -> Option<(f64, [f64; 2])> {
        let d = ray.dir.to_array();
        let kz = crate::math::max_axis(ray.dir).min(2);
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        let sz = 1.0 / d[kz];
        let (sx, sy) = (d[kx] * sz, d[ky] * sz);
        let shear = |p: Vec3| {
            let a = (p - ray.origin).to_array();
            (a[kx] - sx * a[kz], a[ky] - sy * a[kz], a[kz])
        };
        let ((ax, ay, az), (bx, by, bz), (cx, cy, cz)) = (shear(v[0]), shear(v[1]), shear(v[2]));
        let u = diff_of_products(cx, by, cy, bx);
        let w = diff_of_products(ax, cy, ay, cx);
        let x = diff_of_products(bx, ay, by, ax);
        if (u < 0.0 || w < 0.0 || x < 0.0) && (u > 0.0 || w > 0.0 || x > 0.0) {
            return None;
        }
        let det = u + w + x;
        if det == 0.0 {
            return None;
        }
        let inv = 1.0 / det;
        let t = sz * (u * az + w * bz + x * cz) * inv;
        (t > T_HIT_MIN && t < t_max).then_some((t, [w * inv, x * inv]))
    }

    #[test]
    fn watertight_matches_its_runtime_permuted_reference_bit_for_bit() {
        // Random triangles and rays aimed at them (hits, edges, misses), with the dominant
        // axis and its sign spread over all six permutations; also rays aimed exactly at
        // vertices and edge midpoints, where the early exit on two edge functions meets
        // the zero cases.
        let mut rng = Rng(0x7E57);
        let mut seen = [0usize; 6];
        let mut hits = 0;
        for k in 0..60_000 {
            let p = |rng: &mut Rng| Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - Vec3::splat(2.0);
            let v = [p(&mut rng), p(&mut rng), p(&mut rng)];
            let o = p(&mut rng) * 3.0;
            let (a, b) = (rng.next(), rng.next());
            let target = match k % 4 {
                0 => v[k % 3],
                1 => (v[0] + v[1]) * 0.5,
                _ => v[0] + (v[1] - v[0]) * a * 1.2 + (v[2] - v[0]) * b * 1.2,
            };
            if target == o {
                continue;
            }
            let ray = Ray::new(o, target - o);
            let sr = ShearedRay::new(&ray);
            seen[sr.perm as usize] += 1;
            let t_max = if k % 5 == 0 { 1.0 + rng.next() } else { INF };
            let got = watertight(&sr, &v, t_max);
            let want = watertight_reference(&ray, &v, t_max);
            hits += got.is_some() as usize;
            let bits = |r: Option<(f64, [f64; 2])>| r.map(|(t, [u, w])| [t.to_bits(), u.to_bits(), w.to_bits()]);
            assert_eq!(bits(got), bits(want), "ray {ray:?} triangle {v:?}");
        }
        assert!(seen.iter().all(|&n| n > 5000), "permutations {seen:?}");
        assert!(hits > 10_000 && hits < 50_000, "hits {hits}");
    }

    fn tri() -> [Vec3; 3] {
        [Vec3::new(0.0, 0.0, 2.0), Vec3::new(1.0, 0.0, 2.0), Vec3::new(0.0, 1.0, 2.0)]
    }

    fn run(alg: TriangleAlgorithm, v: [Vec3; 3], ray: Ray) -> Option<Hit> {
        let t = Triangle { v, algorithm: alg };
        let h = t.intersect(&ray, INF);
        assert_eq!(h.is_some(), t.occluded(&ray, INF), "{alg:?} occluded disagrees");
        h
    }

    fn assert_hit(alg: TriangleAlgorithm, h: Option<Hit>, t: f64, uv: [f64; 2], tol: f64) {
        let h = h.unwrap_or_else(|| panic!("{alg:?} missed"));
        assert!((h.t - t).abs() <= tol * t, "{alg:?}: t = {} not {t}", h.t);
        assert!(
            (h.uv[0] - uv[0]).abs() <= tol && (h.uv[1] - uv[1]).abs() <= tol,
            "{alg:?}: uv = {:?} not {uv:?}",
            h.uv
        );
    }

    #[test]
    fn hit_with_analytic_t_and_barycentrics() {
        for alg in TriangleAlgorithm::ALL {
            let r = Ray::new(Vec3::new(0.25, 0.5, 0.0), Vec3::Z);
            let h = run(alg, tri(), r);
            assert_hit(alg, h, 2.0, [0.25, 0.5], 1e-15);
            let s = Triangle::new(tri()[0], tri()[1], tri()[2]).surface(&r, &h.unwrap());
            assert_eq!(s.n, Vec3::Z);
            assert!((s.p - Vec3::new(0.25, 0.5, 2.0)).length() < 1e-15);
            // A non-unit direction halves t, same point.
            let r2 = Ray::new(r.origin, Vec3::Z * 4.0);
            assert_hit(alg, run(alg, tri(), r2), 0.5, [0.25, 0.5], 1e-15);
        }
    }

    #[test]
    fn skewed_triangle_oblique_rays_match_the_analytic_point() {
        let v = [Vec3::new(1.0, -2.0, 0.5), Vec3::new(3.0, 1.0, -1.0), Vec3::new(-1.0, 2.0, 2.0)];
        let mut rng = Rng(7);
        for _ in 0..200 {
            let (u, w) = (rng.next(), rng.next());
            let (u, w) = if u + w > 1.0 { (1.0 - u, 1.0 - w) } else { (u, w) };
            let p = v[0] * (1.0 - u - w) + v[1] * u + v[2] * w;
            let o = p + rng.dir() * 5.0;
            let d = (p - o) * 0.7; // non-unit: t = 1/0.7
            for alg in TriangleAlgorithm::ALL {
                assert_hit(alg, run(alg, v, Ray::new(o, d)), 1.0 / 0.7, [u, w], 1e-12);
            }
        }
    }

    #[test]
    fn edges_and_vertices_are_hits() {
        let cases = [
            (Vec3::new(0.5, 0.0, 0.0), [0.5, 0.0]), // edge v0 v1
            (Vec3::new(0.0, 0.5, 0.0), [0.0, 0.5]), // edge v2 v0
            (Vec3::new(0.5, 0.5, 0.0), [0.5, 0.5]), // edge v1 v2
            (Vec3::new(0.0, 0.0, 0.0), [0.0, 0.0]), // vertex v0
            (Vec3::new(1.0, 0.0, 0.0), [1.0, 0.0]), // vertex v1
            (Vec3::new(0.0, 1.0, 0.0), [0.0, 1.0]), // vertex v2
        ];
        for alg in TriangleAlgorithm::ALL {
            for (o, uv) in cases {
                assert_hit(alg, run(alg, tri(), Ray::new(o, Vec3::Z)), 2.0, uv, 1e-15);
            }
        }
    }

    #[test]
    fn miss_parallel_behind_backface_and_t_max() {
        for alg in TriangleAlgorithm::ALL {
            let miss = Ray::new(Vec3::new(0.6, 0.6, 0.0), Vec3::Z);
            assert!(run(alg, tri(), miss).is_none(), "{alg:?} outside");
            let just_out = Ray::new(Vec3::new(-1e-12, 0.5, 0.0), Vec3::Z);
            assert!(run(alg, tri(), just_out).is_none(), "{alg:?} just outside");
            let par = Ray::new(Vec3::new(0.2, 0.2, 0.0), Vec3::X);
            assert!(run(alg, tri(), par).is_none(), "{alg:?} parallel");
            let in_plane = Ray::new(Vec3::new(-1.0, 0.2, 2.0), Vec3::X);
            assert!(run(alg, tri(), in_plane).is_none(), "{alg:?} in the plane");
            // Two-sided: from behind it hits at the same distance.
            let back = Ray::new(Vec3::new(0.2, 0.2, 4.0), -Vec3::Z);
            assert_hit(alg, run(alg, tri(), back), 2.0, [0.2, 0.2], 1e-15);
            let away = Ray::new(Vec3::new(0.2, 0.2, 4.0), Vec3::Z);
            assert!(run(alg, tri(), away).is_none(), "{alg:?} behind the origin");
            let t = Triangle { v: tri(), algorithm: alg };
            let r = Ray::new(Vec3::new(0.2, 0.2, 0.0), Vec3::Z);
            assert!(t.intersect(&r, 1.999).is_none() && !t.occluded(&r, 1.999));
            assert!(t.intersect(&r, 2.001).is_some() && t.occluded(&r, 2.001));
        }
    }

    #[test]
    fn degenerate_triangles_never_hit_and_never_nan() {
        let degenerate = [
            [Vec3::ZERO, Vec3::X, Vec3::X * 2.0], // collinear
            [Vec3::ZERO, Vec3::ZERO, Vec3::Y],    // two equal vertices
            [Vec3::ONE, Vec3::ONE, Vec3::ONE],    // a point
            [Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.3, 0.6, 0.9), Vec3::new(0.7, 1.4, 2.1)],
        ];
        let mut rng = Rng(3);
        for v in degenerate {
            assert!(is_degenerate(&v));
            for alg in TriangleAlgorithm::ALL {
                let t = Triangle { v, algorithm: alg };
                let aimed = Ray::new(Vec3::new(0.5, 0.0, -1.0), Vec3::Z);
                assert!(t.intersect(&aimed, INF).is_none(), "{alg:?} {v:?}");
                for _ in 0..200 {
                    let r = Ray::new(rng.dir() * 3.0, rng.dir());
                    assert!(t.intersect(&r, INF).is_none() && !t.occluded(&r, INF));
                }
            }
        }
    }

    #[test]
    fn random_rays_and_reintersection() {
        let v = [Vec3::new(-1.0, 0.0, 0.3), Vec3::new(1.0, 0.5, -0.2), Vec3::new(0.0, 1.2, 0.1)];
        for alg in TriangleAlgorithm::ALL {
            let s = Shape::Triangle(Triangle { v, algorithm: alg });
            assert!(random_rays_stay_in_bounds(&s, 11, 2000) > 100, "{alg:?}");
        }
    }

    #[test]
    fn segura_feito_segment_matches_the_nearest_hit() {
        let v = tri();
        let mut rng = Rng(5);
        for _ in 0..2000 {
            let o = Vec3::new(rng.next(), rng.next(), 4.0 * rng.next());
            let d = Vec3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
            let r = Ray::new(o, d);
            let t_max = 10.0 * rng.next();
            let near = segura_feito(&r, &v, t_max).is_some();
            assert_eq!(segura_feito_occluded(&r, &v, t_max), near);
            let mt = moller_trumbore(&r, &v, t_max).is_some();
            assert_eq!(mt, near);
        }
    }
}
