//! Pixel packets: up to `K` camera samples traced side by side through the Whitted
//! recursion, their intersection and shadow queries answered K rays at a time by SIMD
//! kernels (Wald, Slusallek, Benthin and Wagner 2001, "Interactive rendering with coherent
//! ray tracing", Computer Graphics Forum 20(3): packets of coherent rays, one ray per SIMD
//! lane).
//!
//! A packet holds the samples of one pixel (or of neighbouring pixels, at few samples per
//! pixel); its reflected and refracted rays form the child packets, whatever object each
//! lane hit, so the lanes stay together as deep as their trees do. The kernels test every
//! object of the scene for every lane, in the order the scene's own search tests them, so
//! each lane finds exactly the hit, the face and the occluder its one-ray query would;
//! the shading is each lane's own, the same operations on the same values as
//! `Whitted::shade`, so a render is the same bits with packets or without
//! (`render::tests`). Lanes whose path the packet does not follow (a refracted ray of part
//! of a colour's channels, a ray inside a transparent object towards a light when
//! shadows are transparent) go to the one-ray trace.
//!
//! Each lane carries its own sample's wavelengths (in RGB mode the three channels). Used
//! where the kernels cover the scene (`Packets::new`): a scene small enough to be tested
//! in order (no BVH: `SCENE_LINEAR_MAX_OBJECTS`) of untransformed spheres, untransformed
//! planes and boxes under any transform, without dispersion, in RGB mode or with at most
//! `PACKET_MAX_WAVELENGTHS` wavelengths.

use super::split::lanes;
use super::{fresnel_refract, MediumStack, Whitted};
use crate::integrator::ray_tree::{NodeId, RayKind, RayTreeSink};
use crate::material::phong_factors;
use crate::math::fp::{PARALLEL_EPS, SPHERE_REJECT_REL, T_HIT_MIN};
use crate::math::transform::Transform;
use crate::math::{fp, Ray, Vec3};
use crate::optics::snell;
use crate::scene::{Scene, SceneHit, SurfaceInteraction};
use crate::shapes::boxes::AaBox;
use crate::shapes::sphere::SphereAlgorithm;
use crate::shapes::{Hit, Shape};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};
use std::sync::Arc;

/// Rays per packet: eight f64 lanes fill an AVX-512 register.
pub const K: usize = 8;

/// Deepest recursion traced in packets: a level's frames hold K surface records, rays and
/// spectra (about 6 KiB), which the margin of `trace_stack_bytes` covers to this depth.
pub const PACKET_MAX_DEPTH: u32 = 256;

/// Packets of at most this many rays ask the scene's one-ray queries instead of the
/// kernels, which test all K lanes whatever the mask (callgrind, the peers' Scene A).
const SCALAR_MAX_LANES: u32 = 2;

/// Widest wavelength packet traced in pixel packets: a level of the recursion holds a
/// dozen spectra per ray, K·L values each.
pub const PACKET_MAX_WAVELENGTHS: usize = 8;

/// A lane mask (bit i: lane i).
type Mask = u32;

/// One object as the kernels test it.
#[derive(Clone, Debug)]
enum Kernel {
    /// An untransformed sphere (the geometric test of `Sphere::intersect`).
    Sphere { c: [f64; 3], r: f64 },
    /// An untransformed plane n·p = offset.
    Plane { n: [f64; 3], offset: f64 },
    /// A box, in object space under `to_object` (the world → object map) when transformed.
    Box { b: AaBox, to_object: Option<Arc<Transform>> },
}

/// Which compiled version of the kernels the machine runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    Base,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

/// The packet kernels of a scene.
#[derive(Clone, Debug)]
pub struct Packets {
    /// (object, kernel), in the order the scene's search tests the objects.
    kernels: Vec<(u32, Kernel)>,
    isa: Isa,
}

/// K rays, coordinates by lane (structure of arrays).
#[derive(Clone, Copy)]
struct Soa {
    o: [[f64; K]; 3],
    d: [[f64; K]; 3],
}

