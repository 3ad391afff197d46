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
//! of a colour's channels, a feeler where shadows pass through transparent objects, the
//! rays of a packet of one or two) go to the one-ray code.
//!
//! Each lane carries its own sample's wavelengths (in RGB mode the three channels). Used
//! for scenes without dispersion, in RGB mode or with at most `PACKET_MAX_WAVELENGTHS`
//! wavelengths (`Packets::new`). The kernels cover scenes small enough to be tested in
//! order (no BVH: `SCENE_LINEAR_MAX_OBJECTS`) of untransformed spheres, untransformed
//! planes and boxes under any transform; elsewhere, in scenes whose shadows are opaque,
//! each lane asks the scene's one-ray queries (its BVH walk), and the packet still shares
//! the light loop's arithmetic (`feelers_lanes`), the camera rays and its levels' arrays.

use super::split::lanes;
use super::{fresnel_refract, fresnel_terms, refracting, MediumStack, Whitted};
use crate::camera::Pinhole;
use crate::integrator::ray_tree::{NodeId, RayKind, RayTreeSink};
use crate::math::fp::{PARALLEL_EPS, SPHERE_REJECT_REL, T_HIT_MIN};
use crate::math::transform::Transform;
use crate::math::{fp, Ray, Vec3};
use crate::optics::snell;
use crate::scene::light::{Falloff, Light};
use crate::scene::{Leaving, Scene, SceneHit, SurfaceInteraction};
use crate::shapes::boxes::AaBox;
use crate::shapes::sphere::SphereAlgorithm;
use crate::shapes::{Hit, Shape};
use crate::spectrum::{Mode, SampledSpectrum, SampledWavelengths};
use std::sync::Arc;

/// Rays per packet: eight f64 lanes fill an AVX-512 register.
pub const K: usize = 8;

/// Deepest recursion traced in packets: each level keeps its arrays (`Level`: K surface
/// records, rays and a dozen spectra, about 12 KiB at 8 wavelengths) for the thread's
/// life, which this bounds to some 3 MiB; the frames on the stack are small.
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
    /// A box, in object space under `to_object` (the world → object map) when transformed,
    /// with the world sphere enclosing it (`Scene::enclosing`), if any: rays that certainly
    /// miss the sphere miss the box.
    Box { b: AaBox, to_object: Option<Arc<Transform>>, enclosing: Option<([f64; 3], f64)> },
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
    /// No kernels: the scene's one-ray queries answer every lane.
    scalar: bool,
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

    /// K rays at the origin with no direction.
    #[inline(always)]
    fn zero() -> Self {
        Soa { o: [[0.0; K]; 3], d: [[0.0; K]; 3] }
    }

    /// The ray of lane `i`.
    #[inline(always)]
    fn ray(&self, i: usize) -> Ray {
        Ray::new(
            Vec3::new(self.o[0][i], self.o[1][i], self.o[2][i]),
            Vec3::new(self.d[0][i], self.d[1][i], self.d[2][i]),
        )
    }
}

