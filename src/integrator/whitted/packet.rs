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
//! each lane finds exactly the hit, the face and the occluder its one-ray query would.
//! A packet keeps its rays (`Soa`) and its hits' surface records (`Geo`) by lane, so the
//! shading's geometry is lane-wise kernels as well (the surface records of spheres,
//! planes and boxes, the side normals and directions, the feelers, the reflected and
//! refracted rays with their Fresnel terms); what depends on a lane's own spectra is
//! found lane by lane. Every step does the same operations on the same values as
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
use crate::optics::fresnel::FresnelMode;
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
    /// The shading's own code (`trace_packet`, `branch_packet`, the tile loop) in the
    /// version compiled for x86-64-v3: the CPU has its features (`has_v3`).
    v3: bool,
    /// No kernels: the scene's one-ray queries answer every lane.
    scalar: bool,
    /// Per material, what the shading decides from it alone (`MatInfo`). Nothing is kept
    /// per object: what a hit needs of its object is read from the object itself, which
    /// its intersection test has just brought into the cache (a table per object, read
    /// at every hit, made the sphereflake of 597,871 spheres trace 1.37 times as long).
    mats: Vec<MatInfo>,
}

/// What the packets' shading decides from a material alone, found once per render
/// instead of at every hit of every lane: the same tests on the same spectra
/// (`Spectrum::is_zero` and the rest), whose answers do not change during a render.
#[derive(Clone, Copy, Debug)]
struct MatInfo {
    /// Lit by a Phong term: a diffuse or a specular colour.
    phong: bool,
    /// A specular colour.
    spec: bool,
    /// The shininess as a whole exponent (`fp::whole_up_to`), else `powf`.
    whole: Option<u32>,
    /// Neither an ambient coefficient nor an emission: `Whitted::unlit` is zero.
    dark: bool,
    /// Reflected or refracted rays (`Material::is_reflective`, `is_transparent`).
    branches: bool,
    transparent: bool,
    /// The index at the d line (`Whitted::ior_of`'s value: no index of a packet scene is
    /// dispersive).
    n_d: f64,
    /// A textured diffuse colour (`surface_with`'s `want_uv`).
    textured: bool,
    /// An absorbing interior (`Whitted::absorbed` attenuates inside it).
    absorbs: bool,
}

impl MatInfo {
    fn of(m: &crate::material::Material) -> Self {
        MatInfo {
            phong: !m.diffuse.is_zero() || !m.specular.is_zero(),
            spec: !m.specular.is_zero(),
            whole: fp::whole_up_to(m.shininess, 4096),
            dark: m.ambient.is_zero() && m.emission.is_zero(),
            branches: m.is_reflective() || m.is_transparent(),
            transparent: m.is_transparent(),
            n_d: m.ior.n(crate::optics::ior::LAMBDA_D_NM),
            textured: m.diffuse.is_textured(),
            absorbs: m.absorption.is_some(),
        }
    }
}

/// K rays, coordinates by lane (structure of arrays): a packet's rays, as the kernels
/// read them (`PacketRays` outside this module).
#[derive(Clone, Copy)]
pub struct Soa {
    o: [[f64; K]; 3],
    d: [[f64; K]; 3],
}

impl Soa {
    /// The rays of `mask`; the other lanes hold the first ray of the mask (the tests'
    /// packets; a render's lanes outside a mask hold what earlier packets left, on which
    /// the kernels compute and which no answer reads).
    #[cfg(test)]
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
    pub fn zero() -> Self {
        Soa { o: [[0.0; K]; 3], d: [[0.0; K]; 3] }
    }

    /// Lane `i` set to `ray`.
    #[inline(always)]
    pub fn set(&mut self, i: usize, ray: &Ray) {
        let (o, d) = (ray.origin.to_array(), ray.dir.to_array());
        for a in 0..3 {
            (self.o[a][i], self.d[a][i]) = (o[a], d[a]);
        }
    }

