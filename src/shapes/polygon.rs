//! Planar polygon with n ≥ 3 vertices v₀ … vₙ₋₁ (closed by the edge vₙ₋₁ v₀), possibly
//! non-convex and self-intersecting.
//!
//! The ray meets the plane n·(p − v₀) = 0 at t = n·(v₀ − o)/(n·d); the hit point is then
//! tested in 2D after dropping the dominant axis of n, the projection that keeps the most
//! area (Haines, "Point in polygon strategies", Graphics Gems IV, 1994). Two fill rules:
//! - `even_odd`: the crossing count (Jordan curve test): inside when a half-line from the
//!   point crosses the boundary an odd number of times;
//! - `nonzero`: the winding number (Sunday 2001, "Inclusion of a point in a polygon";
//!   Hormann & Agathos 2001, "The point in polygon problem for arbitrary polygons"): inside
//!   when the boundary winds around the point a non-zero number of times.
//!
//! The two differ only where the boundary overlaps itself: the centre pentagon of a
//! five-point star {5/2} has winding number 2, so it is outside under `even_odd` and inside
//! under `nonzero`. Both count the same edges (the winding number's parity is the crossing
//! count's), so on a simple polygon they agree everywhere.
//!
//! Points on the boundary follow the half-open crossing rule: the half-line runs along +u
//! in the projected (u, v) plane, an edge straddles it when exactly one endpoint has v > 0
//! (so a vertex at v = 0 counts as below), and an edge is crossed only when the point lies
//! strictly on its left or right as the orientation says, decided with an exact sign
//! (`fp::diff_of_products`). A point exactly on an edge thus belongs to the polygon on the
//! edge's −u / −v side, like the top-left rule of rasterisers: of two coplanar polygons
//! sharing an edge, each point of that edge is in exactly one. (A single square owns its
//! low-u and low-v edges, not the other two.)
//!
//! The polygon is validated on construction: at least three finite vertices, not all
//! collinear (`fp::POLYGON_DEGENERATE_EPS`), and all within `fp::COPLANAR_EPS` of one
//! plane. The normal is oriented so the vertices run counter-clockwise around it (by
//! Newell's area vector; for a figure-of-eight, whose area vector vanishes, the sign is
//! that of the first well-spread vertex triple). It is the normal on both sides (an open
//! surface).
//!
//! ```toml
//! [[object]]
//! shape = "polygon"
//! vertices = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]   # ≥ 3, coplanar, in order
//! rule = "even_odd"   # or "nonzero"
//! ```

use std::sync::Arc;

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::{diff_of_products, COPLANAR_EPS, PARALLEL_EPS, POLYGON_DEGENERATE_EPS, T_HIT_MIN};
use crate::math::{max_axis, Frame, Ray, Vec3};

/// Which points of a self-overlapping polygon are inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum FillRule {
    /// Odd crossing count (Jordan curve test, Haines 1994).
    #[default]
    EvenOdd,
    /// Non-zero winding number (Sunday 2001).
    NonZero,
}

/// A planar polygon.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    verts: Arc<[Vec3]>,
    normal: Vec3,
    /// Projection axes (u, v): the two coordinates kept after dropping n's dominant axis.
    axes: [u8; 2],
    /// Inside rule.
    pub rule: FillRule,
}

impl Polygon {
    /// A validated polygon from its vertices in boundary order.
    pub fn new(vertices: &[Vec3], rule: FillRule) -> Result<Self, String> {
        let n = vertices.len();
        if n < 3 {
            return Err(format!("a polygon needs at least 3 vertices, got {n}"));
        }
        if let Some(i) = vertices.iter().position(|v| !v.is_finite()) {
            return Err(format!("polygon vertex {i} is not finite"));
        }
        let bounds = vertices.iter().fold(Aabb::EMPTY, |b, &v| b.grow(v));
        let extent = (bounds.max - bounds.min).length();
        // Plane from a well-spread triple: v0, the vertex farthest from it, and the vertex
        // farthest from the line through those two.
        let a = vertices[0];
        let farthest = |key: &dyn Fn(Vec3) -> f64| {
            (0..n).max_by(|&i, &j| key(vertices[i]).total_cmp(&key(vertices[j]))).unwrap_or(0)
        };
        let ib = farthest(&|p| (p - a).length_squared());
        let b = vertices[ib];
        let ic = farthest(&|c| (b - a).cross(c - a).length_squared());
        let cross = (b - a).cross(vertices[ic] - a);
        if cross.length() <= POLYGON_DEGENERATE_EPS * extent * extent {
            return Err("polygon is degenerate: its vertices are collinear or coincide".into());
        }
        let mut normal = cross.normalize();
        // Newell's area vector, relative to v0 for precision, fixes the orientation.
        let newell = (0..n).fold(Vec3::ZERO, |acc, i| acc + (vertices[i] - a).cross(vertices[(i + 1) % n] - a));
        if newell.dot(normal) < 0.0 {
            normal = -normal;
        }
        for (i, v) in vertices.iter().enumerate() {
            let dist = normal.dot(*v - a).abs();
            if dist > COPLANAR_EPS * extent {
                return Err(format!(
                    "polygon is not planar: vertex {i} lies {dist:e} off the plane through \
                     vertices 0, {ib} and {ic} (tolerance {:e})",
                    COPLANAR_EPS * extent
                ));
            }
        }
        let k = max_axis(normal);
        Ok(Polygon { verts: vertices.into(), normal, axes: [((k + 1) % 3) as u8, ((k + 2) % 3) as u8], rule })
    }

