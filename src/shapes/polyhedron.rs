//! Convex polyhedron: the intersection of half-spaces nᵢ·p ≤ dᵢ (unit outward normals nᵢ),
//! intersected by clipping the ray's parameter interval against each plane (E. Haines,
//! "Fast Ray–Convex Polyhedron Intersection", Graphics Gems II, 1991, pp. 247–250; the
//! slab method of Kay & Kajiya 1986 with one plane per face).
//!
//! For plane i, with vₙ = nᵢ·d and v_d = dᵢ − nᵢ·o (positive when the origin is on the
//! inner side): a ray parallel to the plane (vₙ = 0) misses when the origin is outside
//! (v_d < 0) and is not limited otherwise; else t = v_d/vₙ enters the solid when vₙ < 0
//! (the entry is the largest such t) and leaves it when vₙ > 0 (the exit is the smallest).
//! The ray meets the solid when entry ≤ exit; the hit is the entry, or from inside the
//! exit, and its face is the plane that gave it. A single convex solid has no cracks
//! between its faces, so edges and vertices need no care of their own.
//!
//! At load the planes are checked to enclose a bounded solid with an interior (every
//! direction is stopped by some face; some vertex exists), and its vertices (the points
//! where three planes meet inside all the others) give the bounds.
//!
//! ```toml
//! [[object]]
//! shape = "polyhedron"
//! # [nx, ny, nz, d]: the half-space nx·x + ny·y + nz·z ≤ d; n of any non-zero length
//! # (normalised with d); at least 4 planes, at most 64
//! planes = [[0, -1, 0, 0], [0, 1, 0, 1], [-1, 0, 0, 1], [1, 0, 0, 1], [0, 0, -1, 1], [0, 0, 1, 1]]
//! ```

use super::{Hit, LocalSurface, Plane};
use crate::accel::Aabb;
use crate::math::fp::{self, T_HIT_MIN};
use crate::math::{Frame, Ray, Vec3};

/// Most planes a polyhedron may have (the vertex search at load visits every triple).
pub const POLYHEDRON_MAX_PLANES: usize = 64;

/// The load-time tolerance ([`fp::POLYHEDRON_LOAD_REL`]).
const LOAD_TOL: f64 = fp::POLYHEDRON_LOAD_REL;

/// A bounded convex polyhedron. Each face is the [`Plane`] of its boundary, with its
/// unit normal outward: the solid is the side n·p ≤ offset of every one.
#[derive(Clone, Debug, PartialEq)]
pub struct Polyhedron {
    planes: Vec<Plane>,
    bounds: Aabb,
}

impl Polyhedron {
    /// The solid ⋂ {p : nᵢ·p ≤ dᵢ} of `[nx, ny, nz, d]` rows, or why it is not a bounded
    /// solid with an interior.
    pub fn new(rows: &[[f64; 4]]) -> Result<Self, String> {
        if rows.len() < 4 || rows.len() > POLYHEDRON_MAX_PLANES {
            return Err(format!("a polyhedron needs 4 to {POLYHEDRON_MAX_PLANES} planes (got {})", rows.len()));
        }
        let mut planes = Vec::with_capacity(rows.len());
        for (i, r) in rows.iter().enumerate() {
            let n = Vec3::new(r[0], r[1], r[2]);
            let len = n.length();
            if !(len > 0.0 && len.is_finite() && r[3].is_finite()) {
                return Err(format!("plane {} needs a finite, non-zero normal and a finite d", i + 1));
            }
            planes.push(Plane { normal: n / len, offset: r[3] / len });
        }
        // Bounded: no direction v ≠ 0 with nᵢ·v ≤ 0 for every i. Such a cone, when not
        // {0}, has an edge where two planes through the origin meet (v = ±nᵢ × nⱼ), or
        // holds a whole line when the normals do not span space (checked by the vertices
        // below: three independent normals are needed for any vertex).
        for i in 0..planes.len() {
            for j in i + 1..planes.len() {
                let c = planes[i].normal.cross(planes[j].normal);
                if c.length() < LOAD_TOL {
                    continue;
                }
                let c = c.normalize();
                for v in [c, -c] {
                    if planes.iter().all(|p| p.normal.dot(v) <= LOAD_TOL) {
                        // Whole components print as such: the common case, an open axis.
                        let c = v.to_array().map(|x| if x.abs() < LOAD_TOL { 0.0 } else { x });
                        return Err(format!(
                            "the planes do not enclose a bounded solid (open towards [{}, {}, {}])",
                            c[0], c[1], c[2]
                        ));
                    }
                }
            }
        }
        let scale = planes.iter().map(|p| p.offset.abs()).fold(1.0, f64::max);
        let mut bounds = Aabb::EMPTY;
        let mut vertices = 0;
        for i in 0..planes.len() {
            for j in i + 1..planes.len() {
                for k in j + 1..planes.len() {
                    let Some(p) = meet(&planes[i], &planes[j], &planes[k]) else { continue };
                    if planes.iter().all(|h| h.normal.dot(p) - h.offset <= LOAD_TOL * scale) {
                        bounds = bounds.grow(p);
                        vertices += 1;
                    }
                }
            }
        }
        if vertices < 4 || (bounds.max - bounds.min).min_element() <= LOAD_TOL * scale {
            return Err("the planes enclose no solid (empty or flat)".into());
        }
        // Widened by the tolerance the vertices were accepted with.
        let pad = Vec3::splat(2.0 * LOAD_TOL * scale);
        Ok(Polyhedron { planes, bounds: Aabb::new(bounds.min - pad, bounds.max + pad) })
    }

