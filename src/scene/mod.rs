//! The scene: objects (shape, material, optional transform), materials, lights, camera
//! and render settings, with the world-space intersection queries the integrator uses.

mod flatten;
pub mod light;
pub mod report;

pub use light::{Falloff, Light};
pub use report::{peak_rss_bytes, GeometryReport};

use crate::accel::{Aabb, Bvh};
use crate::camera::Camera;
use crate::material::Material;
use crate::math::{fp, Ray, Transform, Vec3};
use crate::shapes::{Hit, Shape};
use crate::spectrum::Spectrum;

/// The SAH's cost of visiting a node of the scene's tree, relative to one object test (the
/// meshes' trees use 1, measured for triangles). Objects cost more than triangles (a
/// quartic, a march, a transform and a walk of their own), so splitting pays sooner.
pub const SCENE_BVH_TRAVERSAL_COST: f64 = 0.25;

/// Which light transport mode to render in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RenderMode {
    /// Wavelength packets projected on the CIE functions.
    #[default]
    Spectral,
    /// Three channels.
    Rgb,
    /// Spectral where the scene has wavelength-dependent data, RGB otherwise.
    Auto,
}

/// Render settings of a scene (overridable from the command line).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Mode.
    pub mode: RenderMode,
    /// Wavelengths per sample in spectral mode.
    pub wavelengths: usize,
    /// Maximum recursion depth (the primary ray is depth 0).
    pub max_depth: u32,
    /// Branches whose accumulated weight falls below this are not traced.
    pub min_weight: f64,
    /// Radiance of rays that leave the scene.
    pub background: Spectrum,
    /// Ambient light I_a.
    pub ambient: Spectrum,
    /// Random seed.
    pub seed: u64,
    /// Refracted lanes whose directions differ by at most this (radians) stay together.
    pub split_tolerance: f64,
    /// How the wavelengths of a packet are placed and with which density.
    pub wavelength_sampling: crate::spectrum::WavelengthSampling,
    /// Whether every object blocks shadow feelers (the lecture's Whitted model) rather than
    /// transparent ones letting light through, attenuated.
    pub opaque_shadows: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 640,
            height: 480,
            spp: 1,
            mode: RenderMode::Spectral,
            wavelengths: 8,
            max_depth: 5,
            min_weight: fp::DEFAULT_MIN_WEIGHT,
            background: Spectrum::constant(0.0),
            ambient: Spectrum::named("d65", crate::spectrum::SpectrumKind::Illuminant).expect("d65 is built in"),
            seed: 0,
            split_tolerance: 0.0,
            wavelength_sampling: crate::spectrum::WavelengthSampling::default(),
            opaque_shadows: false,
        }
    }
}

/// One object: a shape with a material, optionally placed by a transform.
#[derive(Clone, Debug)]
pub struct Object {
    /// The shape in object space.
    pub shape: Shape,
    /// Index into `Scene::materials`.
    pub material: u32,
    /// Object → world, when not the identity.
    pub transform: Option<Box<Transform>>,
}

/// The nearest hit in the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneHit {
    /// The shape-level hit (t is shared by world and object space).
    pub hit: Hit,
    /// Index of the object hit.
    pub object: u32,
}

/// The full world-space record at the nearest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceInteraction {
    /// Ray parameter.
    pub t: f64,
    /// Hit point.
    pub p: Vec3,
    /// Unit geometric normal, outward.
    pub n: Vec3,
    /// Unit shading normal, outward.
    pub shading_n: Vec3,
    /// Texture coordinates.
    pub uv: [f64; 2],
    /// Object index.
    pub object: u32,
    /// Material index.
    pub material: u32,
    /// Whether the ray arrives from outside (d·n < 0).
    pub entering: bool,
    /// World-space bound on the hit point's error beyond rounding (`LocalSurface::p_err`).
    pub p_err: f64,
}

impl SurfaceInteraction {
    /// The origin of a secondary ray leaving towards `dir`, pushed off the surface with
    /// normal `n` past rounding and past the hit's own error bound.
    #[inline]
    pub fn spawn(&self, n: Vec3, dir: Vec3) -> Vec3 {
        crate::math::fp::offset_origin_err(self.p, self.p_err, n, dir)
    }
}

/// Counters of one render (or one thread's share of it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Camera rays.
    pub primary: u64,
    /// Shadow feelers.
    pub shadow: u64,
    /// Reflected rays.
    pub reflected: u64,
    /// Refracted rays.
    pub refracted: u64,
    /// Ray–object intersection tests.
    pub tests: u64,
}

impl Stats {
    /// Sum of two counters.
    pub fn merge(&mut self, o: &Stats) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.tests += o.tests;
    }

    /// All rays.
    pub fn rays(&self) -> u64 {
        self.primary + self.shadow + self.reflected + self.refracted
    }
}

/// A scene ready to render.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Objects.
    pub objects: Vec<Object>,
    /// Object names (empty when not given), parallel to `objects`.
    pub object_names: Vec<String>,
    /// Materials.
    pub materials: Vec<Material>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Camera.
    pub camera: Camera,
    /// Settings.
    pub settings: RenderSettings,
    /// Bounding volume hierarchy over the objects' world bounds (`build_accel`).
    pub bvh: Bvh,
    /// Wall time of the last `build_accel` (the top-level BVH only; meshes keep their own).
    pub top_build_time: std::time::Duration,
}