    /// The vertices, in boundary order.
    pub fn vertices(&self) -> &[Vec3] {
        &self.verts
    }

    /// Unit normal (vertices counter-clockwise around it).
    pub fn normal(&self) -> Vec3 {
        self.normal
    }

    /// The crossing count and the winding number of the boundary around `p` (a point in
    /// the plane), with the half-open rule of the module header.
    pub fn crossings_and_winding(&self, p: Vec3) -> (u32, i32) {
        // Arrays: a `DVec3` indexed at run time is a chain of branches per read.
        let (iu, iv) = ((self.axes[0] as usize).min(2), (self.axes[1] as usize).min(2));
        let p = p.to_array();
        let rel = |q: Vec3| {
            let q = q.to_array();
            (q[iu] - p[iu], q[iv] - p[iv])
        };
        let mut crossings = 0u32;
        let mut winding = 0i32;
        let mut prev = rel(self.verts[self.verts.len() - 1]);
        for &q in self.verts.iter() {
            let cur = rel(q);
            let (above0, above1) = (prev.1 > 0.0, cur.1 > 0.0);
            if above0 != above1 {
                // Sign of prev × cur: positive when an upward edge passes the point on +u.
                let side = diff_of_products(prev.0, cur.1, prev.1, cur.0);
                if above1 && side > 0.0 {
                    crossings += 1;
                    winding += 1;
                } else if above0 && side < 0.0 {
                    crossings += 1;
                    winding -= 1;
                }
            }
            prev = cur;
        }
        (crossings, winding)
    }

    /// Whether `p` (a point in the plane) is inside under the polygon's rule.
    #[inline]
    pub fn contains(&self, p: Vec3) -> bool {
        let (crossings, winding) = self.crossings_and_winding(p);
        match self.rule {
            FillRule::EvenOdd => crossings % 2 == 1,
            FillRule::NonZero => winding != 0,
        }
    }

