//! Infinite plane: n·p = d, with unit normal n.
//!
//! t = (d − n·o)/(n·d_ray); no hit when the ray is parallel (|n·d| below
//! `PARALLEL_EPS`). The normal is the given one on both sides (an open surface); texture
//! coordinates are the point's coordinates along the plane's frame, for checkerboards.
//!
//! ```toml
//! [[object]]
//! shape = "plane"
//! normal = [0.0, 1.0, 0.0]   # any non-zero length; normalised
//! point = [0.0, 0.0, 0.0]    # a point on the plane (or `offset = d`)
//! ```

use super::{Hit, LocalSurface};
use crate::math::fp::{PARALLEL_EPS, T_HIT_MIN};
use crate::math::{Frame, Ray, Vec3};

/// An infinite plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vec3,
    /// Signed distance of the plane from the origin along the normal.
    pub offset: f64,
}

impl Plane {
    /// The plane through `point` with normal `normal` (normalised here).
    pub fn new(normal: Vec3, point: Vec3) -> Self {
        let n = normal.normalize();
        Plane { normal: n, offset: n.dot(point) }
    }

    /// Nearest hit.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let denom = self.normal.dot(ray.dir);
        // |n·d| < ε|d|, squared: no square root per test.
        if denom * denom < PARALLEL_EPS * PARALLEL_EPS * ray.dir.length_squared() {
            return None;
        }
        let t = (self.offset - self.normal.dot(ray.origin)) / denom;
        (t > T_HIT_MIN && t < t_max).then(|| Hit::at(t))
    }

    /// Surface record; uv are coordinates in the plane's own frame.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let p = ray.at(hit.t);
        let f = Frame::from_normal(self.normal);
        // For the common y-up floor, make u = x and v = z so checks line up with axes.
        let uv = if self.normal == Vec3::Y { [p.x, p.z] } else { [p.dot(f.s), p.dot(f.t)] };
        LocalSurface::flat(p, self.normal, uv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hit_miss_parallel() {
        let p = Plane::new(Vec3::Y * 3.0, Vec3::new(0.0, -1.0, 0.0));
        let r = Ray::new(Vec3::new(0.0, 2.0, 0.0), Vec3::new(0.0, -1.0, 1.0).normalize());
        let h = p.intersect(&r, f64::INFINITY).unwrap();
        assert!((h.t - 3.0 * 2f64.sqrt()).abs() < 1e-14);
        let s = p.surface(&r, &h);
        assert!((s.p.y + 1.0).abs() < 1e-14 && s.n == Vec3::Y);
        assert!(p.intersect(&Ray::new(Vec3::ZERO, Vec3::Y), f64::INFINITY).is_none(), "pointing away");
        assert!(p.intersect(&Ray::new(Vec3::ZERO, Vec3::X), f64::INFINITY).is_none(), "parallel");
        // From below, the normal stays the given one.
        let up = Ray::new(Vec3::new(0.0, -3.0, 0.0), Vec3::Y);
        let h = p.intersect(&up, f64::INFINITY).unwrap();
        assert_eq!(h.t, 2.0);
        assert_eq!(p.surface(&up, &h).n, Vec3::Y);
    }

    #[test]
    fn reintersection_from_hit_point_misses() {
        let p = Plane::new(Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0));
        let r = Ray::new(Vec3::new(-10.0, 0.0, 0.0), Vec3::new(1.0, 0.2, 0.1).normalize());
        let h = p.intersect(&r, f64::INFINITY).unwrap();
        let s = p.surface(&r, &h);
        let refl = r.dir - 2.0 * r.dir.dot(s.n) * s.n;
        let o = crate::math::fp::offset_origin(s.p, s.n, refl);
        assert!(p.intersect(&Ray::new(o, refl), f64::INFINITY).is_none());
    }
}