impl Soa {
    /// The rays of `mask`; the other lanes hold the first ray of the mask, so that they
    /// compute finite values (their answers are not read).
    #[inline(always)]
    fn new(rays: &[Ray; K], mask: Mask) -> Self {
        let fill = rays[mask.trailing_zeros() as usize % K];
        let mut s = Soa { o: [[0.0; K]; 3], d: [[0.0; K]; 3] };
        for i in 0..K {
            let r = if mask & (1 << i) != 0 { rays[i] } else { fill };
            let (o, d) = (r.origin.to_array(), r.dir.to_array());
            for a in 0..3 {
                s.o[a][i] = o[a];
                s.d[a][i] = d[a];
            }
        }
        s
    }
}

impl Packets {
    /// The kernels of `scene` when packets of `lanes`-lane samples cover it: at most
    /// `PACKET_MAX_WAVELENGTHS` lanes, no BVH, every object a sphere or plane without a
    /// transform or a box, no dispersive index and a depth within `PACKET_MAX_DEPTH`;
    /// else `None` (the render traces one ray at a time).
    pub fn new(scene: &Scene, lanes: usize) -> Option<Self> {
        if lanes > PACKET_MAX_WAVELENGTHS || !scene.bvh.is_flat() || scene.settings.max_depth > PACKET_MAX_DEPTH {
            return None;
        }
        if scene
            .materials
            .iter()
            .any(|m| m.ior.is_dispersive() || !m.ior.n(crate::optics::ior::LAMBDA_D_NM).is_finite())
        {
            return None;
        }
        let mut kernels = Vec::new();
        for &i in scene.bvh.always_tested() {
            let o = &scene.objects[i as usize];
            let k = match (&o.shape, &o.transform) {
                (Shape::Sphere(s), None) if s.algorithm == SphereAlgorithm::Geometric => {
                    Kernel::Sphere { c: s.center.to_array(), r: s.radius }
                }
                (Shape::Plane(p), None) => Kernel::Plane { n: p.normal.to_array(), offset: p.offset },
                (Shape::Box(b), t) => Kernel::Box { b: *b, to_object: t.clone() },
                _ => return None,
            };
            kernels.push((i, k));
        }
        Some(Packets { kernels, isa: Isa::detect() })
    }