impl Scene {
    /// Whether anything in the scene depends on wavelength in a way RGB mode cannot
    /// represent: a dispersive index, or a spectrum given as a table, a black body or
    /// illuminant A (RGB triples, constants and D65 do not count).
    pub fn needs_spectral(&self) -> bool {
        let s = &self.settings;
        self.materials.iter().any(|m| {
            m.ior.is_dispersive()
                || m.diffuse.is_spectral_data()
                || m.ambient.is_spectral_data()
                || m.specular.is_spectral_data()
                || m.reflect.is_spectral_data()
                || m.transmit.is_spectral_data()
                || m.absorption.as_ref().is_some_and(|a| a.is_spectral_data())
                || m.emission.is_spectral_data()
        }) || self.lights.iter().any(|l| l.emission().is_spectral_data())
            || s.background.is_spectral_data()
            || s.ambient.is_spectral_data()
    }

    /// World-space bounds of object `i`.
    pub fn object_bounds(&self, i: usize) -> Aabb {
        let o = &self.objects[i];
        let b = o.shape.bounds();
        match &o.transform {
            None => b,
            Some(m) => b.transformed(&m.to_world),
        }
    }

    /// (Re)build the BVH over the objects; call after changing `objects`.
    pub fn build_accel(&mut self) {
        let start = std::time::Instant::now();
        let bounds: Vec<Aabb> = (0..self.objects.len()).map(|i| self.object_bounds(i)).collect();
        self.bvh = Bvh::build_with_traversal_cost(&bounds, SCENE_BVH_TRAVERSAL_COST);
        self.top_build_time = start.elapsed();
    }

    /// The hit of `ray` with object `i`, if nearer than `t_max`.
    #[inline]
    fn intersect_object(&self, i: usize, ray: &Ray, t_max: f64) -> Option<Hit> {
        let o = &self.objects[i];
        match &o.transform {
            // Spheres, the commonest leaf, are tested here, without a call into the
            // dispatch over every shape.
            None if let Shape::Sphere(s) = &o.shape => s.intersect(ray, t_max),
            None => o.shape.intersect(ray, t_max),
            Some(m) => o.shape.intersect(&m.ray_to_object(ray), t_max),
        }
    }

    /// The nearest hit with `t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64, stats: &mut Stats) -> Option<SceneHit> {
        let mut tests = 0u64;
        let r = self.bvh.traverse_nearest(ray, t_max, |prim, t| {
            tests += 1;
            self.intersect_object(prim as usize, ray, t)
        });
        stats.tests += tests;
        r.map(|(object, hit)| SceneHit { hit, object })
    }

    /// Whether anything lies on the ray before `t_max` (shadow feelers: stops at the
    /// first occluder).
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64, stats: &mut Stats) -> bool {
        let mut tests = 0u64;
        let r = self.bvh.traverse_any(ray, t_max, |prim, t| {
            tests += 1;
            self.object_occludes(prim as usize, ray, t)
        });
        stats.tests += tests;
        r
    }

    /// Whether object `i` lies on the ray before `t_max`.
    #[inline]
    pub fn object_occludes(&self, i: usize, ray: &Ray, t_max: f64) -> bool {
        let o = &self.objects[i];
        match &o.transform {
            None if let Shape::Sphere(s) = &o.shape => s.intersect(ray, t_max).is_some(),
            None => o.shape.occluded(ray, t_max),
            Some(m) => o.shape.occluded(&m.ray_to_object(ray), t_max),
        }
    }

    /// Whether the object in a shadow-cache `hint` (`u32::MAX`: none) lies on the ray
    /// before `t_max`; counts the test.
    #[inline]
    pub fn hint_occludes(&self, hint: u32, ray: &Ray, t_max: f64, stats: &mut Stats) -> bool {
        if (hint as usize) < self.objects.len() {
            stats.tests += 1;
            self.object_occludes(hint as usize, ray, t_max)
        } else {
            false
        }
    }

    /// `occluded`, trying first the object in `hint` (the last occluder of a feeler to the
    /// same light: Haines & Greenberg's shadow cache, "The light buffer", IEEE CG&A 6(9),
    /// 1986), and leaving there the object that blocked this one. The answer is the same as
    /// `occluded`'s; only the work to find it changes. `u32::MAX` is an empty hint.
    #[inline]
    pub fn occluded_hinted(&self, ray: &Ray, t_max: f64, hint: &mut u32, stats: &mut Stats) -> bool {
        if self.hint_occludes(*hint, ray, t_max, stats) {
            return true;
        }
        let mut tests = 0u64;
        let mut blocker = u32::MAX;
        let r = self.bvh.traverse_any(ray, t_max, |prim, t| {
            tests += 1;
            let hit = self.object_occludes(prim as usize, ray, t);
            if hit {
                blocker = prim;
            }
            hit
        });
        stats.tests += tests;
        if r {
            *hint = blocker;
        }
        r
    }

    /// The surface record at a hit.
    #[inline]
    pub fn surface(&self, ray: &Ray, sh: &SceneHit) -> SurfaceInteraction {
        let o = &self.objects[sh.object as usize];
        let want_uv = self.materials[o.material as usize].diffuse.is_textured();
        let (p, n, shading_n, uv, p_err) = match &o.transform {
            None => {
                let s = o.shape.surface_with(ray, &sh.hit, want_uv);
                (s.p, s.n, s.shading_n, s.uv, s.p_err)
            }
            Some(m) => {
                let local = m.ray_to_object(ray);
                let s = o.shape.surface_with(&local, &sh.hit, want_uv);
                let p_err = if s.p_err > 0.0 { s.p_err * m.max_stretch() } else { 0.0 };
                (m.point_to_world(s.p), m.normal_to_world(s.n), m.normal_to_world(s.shading_n), s.uv, p_err)
            }
        };
        SurfaceInteraction {
            t: sh.hit.t,
            p,
            n,
            shading_n,
            uv,
            object: sh.object,
            material: o.material,
            entering: ray.dir.dot(n) < 0.0,
            p_err,
        }
    }
}