    /// The faces.
    pub fn planes(&self) -> &[Plane] {
        &self.planes
    }

    /// Nearest hit; `prim` is the face's index.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let (mut t0, mut t1) = (f64::NEG_INFINITY, t_max);
        let (mut f0, mut f1) = (0u32, u32::MAX);
        for (i, h) in self.planes.iter().enumerate() {
            let vn = h.normal.dot(ray.dir);
            let vd = h.offset - h.normal.dot(ray.origin);
            if vn < 0.0 {
                let t = vd / vn;
                if t > t0 {
                    (t0, f0) = (t, i as u32);
                }
            } else if vn > 0.0 {
                let t = vd / vn;
                if t < t1 {
                    (t1, f1) = (t, i as u32);
                }
            } else if vd < 0.0 {
                return None; // parallel to the face and outside it
            }
            // Empty interval, or it ends before the ray starts: no hit.
            if t0 > t1 || t1 <= T_HIT_MIN {
                return None;
            }
        }
        if t0 > T_HIT_MIN {
            // t0 ≤ t1 ≤ t_max here; the range is open at t_max.
            (t0 < t_max).then_some(Hit { t: t0, uv: [0.0; 2], prim: f0 })
        } else if f1 != u32::MAX {
            // From inside: the exit (t1 < t_max, set by a face).
            Some(Hit { t: t1, uv: [0.0; 2], prim: f1 })
        } else {
            None
        }
    }

    /// The point (moved onto its face's plane), the face's outward normal, and uv along
    /// the face's frame (scene units).
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let h = self.planes[(hit.prim as usize).min(self.planes.len() - 1)];
        let p = ray.at(hit.t);
        let p = p + (h.offset - h.normal.dot(p)) * h.normal;
        let f = Frame::from_normal(h.normal);
        LocalSurface::flat(p, h.normal, [p.dot(f.s), p.dot(f.t)])
    }

    /// Bounds (the vertices' box).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
}