    /// The ray of lane `i`.
    #[inline(always)]
    pub fn ray(&self, i: usize) -> Ray {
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

/// Two versions of one function of the shading, whose body `$body` (an
/// `#[inline(always)]` function) is compiled into each: `$name`, out of line, runs
/// `$v3`, the version compiled for x86-64-v3 (AVX2, FMA, BMI1/2, LZCNT, POPCNT), when
/// `$cond` (the CPU has them: `has_v3`), and the baseline version otherwise. Both do the
/// same IEEE operations, so they give the same bits. The first form makes methods of
/// the tracer (with a return type written `-> T,` before the condition, which may read
/// the tracer: `if self.v3`), the second free functions.
macro_rules! v3_versions {
    // `$s` is the caller's `self`, so that `$cond` may read the tracer's fields.
    ($(#[$doc:meta])* fn $name:ident / $v3:ident = $body:ident <const L: usize> (&mut $s:ident, $($a:ident: $t:ty),* $(,)?) $(-> $r:ty,)? if $cond:expr;) => {
        $(#[$doc])*
        #[allow(clippy::too_many_arguments)]
        #[inline(never)]
        fn $name<const L: usize>(&mut $s, $($a: $t),*) $(-> $r)? {
            #[cfg(target_arch = "x86_64")]
            if $cond {
                // SAFETY: the CPU has the features (`has_v3`).
                return unsafe { $s.$v3::<L>($($a),*) };
            }
            $s.$body::<L>($($a),*)
        }

        /// The version compiled for x86-64-v3.
        ///
        /// # Safety
        /// The CPU must have the features (`has_v3`).
        #[cfg(target_arch = "x86_64")]
        #[allow(clippy::too_many_arguments)]
        #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
        unsafe fn $v3<const L: usize>(&mut $s, $($a: $t),*) $(-> $r)? {
            $s.$body::<L>($($a),*)
        }
    };
    ($(#[$doc:meta])* fn $name:ident = $body:ident <const L: usize> ($($a:ident: $t:ty),* $(,)?) if $cond:expr;) => {
        $(#[$doc])*
        #[allow(clippy::too_many_arguments)]
        fn $name<const L: usize>($($a: $t),*) {
            /// The version compiled for x86-64-v3.
            ///
            /// # Safety
            /// The CPU must have the features (`has_v3`).
            #[cfg(target_arch = "x86_64")]
            #[allow(clippy::too_many_arguments)]
            #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
            unsafe fn v3<const L: usize>($($a: $t),*) {
                $body::<L>($($a),*)
            }
            #[cfg(target_arch = "x86_64")]
            if $cond {
                // SAFETY: the CPU has the features (`has_v3`).
                unsafe { v3::<L>($($a),*) };
                return;
            }
            $body::<L>($($a),*)
        }
    };
}
pub(crate) use v3_versions;

isa_dispatch! {
    /// The nearest hit of each ray of `mask` (`None` for a miss), object `skip[i]` not
    /// tested for lane i: per lane what `Scene::intersect_skipping` answers (and
    /// `Scene::intersect_from`, which answers the same). Returns the tests made.
    fn nearest_isa(kernels: &[(u32, Kernel)], rays: &Soa, mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 = nearest_lanes;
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
        let mats: Vec<MatInfo> = scene.materials.iter().map(MatInfo::of).collect();
        let scalar = (!scene.transparent_shadows()).then(|| Packets {
            kernels: Vec::new(),
            isa: Isa::detect(),
            v3: has_v3(),
            scalar: true,
            mats: mats.clone(),
        });
        if !scene.bvh.is_flat() {
            return scalar;
        }
        let mut kernels = Vec::new();
        for &i in scene.bvh.always_tested() {
            let Some(k) = Self::kernel_of(scene, i as usize) else {
                return scalar;
            };
            kernels.push((i, k));
        }
        Some(Packets { kernels, isa: Isa::detect(), v3: has_v3(), scalar: false, mats })
    }

    /// Object `i` as the kernels test it: an untransformed sphere (geometric test) or
    /// plane, or a box under any transform; `None` for the other shapes.
    fn kernel_of(scene: &Scene, i: usize) -> Option<Kernel> {
        let o = &scene.objects[i];
        Some(match (&o.shape, &o.transform) {
            (Shape::Sphere(s), None) if s.algorithm == SphereAlgorithm::Geometric => {
                Kernel::Sphere { c: s.center.to_array(), r: s.radius }
            }
            (Shape::Plane(p), None) => Kernel::Plane { n: p.normal.to_array(), offset: p.offset },
            (Shape::Box(b), t) => Kernel::Box {
                b: *b,
                to_object: t.clone(),
                enclosing: scene.enclosing.get(i).and_then(|e| e.as_ref()).map(|e| (e.center.to_array(), e.radius)),
            },
            _ => return None,
        })
    }

    /// Whether the shading runs in its version for x86-64-v3 (`has_v3`).
    pub fn v3(&self) -> bool {
        self.v3
    }

    /// These packets, with the shading in its baseline version if `baseline`.
    pub fn baseline_if(mut self, baseline: bool) -> Self {
        self.v3 &= !baseline;
        self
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

    /// `Whitted::interface` where no index is dispersive (`Packets::new`), from the
    /// materials' indices: the one value every lane of n1 and of n2 holds, and the media
    /// stack beyond the surface of `object` (met from outside if `entering`), for a ray in
    /// `media`. Through `interface` with the packet's lane 0 instead, whitted1980
    /// (160×120) took 249.8 M instructions against 247.3 M in RGB mode and 320.5 M against
    /// 318.3 M in spectral mode. Forced inline (into the branches' x86-64-v3 version, where
    /// `#[inline]` left it out of line): 183.2 M against 184.6 M and 226.7 M against 228.5 M.
    #[inline(always)]
    fn interface(&self, scene: &Scene, object: u32, entering: bool, media: MediumStack) -> (f64, f64, MediumStack) {
        let n_of_object = |o: u32| self.mats[scene.objects[o as usize].material as usize].n_d;
        let n_of = |stack: &MediumStack| match stack.top() {
            None => 1.0,
            Some(o) => n_of_object(o),
        };
        let nm = n_of_object(object);
        if entering {
            (n_of(&media), nm, media.entered(object))
        } else {
            let inner = media.left(object);
            (nm, n_of(&inner), inner)
        }
    }

    /// The surface records of the lanes of `mask`, which all hit object `obj`, written to
    /// `geo` by `surfaces_isa` if its kernel covers the object (an untextured sphere, a
    /// plane, a box); false, and nothing written, if not.
    #[inline]
    fn surfaces(
        &self,
        scene: &Scene,
        obj: u32,
        rays: &Soa,
        mask: Mask,
        hits: &[Option<SceneHit>; K],
        geo: &mut Geo,
    ) -> bool {
        let o = &scene.objects[obj as usize];
        let k = match (&o.shape, &o.transform) {
            (Shape::Sphere(s), None) if !self.mats[o.material as usize].textured => {
                Surf::Sphere { c: s.center.to_array(), r: s.radius }
            }
            (Shape::Plane(p), None) => Surf::Plane { n: p.normal.to_array() },
            (Shape::Box(b), t) => Surf::Box { b, m: t.as_deref() },
            _ => return false,
        };
        surfaces_isa(self.isa, k, (obj, o.material, scene.leaving(obj)), rays, mask, hits, geo);
        true
    }

    /// `nearest_isa` with the kernels of the scene.
    #[inline]
    fn nearest(&self, rays: &Soa, mask: Mask, skip: &[u32; K], out: &mut [Option<SceneHit>; K]) -> u64 {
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
    s: &Soa,
    mask: Mask,
    skip: &[u32; K],
    out: &mut [Option<SceneHit>; K],
) -> u64 {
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
        let (hit, th, face) = test(k, s, &t, want);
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

/// Whether the CPU has the x86-64-v3 features the shading's second version is compiled
/// for (`#[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]`: AVX2 and FMA,
/// the bit instructions of the lane masks' counts and scans). The version changes no
/// floating-point operation (Rust never fuses a product and a sum on its own), so its
/// answers are the same bits; what it buys is wider registers for the per-lane spectra
/// and loops, and single instructions for `count_ones`, `trailing_zeros` and `floor`.
pub(crate) fn has_v3() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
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

/// An object as `surfaces_lanes` reads it: an untransformed sphere or plane, or a box
/// (in object space under `m`, if transformed).
#[derive(Clone, Copy)]
enum Surf<'a> {
    Sphere { c: [f64; 3], r: f64 },
    Plane { n: [f64; 3] },
    Box { b: &'a AaBox, m: Option<&'a Transform> },
}

/// Per lane of `mask`, into `geo`, the surface record `Scene::surface_into` writes for
/// the hit `hits[i]` of ray `rays[i]` on object `obj` (kernel `k`, material `material`),
/// the same operations in the same order: `Ray::at`, glam's `normalize` (the vector times
/// 1/‖v‖), `transform_point3` and `mul_vec3` (((x·X + y·Y) + z·Z) + T), and the shapes'
/// `surface` (the sphere's without texture coordinates: `Packets::surfaces` keeps textured
/// spheres out), and the object's rule of `Scene::never_returns` (`leaving`).
#[inline(always)]
fn surfaces_lanes(
    k: Surf<'_>,
    (obj, material, leaving): (u32, u32, Leaving),
    s: &Soa,
    mask: Mask,
    hits: &[Option<SceneHit>; K],
    geo: &mut Geo,
) {
    let fill = mask.trailing_zeros() as usize % K;
    let mut t = [0.0; K];
    let mut prim = [0u32; K];
    for i in 0..K {
        let h = if mask & (1 << i) != 0 { &hits[i] } else { &hits[fill] };
        (t[i], prim[i]) = h.as_ref().map_or((0.0, 0), |h| (h.hit.t, h.hit.prim));
    }
    let mut p = [[0.0; K]; 3];
    let mut n = [[0.0; K]; 3];
    let mut uv = [[0.0; K]; 2];
    match k {
        Surf::Sphere { c, r } => {
            for i in 0..K {
                let (px, py, pz) =
                    (s.o[0][i] + s.d[0][i] * t[i], s.o[1][i] + s.d[1][i] * t[i], s.o[2][i] + s.d[2][i] * t[i]);
                let (qx, qy, qz) = ((px - c[0]) / r, (py - c[1]) / r, (pz - c[2]) / r);
                let inv = 1.0 / (qx * qx + qy * qy + qz * qz).sqrt();
                (p[0][i], p[1][i], p[2][i]) = (px, py, pz);
                (n[0][i], n[1][i], n[2][i]) = (qx * inv, qy * inv, qz * inv);
            }
        }
        Surf::Plane { n: pn } => {
            // `Plane::surface`: u = x and v = z on the y-up floor, else along its frame.
            let y_up = Vec3::from_array(pn) == Vec3::Y;
            let f = crate::math::Frame::from_normal(Vec3::from_array(pn));
            let (fs, ft) = (f.s.to_array(), f.t.to_array());
            for i in 0..K {
                let (px, py, pz) =
                    (s.o[0][i] + s.d[0][i] * t[i], s.o[1][i] + s.d[1][i] * t[i], s.o[2][i] + s.d[2][i] * t[i]);
                (p[0][i], p[1][i], p[2][i]) = (px, py, pz);
                (n[0][i], n[1][i], n[2][i]) = (pn[0], pn[1], pn[2]);
                if y_up {
                    (uv[0][i], uv[1][i]) = (px, pz);
                } else {
                    uv[0][i] = px * fs[0] + py * fs[1] + pz * fs[2];
                    uv[1][i] = px * ft[0] + py * ft[1] + pz * ft[2];
                }
            }
        }
        Surf::Box { b, m: to_object } => {
            let local = match to_object {
                Some(m) => to_object_space(m, s),
                None => *s,
            };
            let (lo, hi) = (b.min.to_array(), b.max.to_array());
            let mut nl = [[0.0; K]; 3];
            let mut pl = [[0.0; K]; 3];
            for i in 0..K {
                // `AaBox::surface`: the face's axis and side, the point snapped to its plane.
                let axis = ((prim[i] / 2) as usize).min(2);
                let sign = if prim[i] % 2 == 1 { 1.0 } else { -1.0 };
                let mut q = [0.0; 3];
                for a in 0..3 {
                    q[a] = local.o[a][i] + local.d[a][i] * t[i];
                    let on = axis == a;
                    nl[a][i] = if on { sign } else { 0.0 };
                    let face = if sign > 0.0 { hi[a] } else { lo[a] };
                    q[a] = if on { face } else { q[a] };
                    pl[a][i] = q[a];
                }
                let (ua, va) = ((axis + 1) % 3, (axis + 2) % 3);
                uv[0][i] = (q[ua] - lo[ua]) / (hi[ua] - lo[ua]);
                uv[1][i] = (q[va] - lo[va]) / (hi[va] - lo[va]);
            }
            match to_object {
                None => (p, n) = (pl, nl),
                Some(m) => {
                    let w = m.to_world.matrix3;
                    let (wx, wy, wz) = (w.x_axis.to_array(), w.y_axis.to_array(), w.z_axis.to_array());
                    let tr = m.to_world.translation.to_array();
                    let nm = m.normal;
                    let (mx, my, mz) = (nm.x_axis.to_array(), nm.y_axis.to_array(), nm.z_axis.to_array());
                    for i in 0..K {
                        let (x, y, z) = (pl[0][i], pl[1][i], pl[2][i]);
                        let (a, bb, c) = (nl[0][i], nl[1][i], nl[2][i]);
                        let mut v = [0.0; 3];
                        for ax in 0..3 {
                            p[ax][i] = wx[ax] * x + wy[ax] * y + wz[ax] * z + tr[ax];
                            v[ax] = mx[ax] * a + my[ax] * bb + mz[ax] * c;
                        }
                        let inv = 1.0 / (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
                        for ax in 0..3 {
                            n[ax][i] = v[ax] * inv;
                        }
                    }
                }
            }
        }
    }
    let mut entering: Mask = 0;
    for i in 0..K {
        let on = mask & (1 << i) != 0;
        let pick = |new: f64, old: f64| if on { new } else { old };
        geo.t[i] = pick(t[i], geo.t[i]);
        geo.p_err[i] = pick(0.0, geo.p_err[i]);
        for a in 0..3 {
            geo.p[a][i] = pick(p[a][i], geo.p[a][i]);
            geo.n[a][i] = pick(n[a][i], geo.n[a][i]);
            geo.ns[a][i] = pick(n[a][i], geo.ns[a][i]);
        }
        for a in 0..2 {
            geo.uv[a][i] = pick(uv[a][i], geo.uv[a][i]);
        }
        geo.object[i] = if on { obj } else { geo.object[i] };
        geo.material[i] = if on { material } else { geo.material[i] };
        let e = s.d[0][i] * n[0][i] + s.d[1][i] * n[1][i] + s.d[2][i] * n[2][i] < 0.0;
        entering |= Mask::from(e) << i;
    }
    geo.entering = (geo.entering & !mask) | (entering & mask);
    geo.set_leaving(mask, leaving);
}

isa_dispatch! {
    /// `surfaces_lanes` in the machine's version.
    fn surfaces_isa(k: Surf<'_>, id: (u32, u32, Leaving), rays: &Soa, mask: Mask, hits: &[Option<SceneHit>; K], geo: &mut Geo) = surfaces_lanes;
}

/// The surface records of a level's hits by lane (structure of arrays): per lane what
/// `Scene::surface_into` writes, read eight lanes at a time by the lane kernels below.
#[derive(Clone, Copy)]
struct Geo {
    t: [f64; K],
    p: [[f64; K]; 3],
    p_err: [f64; K],
    /// The outward geometric and shading normals.
    n: [[f64; K]; 3],
    ns: [[f64; K]; 3],
    uv: [[f64; K]; 2],
    object: [u32; K],
    material: [u32; K],
    /// Lanes whose ray arrives from outside (d·n < 0).
    entering: Mask,
    /// Lanes whose object a ray leaving it never meets again (`Scene::never_returns`):
    /// always (`flat`) or when leaving outwards (`convex`).
    flat: Mask,
    convex: Mask,
}

impl Geo {
    fn zero() -> Self {
        let z3 = [[0.0; K]; 3];
        Geo {
            t: [0.0; K],
            p: z3,
            p_err: [0.0; K],
            n: z3,
            ns: z3,
            uv: [[0.0; K]; 2],
            object: [u32::MAX; K],
            material: [0; K],
            entering: 0,
            flat: 0,
            convex: 0,
        }
    }

    /// The lanes of `mask` set to the rule `leaving`.
    #[inline]
    fn set_leaving(&mut self, mask: Mask, leaving: Leaving) {
        let (flat, convex) = match leaving {
            Leaving::Flat => (mask, 0),
            Leaving::Convex => (0, mask),
            Leaving::Other => (0, 0),
        };
        self.flat = (self.flat & !mask) | flat;
        self.convex = (self.convex & !mask) | convex;
    }

    /// Lane `i` set to the record `si`, on an object of rule `leaving`.
    #[inline]
    fn set(&mut self, i: usize, si: &SurfaceInteraction, leaving: Leaving) {
        let (p, n, ns) = (si.p.to_array(), si.n.to_array(), si.shading_n.to_array());
        for a in 0..3 {
            (self.p[a][i], self.n[a][i], self.ns[a][i]) = (p[a], n[a], ns[a]);
        }
        (self.t[i], self.p_err[i], self.uv[0][i], self.uv[1][i]) = (si.t, si.p_err, si.uv[0], si.uv[1]);
        (self.object[i], self.material[i]) = (si.object, si.material);
        self.entering = (self.entering & !(1 << i)) | (Mask::from(si.entering) << i);
        self.set_leaving(1 << i, leaving);
    }

    /// The record of lane `i`.
    #[inline]
    fn get(&self, i: usize) -> SurfaceInteraction {
        let v = |a: &[[f64; K]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
        SurfaceInteraction {
            t: self.t[i],
            p: v(&self.p),
            n: v(&self.n),
            shading_n: v(&self.ns),
            uv: [self.uv[0][i], self.uv[1][i]],
            object: self.object[i],
            material: self.material[i],
            entering: self.entering & (1 << i) != 0,
            p_err: self.p_err[i],
        }
    }
}

/// The start of `Whitted::shade` for every lane: the normals on the ray's side (the
/// outward ones negated where the ray arrives from inside), the unit direction (glam's
/// `normalize`) and the direction to the viewer, into `lit`, and the unit directions into
/// `dv`.
#[inline(always)]
fn prepare_lanes(rays: &Soa, geo: &Geo, lit: &mut Lit, dv: &mut [[f64; K]; 3]) {
    let d = &rays.d;
    for i in 0..K {
        let inv = 1.0 / (d[0][i] * d[0][i] + d[1][i] * d[1][i] + d[2][i] * d[2][i]).sqrt();
        let e = geo.entering & (1 << i) != 0;
        for a in 0..3 {
            let u = d[a][i] * inv;
            dv[a][i] = u;
            lit.v[a][i] = -u;
            lit.n[a][i] = if e { geo.n[a][i] } else { -geo.n[a][i] };
            lit.ns[a][i] = if e { geo.ns[a][i] } else { -geo.ns[a][i] };
        }
    }
}

isa_dispatch! {
    /// `prepare_lanes` in the machine's version.
    fn prepare_isa(rays: &Soa, geo: &Geo, lit: &mut Lit, dv: &mut [[f64; K]; 3]) = prepare_lanes;
}

/// What `branch_lanes` finds for the reflected and refracted rays of a level's hits.
struct Branch {
    /// Per lane: cos θᵢ (clamped to [0, 1]) and the indices on both sides.
    cos_i: [f64; K],
    n1: [f64; K],
    n2: [f64; K],
    /// The exact Fresnel reflectance (`fresnel::dielectric`'s R, 1 under its total
    /// internal reflection), and the lanes that refract (`snell::refract` is not `None`)
    /// with their directions.
    f: [f64; K],
    refracts: Mask,
    dt: [[f64; K]; 3],
    /// The mirror directions, and both rays' origins (`SurfaceInteraction::spawn`).
    dr: [[f64; K]; 3],
    or: [[f64; K]; 3],
    ot: [[f64; K]; 3],
    /// The lanes whose reflected and refracted rays skip their object (`never_returns`).
    skip_r: Mask,
    skip_t: Mask,
}

/// The pushed-off origin `fp::offset_origin_err` of a ray along `dir` from lane i's hit.
#[inline(always)]
fn spawn_lane(geo: &Geo, n: &[[f64; K]; 3], dir: [f64; 3], i: usize) -> [f64; 3] {
    let (px, py, pz) = (geo.p[0][i], geo.p[1][i], geo.p[2][i]);
    let pa = fp::greater(fp::greater(px.abs(), py.abs()), pz.abs());
    let so = (fp::ORIGIN_OFFSET_REL * (1.0 + pa)).max(fp::P_ERR_OFFSET_FACTOR * geo.p_err[i]);
    let (nx, ny, nz) = (n[0][i], n[1][i], n[2][i]);
    let (ox, oy, oz) = (nx * so, ny * so, nz * so);
    let below = dir[0] * nx + dir[1] * ny + dir[2] * nz < 0.0;
    if below {
        [px - ox, py - oy, pz - oz]
    } else {
        [px + ox, py + oy, pz + oz]
    }
}

/// The lane-wise part of `branch_packet` for every lane: cos θᵢ = clamp(−d·n), the mirror
/// direction (`snell::reflect`), with the indices `b.n1`, `b.n2` the refracted direction
/// (`snell::refract`) and the exact Fresnel reflectance (`fresnel::dielectric`), both
/// rays' origins (`spawn`) and whether they skip their object (`skip_leaving`): the same
/// operations in the same order as the one-ray code.
#[inline(always)]
fn branch_lanes(geo: &Geo, n: &[[f64; K]; 3], d: &[[f64; K]; 3], b: &mut Branch) {
    let mut refracts: Mask = 0;
    let (mut skip_r, mut skip_t): (Mask, Mask) = (0, 0);
    for i in 0..K {
        let (dx, dy, dz) = (d[0][i], d[1][i], d[2][i]);
        let (nx, ny, nz) = (n[0][i], n[1][i], n[2][i]);
        let dn = dx * nx + dy * ny + dz * nz;
        let cos_i = (-dn).clamp(0.0, 1.0);
        b.cos_i[i] = cos_i;
        // `snell::reflect`: d − 2(d·n)n.
        let k = 2.0 * dn;
        let r = [dx - k * nx, dy - k * ny, dz - k * nz];
        // `snell::refract` with η = n1/n2 and its own, unclamped cos θᵢ.
        let (n1, n2) = (b.n1[i], b.n2[i]);
        let eta = n1 / n2;
        let ci = -dn;
        let sin2_t = eta * eta * (1.0 - ci * ci).max(0.0);
        let tir = sin2_t >= 1.0;
        let cos_t = (1.0 - sin2_t).sqrt();
        let g = eta * ci - cos_t;
        let t = [eta * dx + g * nx, eta * dy + g * ny, eta * dz + g * nz];
        // `fresnel::dielectric`.
        let s2 = (n1 / n2).powi(2) * (1.0 - cos_i * cos_i);
        let ct = (1.0 - s2).sqrt();
        let (a1, b1) = (n1 * cos_i, n2 * ct);
        let rs = ((a1 - b1) / (a1 + b1)).powi(2);
        let (c1, d1) = (n2 * cos_i, n1 * ct);
        let rp = ((c1 - d1) / (c1 + d1)).powi(2);
        b.f[i] = if s2 >= 1.0 { 1.0 } else { 0.5 * (rs + rp) };
        refracts |= Mask::from(!tir) << i;
        let or = spawn_lane(geo, n, r, i);
        let ot = spawn_lane(geo, n, t, i);
        let (ox, oy, oz) = (geo.n[0][i], geo.n[1][i], geo.n[2][i]);
        let out_r = ox * r[0] + oy * r[1] + oz * r[2] > 0.0;
        let out_t = ox * t[0] + oy * t[1] + oz * t[2] > 0.0;
        let (flat, convex) = (geo.flat & (1 << i) != 0, geo.convex & (1 << i) != 0);
        skip_r |= Mask::from(flat | (convex & out_r)) << i;
        skip_t |= Mask::from(flat | (convex & out_t)) << i;
        for a in 0..3 {
            b.dr[a][i] = r[a];
            b.dt[a][i] = t[a];
            b.or[a][i] = or[a];
            b.ot[a][i] = ot[a];
        }
    }
    (b.refracts, b.skip_r, b.skip_t) = (refracts, skip_r, skip_t);
}

isa_dispatch! {
    /// `branch_lanes` in the machine's version.
    fn branch_isa(geo: &Geo, n: &[[f64; K]; 3], d: &[[f64; K]; 3], b: &mut Branch) = branch_lanes;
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

/// The Phong lanes of a packet's hits, by lane, as the feeler kernel reads them beside
/// their surface records (`Geo`).
struct Lit {
    /// Lanes lit by a Phong term (diffuse or specular colour).
    lanes: Mask,
    /// Geometric and shading normals on the ray's side, and the direction to the viewer.
    n: [[f64; K]; 3],
    ns: [[f64; K]; 3],
    v: [[f64; K]; 3],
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
fn feelers_lanes(lit: &Lit, geo: &Geo, src: Source, out: &mut Feelers) {
    let mut l = [[0.0; K]; 3];
    let mut dist = [0.0; K];
    let mut scale = [0.0; K];
    match src {
        Source::Point { pos, inverse_square } => {
            for i in 0..K {
                let (dx, dy, dz) = (pos[0] - geo.p[0][i], pos[1] - geo.p[1][i], pos[2] - geo.p[2][i]);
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
    // Three loops of selects and arithmetic, each vectorised on its own (in one loop the
    // compiler left them scalar, and the occluded kernel's vector loads of the feelers
    // waited on the scalar stores).
    for i in 0..K {
        let spec = lit.spec & (1 << i) != 0;
        // With a specular term (0, 0) where n·l ≤ 0 (`phong_factors`); without, max(n·l, 0).
        let back = ndl[i] <= 0.0;
        let fd_spec = if back { 0.0 } else { ndl[i] };
        let fs_spec = if !back & (rdv[i] > 0.0) { pw[i] } else { 0.0 };
        out.fd[i] = if spec { fd_spec } else { ndl[i].max(0.0) };
        out.fs[i] = if spec { fs_spec } else { 0.0 };
        out.scale[i] = scale[i];
        out.dist[i] = dist[i];
    }
    for i in 0..K {
        // The origin pushed off the surface (`offset_origin_err`).
        let dir = [l[0][i], l[1][i], l[2][i]];
        let o = spawn_lane(geo, &lit.n, dir, i);
        for a in 0..3 {
            (out.rays.o[a][i], out.rays.d[a][i]) = (o[a], dir[a]);
        }
    }
    let mut skip_own: Mask = 0;
    for i in 0..K {
        let leaves = geo.n[0][i] * l[0][i] + geo.n[1][i] * l[1][i] + geo.n[2][i] * l[2][i] > 0.0;
        skip_own |= Mask::from((geo.flat & (1 << i) != 0) | ((geo.convex & (1 << i) != 0) & leaves)) << i;
    }
    out.skip_own = skip_own;
}

isa_dispatch! {
    /// `feelers_lanes` in the machine's version.
    fn feelers_isa(lit: &Lit, geo: &Geo, src: Source, out: &mut Feelers) = feelers_lanes;
}

impl Packets {
    /// `feelers_lanes`, in the machine's compiled version.
    #[inline]
    fn feelers(&self, lit: &Lit, geo: &Geo, src: Source, out: &mut Feelers) {
        feelers_isa(self.isa, lit, geo, src, out)
    }
}

/// `Pinhole::ray` lane-wise: the camera rays through pixel positions (x[i], y[i]) of a
/// `width`×`height` image, the same operations in the same order (`View::to_world`,
/// glam's `normalize`: the vector times 1/‖v‖).
#[inline(always)]
fn pinhole_lanes(cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut Soa) {
    let (w, h) = (width as f64, height as f64);
    let aspect = w / h;
    let (r, up, f) = (cam.view.right.to_array(), cam.view.up.to_array(), cam.view.forward.to_array());
    let eye = cam.view.eye.to_array();
    for i in 0..K {
        let u = (2.0 * x[i] / w - 1.0) * cam.half_h * aspect;
        let v = (1.0 - 2.0 * y[i] / h) * cam.half_h;
        let (dx, dy, dz) =
            (r[0] * u + up[0] * v + f[0] * 1.0, r[1] * u + up[1] * v + f[1] * 1.0, r[2] * u + up[2] * v + f[2] * 1.0);
        let k = 1.0 / (dx * dx + dy * dy + dz * dz).sqrt();
        (out.d[0][i], out.d[1][i], out.d[2][i]) = (dx * k, dy * k, dz * k);
        (out.o[0][i], out.o[1][i], out.o[2][i]) = (eye[0], eye[1], eye[2]);
    }
}

isa_dispatch! {
    /// `pinhole_lanes` in the machine's version.
    fn pinhole_isa(cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut Soa) = pinhole_lanes;
}

impl Packets {
    /// The pinhole camera's rays through (x[i], y[i]), every lane: `Pinhole::ray` each.
    pub fn pinhole_rays(&self, cam: &Pinhole, x: &[f64; K], y: &[f64; K], width: u32, height: u32, out: &mut Soa) {
        pinhole_isa(self.isa, cam, x, y, width, height, out)
    }
}

/// The arrays one level of the packet recursion keeps across its recursive calls, kept
/// from packet to packet (`Levels`): a level's frame is then a few pointers, and nothing is
/// cleared per call. Every value a level reads for a lane it writes first for that lane;
/// the other lanes hold what earlier packets left, which the kernels compute on and ignore.
///
/// What a level needs only until it recurses (its hits, surface records, lights and
/// branch directions) is in the one `Scratch` that every level shares: each level's own
/// would make the recursion's working set larger than the first-level data cache.
pub struct Level<const L: usize> {
    l: [SampledSpectrum<L>; K],
    /// The hits' distances (`Geo::t`), for the absorption after the recursion.
    t: [f64; K],
    rrays: Soa,
    rw: [SampledSpectrum<L>; K],
    rskip: [u32; K],
    kr: [SampledSpectrum<L>; K],
    lr: [SampledSpectrum<L>; K],
    trays: Soa,
    tw: [SampledSpectrum<L>; K],
    tskip: [u32; K],
    tmedia: [MediumStack; K],
    kt: [SampledSpectrum<L>; K],
    lt: [SampledSpectrum<L>; K],
}

/// The arrays a level of the packet recursion reads and writes only before it recurses,
/// one set for all levels (`Levels`): a level's recursive calls overwrite them, and it
/// reads none of them after its first.
pub struct Scratch<const L: usize> {
    hits: [Option<SceneHit>; K],
    geo: Geo,
    dv: [[f64; K]; 3],
    br: Branch,
    cdv: [SampledSpectrum<L>; K],
    ksv: [SampledSpectrum<L>; K],
    lit: Lit,
    f: Feelers,
    unblocked: [SampledSpectrum<L>; K],
    fskip: [u32; K],
}

impl<const L: usize> Level<L> {
    fn new() -> Box<Self> {
        let z = [SampledSpectrum::zero(); K];
        Box::new(Level {
            l: z,
            t: [0.0; K],
            rrays: Soa::zero(),
            rw: z,
            rskip: [u32::MAX; K],
            kr: z,
            lr: z,
            trays: Soa::zero(),
            tw: z,
            tskip: [u32::MAX; K],
            tmedia: [MediumStack::default(); K],
            kt: z,
            lt: z,
        })
    }
}

impl<const L: usize> Scratch<L> {
    fn new() -> Box<Self> {
        let z = [SampledSpectrum::zero(); K];
        let z3 = [[0.0; K]; 3];
        Box::new(Scratch {
            hits: [None; K],
            geo: Geo::zero(),
            dv: z3,
            br: Branch {
                cos_i: [0.0; K],
                n1: [1.0; K],
                n2: [1.0; K],
                f: [0.0; K],
                refracts: 0,
                dt: z3,
                dr: z3,
                or: z3,
                ot: z3,
                skip_r: 0,
                skip_t: 0,
            },
            cdv: z,
            lit: Lit { lanes: 0, n: z3, ns: z3, v: z3, spec: 0, whole: [0; K], powf: 0, shininess: [0.0; K] },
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
        })
    }
}

/// The levels of a packet recursion, made as deep as the recursion has gone (one set per
/// thread, kept by the render from tile to tile and reused for every packet).
pub struct Levels<const L: usize> {
    levels: Vec<Option<Box<Level<L>>>>,
    /// The levels' shared `Scratch` (made on first use).
    scratch: Option<Box<Scratch<L>>>,
}

impl<const L: usize> Default for Levels<L> {
    fn default() -> Self {
        Levels { levels: Vec::new(), scratch: None }
    }
}

impl<const L: usize> Levels<L> {
    /// Level `d`, taken out for the call at that depth (made on first use).
    #[inline]
    fn take(&mut self, d: usize) -> Box<Level<L>> {
        if self.levels.len() <= d {
            self.levels.resize_with(d + 1, || None);
        }
        self.levels[d].take().unwrap_or_else(Level::new)
    }

    /// Level `d` given back.
    #[inline]
    fn put(&mut self, d: usize, level: Box<Level<L>>) {
        self.levels[d] = Some(level);
    }
}

impl<S: RayTreeSink> Whitted<'_, S> {
    /// Radiance along the camera rays `rays[i]` of lanes `mask`, per lane what `radiance`
    /// returns, written to `out[i]` (the other lanes untouched).
    pub fn radiance_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        rays: &Soa,
        mask: u32,
        wls: &[SampledWavelengths<L>; K],
        out: &mut [SampledSpectrum<L>; K],
    ) {
        let weight = [SampledSpectrum::splat(1.0); K];
        let media = [MediumStack::default(); K];
        let skip = [u32::MAX; K];
        let mut sc = levels.scratch.take().unwrap_or_else(Scratch::new);
        self.trace_packet(pk, levels, &mut sc, rays, mask, wls, RayKind::Primary, 0, &weight, &media, &skip, out);
        levels.scratch = Some(sc);
    }

    v3_versions! {
        /// `trace` for the rays of lanes `mask`, lane i with its weight, media and skipped
        /// object, its radiance written to `out[i]`.
        fn trace_packet / trace_packet_v3 = trace_packet_body<const L: usize>(
            &mut self,
            pk: &Packets,
            levels: &mut Levels<L>,
            sc: &mut Scratch<L>,
            rays: &Soa,
            mask: Mask,
            wls: &[SampledWavelengths<L>; K],
            kind: RayKind,
            depth: u32,
            weight: &[SampledSpectrum<L>; K],
            media: &[MediumStack; K],
            skip: &[u32; K],
            out: &mut [SampledSpectrum<L>; K],
        ) if pk.v3;
    }

    /// The body of `trace_packet`, inlined into each version.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn trace_packet_body<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        sc: &mut Scratch<L>,
        rays: &Soa,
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
            self.stats.tests += pk.nearest(rays, mask, skip, &mut sc.hits);
        } else {
            for i in lanes(u64::from(mask)) {
                sc.hits[i] =
                    scene.intersect_from(&rays.ray(i), f64::INFINITY, media[i].top(), skip[i], &mut self.stats);
            }
        }
        let mut group: Mask = 0;
        for i in lanes(u64::from(mask)) {
            match &sc.hits[i] {
                None => out[i] = scene.settings.background.sample(&wls[i]),
                Some(_) => group |= 1 << i,
            }
        }
        // The surface records, object by object: lanes on an object a kernel covers
        // together, the others one by one.
        let mut rest = group;
        while rest != 0 {
            let obj = sc.hits[rest.trailing_zeros() as usize].as_ref().map_or(u32::MAX, |h| h.object);
            let mut same: Mask = 0;
            for i in lanes(u64::from(rest)) {
                same |= Mask::from(sc.hits[i].as_ref().is_some_and(|h| h.object == obj)) << i;
            }
            rest &= !same;
            if pk.surfaces(scene, obj, rays, same, &sc.hits, &mut sc.geo) {
                continue;
            }
            let mut si = SurfaceInteraction::default();
            for i in lanes(u64::from(same)) {
                if let Some(sh) = &sc.hits[i] {
                    scene.surface_into(&rays.ray(i), sh, &mut si);
                    sc.geo.set(i, &si, scene.leaving(obj));
                }
            }
        }
        if group != 0 {
            lv.t = sc.geo.t;
            self.shade_packet(pk, levels, lv, sc, rays, group, wls, depth, weight, media);
            for i in lanes(u64::from(group)) {
                // `absorbed` only inside an absorbing medium (else it returns l as it is).
                let absorbs =
                    media[i].top().is_some_and(|o| pk.mats[scene.objects[o as usize].material as usize].absorbs);
                let l =
                    if absorbs { self.absorbed(lv.l[i], &rays.ray(i), lv.t[i], &media[i], &wls[i]) } else { lv.l[i] };
                out[i] = l.map(fp::sanitize);
            }
        }
        levels.put(depth as usize, level);
    }

    /// `shade` for the lanes of `group`, each at its own hit (`sc.geo`), into `lv.l`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn shade_packet<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        lv: &mut Level<L>,
        sc: &mut Scratch<L>,
        rays: &Soa,
        group: Mask,
        wls: &[SampledWavelengths<L>; K],
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
    ) {
        let scene = self.scene;
        prepare_isa(pk.isa, rays, &sc.geo, &mut sc.lit, &mut sc.dv);
        let mut phong: Mask = 0;
        for i in lanes(u64::from(group)) {
            let (g, wl) = (&sc.geo, &wls[i]);
            let mat = g.material[i] as usize;
            let (m, mi) = (&scene.materials[mat], &pk.mats[mat]);
            sc.cdv[i] = m.diffuse.at([g.uv[0][i], g.uv[1][i]]).sample(wl);
            lv.l[i] = if mi.dark { SampledSpectrum::zero() } else { self.unlit(m, sc.cdv[i], wl) };
            phong |= Mask::from(mi.phong) << i;
        }

        // Direct light: per light, the lanes' feelers found and cast together.
        if phong != 0 {
            self.lit(pk, phong, sc, wls);
            let uniform_wl = wls[0].mode == Mode::Rgb;
            for (li, light) in scene.lights.iter().enumerate() {
                if light.emission().is_zero() {
                    continue;
                }
                pk.feelers(&sc.lit, &sc.geo, Source::of(light), &mut sc.f);
                // The unblocked contribution of each lit lane and the feeler cut, channel
                // by channel from the lane's own spectra (the light's emission at its
                // wavelengths, once for all lanes in RGB mode).
                let f = &sc.f;
                let e0 = if uniform_wl { light.emission().sample(&wls[0]) } else { SampledSpectrum::zero() };
                let mut cast: Mask = 0;
                for i in lanes(u64::from(sc.lit.lanes & f.front)) {
                    let wl = &wls[i];
                    let e = if uniform_wl { e0 } else { light.emission().sample(wl) };
                    let (cd, ks, w, imp) = (&sc.cdv[i].0, &sc.ksv[i].0, &weight[i].0, &wl.imp);
                    let (fd, fs, scale) = (f.fd[i], f.fs[i], f.scale[i]);
                    // The cut's maximum over the carrying channels; for wide packets in
                    // four partial maxima, which vectorise (the value does not depend on
                    // the order: NaN is skipped and the start is +0). A channel outside
                    // the mask is a padding lane (packets never split), whose importance
                    // is 0: its product is ±0 or NaN, which leave the maximum as it is, so
                    // no select keeps it out (2.6 M of 329 M instructions, whitted1980).
                    debug_assert!((0..L).all(|c| (wl.mask >> c) & 1 != 0 || imp[c] == 0.0));
                    let mut mm = [0.0f64; 4];
                    let u = &mut sc.unblocked[i].0;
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
                    sc.fskip[i] = if sc.f.skip_own & (1 << i) != 0 { sc.geo.object[i] } else { u32::MAX };
                }
                let f = &sc.f;
                if self.opts.transparent_shadows || pk.scalar || cast.count_ones() <= SCALAR_MAX_LANES {
                    for i in lanes(u64::from(cast)) {
                        let t =
                            self.feeler_transmittance(&f.rays.ray(i), f.dist[i], &wls[i], media[i], li, sc.fskip[i]);
                        // `shade`'s "not blocked": `max_in` is never NaN.
                        if t.max_in(wls[i].mask) > 0.0 {
                            lv.l[i] += sc.unblocked[i] * t;
                        }
                    }
                } else {
                    let (blocked, tests) = pk.occluded(&f.rays, cast, &f.dist, &sc.fskip);
                    self.stats.tests += tests;
                    for i in lanes(u64::from(cast & !blocked)) {
                        lv.l[i] += sc.unblocked[i] * SampledSpectrum::splat(1.0);
                    }
                }
            }
        }

        if depth >= self.opts.max_depth {
            return;
        }
        let mut branching: Mask = 0;
        for i in lanes(u64::from(group)) {
            branching |= Mask::from(pk.mats[sc.geo.material[i] as usize].branches) << i;
        }
        if branching != 0 {
            self.branch_packet(pk, levels, lv, sc, branching, wls, depth, weight, media);
        }
    }

    /// The rest of the `Lit` record (`sc.lit`, after `prepare_lanes`) of lanes `phong` of
    /// a packet's hits, and their specular colours (`sc.ksv`).
    #[inline(always)]
    fn lit<const L: usize>(&self, pk: &Packets, phong: Mask, sc: &mut Scratch<L>, wls: &[SampledWavelengths<L>; K]) {
        let scene = self.scene;
        let lit = &mut sc.lit;
        (lit.lanes, lit.spec, lit.powf) = (phong, 0, 0);
        lit.whole = [0; K];
        for i in lanes(u64::from(phong)) {
            let mat = sc.geo.material[i] as usize;
            let m = &scene.materials[mat];
            sc.ksv[i] = m.specular.sample(&wls[i]);
            let mi = &pk.mats[mat];
            if mi.spec {
                lit.spec |= 1 << i;
                match mi.whole {
                    Some(n) => lit.whole[i] = n,
                    None => {
                        lit.powf |= 1 << i;
                        lit.shininess[i] = m.shininess;
                    }
                }
            }
        }
    }

    v3_versions! {
        /// The reflected and refracted rays of the lanes of `branching` (reflective or
        /// transparent hits), each kind traced as one packet, their radiance added to `lv.l`:
        /// the end of `shade`. Out of line: packets of opaque hits keep a small frame.
        fn branch_packet / branch_packet_v3 = branch_packet_body<const L: usize>(
            &mut self,
            pk: &Packets,
            levels: &mut Levels<L>,
            lv: &mut Level<L>,
            sc: &mut Scratch<L>,
            branching: Mask,
            wls: &[SampledWavelengths<L>; K],
            depth: u32,
            weight: &[SampledSpectrum<L>; K],
            media: &[MediumStack; K],
        ) if pk.v3;
    }

    /// The body of `branch_packet`, inlined into each version.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn branch_packet_body<const L: usize>(
        &mut self,
        pk: &Packets,
        levels: &mut Levels<L>,
        lv: &mut Level<L>,
        sc: &mut Scratch<L>,
        branching: Mask,
        wls: &[SampledWavelengths<L>; K],
        depth: u32,
        weight: &[SampledSpectrum<L>; K],
        media: &[MediumStack; K],
    ) {
        let scene = self.scene;
        // Per lane, what the lane kernel reads besides the surface records: both sides'
        // indices and the media beyond (no index is dispersive, `Packets::new`: each side
        // is one value in every lane; a mirror needs neither).
        let mut transparent: Mask = 0;
        for i in lanes(u64::from(branching)) {
            let g = &sc.geo;
            if pk.mats[g.material[i] as usize].transparent {
                let entering = g.entering & (1 << i) != 0;
                (sc.br.n1[i], sc.br.n2[i], lv.tmedia[i]) = pk.interface(scene, g.object[i], entering, media[i]);
                transparent |= 1 << i;
            }
        }
        branch_isa(pk.isa, &sc.geo, &sc.lit.n, &sc.dv, &mut sc.br);
        // The reflected rays of every lane (those not traced are ignored, as the kernels
        // ignore the lanes outside a mask).
        (lv.rrays.o, lv.rrays.d) = (sc.br.or, sc.br.dr);
        let (mut rm, mut tm) = (0, 0);
        for i in lanes(u64::from(branching)) {
            let wl = &wls[i];
            let mat = sc.geo.material[i] as usize;
            let m = &scene.materials[mat];
            let is_t = transparent & (1 << i) != 0;
            let b = &sc.br;
            let v = |a: &[[f64; K]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
            lv.kr[i] = m.reflect.sample(wl);
            let mut dir = None;
            if is_t {
                let rt = m.transmit.sample(wl);
                let t = (b.refracts & (1 << i) != 0).then(|| v(&b.dt));
                // `fresnel_refract`: the lane kernel's terms, Schlick's one lane at a time.
                let fr = match m.fresnel {
                    FresnelMode::Exact => (b.f[i], t),
                    FresnelMode::None => (if t.is_none() { 1.0 } else { 0.0 }, t),
                    mode => fresnel_refract(mode, v(&sc.dv), v(&sc.lit.n), b.cos_i[i], b.n1[i], b.n2[i]),
                };
                dir = fresnel_terms(fr, &rt, &mut lv.kr[i], &mut lv.kt[i]);
                lv.lt[i] = SampledSpectrum::zero();
            }
            let wr = weight[i] * lv.kr[i];
            if self.keeps(wr.max_in(wl.mask) * wl.share(wl.mask)) {
                lv.rskip[i] = if b.skip_r & (1 << i) != 0 { sc.geo.object[i] } else { u32::MAX };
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
                    let (si, n, media_t) = (sc.geo.get(i), v(&sc.lit.n), lv.tmedia[i]);
                    self.refract_group(&si, n, dir, pending, wl, wt, depth, media_t, NodeId(0), &mut lv.lt[i]);
                } else if self.keeps(wt.max_in(pending) * wl.share(pending)) {
                    lv.trays.set(i, &Ray::new(v(&b.ot), dir));
                    lv.tskip[i] = if b.skip_t & (1 << i) != 0 { sc.geo.object[i] } else { u32::MAX };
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
                sc,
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
            // Into `lt` directly: the lanes of `tm` are those `refract_group` left alone.
            let (trays, tw, tmedia, tskip) = (&lv.trays, &lv.tw, &lv.tmedia, &lv.tskip);
            self.trace_packet(pk, levels, sc, trays, tm, wls, RayKind::Refracted, next, tw, tmedia, tskip, &mut lv.lt);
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
                pk.nearest(&Soa::new(&rays, mask), mask, &skip, &mut got);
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

    /// The lane kernels of the shading give each lane the one-ray code's numbers, bit for
    /// bit: the surface records of `surfaces_lanes` are `Scene::surface_into`'s (spheres,
    /// a y-up floor and a tilted, textured plane, boxes with and without a transform, hit
    /// from outside and inside), and `branch_lanes` finds `snell::reflect`'s and
    /// `snell::refract`'s directions, `fresnel::reflectance`'s exact term, the origins of
    /// `Scene::ray_leaving` and the objects it skips, entering glass and leaving it.
    #[test]
    fn the_shading_kernels_give_each_lane_the_one_ray_numbers() {
        let tilted = "[[object]]\nshape = \"plane\"\nnormal = [0.3, 0.2, -0.9327379053088815]\noffset = -2.5\nmaterial = \"check\"\n\
            [materials.check]\ndiffuse = { checker = [[0.1, 0.1, 0.1], [0.8, 0.8, 0.8]], scale = 0.5 }\n";
        // The scene's untransformed box, or in its place the tilted plane.
        let boxed = "[[object]]\nshape = \"box\"\nmin = [0.5, 0.0, 0.5]\nmax = [1.5, 1.0, 1.5]\n";
        assert!(SCENE.contains(boxed));
        let isas = [Isa::Base, Isa::detect()];
        let mut rng = Rng::for_pixel(11, 0);
        let mut u = |a: f64, b: f64| a + (b - a) * rng.next_f64();
        let bits = |v: Vec3| v.to_array().map(f64::to_bits);
        let (mut records, mut refracted, mut tir, mut inside) = (0, 0, 0, 0);
        for round in 0..4000 {
            let src = if round % 2 == 0 { SCENE.to_string() } else { SCENE.replace(boxed, tilted) };
            let scene = crate::loader::load_str(&src, "t.toml", Path::new(".")).unwrap();
            let pk = Packets::new(&scene, 3).expect("the kernels cover the scene");
            assert_eq!(pk.kernels.len(), 4);
            let mut rays = [Ray::new(Vec3::ZERO, Vec3::X); K];
            for ray in rays.iter_mut() {
                let o = Vec3::new(u(-3.0, 3.0), u(-0.5, 3.0), u(-3.0, 3.0));
                let target = Vec3::new(u(-2.5, 2.5), u(-0.2, 2.5), u(-2.0, 2.0));
                // Directions of any length: the records normalise them.
                *ray = Ray::new(o, (target - o) * u(0.2, 3.0));
            }
            let mask: Mask = if round % 5 == 0 { 0b0110_1101 } else { (1 << K) - 1 };
            let mut hits = [None; K];
            for i in lanes(u64::from(mask)) {
                hits[i] = scene.intersect_skipping(&rays[i], f64::INFINITY, u32::MAX, &mut Stats::default());
            }
            for isa in isas {
                let pk = Packets { isa, ..pk.clone() };
                let mut geo = Geo::zero();
                let mut want = [SurfaceInteraction::default(); K];
                let mut rest: Mask = lanes(u64::from(mask)).filter(|&i| hits[i].is_some()).fold(0, |m, i| m | 1 << i);
                while rest != 0 {
                    let obj = hits[rest.trailing_zeros() as usize].unwrap().object;
                    let same =
                        lanes(u64::from(rest)).filter(|&i| hits[i].unwrap().object == obj).fold(0, |m, i| m | 1 << i);
                    rest &= !same;
                    // Only the textured sphere is not covered; this scene has none.
                    assert!(pk.surfaces(&scene, obj, &Soa::new(&rays, mask), same, &hits, &mut geo), "object {obj}");
                    for i in lanes(u64::from(same)) {
                        scene.surface_into(&rays[i], hits[i].as_ref().unwrap(), &mut want[i]);
                        let got = geo.get(i);
                        let w = &want[i];
                        assert_eq!(
                            (bits(got.p), bits(got.n), bits(got.shading_n), got.uv.map(f64::to_bits)),
                            (bits(w.p), bits(w.n), bits(w.shading_n), w.uv.map(f64::to_bits)),
                            "{isa:?} lane {i} object {obj} {:?}",
                            rays[i]
                        );
                        assert_eq!(
                            (got.t.to_bits(), got.p_err.to_bits(), got.object, got.material, got.entering),
                            (w.t.to_bits(), w.p_err.to_bits(), w.object, w.material, w.entering)
                        );
                        records += 1;
                        inside += usize::from(!w.entering);
                    }
                }
                // The branches of every hit lane, as glass of index 1.5 in air.
                let mut lit = Scratch::<3>::new().lit;
                let mut dv = [[0.0; K]; 3];
                prepare_isa(isa, &Soa::new(&rays, mask), &geo, &mut lit, &mut dv);
                let mut br = Scratch::<3>::new().br;
                for i in lanes(u64::from(mask)).filter(|&i| hits[i].is_some()) {
                    let w = &want[i];
                    (br.n1[i], br.n2[i]) = if w.entering { (1.0, 1.5) } else { (1.5, 1.0) };
                }
                branch_isa(isa, &geo, &lit.n, &dv, &mut br);
                for i in lanes(u64::from(mask)).filter(|&i| hits[i].is_some()) {
                    let w = &want[i];
                    let v = |a: &[[f64; K]; 3]| Vec3::new(a[0][i], a[1][i], a[2][i]);
                    let (n, d) =
                        if w.entering { (w.n, rays[i].dir.normalize()) } else { (-w.n, rays[i].dir.normalize()) };
                    assert_eq!((bits(v(&lit.n)), bits(v(&dv))), (bits(n), bits(d)), "{isa:?} lane {i}");
                    let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
                    assert_eq!(br.cos_i[i].to_bits(), cos_i.to_bits());
                    let (n1, n2) = (br.n1[i], br.n2[i]);
                    let (f, t) = fresnel_refract(FresnelMode::Exact, d, n, cos_i, n1, n2);
                    assert_eq!(br.f[i].to_bits(), f.to_bits(), "{isa:?} lane {i}: F");
                    let r = crate::optics::snell::reflect(d, n);
                    let (ray_r, skip_r) = scene.ray_leaving(w, n, r);
                    assert_eq!((bits(v(&br.dr)), bits(v(&br.or))), (bits(r), bits(ray_r.origin)), "{isa:?} lane {i}");
                    assert_eq!(br.skip_r & (1 << i) != 0, skip_r != u32::MAX);
                    assert_eq!(br.refracts & (1 << i) != 0, t.is_some(), "{isa:?} lane {i}: TIR");
                    if let Some(t) = t {
                        let (ray_t, skip_t) = scene.ray_leaving(w, n, t);
                        assert_eq!(
                            (bits(v(&br.dt)), bits(v(&br.ot))),
                            (bits(t), bits(ray_t.origin)),
                            "{isa:?} lane {i}"
                        );
                        assert_eq!(br.skip_t & (1 << i) != 0, skip_t != u32::MAX);
                        refracted += 1;
                    } else {
                        tir += 1;
                    }
                }
            }
        }
        // Rays meet every kind of surface from both sides, and light both refracts and is
        // totally reflected, so no branch of the kernels goes untested.
        assert!(
            records > 20_000 && inside > 1000 && refracted > 10_000 && tir > 100,
            "{records} {inside} {refracted} {tir}"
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