    /// The nearest hit of each ray of `mask` (`None` for a miss), object `skip[i]` not
    /// tested for lane i: per lane what `Scene::intersect_skipping` answers (and
    /// `Scene::intersect_from`, which answers the same). Returns the tests made.
    #[inline]
    fn nearest(&self, rays: &[Ray; K], mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 {
        match self.isa {
            // SAFETY: `Isa::detect` chose these versions only where the CPU has the features.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.nearest_avx512(rays, mask, skip, out) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.nearest_avx2(rays, mask, skip, out) },
            Isa::Base => self.nearest_lanes(rays, mask, skip, out),
        }
    }

    /// Per lane of `mask`, whether anything lies on the ray before `t_max[i]` (object
    /// `skip[i]` not tested): what `Scene::occluded_hinted` answers. Returns the blocked
    /// lanes and the tests made.
    #[inline]
    fn occluded(&self, rays: &[Ray; K], mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
        match self.isa {
            // SAFETY: as in `nearest`.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.occluded_avx512(rays, mask, t_max, skip) },
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.occluded_avx2(rays, mask, t_max, skip) },
            Isa::Base => self.occluded_lanes(rays, mask, t_max, skip),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq")]
    unsafe fn nearest_avx512(
        &self,
        rays: &[Ray; K],
        mask: Mask,
        skip: &[u32; K],
        out: &mut [Option<SceneHit>; K],
    ) -> u64 {
        self.nearest_lanes(rays, mask, skip, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn nearest_avx2(
        &self,
        rays: &[Ray; K],
        mask: Mask,
        skip: &[u32; K],
        out: &mut [Option<SceneHit>; K],
    ) -> u64 {
        self.nearest_lanes(rays, mask, skip, out)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq")]
    unsafe fn occluded_avx512(&self, rays: &[Ray; K], mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
        self.occluded_lanes(rays, mask, t_max, skip)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_avx2(&self, rays: &[Ray; K], mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
        self.occluded_lanes(rays, mask, t_max, skip)
    }

    /// `nearest`, written lane-wise for the compiler to vectorise.
    #[inline(always)]
    fn nearest_lanes(&self, rays: &[Ray; K], mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 {
        let s = Soa::new(rays, mask);
        let mut t = [f64::INFINITY; K];
        let mut obj = [u32::MAX; K];
        let mut prim = [0u32; K];
        let mut tests = 0u64;
        for &(id, ref k) in &self.kernels {
            let mut want: Mask = 0;
            for i in 0..K {
                want |= Mask::from(mask & (1 << i) != 0 && skip[i] != id) << i;
            }
            if want == 0 {
                continue;
            }
            tests += u64::from(want.count_ones());
            let (hit, th, face) = test(k, &s, &t, rays, want);
            for i in 0..K {
                if want & hit & (1 << i) != 0 {
                    t[i] = th[i];
                    obj[i] = id;
                    prim[i] = face[i];
                }
            }
        }
        for i in lanes(u64::from(mask)) {
            out[i] = (obj[i] != u32::MAX)
                .then(|| SceneHit { hit: Hit { t: t[i], uv: [0.0; 2], prim: prim[i] }, object: obj[i] });
        }
        tests
    }

    /// `occluded`, written lane-wise for the compiler to vectorise.
    #[inline(always)]
    fn occluded_lanes(&self, rays: &[Ray; K], mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
        let s = Soa::new(rays, mask);
        let mut blocked: Mask = 0;
        let mut tests = 0u64;
        for &(id, ref k) in &self.kernels {
            let mut want: Mask = 0;
            for i in 0..K {
                want |= Mask::from(mask & !blocked & (1 << i) != 0 && skip[i] != id) << i;
            }
            if want == 0 {
                continue;
            }
            tests += u64::from(want.count_ones());
            let (hit, _, _) = test(k, &s, t_max, rays, want);
            blocked |= hit & want;
        }
        (blocked, tests)
    }
}

impl Isa {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f")
                && std::arch::is_x86_feature_detected!("avx512vl")
                && std::arch::is_x86_feature_detected!("avx512dq")
            {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Base
    }
}

/// The lanes of `want` whose ray hits kernel `k` in (T_HIT_MIN, t_max[i]), with the
/// distance and the face (boxes; 0 for the others) of each.
#[inline(always)]
fn test(k: &Kernel, s: &Soa, t_max: &[f64; K], rays: &[Ray; K], want: Mask) -> (Mask, [f64; K], [u32; K]) {
    match k {
        Kernel::Sphere { c, r } => {
            let (h, t) = sphere(*c, *r, s, t_max);
            (h, t, [0; K])
        }
        Kernel::Plane { n, offset } => {
            let (h, t) = plane(*n, *offset, s, t_max);
            (h, t, [0; K])
        }
        Kernel::Box { b, to_object } => match to_object {
            None => aabox(b, s, t_max, rays, want, None),
            Some(m) => {
                let local = to_object_space(m, s);
                aabox(b, &local, t_max, rays, want, Some(m))
            }
        },
    }
}

/// `Sphere::intersect` (geometric) lane-wise: `certain_miss`, then `geometric_precise`,
/// the same operations in the same order.
#[inline(always)]
fn sphere(c: [f64; 3], r: f64, s: &Soa, t_max: &[f64; K]) -> (Mask, [f64; K]) {
    let mut hit: Mask = 0;
    let mut out = [0.0; K];
    for i in 0..K {
        let (dx, dy, dz) = (s.d[0][i], s.d[1][i], s.d[2][i]);
        let ocx = c[0] - s.o[0][i];
        let ocy = c[1] - s.o[1][i];
        let ocz = c[2] - s.o[2][i];
        let r2 = r * r;
        let l2 = ocx * ocx + ocy * ocy + ocz * ocz;
        let b = ocx * dx + ocy * dy + ocz * dz;
        let dd = dx * dx + dy * dy + dz * dz;
        let miss = (b < 0.0 && l2 > r2) || b * b - dd * (l2 - r2) < -SPHERE_REJECT_REL * dd * (l2 + r2);
        let inv_len = 1.0 / dd.sqrt();
        let (nx, ny, nz) = (dx * inv_len, dy * inv_len, dz * inv_len);
        let tca = ocx * nx + ocy * ny + ocz * nz;
        let behind = tca < 0.0 && l2 > r2;
        let (px, py, pz) = (ocx - nx * tca, ocy - ny * tca, ocz - nz * tca);
        let d2 = px * px + py * py + pz * pz;
        let wide = d2 > r2;
        let thc = (r2 - d2).sqrt();
        let q = tca + thc.copysign(tca);
        let (a, bb) = if q != 0.0 { (q, (l2 - r2) / q) } else { (thc, -thc) };
        let (t0, t1) = if a < bb { (a, bb) } else { (bb, a) };
        let (t0, t1) = (t0 * inv_len, t1 * inv_len);
        let h0 = t0 > T_HIT_MIN && t0 < t_max[i];
        let h1 = t1 > T_HIT_MIN && t1 < t_max[i];
        hit |= Mask::from(!(miss || behind || wide) && (h0 || h1)) << i;
        out[i] = if h0 { t0 } else { t1 };
    }
    (hit, out)
}

/// `Plane::intersect` lane-wise.
#[inline(always)]
fn plane(n: [f64; 3], offset: f64, s: &Soa, t_max: &[f64; K]) -> (Mask, [f64; K]) {
    let mut hit: Mask = 0;
    let mut out = [0.0; K];
    for i in 0..K {
        let (dx, dy, dz) = (s.d[0][i], s.d[1][i], s.d[2][i]);
        let denom = n[0] * dx + n[1] * dy + n[2] * dz;
        let dd = dx * dx + dy * dy + dz * dz;
        let parallel = denom * denom < PARALLEL_EPS * PARALLEL_EPS * dd;
        let t = (offset - (n[0] * s.o[0][i] + n[1] * s.o[1][i] + n[2] * s.o[2][i])) / denom;
        hit |= Mask::from(!parallel && t > T_HIT_MIN && t < t_max[i]) << i;
        out[i] = t;
    }
    (hit, out)
}

/// The rays in object space: `Transform::ray_to_object` lane-wise (glam's
/// `transform_point3` and `transform_vector3`: ((x·X + y·Y) + z·Z) + T).
#[inline(always)]
fn to_object_space(m: &Transform, s: &Soa) -> Soa {
    let a = m.to_object.matrix3;
    let (xa, ya, za) = (a.x_axis.to_array(), a.y_axis.to_array(), a.z_axis.to_array());
    let tr = m.to_object.translation.to_array();
    let mut l = Soa { o: [[0.0; K]; 3], d: [[0.0; K]; 3] };
    for c in 0..3 {
        for i in 0..K {
            let (ox, oy, oz) = (s.o[0][i], s.o[1][i], s.o[2][i]);
            let (dx, dy, dz) = (s.d[0][i], s.d[1][i], s.d[2][i]);
            l.o[c][i] = xa[c] * ox + ya[c] * oy + za[c] * oz + tr[c];
            l.d[c][i] = xa[c] * dx + ya[c] * dy + za[c] * dz;
        }
    }
    l
}

/// `AaBox::intersect` lane-wise on rays `s` (in the box's space); a lane whose direction
/// is parallel to a slab (1/d infinite) is answered by `AaBox::intersect` itself, from
/// the world ray `rays[i]` taken to object space by `m`.
#[inline(always)]
fn aabox(
    b: &AaBox,
    s: &Soa,
    t_max: &[f64; K],
    rays: &[Ray; K],
    want: Mask,
    m: Option<&Arc<Transform>>,
) -> (Mask, [f64; K], [u32; K]) {
    let (lo, hi) = (b.min.to_array(), b.max.to_array());
    let mut hit: Mask = 0;
    let mut parallel: Mask = 0;
    let mut out = [0.0; K];
    let mut face = [0u32; K];
    for i in 0..K {
        let mut t0 = f64::NEG_INFINITY;
        let mut t1 = f64::INFINITY;
        let (mut f0, mut f1) = (0u32, 0u32);
        let mut flat = false;
        for a in 0..3 {
            let inv = 1.0 / s.d[a][i];
            flat |= inv.is_infinite();
            let ta = (lo[a] - s.o[a][i]) * inv;
            let tb = (hi[a] - s.o[a][i]) * inv;
            let (near, far, fnear, ffar) = if ta <= tb {
                (ta, tb, 2 * a as u32, 2 * a as u32 + 1)
            } else {
                (tb, ta, 2 * a as u32 + 1, 2 * a as u32)
            };
            if near > t0 {
                (t0, f0) = (near, fnear);
            }
            if far < t1 {
                (t1, f1) = (far, ffar);
            }
        }
        let h0 = t0 > T_HIT_MIN && t0 < t_max[i];
        let h1 = t1 > T_HIT_MIN && t1 < t_max[i];
        let empty = t0 > t1;
        hit |= Mask::from(!empty && (h0 || h1)) << i;
        parallel |= Mask::from(flat) << i;
        out[i] = if h0 { t0 } else { t1 };
        face[i] = if h0 { f0 } else { f1 };
    }
    let parallel = parallel & want;
    if parallel != 0 {
        for i in lanes(u64::from(parallel)) {
            let ray = match m {
                Some(m) => m.ray_to_object(&rays[i]),
                None => rays[i],
            };
            hit &= !(1 << i);
            if let Some(h) = b.intersect(&ray, t_max[i]) {
                hit |= 1 << i;
                out[i] = h.t;
                face[i] = h.prim;
            }
        }
    }
    (hit, out, face)
}

impl<S: RayTreeSink> Whitted<'_, S> {
    /// Radiance along the camera rays `rays[i]` of lanes `mask`, per lane what `radiance`
    /// returns (the other lanes zero).
    pub fn radiance_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        rays: &[Ray; K],
        mask: u32,
        wls: &[SampledWavelengths<L>; K],
    ) -> [SampledSpectrum<L>; K] {
        let weight = [SampledSpectrum::splat(1.0); K];
        let media = [MediumStack::default(); K];
        self.trace_packet(pk, rays, mask, wls, RayKind::Primary, 0, &weight, &media, &[u32::MAX; K])
    }

    /// `trace` for the rays of lanes `mask`, lane i with its weight, media and skipped
    /// object.
    #[allow(clippy::too_many_arguments)]
    fn trace_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        rays: &[Ray; K],
        mask: Mask,
        wls: &[SampledWavelengths<L>; K],
        kind: RayKind,
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
        skip: &[u32; K],
    ) -> [SampledSpectrum<L>; K] {
        self.count_rays(kind, u64::from(mask.count_ones()));
        let scene = self.scene;
        let mut hits = [None; K];
        if mask.count_ones() > SCALAR_MAX_LANES {
            self.stats.tests += pk.nearest(rays, mask, skip, &mut hits);
        } else {
            for i in lanes(u64::from(mask)) {
                hits[i] = scene.intersect_from(&rays[i], f64::INFINITY, media[i].top(), skip[i], &mut self.stats);
            }
        }
        let mut out = [SampledSpectrum::zero(); K];
        let mut sis = [SurfaceInteraction::default(); K];
        let mut group: Mask = 0;
        for i in lanes(u64::from(mask)) {
            match &hits[i] {
                None => out[i] = scene.settings.background.sample(&wls[i]),
                Some(sh) => {
                    sis[i] = scene.surface(&rays[i], sh);
                    group |= 1 << i;
                }
            }
        }
        if group == 0 {
            return out;
        }
        let l = self.shade_packet(pk, rays, group, &sis, wls, depth, weight, media);
        for i in lanes(u64::from(group)) {
            let wl = &wls[i];
            let mut li = l[i];
            if let Some(o) = media[i].top() {
                if let Some(a) = &self.material_of(o).absorption {
                    li *= (a.alpha(wl) * (sis[i].t * rays[i].dir.length())).exp_neg();
                }
            }
            out[i] = li.map(fp::sanitize);
        }
        out
    }

    /// `shade` for the lanes of `group`, each at its own hit `sis[i]`.
    #[allow(clippy::too_many_arguments)]
    fn shade_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        rays: &[Ray; K],
        group: Mask,
        sis: &[SurfaceInteraction; K],
        wls: &[SampledWavelengths<L>; K],
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
    ) -> [SampledSpectrum<L>; K] {
        let scene = self.scene;
        let mut l = [SampledSpectrum::zero(); K];
        let mut nv = [Vec3::ZERO; K];
        let mut nsv = [Vec3::ZERO; K];
        let mut dv = [Vec3::ZERO; K];
        let mut cdv = [SampledSpectrum::zero(); K];
        let mut phong: Mask = 0;
        for i in lanes(u64::from(group)) {
            let (si, wl) = (&sis[i], &wls[i]);
            let m = &scene.materials[si.material as usize];
            (nv[i], nsv[i]) = if si.entering { (si.n, si.shading_n) } else { (-si.n, -si.shading_n) };
            dv[i] = rays[i].dir.normalize();
            cdv[i] = m.diffuse.at(si.uv).sample(wl);
            l[i] = if m.ambient.is_zero() {
                SampledSpectrum::zero()
            } else {
                m.ambient.sample(wl) * cdv[i] * scene.settings.ambient.sample(wl)
            };
            if !m.emission.is_zero() {
                l[i] += m.emission.sample(wl);
            }
            phong |= Mask::from(!m.diffuse.is_zero() || !m.specular.is_zero()) << i;
        }

        // Direct light: per light, the lanes' feelers cast together.
        if phong != 0 {
            for (li, light) in scene.lights.iter().enumerate() {
                if light.emission().is_zero() {
                    continue;
                }
                let mut cast: Mask = 0;
                let mut feelers = [Ray::new(Vec3::ZERO, Vec3::ZERO); K];
                let mut t_max = [0.0; K];
                let mut fskip = [u32::MAX; K];
                let mut unblocked = [SampledSpectrum::zero(); K];
                for i in lanes(u64::from(phong)) {
                    let (si, wl) = (&sis[i], &wls[i]);
                    let m = &scene.materials[si.material as usize];
                    let ls = light.sample(si.p);
                    if nv[i].dot(ls.to_light) <= 0.0 {
                        continue;
                    }
                    let (fd, fs) = if !m.specular.is_zero() {
                        phong_factors(nsv[i], ls.to_light, -dv[i], m.shininess)
                    } else {
                        (nsv[i].dot(ls.to_light).max(0.0), 0.0)
                    };
                    let e = light.emission().sample(wl) * ls.scale;
                    let u = (cdv[i] * fd + m.specular.sample(wl) * fs) * e;
                    if (u * weight[i] * SampledSpectrum(wl.importance())).max_in(wl.mask) < fp::FEELER_CUTOFF {
                        continue;
                    }
                    feelers[i] = Ray::new(si.spawn(nv[i], ls.to_light), ls.to_light);
                    t_max[i] = ls.distance;
                    fskip[i] = scene.skip_leaving(si.object, si.n, ls.to_light);
                    unblocked[i] = u;
                    cast |= 1 << i;
                }
                if cast == 0 {
                    continue;
                }
                self.stats.shadow += u64::from(cast.count_ones());
                let mut through = [SampledSpectrum::zero(); K];
                if self.opts.transparent_shadows {
                    for i in lanes(u64::from(cast)) {
                        through[i] = self.shadow_transmittance(&feelers[i], t_max[i], &wls[i], media[i], li, fskip[i]);
                    }
                } else if cast.count_ones() <= SCALAR_MAX_LANES {
                    for i in lanes(u64::from(cast)) {
                        through[i] = self.feeler_transmittance(&feelers[i], t_max[i], &wls[i], media[i], li, fskip[i]);
                    }
                } else {
                    let (blocked, tests) = pk.occluded(&feelers, cast, &t_max, &fskip);
                    self.stats.tests += tests;
                    for i in lanes(u64::from(cast & !blocked)) {
                        through[i] = SampledSpectrum::splat(1.0);
                    }
                }
                for i in lanes(u64::from(cast)) {
                    // `shade`'s "not blocked": `max_in` is never NaN.
                    if through[i].max_in(wls[i].mask) > 0.0 {
                        l[i] += unblocked[i] * through[i];
                    }
                }
            }
        }

        if depth >= self.opts.max_depth {
            return l;
        }

        // The reflected and refracted rays of every lane, each traced as one packet.
        let mut rm: Mask = 0;
        let mut rrays = [Ray::new(Vec3::ZERO, Vec3::ZERO); K];
        let mut rw = [SampledSpectrum::zero(); K];
        let mut rskip = [u32::MAX; K];
        let mut kr = [SampledSpectrum::zero(); K];
        let mut tm: Mask = 0;
        let mut trays = [Ray::new(Vec3::ZERO, Vec3::ZERO); K];
        let mut tw = [SampledSpectrum::zero(); K];
        let mut tskip = [u32::MAX; K];
        let mut tmedia = [MediumStack::default(); K];
        let mut kt = [SampledSpectrum::zero(); K];
        let mut lt = [SampledSpectrum::zero(); K];
        let mut transparent: Mask = 0;
        for i in lanes(u64::from(group)) {
            let (si, wl) = (&sis[i], &wls[i]);
            let m = &scene.materials[si.material as usize];
            let is_t = m.is_transparent();
            if !m.is_reflective() && !is_t {
                continue;
            }
            let (n, d) = (nv[i], dv[i]);
            let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
            // No index is dispersive (`Packets::new`): both sides are one value in every
            // lane (`interface`), and lane 0 answers for all.
            let (n1, n2, media_t, _) = self.interface(si, m, media[i], wl);
            kr[i] = m.reflect.sample(wl);
            let mut dir = None;
            if is_t {
                let rt = m.transmit.sample(wl);
                let (f, t) = fresnel_refract(m.fresnel, d, n, cos_i, n1[0], n2[0]);
                let pass = if t.is_some() { 1.0 - f } else { 0.0 };
                for c in 0..L {
                    kr[i][c] += rt[c] * f;
                    kt[i][c] = rt[c] * pass;
                }
                dir = t;
                transparent |= 1 << i;
            }
            let wr = weight[i] * kr[i];
            if self.keeps(wr.max_in(wl.mask) * wl.share(wl.mask)) {
                let r = snell::reflect(d, n);
                rrays[i] = Ray::new(si.spawn(n, r), r);
                rskip[i] = scene.skip_leaving(si.object, si.n, r);
                rw[i] = wr;
                rm |= 1 << i;
            }
            if is_t {
                let mut pending = wl.mask;
                for c in 0..L {
                    if kt[i][c] <= 0.0 {
                        pending &= !(1 << c);
                    }
                }
                let wt = weight[i] * kt[i];
                let Some(dir) = dir.filter(|_| pending != 0) else {
                    continue;
                };
                if pending != wl.mask {
                    // Part of the channels refracts: `refract_group`, one ray at a time.
                    self.refract_group(si, n, dir, pending, wl, wt, depth, media_t, NodeId(0), &mut lt[i]);
                } else if self.keeps(wt.max_in(pending) * wl.share(pending)) {
                    trays[i] = Ray::new(si.spawn(n, dir), dir);
                    tskip[i] = scene.skip_leaving(si.object, si.n, dir);
                    tmedia[i] = media_t;
                    tw[i] = wt;
                    tm |= 1 << i;
                }
            }
        }
        if rm != 0 {
            let lr = self.trace_packet(pk, &rrays, rm, wls, RayKind::Reflected, depth + 1, &rw, media, &rskip);
            for i in lanes(u64::from(rm)) {
                l[i] += kr[i] * lr[i];
            }
        }
        if tm != 0 {
            let r = self.trace_packet(pk, &trays, tm, wls, RayKind::Refracted, depth + 1, &tw, &tmedia, &tskip);
            for i in lanes(u64::from(tm)) {
                lt[i] = r[i];
            }
        }
        for i in lanes(u64::from(transparent)) {
            l[i] += kt[i] * lt[i];
        }
        l
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;
    use crate::scene::Stats;
    use std::path::Path;

    /// A sphere, the floor, an untransformed box and a turned, scaled box touching the
    /// floor (faces at the plane's distance: ties), all tested in order.
    const SCENE: &str = r#"
[camera]
eye = [0, 1, 6]
look_at = [0, 0, 0]
[[object]]
shape = "sphere"
center = [-1.1, 1.0, 0.0]
radius = 1.0
[[object]]
shape = "plane"
normal = [0.0, 1.0, 0.0]
offset = 0.0
[[object]]
shape = "box"
min = [0.5, 0.0, 0.5]
max = [1.5, 1.0, 1.5]
[[object]]
shape = "box"
min = [-0.75, -0.75, -0.75]
max = [0.75, 0.75, 0.75]
transform = [{ scale = [1.0, 2.0, 0.5] }, { rotate = [0, 1, 0, 30] }, { translate = [1.3, 1.5, -0.6] }]
"#;

    /// The kernels answer every lane as the scene's one-ray queries do, bit for bit: the
    /// nearest object, distance and face, and whether a segment is blocked, on rays from
    /// everywhere (inside the objects, on the floor, far away), towards the objects' rims
    /// and along the axes (parallel to box faces, where the box kernel hands the lane to
    /// `AaBox::intersect`), with skipped objects and partial masks.
    #[test]
    fn the_kernels_answer_each_lane_as_the_one_ray_queries() {
        let scene = crate::loader::load_str(SCENE, "t.toml", Path::new(".")).unwrap();
        let pk = Packets::new(&scene, 3).expect("the kernels cover the scene");
        assert_eq!(pk.kernels.len(), 4);
        let isas = [Isa::Base, Isa::detect()];
        let mut rng = Rng::for_pixel(7, 0);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.next_f64();
        let (mut hits, mut blocked, mut parallel) = (0, 0, 0);
        for round in 0..4000 {
            let mut rays = [Ray::new(Vec3::ZERO, Vec3::X); K];
            let mut skip = [u32::MAX; K];
            let mut t_max = [f64::INFINITY; K];
            for i in 0..K {
                let o = Vec3::new(u(-3.0, 3.0), u(-0.5, 3.0), u(-3.0, 3.0));
                let target = Vec3::new(u(-2.5, 2.5), u(-0.2, 2.5), u(-2.0, 2.0));
                let mut d = (target - o).normalize();
                if (round + i) % 5 == 0 {
                    // Along an axis: parallel to the untransformed box's faces.
                    d = [Vec3::X, -Vec3::Y, Vec3::Z, -Vec3::X][(round + i) % 4];
                    parallel += 1;
                }
                rays[i] = Ray::new(o, d);
                if (round + i) % 3 == 0 {
                    skip[i] = ((round + i) % 4) as u32;
                }
                if (round + i) % 2 == 0 {
                    t_max[i] = u(0.1, 6.0);
                }
            }
            let mask = if round % 7 == 0 { 0b1011_0110 } else { (1 << K) - 1 };
            for isa in isas {
                let pk = Packets { isa, ..pk.clone() };
                let mut got = [None; K];
                pk.nearest(&rays, mask, &skip, &mut got);
                let (occl, _) = pk.occluded(&rays, mask, &t_max, &skip);
                for i in lanes(u64::from(mask)) {
                    let want = scene.intersect_skipping(&rays[i], f64::INFINITY, skip[i], &mut Stats::default());
                    assert_eq!(got[i], want, "{isa:?} lane {i} {:?} skip {}", rays[i], skip[i]);
                    let mut hint = u32::MAX;
                    let want = scene.occluded_hinted(&rays[i], t_max[i], &mut hint, skip[i], &mut Stats::default());
                    assert_eq!(occl & (1 << i) != 0, want, "{isa:?} lane {i} {:?} to {}", rays[i], t_max[i]);
                    hits += usize::from(got[i].is_some());
                    blocked += usize::from(want);
                }
                assert_eq!(occl & !mask, 0);
            }
        }
        // Most rays hit something, and the segments are blocked and clear in about equal
        // measure, so neither answer can pass unseen.
        assert!(
            hits > 30_000 && blocked > 10_000 && blocked < 50_000 && parallel > 5000,
            "{hits} {blocked} {parallel}"
        );
    }

    /// Scenes the kernels do not cover trace one ray at a time.
    #[test]
    fn packets_only_where_the_kernels_cover_the_scene() {
        let load = |extra: &str| crate::loader::load_str(&format!("{SCENE}{extra}"), "t.toml", Path::new(".")).unwrap();
        assert!(Packets::new(&load(""), 8).is_some());
        assert!(Packets::new(&load(""), 16).is_none(), "wider than PACKET_MAX_WAVELENGTHS");
        let torus = "[[object]]\nshape = \"torus\"\nmajor_radius = 1.0\nminor_radius = 0.2\n";
        assert!(Packets::new(&load(torus), 3).is_none(), "a shape without a kernel");
        let sphere = "[[object]]\nshape = \"sphere\"\ncenter = [3, 1, 0]\nradius = 0.5\n";
        assert!(!load(sphere).bvh.is_flat() && Packets::new(&load(sphere), 3).is_none(), "five objects: a BVH");
        let glass = "[materials.g]\ntransmit = 1.0\nior = { cauchy = { a = 1.6, b = 0.04 } }\n";
        let disp = SCENE.replace("radius = 1.0\n", "radius = 1.0\nmaterial = \"g\"\n");
        let sc = crate::loader::load_str(&format!("{disp}{glass}"), "t.toml", Path::new(".")).unwrap();
        assert!(Packets::new(&sc, 3).is_none(), "a dispersive index");
    }
}
