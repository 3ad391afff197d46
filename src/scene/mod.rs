//! The scene: objects (shape, material, optional transform), materials, lights, camera
//! and render settings, with the world-space intersection queries the integrator uses.

mod absorb;
mod flatten;
pub mod light;
pub mod report;

pub use light::{Falloff, Light};
pub use report::{peak_rss_bytes, GeometryReport};

use crate::accel::{Aabb, Bvh};
use crate::camera::Camera;
use crate::material::Material;
use crate::math::{fp, Ray, Transform, Vec3};
use crate::shapes::{Hit, Shape, Sphere};
use crate::spectrum::Spectrum;
use std::sync::Arc;

/// The SAH's cost of visiting a node of the scene's tree, relative to one object test (the
/// meshes' trees use 1, measured for triangles). Objects cost more than triangles (a
/// quartic, a march, a transform and a walk of their own), so splitting pays sooner.
pub const SCENE_BVH_TRAVERSAL_COST: f64 = 0.25;

/// Scenes of at most this many objects, every one of them a shape whose test rejects a
/// miss in a few dozen instructions (`culls_cheaply`; a transformed one behind the sphere
/// of `Scene::enclosing`), test all their objects in order
/// instead of walking the BVH: the walk's set-up and one eight-wide node test cost more
/// than a sphere's or a box's whole test. Callgrind, RGB at 160×120, linear against the
/// BVH: 0.83 of the instructions for `whitted1980.toml` (a plane and two spheres), 0.92 for
/// the peers' Scene A (plane, sphere, box) and for `newton_prism.toml` (mesh, box); but,
/// tested in order through the walk's loop for unbounded objects, 1.57 for `polygons.toml`
/// and 1.15 for `tori.toml`, whose shapes the node test culls more cheaply than their own
/// tests do; and more objects make a walk pay.
pub const SCENE_LINEAR_MAX_OBJECTS: usize = 4;

/// Most (transparent object, other object) pairs `Scene::alone` is worked out for: the
/// check is quadratic, and a scene with more transparent objects keeps none.
pub const ALONE_MAX_PAIRS: usize = 1 << 20;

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
    /// Object → world, when not the identity; shared by the objects of one sphere list.
    pub transform: Option<Arc<Transform>>,
}

/// An object's `Scene::alone` record: its world box, and the untransformed planes that
/// reach into it (a glass box standing on the floor), split by where the full search
/// tests them: before the object (every plane when the BVH is walked, since planes are
/// unbounded and tested first; in a list tested in order, those listed before it) or after
/// it (in a list, those listed after it), so that equal distances resolve as there.
#[derive(Clone, Debug, PartialEq)]
pub struct Alone {
    /// The object's world box.
    pub bounds: Aabb,
    /// Planes the full search tests before the object.
    pub before: Box<[u32]>,
    /// Planes the full search tests after the object.
    pub after: Box<[u32]>,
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
#[derive(Clone, Copy, Debug, Default, PartialEq)]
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
    /// Of the reflected and refracted rays, those traced in split bundles (the one-lane
    /// rays of an exactly split packet, traced side by side: `integrator/whitted/split.rs`).
    pub bundled: u64,
}

impl Stats {
    /// Sum of two counters.
    pub fn merge(&mut self, o: &Stats) {
        self.primary += o.primary;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.refracted += o.refracted;
        self.tests += o.tests;
        self.bundled += o.bundled;
    }

    /// All rays.
    pub fn rays(&self) -> u64 {
        self.primary + self.shadow + self.reflected + self.refracted
    }
}

/// Whether a miss of `shape` costs its test a few dozen instructions (or one node test of
/// the shape's own tree, for a mesh; a plane test per face, for a polyhedron of at most
/// eight), so that a small scene of such shapes is cheaper tested in order than walked
/// (`SCENE_LINEAR_MAX_OBJECTS`).
fn culls_cheaply(shape: &Shape) -> bool {
    matches!(
        shape,
        Shape::Sphere(_)
            | Shape::Plane(_)
            | Shape::Triangle(_)
            | Shape::Box(_)
            | Shape::Mesh(_)
            | Shape::MeshTriangle(_)
    ) || matches!(shape, Shape::Polyhedron(p) if p.planes().len() <= 8)
}

/// A world-space sphere enclosing a transformed object of finite bounds, or `None` for
/// an untransformed object (its own test rejects misses) or an unbounded one. The smaller
/// of two enclosing spheres: the one around the object's world box (centre and half
/// diagonal), and the object box's own sphere carried to world space, its radius scaled by
/// √‖AᵀA‖∞ (A the linear part of object → world), which bounds A's largest singular value
/// from above (Gershgorin) and is exact for a rotation with a uniform scale. The radius is
/// widened by `fp::ENCLOSING_SPHERE_WIDEN_REL` for rounding, so the sphere only rejects
/// rays that miss the object. `world` is the object's world box (`Scene::object_bounds`).
fn enclosing_sphere(o: &Object, world: Aabb) -> Option<Sphere> {
    let m = o.transform.as_ref()?;
    let b = o.shape.bounds();
    if !b.is_finite() {
        return None;
    }
    let (c1, r1) = (world.center(), 0.5 * (world.max - world.min).length());
    let a = m.to_world.matrix3;
    let ata = a.transpose() * a;
    let rows = [ata.row(0), ata.row(1), ata.row(2)];
    let stretch = rows.iter().map(|r| r.abs().element_sum()).fold(0.0, f64::max).sqrt();
    let (c2, r2) = (m.to_world.transform_point3(b.center()), 0.5 * (b.max - b.min).length() * stretch);
    let (c, r) = if r2 < r1 { (c2, r2) } else { (c1, r1) };
    (r.is_finite() && c.is_finite() && r > 0.0).then(|| Sphere::new(c, r * (1.0 + fp::ENCLOSING_SPHERE_WIDEN_REL)))
}