    /// Nearest hit.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let denom = self.normal.dot(ray.dir);
        if denom.abs() < PARALLEL_EPS * ray.dir.length() || denom.is_nan() {
            return None;
        }
        let t = self.normal.dot(self.verts[0] - ray.origin) / denom;
        if !(t > T_HIT_MIN && t < t_max) {
            return None;
        }
        self.contains(ray.at(t)).then(|| Hit::at(t))
    }

    /// Surface record; uv are coordinates relative to v₀ in the plane's own frame.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        // Project back onto the plane: t carries rounding along the ray.
        let p = p - self.normal * self.normal.dot(p - self.verts[0]);
        let f = Frame::from_normal(self.normal);
        let r = p - self.verts[0];
        LocalSurface::flat(p, self.normal, [r.dot(f.s), r.dot(f.t)])
    }

    /// Bounds of the vertices.
    pub fn bounds(&self) -> Aabb {
        self.verts.iter().fold(Aabb::EMPTY, |b, &v| b.grow(v))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::fp;
    use crate::shapes::testing::{random_rays_stay_in_bounds, Rng};
    use crate::shapes::Shape;

    const INF: f64 = f64::INFINITY;

    fn xy(points: &[(f64, f64)], z: f64) -> Vec<Vec3> {
        points.iter().map(|&(x, y)| Vec3::new(x, y, z)).collect()
    }

    /// A regular five-point star {5/2} of radius 1 around (0, 0, z).
    fn star(z: f64) -> Vec<Vec3> {
        (0..5)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 + k as f64 * 4.0 * std::f64::consts::PI / 5.0;
                Vec3::new(a.cos(), a.sin(), z)
            })
            .collect()
    }

    fn down(x: f64, y: f64) -> Ray {
        Ray::new(Vec3::new(x, y, 5.0), -Vec3::Z)
    }

    #[test]
    fn star_centre_is_outside_even_odd_and_inside_nonzero() {
        let eo = Polygon::new(&star(1.0), FillRule::EvenOdd).unwrap();
        let nz = Polygon::new(&star(1.0), FillRule::NonZero).unwrap();
        assert_eq!(eo.crossings_and_winding(Vec3::new(0.0, 0.0, 1.0)), (2, 2));
        assert!(eo.intersect(&down(0.0, 0.0), INF).is_none());
        let h = nz.intersect(&down(0.0, 0.0), INF).unwrap();
        assert_eq!(h.t, 4.0);
        // A point of the star (near the top tip) is inside under both; beyond it, neither.
        for p in [&eo, &nz] {
            assert!(p.intersect(&down(0.0, 0.8), INF).is_some());
            assert!(p.intersect(&down(0.0, 1.1), INF).is_none());
            assert!(p.intersect(&down(0.6, 0.6), INF).is_none(), "between two tips");
        }
        // Anywhere in the pentagon (radius cos 72°/cos 36° ≈ 0.38), the same split.
        let mut rng = Rng(1);
        for _ in 0..1000 {
            let (x, y) = (0.5 * rng.next() - 0.25, 0.5 * rng.next() - 0.25);
            if x.hypot(y) < 0.3 {
                assert!(eo.intersect(&down(x, y), INF).is_none());
                assert!(nz.intersect(&down(x, y), INF).is_some());
            }
        }
    }

    #[test]
    fn winding_parity_is_crossing_parity() {
        let shapes = [
            star(0.0),
            xy(&[(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (1.0, 0.5), (0.0, 2.0)], 0.0),
            xy(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)], 0.0), // bow tie
        ];
        let mut rng = Rng(2);
        for v in shapes {
            let p = Polygon::new(&v, FillRule::EvenOdd).unwrap();
            for _ in 0..2000 {
                let q = Vec3::new(3.0 * rng.next() - 1.0, 3.0 * rng.next() - 1.0, 0.0);
                let (c, w) = p.crossings_and_winding(q);
                assert_eq!(c % 2, w.unsigned_abs() % 2, "{q:?}");
            }
        }
    }

    #[test]
    fn concave_polygon_and_its_notch() {
        // A "U": the notch between the arms is outside under both rules.
        let u =
            xy(&[(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (2.0, 3.0), (2.0, 1.0), (1.0, 1.0), (1.0, 3.0), (0.0, 3.0)], 0.0);
        for rule in [FillRule::EvenOdd, FillRule::NonZero] {
            let p = Polygon::new(&u, rule).unwrap();
            assert!(p.intersect(&down(1.5, 2.0), INF).is_none(), "notch");
            assert!(p.intersect(&down(0.5, 2.0), INF).is_some(), "left arm");
            assert!(p.intersect(&down(2.5, 2.5), INF).is_some(), "right arm");
            assert!(p.intersect(&down(1.5, 0.5), INF).is_some(), "base");
            assert!(p.intersect(&down(4.0, 0.5), INF).is_none(), "outside");
            let h = p.intersect(&down(1.5, 0.5), INF).unwrap();
            let s = p.surface(&down(1.5, 0.5), &h);
            assert_eq!(s.n, Vec3::Z, "counter-clockwise seen from +z");
            assert!((s.p - Vec3::new(1.5, 0.5, 0.0)).length() < 1e-15);
        }
        // Clockwise order flips the normal, not the inside.
        let mut cw = u.clone();
        cw.reverse();
        let p = Polygon::new(&cw, FillRule::NonZero).unwrap();
        assert_eq!(p.normal(), -Vec3::Z);
        assert!(p.intersect(&down(0.5, 2.0), INF).is_some());
        // The bow tie has a zero area vector but both lobes are inside.
        let bow = Polygon::new(&xy(&[(0.0, 0.0), (1.0, 1.0), (1.0, 0.0), (0.0, 1.0)], 0.0), FillRule::NonZero).unwrap();
        assert!(bow.intersect(&down(0.9, 0.5), INF).is_some());
        assert!(bow.intersect(&down(0.1, 0.5), INF).is_some());
        assert!(bow.intersect(&down(0.5, 0.9), INF).is_none());
    }

    #[test]
    fn shared_edge_points_belong_to_exactly_one_polygon() {
        let left = xy(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], 0.0);
        let right = xy(&[(1.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0)], 0.0);
        let (l, r) =
            (Polygon::new(&left, FillRule::EvenOdd).unwrap(), Polygon::new(&right, FillRule::EvenOdd).unwrap());
        let mut rng = Rng(4);
        for i in 0..1000 {
            let y = if i == 0 { 0.0 } else { rng.next() };
            let ray = down(1.0, y);
            let hits = [l.intersect(&ray, INF), r.intersect(&ray, INF)];
            assert_eq!(hits.iter().flatten().count(), 1, "y = {y}");
            assert!(hits[1].is_some(), "the right square owns its low-u edge");
        }
        // Its own low-u and low-v edges are in, the other two out.
        assert!(l.intersect(&down(0.0, 0.5), INF).is_some());
        assert!(l.intersect(&down(0.5, 0.0), INF).is_some());
        assert!(l.intersect(&down(1.0, 0.5), INF).is_none());
        assert!(l.intersect(&down(0.5, 1.0), INF).is_none());
    }

    #[test]
    fn validation() {
        let ok = xy(&[(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], 0.0);
        assert!(Polygon::new(&ok, FillRule::EvenOdd).is_ok());
        let e = Polygon::new(&ok[..2], FillRule::EvenOdd).unwrap_err();
        assert!(e.contains("at least 3"), "{e}");
        let line = xy(&[(0.0, 0.0), (1.0, 1.0), (2.0, 2.0), (3.0, 3.0)], 0.0);
        let e = Polygon::new(&line, FillRule::EvenOdd).unwrap_err();
        assert!(e.contains("degenerate"), "{e}");
        let point = vec![Vec3::ONE; 4];
        assert!(Polygon::new(&point, FillRule::EvenOdd).is_err());
        let mut warped = xy(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], 0.0);
        warped[2].z = 1e-3;
        let e = Polygon::new(&warped, FillRule::NonZero).unwrap_err();
        assert!(e.contains("vertex 1") && e.contains("not planar"), "{e}");
        warped[2].z = 1e-13; // decimal noise is accepted
        assert!(Polygon::new(&warped, FillRule::NonZero).is_ok());
        let mut nan = ok.clone();
        nan[1].x = f64::NAN;
        assert!(Polygon::new(&nan, FillRule::EvenOdd).is_err());
        assert!(std::mem::size_of::<Polygon>() <= 64);
    }

    #[test]
    fn tilted_polygon_hits_misses_parallel_and_reintersection() {
        // A hexagon in a tilted plane, far from the origin.
        let f = Frame::from_normal(Vec3::new(1.0, -2.0, 0.5).normalize());
        let c = Vec3::new(100.0, -50.0, 20.0);
        let hex: Vec<Vec3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::PI / 3.0;
                c + f.s * a.cos() + f.t * a.sin()
            })
            .collect();
        let p = Polygon::new(&hex, FillRule::EvenOdd).unwrap();
        assert!((p.normal().dot(f.n) - 1.0).abs() < 1e-12);
        let o = c + f.n * 3.0;
        let h = p.intersect(&Ray::new(o, -f.n * 2.0), INF).unwrap();
        assert!((h.t - 1.5).abs() < 1e-12);
        let miss = Ray::new(o + f.s * 1.5, -f.n);
        assert!(p.intersect(&miss, INF).is_none());
        assert!(p.intersect(&Ray::new(o, f.s), INF).is_none(), "parallel");
        assert!(p.intersect(&Ray::new(o, f.n), INF).is_none(), "behind");
        let inside = Ray::new(c + f.s * 0.2, f.n);
        assert!(p.intersect(&inside, INF).is_none(), "origin in the plane");
        // Re-intersection from the hit point along the reflection misses.
        let r = Ray::new(o + f.s * 2.0, (c + f.t * 0.3 - o - f.s * 2.0).normalize());
        let h = p.intersect(&r, INF).unwrap();
        let s = p.surface(&r, &h);
        let refl = r.dir - 2.0 * r.dir.dot(s.n) * s.n;
        let o2 = fp::offset_origin(s.p, s.n, refl);
        assert!(p.intersect(&Ray::new(o2, refl), INF).is_none());
        for rule in [FillRule::EvenOdd, FillRule::NonZero] {
            let shape = Shape::Polygon(Polygon::new(&star(0.3), rule).unwrap());
            assert!(random_rays_stay_in_bounds(&shape, 9, 2000) > 100);
            let shape = Shape::Polygon(Polygon::new(&hex, rule).unwrap());
            assert!(random_rays_stay_in_bounds(&shape, 10, 2000) > 100);
        }
    }
}
