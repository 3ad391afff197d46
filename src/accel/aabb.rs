//! Axis-aligned bounding boxes and the slab test (Kay & Kajiya 1986; Williams et al. 2005,
//! "An efficient and robust ray-box intersection algorithm", JGT 10(1)).
//!
//! A ray parallel to a slab has `1/d = ±∞`, and where its origin lies exactly on the
//! slab's plane `(min − o)·(1/d)` would be `0·∞ = NaN`. Such an axis is decided exactly
//! instead: the slab constrains nothing when `min ≤ o ≤ max` (a ray in the plane of a face
//! counts as inside, like a closed interval) and rejects the ray otherwise.

use crate::math::{Ray, Vec3};

/// An axis-aligned box `[min, max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

impl Aabb {
    /// The empty box (min = +∞, max = −∞), the identity of `union`.
    pub const EMPTY: Aabb = Aabb { min: Vec3::splat(f64::INFINITY), max: Vec3::splat(f64::NEG_INFINITY) };

    /// The box spanned by two corners in any order.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Aabb { min: a.min(b), max: a.max(b) }
    }

    /// The whole space, for unbounded shapes (planes, unclipped quadrics).
    pub fn infinite() -> Self {
        Aabb { min: Vec3::splat(f64::NEG_INFINITY), max: Vec3::splat(f64::INFINITY) }
    }

    /// Smallest box holding both.
    pub fn union(&self, o: &Aabb) -> Aabb {
        Aabb { min: self.min.min(o.min), max: self.max.max(o.max) }
    }

    /// Smallest box holding `self` and `p`.
    pub fn grow(&self, p: Vec3) -> Aabb {
        Aabb { min: self.min.min(p), max: self.max.max(p) }
    }

    /// Centre point.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Whether every extent is finite.
    pub fn is_finite(&self) -> bool {
        self.min.is_finite() && self.max.is_finite()
    }

    /// Whether `p` lies inside or on the box, with slack `eps` on every side.
    pub fn contains(&self, p: Vec3, eps: f64) -> bool {
        p.cmpge(self.min - Vec3::splat(eps)).all() && p.cmple(self.max + Vec3::splat(eps)).all()
    }

    /// Surface area (for the SAH).
    pub fn area(&self) -> f64 {
        let d = self.max - self.min;
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// The box in world space under an affine map (bounds of its eight transformed corners).
    pub fn transformed(&self, m: &glam::DAffine3) -> Aabb {
        if !self.is_finite() {
            return Aabb::infinite();
        }
        (0..8).fold(Aabb::EMPTY, |out, i| out.grow(m.transform_point3(self.corner(i))))
    }

    /// Corner `i` of 8: bit 0 of `i` picks max x, bit 1 max y, bit 2 max z.
    #[inline]
    pub fn corner(&self, i: usize) -> Vec3 {
        Vec3::new(
            if i & 1 == 0 { self.min.x } else { self.max.x },
            if i & 2 == 0 { self.min.y } else { self.max.y },
            if i & 4 == 0 { self.min.z } else { self.max.z },
        )
    }

    /// Parametric entry and exit `(t0, t1)` of the ray through the box, clipped to
    /// `[0, t_max]`, or `None` when it misses. `inv_dir` is `1/ray.dir` component-wise.
    #[inline]
    pub fn slab(&self, ray: &Ray, inv_dir: Vec3, t_max: f64) -> Option<(f64, f64)> {
        let mut t0 = 0.0f64;
        let mut t1 = t_max;
        // Arrays: a `DVec3` indexed by the loop's axis is a chain of branches per read.
        let (o, inv_dir, lo, hi) =
            (ray.origin.to_array(), inv_dir.to_array(), self.min.to_array(), self.max.to_array());
        for a in 0..3 {
            if inv_dir[a].is_infinite() {
                if o[a] < lo[a] || o[a] > hi[a] {
                    return None;
                }
                continue;
            }
            let ta = (lo[a] - o[a]) * inv_dir[a];
            let tb = (hi[a] - o[a]) * inv_dir[a];
            let (near, far) = if ta <= tb { (ta, tb) } else { (tb, ta) };
            t0 = t0.max(near);
            t1 = t1.min(far);
        }
        (t0 <= t1).then_some((t0, t1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inv(d: Vec3) -> Vec3 {
        Vec3::ONE / d
    }

    #[test]
    fn slab_hits_and_misses() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        let r = Ray::new(Vec3::new(0.0, 0.0, -5.0), Vec3::Z);
        assert_eq!(b.slab(&r, inv(r.dir), f64::INFINITY), Some((4.0, 6.0)));
        let miss = Ray::new(Vec3::new(2.0, 0.0, -5.0), Vec3::Z);
        assert_eq!(b.slab(&miss, inv(miss.dir), f64::INFINITY), None);
        let inside = Ray::new(Vec3::ZERO, Vec3::X);
        assert_eq!(b.slab(&inside, inv(inside.dir), f64::INFINITY), Some((0.0, 1.0)));
    }

    #[test]
    fn parallel_ray_in_the_face_plane_has_no_nan() {
        let b = Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0));
        // Origin exactly on the plane x = 1, travelling along z: 0·∞ in the x slab.
        let r = Ray::new(Vec3::new(1.0, 0.0, -5.0), Vec3::Z);
        let hit = b.slab(&r, inv(r.dir), f64::INFINITY).unwrap();
        assert_eq!(hit, (4.0, 6.0));
        let outside = Ray::new(Vec3::new(1.0 + 1e-12, 0.0, -5.0), Vec3::Z);
        assert_eq!(b.slab(&outside, inv(outside.dir), f64::INFINITY), None);
    }
}