/// What a ray leaving an object's surface knows of meeting it again
/// (`Scene::never_returns`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Leaving {
    /// A plane, polygon or triangle: never.
    Flat,
    /// A sphere, box or polyhedron (under any affine map): never when it leaves outwards.
    Convex,
    /// Any other shape: it may.
    Other,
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
    /// In a scene tested in order (`SCENE_LINEAR_MAX_OBJECTS`), per object, for a
    /// transformed one of finite bounds, a world-space sphere that encloses it
    /// (`enclosing_sphere`): a ray that certainly misses the sphere is not taken to object
    /// space and tested (`None` for the others). Empty when the BVH is walked: a leaf is
    /// reached only by rays that enter the object's world box, and the sphere then culls
    /// too few of them to pay (callgrind, RGB at 160×120: the peers' glass scene 198.4 M
    /// instructions with it, 195.9 M without). Set by `build_accel`.
    pub enclosing: Vec<Option<Sphere>>,
    /// Per object, its world box when nothing else in the scene reaches into it but
    /// untransformed planes (no other object's world box meets the box widened by
    /// `fp::ALONE_BOX_WIDEN_REL`: `alone_boxes`), with those planes, for the objects a ray
    /// can be inside (transparent ones of finite bounds); `None` for the others. A ray from
    /// a point of that box that hits the object meets nothing else before it but those
    /// planes (`intersect_from`). Empty when no object is alone. Set by `build_accel`.
    pub alone: Vec<Option<Alone>>,
    /// The objects whose transform their shape took into its own parameters at load
    /// (`Scene::absorb_transforms`): they are placed in world space, with no transform.
    pub absorbed: Vec<u32>,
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
        let n = self.objects.len();
        // The world boxes, found once for the tree, the enclosing spheres and `alone`.
        let bounds: Vec<Aabb> = (0..n).map(|i| self.object_bounds(i)).collect();
        self.enclosing.clear();
        self.bvh = if n <= SCENE_LINEAR_MAX_OBJECTS && self.objects.iter().all(|o| culls_cheaply(&o.shape)) {
            self.enclosing = self.objects.iter().zip(&bounds).map(|(o, &b)| enclosing_sphere(o, b)).collect();
            Bvh::linear(n)
        } else {
            Bvh::build_with_traversal_cost(&bounds, SCENE_BVH_TRAVERSAL_COST)
        };
        self.alone = self.alone_boxes(&bounds);
        self.top_build_time = start.elapsed();
    }

    /// `Scene::alone` for every object, from the objects' world boxes `bounds`: each
    /// transparent object of finite bounds is checked against every other object, so
    /// scenes with more than `ALONE_MAX_PAIRS` such pairs keep none (their rays walk the
    /// tree as before).
    fn alone_boxes(&self, bounds: &[Aabb]) -> Vec<Option<Alone>> {
        let n = self.objects.len();
        let transparent = |i: usize| self.materials[self.objects[i].material as usize].is_transparent();
        let k = (0..n).filter(|&i| transparent(i)).count();
        if k == 0 || k.saturating_mul(n) > ALONE_MAX_PAIRS {
            return Vec::new();
        }
        let candidate = |i: usize| transparent(i) && bounds[i].is_finite();
        let alone: Vec<Option<Alone>> = (0..n)
            .map(|i| {
                if !candidate(i) {
                    return None;
                }
                let b = bounds[i];
                let pad = fp::ALONE_BOX_WIDEN_REL * b.min.abs().max(b.max.abs()).max_element();
                let wide = Aabb { min: b.min - Vec3::splat(pad), max: b.max + Vec3::splat(pad) };
                // An ellipsoid (a sphere under any affine map) is strictly convex: a plane
                // that leaves its box on one closed side touches it at one point at most,
                // so a ray from the box cannot meet the plane before the ellipsoid except
                // there. Other solids may share a face with the plane (a box on the floor),
                // where the two are hit at the same t all over the face.
                let point_contact = matches!(self.objects[i].shape, Shape::Sphere(_));
                let reached = |j: usize| {
                    let o = &self.objects[j];
                    match (&o.shape, &o.transform) {
                        // A plane reaches in when it meets the widened box (its corners'
                        // signed distances are not all of one strict sign), or for an
                        // ellipsoid when it cuts the box itself.
                        (Shape::Plane(p), None) => {
                            let side = |q: &Aabb| {
                                (0..8)
                                    .map(|c| p.normal.dot(q.corner(c)) - p.offset)
                                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), d| (lo.min(d), hi.max(d)))
                            };
                            if point_contact {
                                let (lo, hi) = side(&b);
                                lo < 0.0 && hi > 0.0
                            } else {
                                let (lo, hi) = side(&wide);
                                !(hi < 0.0 || lo > 0.0)
                            }
                        }
                        // Any other object by its world box (infinite for unbounded
                        // shapes): the boxes meet on every axis.
                        _ => {
                            let c = bounds[j];
                            !(c.min.cmpgt(wide.max).any() || c.max.cmplt(wide.min).any())
                        }
                    }
                };
                // Untransformed planes may reach in: the search below tests them too.
                let is_plane =
                    |j: usize| matches!((&self.objects[j].shape, &self.objects[j].transform), (Shape::Plane(_), None));
                let others: Vec<usize> = (0..n).filter(|&j| j != i && reached(j)).collect();
                if others.iter().any(|&j| !is_plane(j)) {
                    return None;
                }
                // The planes in the order the full search tests them: `always_tested`
                // first (every plane, and in a list every object), then the walk.
                let order = self.bvh.always_tested();
                let pos = |j: usize| order.iter().position(|&k| k as usize == j);
                let mut planes: Vec<(usize, u32)> =
                    others.iter().map(|&j| (pos(j).expect("planes are always tested"), j as u32)).collect();
                planes.sort_unstable();
                let at = pos(i).unwrap_or(usize::MAX);
                let (before, after): (Vec<_>, Vec<_>) = planes.into_iter().partition(|&(k, _)| k < at);
                Some(Alone {
                    bounds: b,
                    before: before.into_iter().map(|(_, j)| j).collect(),
                    after: after.into_iter().map(|(_, j)| j).collect(),
                })
            })
            .collect();
        // None alone: an empty list, so that a ray inside an object finds that out in one
        // length check.
        if alone.iter().all(Option::is_none) {
            Vec::new()
        } else {
            alone
        }
    }

    /// The nearest hit of a secondary ray: `inside` is the object it starts inside (the
    /// innermost medium of its media stack), `skip` one it cannot meet
    /// (`Scene::never_returns`; `u32::MAX`: none). When `inside` has an `alone` box holding
    /// the ray's origin, and the ray hits that object, the nearest of that hit and the
    /// record's planes is the nearest in the scene: the segment from the origin to the
    /// object's hit lies in the box (both ends do, and a box is convex), and no other object
    /// reaches into the box. Otherwise, and when the ray misses it, the scene is searched
    /// as `intersect_skipping` does. Inlined always: it sits on every secondary ray's path.
    #[inline(always)]
    pub fn intersect_from(
        &self,
        ray: &Ray,
        t_max: f64,
        inside: Option<u32>,
        skip: u32,
        stats: &mut Stats,
    ) -> Option<SceneHit> {
        if let Some(o) = inside.filter(|_| !self.alone.is_empty()) {
            if let Some(Some(a)) = self.alone.get(o as usize) {
                if a.bounds.contains(ray.origin, 0.0) {
                    if a.before.is_empty() && a.after.is_empty() {
                        stats.tests += 1;
                        if let Some(hit) = self.intersect_object(o as usize, ray, t_max) {
                            return Some(SceneHit { hit, object: o });
                        }
                    } else if let Some(h) = self.nearest_with_planes(a, o, ray, t_max, skip, stats) {
                        return Some(h);
                    }
                }
            }
        }
        self.intersect_skipping(ray, t_max, skip, stats)
    }

    /// When object `o` is hit before `t_max`, the nearest of that hit and the planes of
    /// its `Alone` record `a`, tested as the full search tests them (in its order, each
    /// with the nearest distance so far, `skip` not at all), so ties resolve as there:
    /// with the object's hit in the box, nothing else lies nearer. `None` when the object
    /// is not hit (the caller searches the scene).
    #[inline(never)]
    fn nearest_with_planes(
        &self,
        a: &Alone,
        o: u32,
        ray: &Ray,
        t_max: f64,
        skip: u32,
        stats: &mut Stats,
    ) -> Option<SceneHit> {
        stats.tests += 1;
        let hit = self.intersect_object(o as usize, ray, t_max)?;
        // The loop of `intersect_skipping`'s list, kept apart: as one shared helper it
        // compiled that hot loop worse (whitted1980 RGB 260.2 M instructions against 256.4 M).
        let (mut best, mut t) = (None, t_max);
        let mut test = |planes: &[u32], best: &mut Option<SceneHit>, t: &mut f64| {
            for &j in planes {
                if j == skip {
                    continue;
                }
                stats.tests += 1;
                if let Some(h) = self.intersect_object(j as usize, ray, *t) {
                    *t = h.t;
                    *best = Some(SceneHit { hit: h, object: j });
                }
            }
        };
        test(&a.before, &mut best, &mut t);
        if hit.t < t {
            t = hit.t;
            best = Some(SceneHit { hit, object: o });
        }
        test(&a.after, &mut best, &mut t);
        best
    }

    /// The hit of `ray` with object `i`, if nearer than `t_max`.
    #[inline]
    fn intersect_object(&self, i: usize, ray: &Ray, t_max: f64) -> Option<Hit> {
        let o = &self.objects[i];
        match &o.transform {
            // Spheres, the commonest leaf, and planes, in nearly every small scene, are
            // tested here, without a call into the dispatch over every shape.
            None if let Shape::Sphere(s) = &o.shape => s.intersect(ray, t_max),
            None if let Shape::Plane(p) = &o.shape => p.intersect(ray, t_max),
            None => o.shape.intersect(ray, t_max),
            Some(_) if self.misses_enclosing(i, ray) => None,
            Some(m) => o.shape.intersect(&m.ray_to_object(ray), t_max),
        }
    }

    /// Whether the ray certainly misses the sphere enclosing (transformed) object `i`.
    #[inline(always)]
    fn misses_enclosing(&self, i: usize, ray: &Ray) -> bool {
        self.enclosing.get(i).and_then(|s| s.as_ref()).is_some_and(|s| s.certain_miss(ray))
    }

    /// The nearest hit with `t < t_max`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64, stats: &mut Stats) -> Option<SceneHit> {
        self.intersect_skipping(ray, t_max, u32::MAX, stats)
    }

    /// `intersect` without testing object `skip` (`u32::MAX`: none), which the caller knows
    /// the ray cannot meet (`Scene::never_returns`): the same answer, one test fewer.
    #[inline]
    pub fn intersect_skipping(&self, ray: &Ray, t_max: f64, skip: u32, stats: &mut Stats) -> Option<SceneHit> {
        if self.bvh.is_flat() {
            // No nodes: the objects are tested in order (`SCENE_LINEAR_MAX_OBJECTS`), the
            // nearest kept, the first of equal distances, as the walk's leaves keep it.
            // `traverse_nearest` would answer the same through its closures; this loop is
            // 3 % fewer instructions on the peers' Scene A (1423 M against 1466 M).
            let (mut best, mut t_max) = (None, t_max);
            let prims = self.bvh.always_tested();
            for &i in prims {
                if i == skip {
                    continue;
                }
                if let Some(hit) = self.intersect_object(i as usize, ray, t_max) {
                    t_max = hit.t;
                    best = Some(SceneHit { hit, object: i });
                }
            }
            stats.tests += prims.len() as u64 - u64::from((skip as usize) < prims.len());
            return best;
        }
        let mut tests = 0u64;
        let r = self.bvh.traverse_nearest(ray, t_max, |prim, t| {
            if prim == skip {
                return None;
            }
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
            None if let Shape::Plane(p) = &o.shape => p.intersect(ray, t_max).is_some(),
            None => o.shape.occluded(ray, t_max),
            Some(_) if self.misses_enclosing(i, ray) => false,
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
    /// Object `skip` is not tested (`u32::MAX`: none): the caller knows the ray cannot
    /// meet it (`Scene::never_returns`).
    #[inline]
    pub fn occluded_hinted(&self, ray: &Ray, t_max: f64, hint: &mut u32, skip: u32, stats: &mut Stats) -> bool {
        if *hint != skip && self.hint_occludes(*hint, ray, t_max, stats) {
            return true;
        }
        // The hint was tested and does not block: the walk skips it too.
        let tried = *hint;
        let mut tests = 0u64;
        let mut blocker = u32::MAX;
        let r = self.bvh.traverse_any(ray, t_max, |prim, t| {
            if prim == skip || prim == tried {
                return false;
            }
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

    /// Whether a ray that leaves the surface of object `i` at a point with outward normal
    /// `n` along `dir` certainly never meets object `i` again: a flat object (a plane,
    /// polygon or triangle: the ray leaves its plane for good), or a convex solid (a
    /// sphere, box, polyhedron or super-ellipsoid with both exponents at most 2, under any
    /// affine map) that the ray leaves towards its
    /// outside (n·dir > 0). The ray's origin lies off the surface on the ray's side
    /// (`SurfaceInteraction::spawn`), so a test of the object would find nothing.
    #[inline]
    pub fn never_returns(&self, i: u32, n: Vec3, dir: Vec3) -> bool {
        match self.leaving(i) {
            Leaving::Flat => true,
            Leaving::Convex => n.dot(dir) > 0.0,
            Leaving::Other => false,
        }
    }

    /// Which rule of `never_returns` object `i` follows: a flat object, a convex solid, or
    /// neither.
    #[inline]
    pub fn leaving(&self, i: u32) -> Leaving {
        match &self.objects[i as usize].shape {
            Shape::Plane(_) | Shape::Polygon(_) | Shape::Triangle(_) | Shape::MeshTriangle(_) => Leaving::Flat,
            Shape::Sphere(_) | Shape::Box(_) | Shape::Polyhedron(_) => Leaving::Convex,
            Shape::Superquadric(s) if s.is_convex() => Leaving::Convex,
            _ => Leaving::Other,
        }
    }

    /// Whether shadow feelers pass through transparent objects, attenuated: the scene
    /// does not ask for opaque shadows and has something transparent (else any hit
    /// blocks a feeler).
    pub fn transparent_shadows(&self) -> bool {
        !self.settings.opaque_shadows && self.materials.iter().any(|m| m.is_transparent())
    }

    /// The object a ray leaving object `i` (outward normal `n`, direction `dir`) can skip:
    /// `i` itself when it `never_returns`, else none (`u32::MAX`).
    #[inline]
    pub fn skip_leaving(&self, i: u32, n: Vec3, dir: Vec3) -> u32 {
        if self.never_returns(i, n, dir) {
            i
        } else {
            u32::MAX
        }
    }

    /// The ray leaving the surface at `si` along `dir` (`n`: the normal on `dir`'s side),
    /// its origin pushed off the surface (`SurfaceInteraction::spawn`), and the object it
    /// can skip (`skip_leaving`).
    #[inline]
    pub fn ray_leaving(&self, si: &SurfaceInteraction, n: Vec3, dir: Vec3) -> (Ray, u32) {
        (Ray::new(si.spawn(n, dir), dir), self.skip_leaving(si.object, si.n, dir))
    }

    /// The surface record at a hit.
    #[inline]
    pub fn surface(&self, ray: &Ray, sh: &SceneHit) -> SurfaceInteraction {
        self.surface_record(ray, sh)
    }

    /// `surface` written into `out`, where the record lies: the packets and the split
    /// bundles keep their records in arrays, and a record returned by value is built in a
    /// temporary and copied in (120 bytes a hit). The peers' Scene A (RGB, one thread)
    /// took 0.96–0.97 of the time this way (minima of three sets of 21–31 alternated runs).
    #[inline(never)]
    pub fn surface_into(&self, ray: &Ray, sh: &SceneHit, out: &mut SurfaceInteraction) {
        *out = self.surface_record(ray, sh);
    }

    /// The body of `surface` and `surface_into`.
    #[inline(always)]
    fn surface_record(&self, ray: &Ray, sh: &SceneHit) -> SurfaceInteraction {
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
                let n = m.normal_to_world(s.n);
                // Flat shapes and unsmoothed meshes shade with the geometric normal: one
                // transform for both.
                let shading_n = if s.shading_n == s.n { n } else { m.normal_to_world(s.shading_n) };
                (m.point_to_world(s.p), n, shading_n, s.uv, p_err)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::Rng;
    use std::path::Path;

    fn load(objects: &str) -> Scene {
        let text = format!("[camera]\neye = [0, 1, 6]\nlook_at = [0, 0, 0]\n{objects}");
        crate::loader::load_str(&text, "t.toml", Path::new(".")).unwrap()
    }

    const SPHERE: &str = "[[object]]\nshape = \"sphere\"\ncenter = [0, 0.5, 0]\nradius = 0.5\n";

    /// A textured material: a box or polyhedron of it keeps its rotation as a transform
    /// (its uv are object space), where an untextured one is absorbed (`absorb`).
    const CHECKER: &str =
        "[materials.check]\ndiffuse = { checker = [[0.1, 0.1, 0.1], [0.9, 0.9, 0.9]], scale = 1.0 }\n";

    #[test]
    fn small_scenes_of_cheap_shapes_are_tested_in_order_with_the_walks_answers() {
        // A plane, two overlapping spheres (so some rays meet both) and a rotated box: the
        // linear hierarchy, against the BVH over the same objects. Every nearest hit is
        // the same object at the same distance, bit for bit, and every occlusion answer
        // agrees, including rays that start inside the objects and segments that stop
        // short of them.
        // The box is textured, so it keeps its transform (`absorb`).
        let cheap = load(&format!(
            "{CHECKER}[[object]]\nshape = \"plane\"\nnormal = [0, 1, 0]\noffset = 0\n{SPHERE}\
             [[object]]\nshape = \"sphere\"\ncenter = [0.4, 0.6, 0.1]\nradius = 0.45\n\
             [[object]]\nshape = \"box\"\nmin = [-1.5, 0, -0.5]\nmax = [-0.7, 1, 0.5]\nmaterial = \"check\"\n\
             transform = [{{ rotate = [0, 1, 0, 30] }}]\n"
        ));
        assert!(cheap.bvh.is_flat() && cheap.bvh.always_tested() == [0, 1, 2, 3]);
        // Only the rotated box has an enclosing sphere; the walk tests without one.
        assert!(cheap.enclosing.iter().map(Option::is_some).eq([false, false, false, true]));
        let mut walked = cheap.clone();
        walked.enclosing.clear();
        let bounds: Vec<Aabb> = (0..walked.objects.len()).map(|i| walked.object_bounds(i)).collect();
        walked.bvh = Bvh::build_with_traversal_cost(&bounds, SCENE_BVH_TRAVERSAL_COST);
        assert!(!walked.bvh.is_flat());
        let mut rng = Rng::for_pixel(7, 0);
        let mut next = move || rng.next_f64();
        let (mut stats, mut hits, mut blocked) = (Stats::default(), [0usize; 4], 0);
        for k in 0..40_000 {
            let p = |next: &mut dyn FnMut() -> f64, s: f64| Vec3::new(next() - 0.5, next(), next() - 0.5) * s;
            let o = if k % 4 == 0 { p(&mut next, 1.2) } else { p(&mut next, 8.0) + Vec3::new(0.0, 0.01, 0.0) };
            let target = p(&mut next, 2.5);
            if target == o {
                continue;
            }
            let ray = Ray::new(o, target - o);
            let t_max = if k % 3 == 0 { next() * 1.5 } else { f64::INFINITY };
            let (a, b) = (cheap.intersect(&ray, t_max, &mut stats), walked.intersect(&ray, t_max, &mut stats));
            let key = |h: Option<SceneHit>| h.map(|h| (h.object, h.hit.t.to_bits(), h.hit.uv.map(f64::to_bits)));
            assert_eq!(key(a), key(b), "{ray:?} up to {t_max}");
            if let Some(h) = a {
                hits[h.object as usize] += 1;
            }
            let occ = cheap.occluded(&ray, t_max, &mut stats);
            assert_eq!(occ, walked.occluded(&ray, t_max, &mut stats), "{ray:?} up to {t_max}");
            blocked += occ as usize;
        }
        assert!(hits.iter().all(|&n| n > 500) && blocked > 10_000, "hits per object {hits:?}, blocked {blocked}");
    }

    #[test]
    fn the_enclosing_sphere_of_a_transformed_object_holds_it_and_no_more() {
        // A cube of edge 1.5 turned 30° about y and moved: its own sphere, radius 0.75·√3
        // about the moved centre (the world box's sphere is larger: the turned cube's box
        // is 2.05 wide in x and z), widened by 1e-9.
        // Textured, so that the transform stays (`absorb`).
        let cube = "[[object]]\nshape = \"box\"\nmin = [-0.75, -0.75, -0.75]\nmax = [0.75, 0.75, 0.75]\n\
                    material = \"check\"\n";
        let s = load(&format!(
            "{CHECKER}{cube}transform = [{{ rotate = [0, 1, 0, 30] }}, {{ translate = [1.3, 0.75, -0.6] }}]\n"
        ));
        let e = s.enclosing[0].as_ref().unwrap();
        assert!((e.center - Vec3::new(1.3, 0.75, -0.6)).length() < 1e-15, "{:?}", e.center);
        let want = 0.75 * 3f64.sqrt() * (1.0 + 1e-9);
        assert!((e.radius - want).abs() < 1e-15, "{} against {want}", e.radius);
        // Under a shear-like map (a non-uniform scale, then turns about two axes) every
        // corner of the box lies inside, and the sphere is no larger than the world box's.
        let s = load(&format!(
            "{CHECKER}{cube}transform = [{{ scale = [2, 0.5, 1] }}, {{ rotate = [1, 0, 0, 40] }}, {{ rotate = [0, 0, 1, 25] }}]\n"
        ));
        let (e, m) = (s.enclosing[0].as_ref().unwrap(), s.objects[0].transform.as_ref().unwrap());
        let world = s.object_bounds(0);
        assert!(e.radius <= 0.5 * (world.max - world.min).length() * (1.0 + 1e-9));
        for i in 0..8 {
            let c = Vec3::new([-0.75, 0.75][i & 1], [-0.75, 0.75][(i >> 1) & 1], [-0.75, 0.75][(i >> 2) & 1]);
            assert!((m.point_to_world(c) - e.center).length() <= e.radius, "corner {c:?}");
        }
        // A ray past the cube is rejected before the transform; one through it is not.
        assert!(s.misses_enclosing(0, &Ray::new(Vec3::new(5.0, 5.0, 5.0), Vec3::X)));
        assert!(!s.misses_enclosing(0, &Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X)));
        // Untransformed and unbounded objects have none; a scene that walks its BVH keeps none.
        let plane = "[[object]]\nshape = \"plane\"\nnormal = [0, 1, 0]\noffset = 0\n";
        let s = load(&format!("{CHECKER}{cube}{plane}{plane}transform = [{{ translate = [0, 1, 0] }}]\n"));
        assert!(s.enclosing.iter().all(Option::is_none) && s.enclosing.len() == 3);
        let many = format!("{cube}transform = [{{ rotate = [0, 1, 0, 30] }}]\n").repeat(SCENE_LINEAR_MAX_OBJECTS + 1);
        assert!(load(&format!("{CHECKER}{many}")).enclosing.is_empty());
    }

    #[test]
    fn a_transparent_object_alone_in_its_box_answers_rays_from_inside_as_the_walk() {
        // A floating glass sphere is alone; so is a glass box standing on the floor plane
        // (its bottom face on the plane), but for the plane, which its rays test too; not a
        // glass sphere holding a small opaque one, nor the small one (inside the other's
        // box); opaque objects get no box.
        let glass = "[materials.glass]\ntransmit = 1.0\nior = 1.5\n";
        let sphere =
            |c: [f64; 3], r: f64, m: &str| format!("[[object]]\nshape = \"sphere\"\ncenter = {c:?}\nradius = {r}\n{m}");
        let s = load(&format!(
            "{glass}[[object]]\nshape = \"plane\"\nnormal = [0, 1, 0]\noffset = 0\n{}\
             [[object]]\nshape = \"box\"\nmin = [-3, 0, -1]\nmax = [-2, 1, 1]\nmaterial = \"glass\"\n{}{}",
            sphere([0.0, 2.0, 0.0], 0.8, "material = \"glass\"\n"),
            sphere([3.0, 2.0, 0.0], 0.8, "material = \"glass\"\n"),
            sphere([3.2, 2.1, 0.0], 0.2, ""),
        ));
        assert!(!s.bvh.is_flat());
        assert_eq!(s.alone.iter().map(Option::is_some).collect::<Vec<_>>(), [false, true, true, false, false]);
        let alone = |b: Aabb, before: &[u32], after: &[u32]| {
            Some(Alone { bounds: b, before: before.into(), after: after.into() })
        };
        assert_eq!(s.alone[1], alone(s.object_bounds(1), &[], &[]));
        assert_eq!(s.alone[2], alone(s.object_bounds(2), &[0], &[]));
        // A sphere resting on the floor touches it at one point: alone. Sunk into the
        // floor it is not, and with nothing alone the list is empty.
        let floor = "[[object]]\nshape = \"plane\"\nnormal = [0, 1, 0]\noffset = 0\n";
        let resting = load(&format!("{glass}{floor}{}", sphere([0.0, 0.8, 0.0], 0.8, "material = \"glass\"\n")));
        assert_eq!(resting.alone, [None, alone(resting.object_bounds(1), &[], &[])]);
        let sunk = load(&format!("{glass}{floor}{}", sphere([0.0, 0.7, 0.0], 0.8, "material = \"glass\"\n")));
        assert_eq!(sunk.alone, [None, alone(sunk.object_bounds(1), &[0], &[])]);
        // In a list tested in order, a plane listed after the object is tested after it.
        let after = load(&format!("{glass}{}{floor}", sphere([0.0, 0.7, 0.0], 0.8, "material = \"glass\"\n")));
        assert!(after.bvh.is_flat());
        assert_eq!(after.alone, [alone(after.object_bounds(0), &[], &[1]), None]);
        // With a bounded object reaching in, nothing is alone and the list is empty.
        let holding = load(&format!(
            "{glass}{floor}{}{}",
            sphere([0.0, 2.0, 0.0], 0.8, "material = \"glass\"\n"),
            sphere([0.2, 2.1, 0.0], 0.2, "")
        ));
        assert!(holding.alone.is_empty());
        // From inside the resting sphere, rays towards the floor (many near the contact
        // point) find what the full search finds; from inside the sunk one, and the one
        // listed before its floor, too (the floor cuts them).
        let mut rng = Rng::for_pixel(13, 0);
        let mut next = move || rng.next_f64();
        let mut stats = Stats::default();
        for _ in 0..20_000 {
            let o = Vec3::new(next() - 0.5, 0.05 + next() * 1.5, next() - 0.5) * Vec3::new(0.8, 1.0, 0.8);
            let to = Vec3::new((next() - 0.5) * 0.02, 0.0, (next() - 0.5) * 0.02);
            let ray = Ray::new(o, to - o);
            let key = |h: Option<SceneHit>| h.map(|h| (h.object, h.hit.t.to_bits()));
            let (a, w) = (
                resting.intersect_from(&ray, f64::INFINITY, Some(1), u32::MAX, &mut stats),
                resting.intersect(&ray, f64::INFINITY, &mut stats),
            );
            assert_eq!(key(a), key(w), "{ray:?}");
            let ray = Ray::new(o + Vec3::new(0.0, -0.1, 0.0), to - o);
            for (sc, obj) in [(&sunk, 1), (&after, 0)] {
                let (a, w) = (
                    sc.intersect_from(&ray, f64::INFINITY, Some(obj), u32::MAX, &mut stats),
                    sc.intersect(&ray, f64::INFINITY, &mut stats),
                );
                assert_eq!(key(a), key(w), "{ray:?}");
            }
        }
        // Rays from inside each glass object: the same hit as the walk's, bit for bit.
        // Inside the sphere that holds the small one, some rays meet the small one first.
        let mut rng = Rng::for_pixel(11, 0);
        let mut next = move || rng.next_f64();
        let mut stats = Stats::default();
        let mut first = [0usize; 5];
        for k in 0..30_000 {
            let o = [1usize, 2, 3][k % 3];
            let b = s.object_bounds(o);
            let inside = b.min + (b.max - b.min) * Vec3::new(next(), next(), next());
            let dir = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            if dir.length() < 1e-3 {
                continue;
            }
            let ray = Ray::new(inside, dir);
            let t_max = if k % 5 == 0 { next() } else { f64::INFINITY };
            let (a, w) = (
                s.intersect_from(&ray, t_max, Some(o as u32), u32::MAX, &mut stats),
                s.intersect(&ray, t_max, &mut stats),
            );
            let key = |h: Option<SceneHit>| h.map(|h| (h.object, h.hit.t.to_bits(), h.hit.uv.map(f64::to_bits)));
            assert_eq!(key(a), key(w), "{ray:?} from inside object {o}, up to {t_max}");
            if let Some(h) = a {
                first[h.object as usize] += 1;
            }
        }
        // Floors, not counts: the alone sphere answered many rays by itself, the floor was
        // met first from inside the box standing on it (its bottom face and the floor are
        // one plane, so those rays decide ties), and the small sphere inside the other was
        // met first often enough that a wrong shortcut shows.
        assert!(first[1] > 5000 && first[0] > 500 && first[4] > 100, "first hits per object {first:?}");
    }

    #[test]
    fn rays_leaving_a_flat_or_convex_surface_outwards_find_what_the_full_search_finds() {
        // From points on a sphere, a turned box, a polyhedron (a tetrahedron), a plane, a
        // turned polygon and a near-box super-ellipsoid (e1 = 0.25, e2 = 0.5, the peers'
        // primitives), rays in random directions (outwards and inwards): where
        // `never_returns` says the object cannot be met again, the search without it gives
        // the full search's answer, bit for bit. A torus and a super-ellipsoid with e1 = 3
        // (pinched: not convex) never qualify, nor a solid left inwards (those rays meet
        // the solid's far side first).
        let s = load(
            "[[object]]\nshape = \"plane\"\nnormal = [0, 1, 0]\noffset = 0\n\
             [[object]]\nshape = \"sphere\"\ncenter = [0, 1, 0]\nradius = 0.7\n\
             [[object]]\nshape = \"box\"\nmin = [1, 0, -0.5]\nmax = [2, 1.2, 0.5]\n\
             transform = [{ rotate = [0, 1, 0, 25] }]\n\
             [[object]]\nshape = \"polyhedron\"\n\
             planes = [[0, -1, 0, 0], [0.9428, 0.3333, 0, 0.5], [-0.4714, 0.3333, 0.8165, 0.5], [-0.4714, 0.3333, -0.8165, 0.5]]\n\
             transform = [{ translate = [-1.6, 0.2, 0.3] }]\n\
             [[object]]\nshape = \"polygon\"\nvertices = [[-1, 0, 0], [1, 0, 0], [0, 1.5, 0]]\n\
             transform = [{ rotate = [1, 0, 0, 20] }, { translate = [0.2, 0.3, -1.4] }]\n\
             [[object]]\nshape = \"torus\"\nmajor_radius = 0.5\nminor_radius = 0.2\n\
             transform = [{ translate = [0.3, 1.2, 1.5] }]\n\
             [[object]]\nshape = \"superellipsoid\"\nradii = [1, 1, 1]\ne1 = 0.25\ne2 = 0.5\n\
             transform = [{ scale = 0.45 }, { rotate = [0, 1, 0, -30] }, { translate = [1.5, 0.5, 1.4] }]\n\
             [[object]]\nshape = \"superellipsoid\"\nradii = [1, 1, 1]\ne1 = 3\ne2 = 1\n\
             transform = [{ scale = 0.45 }, { translate = [-1.3, 0.7, -1.5] }]\n",
        );
        let mut rng = Rng::for_pixel(5, 0);
        let mut next = move || rng.next_f64();
        let mut stats = Stats::default();
        let (mut skipped, mut kept) = ([0usize; 8], [0usize; 8]);
        for _ in 0..40_000 {
            let eye = Vec3::new(next() * 8.0 - 4.0, next() * 3.0 + 0.05, next() * 8.0 - 4.0);
            let target = Vec3::new(next() * 4.0 - 2.0, next() * 1.5, next() * 4.0 - 2.0);
            let Some(sh) = s.intersect(&Ray::new(eye, target - eye), f64::INFINITY, &mut stats) else { continue };
            let si = s.surface(&Ray::new(eye, target - eye), &sh);
            let dir = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5);
            if dir.length() < 1e-3 {
                continue;
            }
            let side = if si.n.dot(dir) > 0.0 { si.n } else { -si.n };
            let ray = Ray::new(si.spawn(side, dir), dir);
            let o = sh.object as usize;
            if s.never_returns(sh.object, si.n, dir) {
                skipped[o] += 1;
                let key = |h: Option<SceneHit>| h.map(|h| (h.object, h.hit.t.to_bits()));
                let (a, b) = (
                    s.intersect_skipping(&ray, f64::INFINITY, sh.object, &mut stats),
                    s.intersect(&ray, f64::INFINITY, &mut stats),
                );
                assert_eq!(key(a), key(b), "{ray:?} leaving object {o}");
            } else {
                kept[o] += 1;
            }
        }
        // Flat objects qualify in every direction, solids only outwards, the torus and the
        // pinched super-ellipsoid never.
        assert!(
            kept[0] == 0 && kept[4] == 0 && skipped[5] == 0 && skipped[7] == 0,
            "skipped {skipped:?}, kept {kept:?}"
        );
        // Floors, not counts: every object was left both ways often enough to be compared.
        assert!(
            [0, 1, 2, 3, 4, 6].iter().all(|&o| skipped[o] > 300)
                && [1, 2, 3, 6].iter().all(|&o| kept[o] > 300)
                && kept[7] > 300,
            "skipped {skipped:?}, kept {kept:?}"
        );
    }

    #[test]
    fn the_walk_stays_for_more_objects_or_costlier_shapes() {
        // Four spheres: tested in order; five: walked; a torus among cheap shapes: walked.
        assert!(load(&SPHERE.repeat(4)).bvh.is_flat());
        assert!(!load(&SPHERE.repeat(SCENE_LINEAR_MAX_OBJECTS + 1)).bvh.is_flat());
        let torus = "[[object]]\nshape = \"torus\"\nmajor_radius = 1\nminor_radius = 0.25\n";
        assert!(!load(&format!("{SPHERE}{torus}")).bvh.is_flat());
    }
}
