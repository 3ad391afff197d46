//! Axis-aligned box [min, max], intersected by the slab method (Kay & Kajiya 1986), with
//! rays parallel to a slab handled without NaN (see `accel::aabb`).
//!
//! The hit face is found from the entering (or, from inside, leaving) slab; the outward
//! normal is ±axis of that face.
//!
//! ```toml
//! [[object]]
//! shape = "box"
//! min = [-1.0, -1.0, -1.0]   # scene units; min < max on every axis
//! max = [1.0, 1.0, 1.0]
//! ```

use super::{Hit, LocalSurface};
use crate::accel::Aabb;
use crate::math::fp::T_HIT_MIN;
use crate::math::{Ray, Vec3};

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AaBox {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl AaBox {
    /// Nearest hit; `prim` is the face: axis·2 + (1 if the max side).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        let (mut f0, mut f1) = (0u32, 0u32);
        // Arrays: a `DVec3` indexed by the loop's axis is a chain of branches per read.
        let (o, d, lo, hi) = (ray.origin.to_array(), ray.dir.to_array(), self.min.to_array(), self.max.to_array());
        for a in 0..3 {
            let inv = 1.0 / d[a];
            if inv.is_infinite() {
                // Parallel to this slab: decided exactly, never 0·∞.
                if o[a] < lo[a] || o[a] > hi[a] {
                    return None;
                }
                continue;
            }
            let ta = (lo[a] - o[a]) * inv;
            let tb = (hi[a] - o[a]) * inv;
            let (near, far, fn_, ff) = if ta <= tb {
                (ta, tb, 2 * a as u32, 2 * a as u32 + 1)
            } else {
                (tb, ta, 2 * a as u32 + 1, 2 * a as u32)
            };
            if near > t0 {
                t0 = near;
                f0 = fn_;
            }
            if far < t1 {
                t1 = far;
                f1 = ff;
            }
        }
        if t0 > t1 {
            return None;
        }
        if t0 > T_HIT_MIN && t0 < t_max {
            Some(Hit { t: t0, uv: [0.0; 2], prim: f0 })
        } else if t1 > T_HIT_MIN && t1 < t_max {
            Some(Hit { t: t1, uv: [0.0; 2], prim: f1 })
        } else {
            None
        }
    }

    /// Surface record: the face's outward normal, uv across the face.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        let axis = ((hit.prim / 2) as usize).min(2);
        let sign = if hit.prim % 2 == 1 { 1.0 } else { -1.0 };
        let mut n = [0.0; 3];
        n[axis] = sign;
        let (lo, hi) = (self.min.to_array(), self.max.to_array());
        let mut p = ray.at(hit.t).to_array();
        // Snap to the face plane: the slab gives it exactly.
        p[axis] = if sign > 0.0 { hi[axis] } else { lo[axis] };
        let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
        let uv = [(p[ua] - lo[ua]) / (hi[ua] - lo[ua]), (p[va] - lo[va]) / (hi[va] - lo[va])];
        LocalSurface::flat(Vec3::from_array(p), Vec3::from_array(n), uv)
    }

    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        Aabb::new(self.min, self.max)
    }
}

#[cfg(test)]
mod tests {
    use super::super::{testing, Shape};
    use super::*;

    fn unit() -> AaBox {
        AaBox { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) }
    }

    #[test]
    fn hit_face_and_normal() {
        let b = unit();
        let r = Ray::new(Vec3::new(0.2, 0.3, -5.0), Vec3::Z);
        let h = b.intersect(&r, f64::INFINITY).unwrap();
        assert_eq!(h.t, 4.0);
        assert_eq!(b.surface(&r, &h).n, -Vec3::Z);
        let r = Ray::new(Vec3::new(5.0, 0.0, 0.0), Vec3::new(-1.0, 0.0, 0.0));
        let h = b.intersect(&r, f64::INFINITY).unwrap();
        assert_eq!((h.t, b.surface(&r, &h).n), (4.0, Vec3::X));
    }

    #[test]
    fn inside_miss_parallel_on_face() {
        let b = unit();
        let r = Ray::new(Vec3::ZERO, Vec3::Y);
        let h = b.intersect(&r, f64::INFINITY).unwrap();
        assert_eq!((h.t, b.surface(&r, &h).n), (1.0, Vec3::Y));
        assert!(b.intersect(&Ray::new(Vec3::new(0.0, 2.0, -5.0), Vec3::Z), f64::INFINITY).is_none());
        // Parallel ray whose origin lies in the plane x = 1 of a face: grazes, no NaN.
        let graze = Ray::new(Vec3::new(1.0, 0.0, -5.0), Vec3::Z);
        let h = b.intersect(&graze, f64::INFINITY).unwrap();
        assert_eq!(h.t, 4.0);
        assert!(!h.t.is_nan());
        // Diagonal through a corner.
        let d = Ray::new(Vec3::splat(-3.0), Vec3::ONE.normalize());
        let h = b.intersect(&d, f64::INFINITY).unwrap();
        assert!((h.t - 2.0 * 3f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn random_rays() {
        let b = AaBox { min: Vec3::new(-1.0, 0.0, 2.0), max: Vec3::new(3.0, 0.5, 4.0) };
        assert!(testing::random_rays_stay_in_bounds(&Shape::Box(b), 3, 2000) > 500);
    }
}