/// `$name`, which runs the lane-wise kernel `$lanes` (an `#[inline(always)]` function)
/// in the version compiled for the machine (`Isa`): with AVX-512 or AVX2 enabled, where
/// the compiler spreads its lane loops over 8 or 4 f64 lanes an instruction, or the
/// baseline's 2. Every version does the same IEEE operations (Rust never fuses a
/// multiply and an add on its own), so all give the same bits.
macro_rules! isa_dispatch {
    ($(#[$doc:meta])* fn $name:ident $(<const $g:ident: usize>)? ($($a:ident: $t:ty),*) $(-> $r:ty)? = $lanes:ident;) => {
        $(#[$doc])*
        #[inline]
        fn $name $(<const $g: usize>)? (isa: Isa, $($a: $t),*) $(-> $r)? {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512vl,avx512dq")]
            unsafe fn avx512 $(<const $g: usize>)? ($($a: $t),*) $(-> $r)? {
                $lanes($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            unsafe fn avx2 $(<const $g: usize>)? ($($a: $t),*) $(-> $r)? {
                $lanes($($a),*)
            }
            match isa {
                // SAFETY: `Isa::detect` chose these versions only where the CPU has the
                // features.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => unsafe { avx512 $(::<$g>)? ($($a),*) },
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => unsafe { avx2 $(::<$g>)? ($($a),*) },
                Isa::Base => $lanes($($a),*),
            }
        }
    };
}

isa_dispatch! {
    /// The nearest hit of each ray of `mask` (`None` for a miss), object `skip[i]` not
    /// tested for lane i: per lane what `Scene::intersect_skipping` answers (and
    /// `Scene::intersect_from`, which answers the same). Returns the tests made.
    fn nearest_isa(kernels: &[(u32, Kernel)], rays: &[Ray; K], mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 = nearest_lanes;
}

isa_dispatch! {
    /// Per lane of `mask`, whether anything lies on ray i of `rays` before `t_max[i]`
    /// (object `skip[i]` not tested): what `Scene::occluded_hinted` answers. Returns the
    /// blocked lanes and the tests made.
    fn occluded_isa(kernels: &[(u32, Kernel)], rays: &Soa, mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) = occluded_lanes;
}

impl Packets {
    /// Packets for samples of `lanes` lanes in `scene`: at most `PACKET_MAX_WAVELENGTHS`
    /// lanes, no dispersive index and a depth within `PACKET_MAX_DEPTH`, else `None` (the
    /// render traces one ray at a time). With kernels when the scene has no BVH and every
    /// object is a sphere or plane without a transform or a box; else the lanes' queries
    /// are the scene's own, where shadows are opaque (or nothing is transparent).
    pub fn new(scene: &Scene, lanes: usize) -> Option<Self> {
        if lanes > PACKET_MAX_WAVELENGTHS || scene.settings.max_depth > PACKET_MAX_DEPTH {
            return None;
        }
        if scene
            .materials
            .iter()
            .any(|m| m.ior.is_dispersive() || !m.ior.n(crate::optics::ior::LAMBDA_D_NM).is_finite())
        {
            return None;
        }
        // Without kernels a packet shares only the light loop's arithmetic and the camera
        // rays; where shadows pass through transparent objects its feelers take the
        // one-ray shadow walk anyway, and the packet does not pay (the peers' undispersed
        // glass: 1.025 times the time in spectral mode).
        let scalar =
            (!scene.transparent_shadows()).then(|| Packets { kernels: Vec::new(), isa: Isa::detect(), scalar: true });
        if !scene.bvh.is_flat() {
            return scalar;
        }
        let mut kernels = Vec::new();
        for &i in scene.bvh.always_tested() {
            let o = &scene.objects[i as usize];
            let k = match (&o.shape, &o.transform) {
                (Shape::Sphere(s), None) if s.algorithm == SphereAlgorithm::Geometric => {
                    Kernel::Sphere { c: s.center.to_array(), r: s.radius }
                }
                (Shape::Plane(p), None) => Kernel::Plane { n: p.normal.to_array(), offset: p.offset },
                (Shape::Box(b), t) => Kernel::Box {
                    b: *b,
                    to_object: t.clone(),
                    enclosing: scene
                        .enclosing
                        .get(i as usize)
                        .and_then(|e| e.as_ref())
                        .map(|e| (e.center.to_array(), e.radius)),
                },
                _ => return scalar,
            };
            kernels.push((i, k));
        }
        Some(Packets { kernels, isa: Isa::detect(), scalar: false })
    }

    /// How a render with `packets` traces its samples, for `--stats`.
    pub fn describe(packets: Option<&Packets>) -> &'static str {
        match packets {
            None => "one ray at a time",
            Some(p) if p.scalar => "pixel packets of 8, the scene's queries",
            Some(p) => match p.isa {
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => "pixel packets of 8, AVX-512 kernels",
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => "pixel packets of 8, AVX2 kernels",
                Isa::Base => "pixel packets of 8, kernels",
            },
        }
    }

    /// `nearest_isa` with the kernels of the scene.
    #[inline]
    fn nearest(&self, rays: &[Ray; K], mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 {
        nearest_isa(self.isa, &self.kernels, rays, mask, skip, out)
    }

    /// `occluded_isa` with the kernels of the scene.
    #[inline]
    fn occluded(&self, rays: &Soa, mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
        occluded_isa(self.isa, &self.kernels, rays, mask, t_max, skip)
    }
}

/// `nearest_isa`, written lane-wise for the compiler to vectorise.
#[inline(always)]
fn nearest_lanes(
    kernels: &[(u32, Kernel)],
    rays: &[Ray; K],
    mask: Mask,
    skip: &[u32; K],
    out: &mut [Option<SceneHit>; K],
) -> u64 {
    let s = Soa::new(rays, mask);
    let mut t = [f64::INFINITY; K];
    let mut obj = [u32::MAX; K];
    let mut prim = [0u32; K];
    let mut tests = 0u64;
    for &(id, ref k) in kernels {
        let mut want: Mask = 0;
        for i in 0..K {
            want |= Mask::from((mask & (1 << i) != 0) & (skip[i] != id)) << i;
        }
        if want == 0 {
            continue;
        }
        tests += u64::from(want.count_ones());
        let (hit, th, face) = test(k, &s, &t, want);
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

/// `occluded_isa`, written lane-wise for the compiler to vectorise.
#[inline(always)]
fn occluded_lanes(kernels: &[(u32, Kernel)], s: &Soa, mask: Mask, t_max: &[f64; K], skip: &[u32; K]) -> (Mask, u64) {
    let mut blocked: Mask = 0;
    let mut tests = 0u64;
    for &(id, ref k) in kernels {
        let mut want: Mask = 0;
        for i in 0..K {
            want |= Mask::from((mask & !blocked & (1 << i) != 0) & (skip[i] != id)) << i;
        }
        if want == 0 {
            continue;
        }
        tests += u64::from(want.count_ones());
        let (hit, _, _) = test(k, s, t_max, want);
        blocked |= hit & want;
    }
    (blocked, tests)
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
fn test(k: &Kernel, s: &Soa, t_max: &[f64; K], want: Mask) -> (Mask, [f64; K], [u32; K]) {
    match k {
        Kernel::Sphere { c, r } => {
            let miss = certain_miss(*c, *r, s);
            if want & !miss == 0 {
                return (0, [0.0; K], [0; K]);
            }
            let (h, t) = sphere(*c, *r, s, t_max, miss);
            (h, t, [0; K])
        }
        Kernel::Plane { n, offset } => {
            let (h, t) = plane(*n, *offset, s, t_max);
            (h, t, [0; K])
        }
        Kernel::Box { b, to_object, enclosing } => match to_object {
            _ if enclosing.is_some_and(|(c, r)| want & !certain_miss(c, r, s) == 0) => (0, [0.0; K], [0; K]),
            None => aabox(b, s, t_max, s, want, None),
            Some(m) => {
                let local = to_object_space(m, s);
                aabox(b, &local, t_max, s, want, Some(m))
            }
        },
    }
}

/// The lanes whose ray certainly misses the sphere (c, r): `Sphere::certain_miss`
/// lane-wise, no square root or division. Only decides whether a kernel runs at all.
#[inline(always)]
fn certain_miss(c: [f64; 3], r: f64, s: &Soa) -> Mask {
    let mut miss: Mask = 0;
    for i in 0..K {
        let (dx, dy, dz) = (s.d[0][i], s.d[1][i], s.d[2][i]);
        let (ocx, ocy, ocz) = (c[0] - s.o[0][i], c[1] - s.o[1][i], c[2] - s.o[2][i]);
        let r2 = r * r;
        let l2 = ocx * ocx + ocy * ocy + ocz * ocz;
        let b = ocx * dx + ocy * dy + ocz * dz;
        let dd = dx * dx + dy * dy + dz * dz;
        // `&` and `|`, not `&&` and `||`: every lane evaluates both sides (pure
        // comparisons), so the loop compiles to vector compares instead of a branch a lane.
        let m = ((b < 0.0) & (l2 > r2)) | (b * b - dd * (l2 - r2) < -SPHERE_REJECT_REL * dd * (l2 + r2));
        miss |= Mask::from(m) << i;
    }
    miss
}

/// `Sphere::intersect` (geometric) lane-wise: `geometric_precise`, the same operations in
/// the same order, for the lanes `certain_miss` left (`miss`: the others).
#[inline(always)]
fn sphere(c: [f64; 3], r: f64, s: &Soa, t_max: &[f64; K], miss: Mask) -> (Mask, [f64; K]) {
    let mut hit: Mask = 0;
    let mut out = [0.0; K];
    for i in 0..K {
        let (dx, dy, dz) = (s.d[0][i], s.d[1][i], s.d[2][i]);
        let ocx = c[0] - s.o[0][i];
        let ocy = c[1] - s.o[1][i];
        let ocz = c[2] - s.o[2][i];
        let r2 = r * r;
        let l2 = ocx * ocx + ocy * ocy + ocz * ocz;
        let dd = dx * dx + dy * dy + dz * dz;
        let miss = miss & (1 << i) != 0;
        let inv_len = 1.0 / dd.sqrt();
        let (nx, ny, nz) = (dx * inv_len, dy * inv_len, dz * inv_len);
        let tca = ocx * nx + ocy * ny + ocz * nz;
        let behind = (tca < 0.0) & (l2 > r2);
        let (px, py, pz) = (ocx - nx * tca, ocy - ny * tca, ocz - nz * tca);
        let d2 = px * px + py * py + pz * pz;
        let wide = d2 > r2;
        let thc = (r2 - d2).sqrt();
        let q = tca + thc.copysign(tca);
        let (a, bb) = if q != 0.0 { (q, (l2 - r2) / q) } else { (thc, -thc) };
        let (t0, t1) = if a < bb { (a, bb) } else { (bb, a) };
        let (t0, t1) = (t0 * inv_len, t1 * inv_len);
        let h0 = (t0 > T_HIT_MIN) & (t0 < t_max[i]);
        let h1 = (t1 > T_HIT_MIN) & (t1 < t_max[i]);
        hit |= Mask::from(!(miss | behind | wide) & (h0 | h1)) << i;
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
        hit |= Mask::from(!parallel & (t > T_HIT_MIN) & (t < t_max[i])) << i;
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
/// the world ray of lane i of `world` taken to object space by `m`.
#[inline(always)]
fn aabox(
    b: &AaBox,
    s: &Soa,
    t_max: &[f64; K],
    world: &Soa,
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
        let h0 = (t0 > T_HIT_MIN) & (t0 < t_max[i]);
        let h1 = (t1 > T_HIT_MIN) & (t1 < t_max[i]);
        let empty = t0 > t1;
        hit |= Mask::from(!empty & (h0 | h1)) << i;
        parallel |= Mask::from(flat) << i;
        out[i] = if h0 { t0 } else { t1 };
        face[i] = if h0 { f0 } else { f1 };
    }
    let parallel = parallel & want;
    if parallel != 0 {
        for i in lanes(u64::from(parallel)) {
            let ray = match m {
                Some(m) => m.ray_to_object(&world.ray(i)),
                None => world.ray(i),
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

/// A light as the feeler kernel sees it.
#[derive(Clone, Copy)]
enum Source {
    /// A point light at `pos`, falling off as 1/d² when `inverse_square`.
    Point { pos: [f64; 3], inverse_square: bool },
    /// A directional light: the unit direction towards it.
    Far { to: [f64; 3] },
}

impl Source {
    fn of(light: &Light) -> Self {
        match light {
            Light::Point { position, falloff, .. } => {
                Source::Point { pos: position.to_array(), inverse_square: *falloff == Falloff::InverseSquare }
            }
            Light::Directional { direction, .. } => Source::Far { to: (-*direction).to_array() },
        }
    }
}

/// The Phong lanes of a packet's hits, by lane, as the feeler kernel reads them.
struct Lit {
    /// Lanes lit by a Phong term (diffuse or specular colour).
    lanes: Mask,
    /// Hit points and their error bounds.
    p: [[f64; K]; 3],
    p_err: [f64; K],
    /// Geometric and shading normals on the ray's side, and the direction to the viewer.
    n: [[f64; K]; 3],
    ns: [[f64; K]; 3],
    v: [[f64; K]; 3],
    /// The outward normal, and the lanes whose object a ray leaving it never meets again
    /// (`Scene::never_returns`): always (`flat`) or when leaving outwards (`convex`).
    out_n: [[f64; K]; 3],
    flat: Mask,
    convex: Mask,
    /// Lanes with a specular term, the whole exponents of those that have one
    /// (`fp::whole_up_to`), and the others' shininess (`powf`).
    spec: Mask,
    whole: [u32; K],
    powf: Mask,
    shininess: [f64; K],
}

/// What the feeler kernel finds for one light.
struct Feelers {
    /// Lanes lit from the front: the Phong lanes whose geometric normal faces the light.
    front: Mask,
    /// Per lane, the diffuse and specular factors of `phong_factors` and the light's
    /// falloff (`Light::sample`'s scale): the unblocked contribution is
    /// (c_d·fd + k_s·fs)·(E·scale), found channel by channel from the lane's own spectra.
    fd: [f64; K],
    fs: [f64; K],
    scale: [f64; K],
    /// The feelers, and the distance to the light.
    rays: Soa,
    dist: [f64; K],
    /// Lanes whose feeler cannot meet the lane's own object.
    skip_own: Mask,
}

/// `Whitted::shade`'s light loop body for one light, lane-wise: the light sample
/// (`Light::sample`), the side test, `phong_factors` with `specular_power`, the
/// factors of the unblocked contribution, the feeler's origin (`fp::offset_origin_err`) and
/// `never_returns`, the same operations in the same order. The contribution itself and the
/// feeler cut are found per lane from its spectra (`Whitted::shade_packet`).
#[inline(always)]
fn feelers_lanes(lit: &Lit, src: Source, out: &mut Feelers) {
    let mut l = [[0.0; K]; 3];
    let mut dist = [0.0; K];
    let mut scale = [0.0; K];
    match src {
        Source::Point { pos, inverse_square } => {
            for i in 0..K {
                let (dx, dy, dz) = (pos[0] - lit.p[0][i], pos[1] - lit.p[1][i], pos[2] - lit.p[2][i]);
                let dist2 = dx * dx + dy * dy + dz * dz;
                let d = dist2.sqrt();
                scale[i] = if inverse_square { 1.0 / dist2 } else { 1.0 };
                (l[0][i], l[1][i], l[2][i]) = (dx / d, dy / d, dz / d);
                dist[i] = d;
            }
        }
        Source::Far { to } => {
            for i in 0..K {
                (l[0][i], l[1][i], l[2][i]) = (to[0], to[1], to[2]);
                dist[i] = f64::INFINITY;
                scale[i] = 1.0;
            }
        }
    }
    let mut front: Mask = 0;
    let mut ndl = [0.0; K];
    let mut rdv = [0.0; K];
    for i in 0..K {
        let (lx, ly, lz) = (l[0][i], l[1][i], l[2][i]);
        let back = lit.n[0][i] * lx + lit.n[1][i] * ly + lit.n[2][i] * lz <= 0.0;
        front |= Mask::from(!back) << i;
        let (nx, ny, nz) = (lit.ns[0][i], lit.ns[1][i], lit.ns[2][i]);
        let d = nx * lx + ny * ly + nz * lz;
        let k = 2.0 * d;
        let (rx, ry, rz) = (k * nx - lx, k * ny - ly, k * nz - lz);
        ndl[i] = d;
        rdv[i] = rx * lit.v[0][i] + ry * lit.v[1][i] + rz * lit.v[2][i];
    }
    // x^n by repeated squaring (`fp::powi_whole`), every lane's own n.
    let mut pw = [1.0; K];
    {
        let mut a = rdv;
        let mut n = lit.whole;
        let top = n.iter().fold(0, |m, &v| m | v);
        let mut bits = 32 - top.leading_zeros();
        while bits > 0 {
            for i in 0..K {
                if n[i] & 1 != 0 {
                    pw[i] *= a[i];
                }
                n[i] >>= 1;
                a[i] *= a[i];
            }
            bits -= 1;
        }
    }
    for i in lanes(u64::from(lit.powf & lit.spec & front)) {
        pw[i] = rdv[i].powf(lit.shininess[i]);
    }
    out.front = front;
    out.skip_own = 0;
    for i in 0..K {
        let spec = lit.spec & (1 << i) != 0;
        let (fd, fs) = if spec {
            if ndl[i] <= 0.0 {
                (0.0, 0.0)
            } else {
                (ndl[i], if rdv[i] > 0.0 { pw[i] } else { 0.0 })
            }
        } else {
            (ndl[i].max(0.0), 0.0)
        };
        (out.fd[i], out.fs[i], out.scale[i]) = (fd, fs, scale[i]);
        // The origin pushed off the surface (`offset_origin_err`).
        let (px, py, pz) = (lit.p[0][i], lit.p[1][i], lit.p[2][i]);
        let pa = fp::greater(fp::greater(px.abs(), py.abs()), pz.abs());
        let so = (fp::ORIGIN_OFFSET_REL * (1.0 + pa)).max(fp::P_ERR_OFFSET_FACTOR * lit.p_err[i]);
        let (nx, ny, nz) = (lit.n[0][i], lit.n[1][i], lit.n[2][i]);
        let (ox, oy, oz) = (nx * so, ny * so, nz * so);
        let (lx, ly, lz) = (l[0][i], l[1][i], l[2][i]);
        let below = lx * nx + ly * ny + lz * nz < 0.0;
        out.rays.o[0][i] = if below { px - ox } else { px + ox };
        out.rays.o[1][i] = if below { py - oy } else { py + oy };
        out.rays.o[2][i] = if below { pz - oz } else { pz + oz };
        (out.rays.d[0][i], out.rays.d[1][i], out.rays.d[2][i]) = (lx, ly, lz);
        out.dist[i] = dist[i];
        let leaves = lit.out_n[0][i] * lx + lit.out_n[1][i] * ly + lit.out_n[2][i] * lz > 0.0;
        out.skip_own |= Mask::from((lit.flat & (1 << i) != 0) | ((lit.convex & (1 << i) != 0) & leaves)) << i;
    }
}

isa_dispatch! {
    /// `feelers_lanes` in the machine's version.
    fn feelers_isa(lit: &Lit, src: Source, out: &mut Feelers) = feelers_lanes;
}

impl Packets {
    /// `feelers_lanes`, in the machine's compiled version.
    #[inline]
    fn feelers(&self, lit: &Lit, src: Source, out: &mut Feelers) {
        feelers_isa(self.isa, lit, src, out)
    }
}

/// `Pinhole::ray` lane-wise: the camera rays through pixel positions (x[i], y[i]) of a
/// `width`×`height` image, the same operations in the same order (`View::to_world`,
/// glam's `normalize`: the vector times 1/‖v‖).
#[inline(always)]
fn pinhole_lanes(cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut [Ray; K]) {
    let (w, h) = (width as f64, height as f64);
    let aspect = w / h;
    let (r, up, f) = (cam.view.right.to_array(), cam.view.up.to_array(), cam.view.forward.to_array());
    let mut d = [[0.0; K]; 3];
    for i in 0..K {
        let u = (2.0 * x[i] / w - 1.0) * cam.half_h * aspect;
        let v = (1.0 - 2.0 * y[i] / h) * cam.half_h;
        let (dx, dy, dz) =
            (r[0] * u + up[0] * v + f[0] * 1.0, r[1] * u + up[1] * v + f[1] * 1.0, r[2] * u + up[2] * v + f[2] * 1.0);
        let k = 1.0 / (dx * dx + dy * dy + dz * dz).sqrt();
        (d[0][i], d[1][i], d[2][i]) = (dx * k, dy * k, dz * k);
    }
    for (i, ray) in out.iter_mut().enumerate() {
        *ray = Ray::new(cam.view.eye, Vec3::new(d[0][i], d[1][i], d[2][i]));
    }
}

isa_dispatch! {
    /// `pinhole_lanes` in the machine's version.
    fn pinhole_isa(cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut [Ray; K]) = pinhole_lanes;
}

impl Packets {
    /// The pinhole camera's rays through (x[i], y[i]), every lane: `Pinhole::ray` each.
    pub fn pinhole_rays(&self, cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut [Ray; K]) {
        pinhole_isa(self.isa, cam, x, y, width, height, out)
    }
}

/// The arrays one level of the packet recursion works in, kept from packet to packet
/// (`Levels`): a level's frame is then a few pointers, and nothing is cleared per call.
/// Every value a level reads for a lane it writes first for that lane; the other lanes
/// hold what earlier packets left, which the kernels compute on and ignore.
pub struct Level<const L: usize> {
    hits: [Option<SceneHit>; K],
    sis: [SurfaceInteraction; K],
    l: [SampledSpectrum<L>; K],
    nv: [Vec3; K],
    nsv: [Vec3; K],
    dv: [Vec3; K],
    cdv: [SampledSpectrum<L>; K],
    ksv: [SampledSpectrum<L>; K],
    lit: Lit,
    f: Feelers,
    unblocked: [SampledSpectrum<L>; K],
    fskip: [u32; K],
    rrays: [Ray; K],
    rw: [SampledSpectrum<L>; K],
    rskip: [u32; K],
    kr: [SampledSpectrum<L>; K],
    lr: [SampledSpectrum<L>; K],
    trays: [Ray; K],
    tw: [SampledSpectrum<L>; K],
    tskip: [u32; K],
    tmedia: [MediumStack; K],
    kt: [SampledSpectrum<L>; K],
    lt: [SampledSpectrum<L>; K],
    tr: [SampledSpectrum<L>; K],
}

impl<const L: usize> Level<L> {
    fn new() -> Box<Self> {
        let z = [SampledSpectrum::zero(); K];
        let (z3, ray) = ([[0.0; K]; 3], Ray::new(Vec3::ZERO, Vec3::ZERO));
        Box::new(Level {
            hits: [None; K],
            sis: [SurfaceInteraction::default(); K],
            l: z,
            nv: [Vec3::ZERO; K],
            nsv: [Vec3::ZERO; K],
            dv: [Vec3::ZERO; K],
            cdv: z,
            lit: Lit {
                lanes: 0,
                p: z3,
                p_err: [0.0; K],
                n: z3,
                ns: z3,
                v: z3,
                out_n: z3,
                flat: 0,
                convex: 0,
                spec: 0,
                whole: [0; K],
                powf: 0,
                shininess: [0.0; K],
            },
            ksv: z,
            f: Feelers {
                front: 0,
                fd: [0.0; K],
                fs: [0.0; K],
                scale: [0.0; K],
                rays: Soa::zero(),
                dist: [0.0; K],
                skip_own: 0,
            },
            unblocked: z,
            fskip: [u32::MAX; K],
            rrays: [ray; K],
            rw: z,
            rskip: [u32::MAX; K],
            kr: z,
            lr: z,
            trays: [ray; K],
            tw: z,
            tskip: [u32::MAX; K],
            tmedia: [MediumStack::default(); K],
            kt: z,
            lt: z,
            tr: z,
        })
    }
}

/// The levels of a packet recursion, made as deep as the recursion has gone (one set per
/// thread, kept by the render from tile to tile and reused for every packet).
pub struct Levels<const L: usize>(Vec<Option<Box<Level<L>>>>);

impl<const L: usize> Default for Levels<L> {
    fn default() -> Self {
        Levels(Vec::new())
    }
}

impl<const L: usize> Levels<L> {
    /// Level `d`, taken out for the call at that depth (made on first use).
    #[inline]
    fn take(&mut self, d: usize) -> Box<Level<L>> {
        if self.0.len() <= d {
            self.0.resize_with(d + 1, || None);
        }
        self.0[d].take().unwrap_or_else(Level::new)
    }

    /// Level `d` given back.
    #[inline]
    fn put(&mut self, d: usize, level: Box<Level<L>>) {
        self.0[d] = Some(level);
    }
}

impl<S: RayTreeSink> Whitted<'_, S> {
    /// Radiance along the camera rays `rays[i]` of lanes `mask`, per lane what `radiance`
    /// returns, written to `out[i]` (the other lanes untouched).
    pub fn radiance_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        rays: &[Ray; K],
        mask: u32,
        wls: &[SampledWavelengths<L>; K],
        out: &mut [SampledSpectrum<L>; K],
    ) {
        let weight = [SampledSpectrum::splat(1.0); K];
        let media = [MediumStack::default(); K];
        let skip = [u32::MAX; K];
        self.trace_packet(pk, levels, rays, mask, wls, RayKind::Primary, 0, &weight, &media, &skip, out);
    }

    /// `trace` for the rays of lanes `mask`, lane i with its weight, media and skipped
    /// object, its radiance written to `out[i]`.
    #[allow(clippy::too_many_arguments)]
    fn trace_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        rays: &[Ray; K],
        mask: Mask,
        wls: &[SampledWavelengths<L>; K],
        kind: RayKind,
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
        skip: &[u32; K],
        out: &mut [SampledSpectrum<L>; K],
    ) {
        self.count_rays(kind, u64::from(mask.count_ones()));
        let scene = self.scene;
        let mut level = levels.take(depth as usize);
        let lv = &mut *level;
        if !pk.scalar && mask.count_ones() > SCALAR_MAX_LANES {
            self.stats.tests += pk.nearest(rays, mask, skip, &mut lv.hits);
        } else {
            for i in lanes(u64::from(mask)) {
                lv.hits[i] = scene.intersect_from(&rays[i], f64::INFINITY, media[i].top(), skip[i], &mut self.stats);
            }
        }
        let mut group: Mask = 0;
        for i in lanes(u64::from(mask)) {
            match &lv.hits[i] {
                None => out[i] = scene.settings.background.sample(&wls[i]),
                Some(sh) => {
                    scene.surface_into(&rays[i], sh, &mut lv.sis[i]);
                    group |= 1 << i;
                }
            }
        }
        if group != 0 {
            self.shade_packet(pk, levels, lv, rays, group, wls, depth, weight, media);
            for i in lanes(u64::from(group)) {
                out[i] = self.absorbed(lv.l[i], &rays[i], lv.sis[i].t, &media[i], &wls[i]).map(fp::sanitize);
            }
        }
        levels.put(depth as usize, level);
    }

    /// `shade` for the lanes of `group`, each at its own hit `lv.sis[i]`, into `lv.l`.
    #[allow(clippy::too_many_arguments)]
    fn shade_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        lv: &mut Level<L>,
        rays: &[Ray; K],
        group: Mask,
        wls: &[SampledWavelengths<L>; K],
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
    ) {
        let scene = self.scene;
        let mut phong: Mask = 0;
        for i in lanes(u64::from(group)) {
            let (si, wl) = (&lv.sis[i], &wls[i]);
            let m = &scene.materials[si.material as usize];
            (lv.nv[i], lv.nsv[i]) = if si.entering { (si.n, si.shading_n) } else { (-si.n, -si.shading_n) };
            lv.dv[i] = rays[i].dir.normalize();
            lv.cdv[i] = m.diffuse.at(si.uv).sample(wl);
            lv.l[i] = self.unlit(m, lv.cdv[i], wl);
            phong |= Mask::from(!m.diffuse.is_zero() || !m.specular.is_zero()) << i;
        }

        // Direct light: per light, the lanes' feelers found and cast together.
        if phong != 0 {
            self.lit(phong, lv, wls);
            let uniform_wl = wls[0].mode == Mode::Rgb;
            for (li, light) in scene.lights.iter().enumerate() {
                if light.emission().is_zero() {
                    continue;
                }
                pk.feelers(&lv.lit, Source::of(light), &mut lv.f);
                // The unblocked contribution of each lit lane and the feeler cut, channel
                // by channel from the lane's own spectra (the light's emission at its
                // wavelengths, once for all lanes in RGB mode).
                let f = &lv.f;
                let e0 = if uniform_wl { light.emission().sample(&wls[0]) } else { SampledSpectrum::zero() };
                let mut cast: Mask = 0;
                for i in lanes(u64::from(lv.lit.lanes & f.front)) {
                    let wl = &wls[i];
                    let e = if uniform_wl { e0 } else { light.emission().sample(wl) };
                    let (cd, ks, w, imp) = (&lv.cdv[i].0, &lv.ksv[i].0, &weight[i].0, &wl.imp);
                    let (fd, fs, scale) = (f.fd[i], f.fs[i], f.scale[i]);
                    // The cut's maximum over the carrying channels; for wide packets in
                    // four partial maxima, which vectorise (the value does not depend on
                    // the order: NaN is skipped and the start is +0). A channel outside
                    // the mask is a padding lane (packets never split), whose importance
                    // is 0: its product is ±0 or NaN, which leave the maximum as it is, so
                    // no select keeps it out (2.6 M of 329 M instructions, whitted1980).
                    debug_assert!((0..L).all(|c| (wl.mask >> c) & 1 != 0 || imp[c] == 0.0));
                    let mut mm = [0.0f64; 4];
                    let u = &mut lv.unblocked[i].0;
                    let part = if L > 4 { 4 } else { 1 };
                    for c in 0..L {
                        u[c] = (cd[c] * fd + ks[c] * fs) * (e[c] * scale);
                        let v = u[c] * w[c] * imp[c];
                        let j = c % part;
                        mm[j] = fp::greater(v, mm[j]);
                    }
                    let m = fp::greater(fp::greater(mm[0], mm[1]), fp::greater(mm[2], mm[3]));
                    cast |= Mask::from(m >= fp::FEELER_CUTOFF) << i;
                }
                if cast == 0 {
                    continue;
                }
                self.stats.shadow += u64::from(cast.count_ones());
                for i in lanes(u64::from(cast)) {
                    lv.fskip[i] = if lv.f.skip_own & (1 << i) != 0 { lv.sis[i].object } else { u32::MAX };
                }
                let f = &lv.f;
                if self.opts.transparent_shadows || pk.scalar || cast.count_ones() <= SCALAR_MAX_LANES {
                    for i in lanes(u64::from(cast)) {
                        let t =
                            self.feeler_transmittance(&f.rays.ray(i), f.dist[i], &wls[i], media[i], li, lv.fskip[i]);
                        // `shade`'s "not blocked": `max_in` is never NaN.
                        if t.max_in(wls[i].mask) > 0.0 {
                            lv.l[i] += lv.unblocked[i] * t;
                        }
                    }
                } else {
                    let (blocked, tests) = pk.occluded(&f.rays, cast, &f.dist, &lv.fskip);
                    self.stats.tests += tests;
                    for i in lanes(u64::from(cast & !blocked)) {
                        lv.l[i] += lv.unblocked[i] * SampledSpectrum::splat(1.0);
                    }
                }
            }
        }

        if depth >= self.opts.max_depth {
            return;
        }
        let mut branching: Mask = 0;
        for i in lanes(u64::from(group)) {
            let m = &scene.materials[lv.sis[i].material as usize];
            branching |= Mask::from(m.is_reflective() || m.is_transparent()) << i;
        }
        if branching != 0 {
            self.branch_packet(pk, levels, lv, branching, wls, depth, weight, media);
        }
    }

    /// The `Lit` record (`lv.lit`) of lanes `phong` of a packet's hits, and their
    /// specular colours (`lv.ksv`).
    #[inline(always)]
    fn lit<const L: usize>(&self, phong: Mask, lv: &mut Level<L>, wls: &[SampledWavelengths<L>; K]) {
        let scene = self.scene;
        let lit = &mut lv.lit;
        (lit.lanes, lit.flat, lit.convex, lit.spec, lit.powf) = (phong, 0, 0, 0, 0);
        lit.whole = [0; K];
        for i in lanes(u64::from(phong)) {
            let si = &lv.sis[i];
            let m = &scene.materials[si.material as usize];
            let (p, n, ns, v, on) =
                (si.p.to_array(), lv.nv[i].to_array(), lv.nsv[i].to_array(), (-lv.dv[i]).to_array(), si.n.to_array());
            for a in 0..3 {
                lit.p[a][i] = p[a];
                lit.n[a][i] = n[a];
                lit.ns[a][i] = ns[a];
                lit.v[a][i] = v[a];
                lit.out_n[a][i] = on[a];
            }
            lit.p_err[i] = si.p_err;
            match scene.leaving(si.object) {
                Leaving::Flat => lit.flat |= 1 << i,
                Leaving::Convex => lit.convex |= 1 << i,
                Leaving::Other => {}
            }
            lv.ksv[i] = m.specular.sample(&wls[i]);
            if !m.specular.is_zero() {
                lit.spec |= 1 << i;
                match fp::whole_up_to(m.shininess, 4096) {
                    Some(n) => lit.whole[i] = n,
                    None => {
                        lit.powf |= 1 << i;
                        lit.shininess[i] = m.shininess;
                    }
                }
            }
        }
    }

    /// The reflected and refracted rays of the lanes of `branching` (reflective or
    /// transparent hits), each kind traced as one packet, their radiance added to `lv.l`:
    /// the end of `shade`. Out of line: packets of opaque hits keep a small frame.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn branch_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        lv: &mut Level<L>,
        branching: Mask,
        wls: &[SampledWavelengths<L>; K],
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
    ) {
        let scene = self.scene;
        let (mut rm, mut tm, mut transparent): (Mask, Mask, Mask) = (0, 0, 0);
        for i in lanes(u64::from(branching)) {
            let (si, wl) = (&lv.sis[i], &wls[i]);
            let m = &scene.materials[si.material as usize];
            let is_t = m.is_transparent();
            let (n, d) = (lv.nv[i], lv.dv[i]);
            let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
            lv.kr[i] = m.reflect.sample(wl);
            let mut dir = None;
            let mut media_t = media[i];
            if is_t {
                // No index is dispersive (`Packets::new`): both sides are one value in
                // every lane (`interface_uniform`); a mirror needs neither.
                let (n1, n2, beyond) = self.interface_uniform(si, m, media[i]);
                media_t = beyond;
                let rt = m.transmit.sample(wl);
                let fr = fresnel_refract(m.fresnel, d, n, cos_i, n1, n2);
                dir = fresnel_terms(fr, &rt, &mut lv.kr[i], &mut lv.kt[i]);
                transparent |= 1 << i;
                lv.lt[i] = SampledSpectrum::zero();
            }
            let wr = weight[i] * lv.kr[i];
            if self.keeps(wr.max_in(wl.mask) * wl.share(wl.mask)) {
                (lv.rrays[i], lv.rskip[i]) = scene.ray_leaving(si, n, snell::reflect(d, n));
                lv.rw[i] = wr;
                rm |= 1 << i;
            }
            if is_t {
                let pending = refracting(&lv.kt[i], wl.mask);
                let wt = weight[i] * lv.kt[i];
                let Some(dir) = dir.filter(|_| pending != 0) else {
                    continue;
                };
                if pending != wl.mask {
                    // Part of the channels refracts: `refract_group`, one ray at a time.
                    let si = lv.sis[i];
                    self.refract_group(&si, n, dir, pending, wl, wt, depth, media_t, NodeId(0), &mut lv.lt[i]);
                } else if self.keeps(wt.max_in(pending) * wl.share(pending)) {
                    (lv.trays[i], lv.tskip[i]) = scene.ray_leaving(&lv.sis[i], n, dir);
                    lv.tmedia[i] = media_t;
                    lv.tw[i] = wt;
                    tm |= 1 << i;
                }
            }
        }
        let next = depth + 1;
        if rm != 0 {
            self.trace_packet(
                pk,
                levels,
                &lv.rrays,
                rm,
                wls,
                RayKind::Reflected,
                next,
                &lv.rw,
                media,
                &lv.rskip,
                &mut lv.lr,
            );
            for i in lanes(u64::from(rm)) {
                lv.l[i] += lv.kr[i] * lv.lr[i];
            }
        }
        if tm != 0 {
            let (trays, tw, tmedia, tskip) = (&lv.trays, &lv.tw, &lv.tmedia, &lv.tskip);
            self.trace_packet(pk, levels, trays, tm, wls, RayKind::Refracted, next, tw, tmedia, tskip, &mut lv.tr);
            for i in lanes(u64::from(tm)) {
                lv.lt[i] = lv.tr[i];
            }
        }
        for i in lanes(u64::from(transparent)) {
            lv.l[i] += lv.kt[i] * lv.lt[i];
        }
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
                let (occl, _) = pk.occluded(&Soa::new(&rays, mask), mask, &t_max, &skip);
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

    /// Scenes the kernels do not cover are traced in packets whose every lane asks the
    /// scene's one-ray queries; dispersive ones, and packets too wide, trace one ray at a
    /// time.
    #[test]
    fn kernels_only_where_they_cover_the_scene() {
        let load = |extra: &str| crate::loader::load_str(&format!("{SCENE}{extra}"), "t.toml", Path::new(".")).unwrap();
        let kernels = |sc: &Scene, lanes: usize| Packets::new(sc, lanes).map(|p| !p.scalar);
        assert_eq!(kernels(&load(""), 8), Some(true));
        assert_eq!(kernels(&load(""), 16), None, "wider than PACKET_MAX_WAVELENGTHS");
        let torus = "[[object]]\nshape = \"torus\"\nmajor_radius = 1.0\nminor_radius = 0.2\n";
        assert_eq!(kernels(&load(torus), 3), Some(false), "a shape without a kernel");
        let sphere = "[[object]]\nshape = \"sphere\"\ncenter = [3, 1, 0]\nradius = 0.5\n";
        assert!(!load(sphere).bvh.is_flat());
        assert_eq!(kernels(&load(sphere), 3), Some(false), "five objects: a BVH");
        let clear = "[materials.c]\ntransmit = 1.0\nior = 1.5\n";
        let glassy = SCENE.replace("radius = 1.0\n", "radius = 1.0\nmaterial = \"c\"\n");
        let sc = crate::loader::load_str(&format!("{glassy}{sphere}{clear}"), "t.toml", Path::new(".")).unwrap();
        assert_eq!(kernels(&sc, 3), None, "a BVH and shadows through glass");
        let sc = crate::loader::load_str(&format!("{glassy}{clear}"), "t.toml", Path::new(".")).unwrap();
        assert_eq!(kernels(&sc, 3), Some(true), "kernels: shadows through glass too");
        let glass = "[materials.g]\ntransmit = 1.0\nior = { cauchy = { a = 1.6, b = 0.04 } }\n";
        let disp = SCENE.replace("radius = 1.0\n", "radius = 1.0\nmaterial = \"g\"\n");
        let sc = crate::loader::load_str(&format!("{disp}{glass}"), "t.toml", Path::new(".")).unwrap();
        assert_eq!(kernels(&sc, 3), None, "a dispersive index");
    }
}
