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
        let (o, d, lo, hi) = (ray.origin.to_array(), ray.dir.to_array(), self.min.to_array(), self.max.to_array());
        let inv = [1.0 / d[0], 1.0 / d[1], 1.0 / d[2]];
        if inv.iter().any(|v| v.is_infinite()) {
            return self.intersect_slabs(ray, t_max);
        }
        // `intersect_slabs` with no slab parallel, written out axis by axis so the three
        // slabs compile to straight-line code (the loop kept its axis in memory and
        // branched per axis): the same operations in the same order, so the same bits.
        let mut span = Span::ALL;
        for a in [0, 1, 2] {
            span.narrow(slab(lo[a], hi[a], o[a], inv[a], a as u32));
        }
        span.hit(t_max)
    }

    /// `intersect` slab by slab, for rays parallel to a slab (1/d infinite on some axis).
    #[inline(never)]
    fn intersect_slabs(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let mut span = Span::ALL;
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
            span.narrow(slab(lo[a], hi[a], o[a], inv, a as u32));
        }
        span.hit(t_max)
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

/// Entry and exit distances of the slab [lo, hi] on axis `a` for an origin coordinate `o`
/// and 1/d = `inv` (finite), with the faces they cross (axis·2 + 1 for the max side).
#[inline(always)]
fn slab(lo: f64, hi: f64, o: f64, inv: f64, a: u32) -> (f64, f64, u32, u32) {
    let ta = (lo - o) * inv;
    let tb = (hi - o) * inv;
    if ta <= tb {
        (ta, tb, 2 * a, 2 * a + 1)
    } else {
        (tb, ta, 2 * a + 1, 2 * a)
    }
}

/// The ray's interval [t0, t1] inside the slabs met so far, entered by face f0 and left
/// by f1.
struct Span {
    t0: f64,
    t1: f64,
    f0: u32,
    f1: u32,
}

impl Span {
    /// No slab yet: the whole line.
    const ALL: Span = Span { t0: f64::NEG_INFINITY, t1: f64::INFINITY, f0: 0, f1: 0 };

    /// The interval cut by one more slab `(near, far, near face, far face)`; on a tie the
    /// earlier slab keeps its face.
    #[inline(always)]
    fn narrow(&mut self, (near, far, fn_, ff): (f64, f64, u32, u32)) {
        if near > self.t0 {
            (self.t0, self.f0) = (near, fn_);
        }
        if far < self.t1 {
            (self.t1, self.f1) = (far, ff);
        }
    }

    /// The hit: the entry when it lies in (T_HIT_MIN, t_max), else the exit (from inside).
    #[inline(always)]
    fn hit(&self, t_max: f64) -> Option<Hit> {
        if self.t0 > self.t1 {
            return None;
        }
        if self.t0 > T_HIT_MIN && self.t0 < t_max {
            Some(Hit { t: self.t0, uv: [0.0; 2], prim: self.f0 })
        } else if self.t1 > T_HIT_MIN && self.t1 < t_max {
            Some(Hit { t: self.t1, uv: [0.0; 2], prim: self.f1 })
        } else {
            None
        }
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
    fn straight_line_slabs_match_the_slab_loop_bit_for_bit() {
        // Random boxes and rays from inside, outside and on the faces, aimed at corners and
        // edges (ties between slabs) as well as anywhere, with finite and short t_max: the
        // unrolled test must give the loop's hit, face and distance exactly.
        let mut rng = testing::Rng(0xB0C5);
        let mut hits = 0;
        for k in 0..100_000 {
            let p = |rng: &mut testing::Rng| Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - Vec3::splat(2.0);
            let (a, c) = (p(&mut rng), p(&mut rng));
            let b = AaBox { min: a.min(c), max: a.max(c) };
            let corner = Vec3::new(
                if rng.next() < 0.5 { b.min.x } else { b.max.x },
                if rng.next() < 0.5 { b.min.y } else { b.max.y },
                if rng.next() < 0.5 { b.min.z } else { b.max.z },
            );
            let o = match k % 3 {
                0 => p(&mut rng) * 2.0,
                1 => b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next()),
                _ => Vec3::new(b.min.x, rng.next(), rng.next()),
            };
            let target = if k % 4 == 0 { corner } else { p(&mut rng) };
            if target == o {
                continue;
            }
            let ray = Ray::new(o, target - o);
            let t_max = if k % 5 == 0 { rng.next() * 3.0 } else { f64::INFINITY };
            let got = b.intersect(&ray, t_max);
            assert_eq!(got, b.intersect_slabs(&ray, t_max), "{b:?} {ray:?}");
            assert_eq!(got.map(|h| h.t.to_bits()), b.intersect_slabs(&ray, t_max).map(|h| h.t.to_bits()));
            hits += got.is_some() as usize;
        }
        assert!(hits > 30_000 && hits < 90_000, "hits {hits}");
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