/// The point where three planes meet (Cramer's rule), or `None` when two are parallel or
/// all three share a line.
fn meet(a: &Plane, b: &Plane, c: &Plane) -> Option<Vec3> {
    let bc = b.normal.cross(c.normal);
    let det = a.normal.dot(bc);
    if det.abs() < LOAD_TOL {
        return None;
    }
    Some((a.offset * bc + b.offset * c.normal.cross(a.normal) + c.offset * a.normal.cross(b.normal)) / det)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{testing, Shape};

    /// The unit cube [−1, 1]³ as six half-spaces, the normals scaled to test normalising.
    fn cube() -> Polyhedron {
        Polyhedron::new(&[
            [2.0, 0.0, 0.0, 2.0],
            [-1.0, 0.0, 0.0, 1.0],
            [0.0, 3.0, 0.0, 3.0],
            [0.0, -1.0, 0.0, 1.0],
            [0.0, 0.0, 1.0, 1.0],
            [0.0, 0.0, -0.5, 0.5],
        ])
        .unwrap()
    }

    /// The peers' glass prism: a triangular prism 1.8 long in x, with an equilateral
    /// cross-section of side 1.2 (apex at y = 0.6·√3), as five planes.
    fn prism() -> Polyhedron {
        let h = 0.6 * 3f64.sqrt();
        Polyhedron::new(&[
            [-1.0, 0.0, 0.0, 0.9],
            [1.0, 0.0, 0.0, 0.9],
            [0.0, -1.0, 0.0, 0.0],
            // The slanted faces through (0, h, 0) and (0, 0, ±0.6).
            [0.0, 0.6, h, 0.6 * h],
            [0.0, 0.6, -h, 0.6 * h],
        ])
        .unwrap()
    }

    #[test]
    fn a_cube_of_planes_is_hit_where_the_box_is() {
        let c = cube();
        assert_eq!(c.bounds().min, Vec3::splat(-1.0 - 2e-9));
        let b = crate::shapes::AaBox { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let mut rng = testing::Rng(5);
        let mut hits = 0;
        for _ in 0..4000 {
            let o = rng.dir() * 3.0 * (0.2 + rng.next());
            let ray = Ray::new(o, rng.dir() * (0.5 + rng.next()));
            let (a, e) = (c.intersect(&ray, 10.0), b.intersect(&ray, 10.0));
            assert_eq!(a.is_some(), e.is_some(), "{ray:?}");
            if let (Some(a), Some(e)) = (a, e) {
                hits += 1;
                assert!((a.t - e.t).abs() < 1e-12 * e.t.max(1.0), "{ray:?}: {} against {}", a.t, e.t);
                let (sa, se) = (c.surface(&ray, &a), b.surface(&ray, &e));
                assert!((sa.n - se.n).length() < 1e-15 && (sa.p - se.p).length() < 1e-12, "{ray:?}");
            }
        }
        // A floor, not a count: enough of the rays hit that hits are compared, not only misses.
        assert!(hits > 1000, "{hits}");
    }

    #[test]
    fn the_prism_is_entered_and_left_at_its_faces() {
        let p = prism();
        let h = 0.6 * 3f64.sqrt();
        let b = p.bounds();
        assert!(
            (b.min - Vec3::new(-0.9, 0.0, -0.6)).length() < 1e-8 && (b.max - Vec3::new(0.9, h, 0.6)).length() < 1e-8
        );
        // Along −z at height y: the slanted faces are at z = ±0.6·(1 − y/h).
        let y = 0.4;
        let half = 0.6 * (1.0 - y / h);
        let ray = Ray::new(Vec3::new(0.2, y, 5.0), -Vec3::Z);
        let hit = p.intersect(&ray, f64::INFINITY).unwrap();
        assert!((hit.t - (5.0 - half)).abs() < 1e-14, "{}", hit.t);
        let s = p.surface(&ray, &hit);
        // The face normal (0, 0.6, h)/1.2: 30° from +z towards +y.
        assert!((s.n - Vec3::new(0.0, 0.5, 0.75f64.sqrt())).length() < 1e-15, "{:?}", s.n);
        // From inside, the exit on the far face; a segment that stops short misses.
        let inside = Ray::new(Vec3::new(0.2, y, 0.0), -Vec3::Z);
        let exit = p.intersect(&inside, f64::INFINITY).unwrap();
        assert!((exit.t - half).abs() < 1e-14);
        assert!(p.intersect(&inside, 0.9 * half).is_none());
        // A segment that ends exactly at the entry (t = 4 to the cube's face z = 1) does
        // not reach it: the range is open at t_max, as the box's is.
        let c = cube();
        let ray = Ray::new(Vec3::new(0.25, 0.5, 5.0), -Vec3::Z);
        assert_eq!(c.intersect(&ray, 4.0), None);
        assert_eq!(c.intersect(&ray, 4.0 + 1e-12).map(|h| h.t), Some(4.0));
        // Above the apex, and parallel to the base just below it: misses.
        assert!(p.intersect(&Ray::new(Vec3::new(0.0, h + 0.01, 5.0), -Vec3::Z), f64::INFINITY).is_none());
        assert!(p.intersect(&Ray::new(Vec3::new(-5.0, -1e-9, 0.0), Vec3::X), f64::INFINITY).is_none());
        // The shared checks run on the rays that hit; the floor makes sure there are some.
        assert!(testing::random_rays_stay_in_bounds(&Shape::Polyhedron(Box::new(p)), 9, 3000) > 500);
    }

    #[test]
    fn hard_rays_at_the_cube_of_planes_get_the_slab_boxs_answers() {
        // 10⁵ seeded hard rays at [−1, 1]³ as six planes and as the slab box: aimed at
        // points on edges and corners pushed 10⁻¹⁰…10⁻² off them (in or out), grazing a
        // face at that height or exactly in its plane with the direction in it, from
        // inside, and from 10²–10⁵ sizes away. A wrong answer (the README's measure of
        // the curved shapes) is a hit/miss disagreement or |Δt|·|d| / size > 1e-7.
        let (c, b) = (cube(), crate::shapes::AaBox { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) });
        let mut rng = testing::Rng(29);
        let (mut wrong, mut hits) = (0, 0);
        for k in 0..100_000 {
            let off = 10f64.powf(-2.0 - 8.0 * rng.next()) * if rng.next() < 0.5 { -1.0 } else { 1.0 };
            let a = (k % 3, (k + 1) % 3, (k + 2) % 3);
            let sign = |r: f64| if r < 0.5 { -1.0 } else { 1.0 };
            let mut p = [0.0; 3];
            let ray = match k % 4 {
                // An edge (two coordinates at ±1) or, one in eight, a corner, pushed off.
                0 | 1 => {
                    p[a.0] = sign(rng.next()) * (1.0 + off);
                    p[a.1] = sign(rng.next()) * (1.0 + off);
                    p[a.2] = if k % 32 == 0 { sign(rng.next()) * (1.0 + off) } else { 2.0 * rng.next() - 1.0 };
                    let target = Vec3::from_array(p);
                    let o = target + rng.dir() * 10f64.powf(2.0 + 3.0 * rng.next());
                    Ray::new(o, target - o)
                }
                // Grazing a face: the origin beside it at the offset (or exactly in its
                // plane), the direction in the face's plane.
                2 => {
                    p[a.0] = sign(rng.next()) * (1.0 + if k % 8 == 2 { 0.0 } else { off });
                    p[a.1] = -5.0;
                    p[a.2] = 2.0 * rng.next() - 1.0;
                    let mut d = [0.0; 3];
                    d[a.1] = 1.0;
                    d[a.2] = rng.next() - 0.5;
                    Ray::new(Vec3::from_array(p), Vec3::from_array(d))
                }
                // From inside, any direction and length.
                _ => Ray::new(rng.dir() * 0.99 * rng.next(), rng.dir() * 10f64.powf(4.0 * rng.next() - 2.0)),
            };
            let (x, y) = (c.intersect(&ray, f64::INFINITY), b.intersect(&ray, f64::INFINITY));
            hits += y.is_some() as usize;
            let bad = match (x, y) {
                (Some(x), Some(y)) => (x.t - y.t).abs() * ray.dir.length() / 2.0 > 1e-7,
                (None, None) => false,
                _ => true,
            };
            if bad {
                wrong += 1;
                eprintln!("{ray:?}: {x:?} against {y:?}");
            }
        }
        assert_eq!(wrong, 0);
        // The 25 000 rays from inside all hit, and about half the edge rays are aimed at
        // points inside: the floor makes sure both kinds were compared as hits.
        assert!(hits > 30_000, "{hits}");
    }

    #[test]
    fn planes_that_enclose_no_bounded_solid_are_refused() {
        // Three planes, an open slab stack, a flat or empty set, a zero normal.
        let open = [[1.0, 0.0, 0.0, 1.0], [-1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [0.0, -1.0, 0.0, 1.0]];
        assert!(Polyhedron::new(&open[..3]).unwrap_err().contains("4 to 64"));
        assert!(Polyhedron::new(&open).unwrap_err().contains("bounded"), "{:?}", Polyhedron::new(&open));
        let mut empty =
            cube().planes().iter().map(|h| [h.normal.x, h.normal.y, h.normal.z, h.offset]).collect::<Vec<_>>();
        empty[0][3] = -1.5; // x ≤ −1.5 and x ≥ −1
        assert!(Polyhedron::new(&empty).unwrap_err().contains("no solid"));
        empty[0][3] = -1.0; // x = −1 exactly: flat
        assert!(Polyhedron::new(&empty).unwrap_err().contains("no solid"));
        let mut zero = open.to_vec();
        zero.push([0.0, 0.0, 0.0, 1.0]);
        assert!(Polyhedron::new(&zero).unwrap_err().contains("plane 5"));
    }
}
