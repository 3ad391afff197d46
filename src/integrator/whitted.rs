//! The Whitted integrator (Whitted 1980, "An improved illumination model for shaded
//! display", CACM 23(6); the lecture's ray tree):
//!
//! L = L_a + Σ_unshadowed lights (L_d + L_s) + k_r·L(reflected) + k_t·L(refracted),
//!
//! each term per lane of the wavelength packet. A refracted ray whose interface index
//! varies with wavelength splits so that every lane follows its own direction (lanes whose
//! directions differ by at most `split_tolerance` radians stay together). Inside an
//! absorbing medium the radiance a ray brings back is attenuated by e^(−α(λ)·s) over its
//! length s (Beer-Lambert). The ray knows its medium through a small stack of the closed
//! objects it is inside, so nested media (glass in water) get the right pair of indices.

use super::ray_tree::{NodeId, RayKind, RayTreeSink};
use crate::material::{phong_factors, Material};
use crate::math::{fp, Ray, Vec3};
use crate::optics::fresnel::{self, FresnelMode};
use crate::optics::ior::LAMBDA_D_NM;
use crate::optics::snell;
use crate::scene::{Scene, Stats, SurfaceInteraction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

mod packet;
mod split;

pub(crate) use packet::v3_versions;
pub use packet::{Levels, Packets, Soa as PacketRays, K as PACKET_LANES, PACKET_MAX_DEPTH};

/// Deepest nesting of media tracked; deeper objects are treated as if entered from the
/// innermost tracked medium.
pub const MEDIUM_STACK_DEPTH: usize = 8;

/// The closed objects a ray is inside, innermost last.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MediumStack {
    objects: [u32; MEDIUM_STACK_DEPTH],
    len: u8,
}

impl MediumStack {
    /// The innermost object, if any.
    #[inline]
    pub fn top(&self) -> Option<u32> {
        (self.len > 0).then(|| self.objects[self.len as usize - 1])
    }

    /// The stack after entering `object`.
    #[inline]
    pub fn entered(mut self, object: u32) -> Self {
        if (self.len as usize) < MEDIUM_STACK_DEPTH {
            self.objects[self.len as usize] = object;
            self.len += 1;
        }
        self
    }

    /// The stack after leaving `object` (removed wherever it is; unchanged if absent).
    /// The common case, the innermost medium left, takes neither the search nor the
    /// shift (a call to `memmove` for the slice's tail).
    #[inline]
    pub fn left(mut self, object: u32) -> Self {
        let n = self.len as usize;
        if n > 0 && self.objects[n - 1] == object {
            self.len -= 1;
            return self;
        }
        if let Some(i) = self.objects[..n].iter().rposition(|&o| o == object) {
            self.objects.copy_within(i + 1..n, i);
            self.len -= 1;
        }
        self
    }

    /// Number of media entered.
    pub fn depth(&self) -> usize {
        self.len as usize
    }
}

/// Deepest recursion a scene or `--depth` may ask for. Far past any picture's need (every
/// bounce multiplies a ray's weight by a reflectance, and `min_weight` cuts it), it bounds
/// the stack a trace needs (`trace_stack_bytes`).
pub const MAX_DEPTH: u32 = 10_000;

/// Stack bytes a thread needs to trace to depth `max_depth` with packets of `lanes` lanes:
/// a margin for the render loop and the first frames, and per level of the recursion a
/// bound on its frames (`trace`, `shade` and, after an exact split, the bundle's
/// `trace_split` and `shade_split`, whose arrays hold a ray and a surface record per lane).
/// Measured, with room to spare: the deepest frames of a render at `MAX_DEPTH` (mirrors
/// facing across a dispersive slab, so that bundles recurse) fit for 3, 8 and 64 lanes.
pub fn trace_stack_bytes(max_depth: u32, lanes: usize) -> usize {
    const MARGIN: usize = 8 << 20;
    const PER_LEVEL: usize = 4 << 10;
    const PER_LEVEL_LANE: usize = 1 << 10;
    MARGIN + (max_depth as usize + 2) * (PER_LEVEL + lanes * PER_LEVEL_LANE)
}

/// Settings of the integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WhittedOptions {
    /// Maximum depth (primary = 0).
    pub max_depth: u32,
    /// Weight cut-off: a branch whose share of the sample weighs less is not traced. The
    /// scene's `min_weight`, raised to the least positive f64 (5e-324) when it is 0, so
    /// that one comparison also cuts branches of zero weight (`Whitted::keeps`).
    pub min_weight: f64,
    /// Lanes whose refracted directions differ by at most this angle (radians) stay in
    /// one ray; 0 splits every distinct direction.
    pub split_tolerance: f64,
    /// Shadow feelers pass through transparent objects, attenuated (false when the scene
    /// asks for opaque shadows or has nothing transparent: then any hit blocks).
    pub transparent_shadows: bool,
}

/// Most transparent surfaces a shadow feeler passes before it counts as blocked.
pub const MAX_SHADOW_CROSSINGS: u32 = 64;

/// A Whitted tracer over one scene, with its counters and tree sink.
pub struct Whitted<'s, S: RayTreeSink> {
    /// The scene.
    pub scene: &'s Scene,
    /// Options.
    pub opts: WhittedOptions,
    /// Counters.
    pub stats: Stats,
    /// The ray tree sink (`NoTree` when rendering).
    pub sink: S,
    /// Per light (the first `SHADOW_CACHE_LIGHTS`), the opaque object that last blocked a
    /// feeler to it, tested first by the next one (`Scene::occluded_hinted`, and the
    /// transparent-shadow walk, where an opaque blocker also means zero).
    shadow_cache: [u32; SHADOW_CACHE_LIGHTS],
    /// The split bundles' recursion (`trace_split`) runs in its x86-64-v3 version: the CPU
    /// has the features (`packet::has_v3`), and `baseline_if` did not turn it off.
    v3: bool,
}

/// Lights with a shadow cache entry; feelers to further lights search the BVH directly.
pub const SHADOW_CACHE_LIGHTS: usize = 16;

impl<'s, S: RayTreeSink> Whitted<'s, S> {
    /// A tracer with the scene's own settings.
    pub fn new(scene: &'s Scene, sink: S) -> Self {
        let s = &scene.settings;
        Whitted {
            scene,
            opts: WhittedOptions {
                max_depth: s.max_depth,
                min_weight: s.min_weight.max(f64::from_bits(1)),
                split_tolerance: s.split_tolerance,
                transparent_shadows: scene.transparent_shadows(),
            },
            stats: Stats::default(),
            sink,
            shadow_cache: [u32::MAX; SHADOW_CACHE_LIGHTS],
            v3: packet::has_v3(),
        }
    }

    /// This tracer, with the split bundles' recursion in its baseline version if
    /// `baseline` (`RenderOptions::baseline_code`).
    pub fn baseline_if(mut self, baseline: bool) -> Self {
        self.v3 &= !baseline;
        self
    }

    /// Radiance along a camera ray, per lane of `wl`.
    pub fn radiance<const L: usize>(&mut self, ray: &Ray, wl: &SampledWavelengths<L>) -> SampledSpectrum<L> {
        self.trace(ray, wl, RayKind::Primary, 0, SampledSpectrum::splat(1.0), MediumStack::default(), None, u32::MAX)
    }

    /// Index of the medium `media` is in, per lane.
    #[inline]
    fn medium_ior<const L: usize>(
        &self,
        media: &MediumStack,
        wl: &SampledWavelengths<L>,
    ) -> (SampledSpectrum<L>, bool) {
        match media.top() {
            None => (SampledSpectrum::splat(1.0), false),
            Some(o) => self.ior_of(self.material_of(o), wl),
        }
    }

    #[inline]
    fn material_of(&self, object: u32) -> &'s Material {
        &self.scene.materials[self.scene.objects[object as usize].material as usize]
    }

    /// The material's index per lane, and whether it is dispersive (if not, every lane
    /// holds the same value).
    #[inline]
    fn ior_of<const L: usize>(&self, m: &Material, wl: &SampledWavelengths<L>) -> (SampledSpectrum<L>, bool) {
        if !m.ior.is_dispersive() {
            // Evaluated at one fixed wavelength, not at a lane's: the value is the same
            // for every packet, so the lanes of a split bundle (`split.rs`) read the index
            // their one-lane rays would.
            return (SampledSpectrum::splat(m.ior.n(LAMBDA_D_NM)), false);
        }
        let mut n = [1.0; L];
        for (i, v) in n.iter_mut().enumerate() {
            *v = m.ior.n_lane(wl, i);
        }
        (SampledSpectrum(n), true)
    }

    /// The indices on the near (n1) and far (n2) side of the interface at `si`, per lane,
    /// the media stack on its far side (entering pushes the object, leaving removes it),
    /// and whether either side is dispersive (if not, every lane of n1 and of n2 holds the
    /// same value).
    #[inline]
    #[allow(clippy::type_complexity)]
    fn interface<const L: usize>(
        &self,
        si: &SurfaceInteraction,
        m: &Material,
        media: MediumStack,
        wl: &SampledWavelengths<L>,
    ) -> (SampledSpectrum<L>, SampledSpectrum<L>, MediumStack, bool) {
        let (nm, dm) = self.ior_of(m, wl);
        if si.entering {
            let (no, d_o) = self.medium_ior(&media, wl);
            (no, nm, media.entered(si.object), dm || d_o)
        } else {
            let inner = media.left(si.object);
            let (ni, di) = self.medium_ior(&inner, wl);
            (nm, ni, inner, dm || di)
        }
    }

    /// `interface` for a material that refracts (`transparent`), else placeholders: unit
    /// indices, the media stack unchanged, not dispersive. A mirror reads no index, so
    /// none is looked up (the one-ray shade and the split bundles; the packets ask
    /// `Packets::interface` for transparent lanes only). The test stays at the call, not
    /// inside `interface`: there it cost every transparent crossing, the shadow feelers'
    /// too, one more test (the dispersed glass 518.0 M instructions against 517.1 M).
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn interface_if<const L: usize>(
        &self,
        transparent: bool,
        si: &SurfaceInteraction,
        m: &Material,
        media: MediumStack,
        wl: &SampledWavelengths<L>,
    ) -> (SampledSpectrum<L>, SampledSpectrum<L>, MediumStack, bool) {
        if transparent {
            self.interface(si, m, media, wl)
        } else {
            (SampledSpectrum::splat(1.0), SampledSpectrum::splat(1.0), media, false)
        }
    }

    /// The Whitted recursion for one ray; object `skip` (`u32::MAX`: none) is one the ray
    /// cannot meet (`Scene::never_returns`), and is not tested.
    #[allow(clippy::too_many_arguments)]
    fn trace<const L: usize>(
        &mut self,
        ray: &Ray,
        wl: &SampledWavelengths<L>,
        kind: RayKind,
        depth: u32,
        weight: SampledSpectrum<L>,
        media: MediumStack,
        parent: Option<NodeId>,
        skip: u32,
    ) -> SampledSpectrum<L> {
        self.count_rays(kind, 1);
        let node = self.sink.open(parent, kind, depth, ray, wl, &weight);
        let scene = self.scene;
        let Some(sh) = scene.intersect_from(ray, f64::INFINITY, media.top(), skip, &mut self.stats) else {
            let bg = scene.settings.background.sample(wl);
            self.sink.hit(node, None);
            self.sink.close(node, wl, &bg);
            return bg;
        };
        let si = scene.surface(ray, &sh);
        self.sink.hit(node, Some(&si));
        let l = self.shade(ray, &si, wl, depth, weight, media, node);
        let l = self.absorbed(l, ray, si.t, &media, wl).map(fp::sanitize);
        self.sink.close(node, wl, &l);
        l
    }

    /// `l`, the radiance a ray brings back over its segment of `t` (ray parameter) inside
    /// the innermost medium of `media`, after Beer-Lambert attenuation when that medium
    /// absorbs.
    #[inline]
    fn absorbed<const L: usize>(
        &self,
        l: SampledSpectrum<L>,
        ray: &Ray,
        t: f64,
        media: &MediumStack,
        wl: &SampledWavelengths<L>,
    ) -> SampledSpectrum<L> {
        match media.top().and_then(|o| self.material_of(o).absorption.as_ref()) {
            Some(a) => l * (a.alpha(wl) * (t * ray.dir.length())).exp_neg(),
            None => l,
        }
    }

    /// What a surface of material `m` with diffuse colour `cd` sends back before any light
    /// is counted: its ambient term and its emission. Without an ambient coefficient
    /// (mirrors, glass) the ambient light is not looked up: the term would be +0 in every
    /// lane, as `zero()` is.
    #[inline(always)]
    fn unlit<const L: usize>(
        &self,
        m: &Material,
        cd: SampledSpectrum<L>,
        wl: &SampledWavelengths<L>,
    ) -> SampledSpectrum<L> {
        let mut l = if m.ambient.is_zero() {
            SampledSpectrum::zero()
        } else {
            m.ambient.sample(wl) * cd * self.scene.settings.ambient.sample(wl)
        };
        if !m.emission.is_zero() {
            l += m.emission.sample(wl);
        }
        l
    }

    /// Whether a branch whose share of the sample weighs `w` is traced: `w` at least
    /// `min_weight` (never NaN: `max_in` counts a NaN lane as 0). The cut is above zero
    /// (`WhittedOptions::min_weight`), so that `min_weight = 0` traces every branch that can
    /// add light and none that cannot (a ray of weight 0, a reflection at glass without a
    /// Fresnel term, would add 0·L; between two such surfaces they doubled at every
    /// level). For any `min_weight` above 0 nothing changes.
    #[inline(always)]
    fn keeps(&self, w: f64) -> bool {
        w >= self.opts.min_weight
    }

    /// Counts `n` rays of `kind`.
    #[inline(always)]
    fn count_rays(&mut self, kind: RayKind, n: u64) {
        match kind {
            RayKind::Primary => self.stats.primary += n,
            RayKind::Reflected => self.stats.reflected += n,
            RayKind::Refracted => self.stats.refracted += n,
            RayKind::Shadow => self.stats.shadow += n,
        }
    }

    /// What reaches the end of the shadow feeler to light `light`: `shadow_transmittance`
    /// when feelers pass through transparent objects, else 1 or 0 by the any-hit search
    /// (with the light's shadow cache).
    #[inline(always)]
    fn feeler_transmittance<const L: usize>(
        &mut self,
        feeler: &Ray,
        distance: f64,
        wl: &SampledWavelengths<L>,
        media: MediumStack,
        light: usize,
        skip: u32,
    ) -> SampledSpectrum<L> {
        if self.opts.transparent_shadows {
            return self.shadow_transmittance(feeler, distance, wl, media, light, skip);
        }
        // Lights past the cache's size search with an empty hint of their own.
        let mut none = u32::MAX;
        let hint = self.shadow_cache.get_mut(light).unwrap_or(&mut none);
        if self.scene.occluded_hinted(feeler, distance, hint, skip, &mut self.stats) {
            SampledSpectrum::zero()
        } else {
            SampledSpectrum::splat(1.0)
        }
    }

    /// What reaches the end of a shadow feeler: straight through transparent objects (not
    /// refracted, as POV-Ray does), each crossing weighted by r_t·(1 − F) at the feeler's
    /// incidence, and Beer-Lambert attenuation inside absorbing media; zero at the first
    /// opaque object. Object `skip` (`u32::MAX`: none) is one the feeler cannot meet
    /// (`Scene::never_returns`).
    fn shadow_transmittance<const L: usize>(
        &mut self,
        feeler: &Ray,
        distance: f64,
        wl: &SampledWavelengths<L>,
        media: MediumStack,
        light: usize,
        skip: u32,
    ) -> SampledSpectrum<L> {
        let scene = self.scene;
        // An opaque object anywhere on the segment makes the answer zero, whatever else
        // lies there: the opaque object that blocked the last feeler to this light is
        // tried first (the shadow cache of `Scene::occluded_hinted`).
        let hint = self.shadow_cache.get(light).copied().unwrap_or(u32::MAX);
        if hint != skip && scene.hint_occludes(hint, feeler, distance, &mut self.stats) {
            return SampledSpectrum::zero();
        }
        let mut t = SampledSpectrum::splat(1.0);
        let mut ray = *feeler;
        let mut left = distance;
        let mut media = media;
        let mut skip = skip;
        for _ in 0..MAX_SHADOW_CROSSINGS {
            let Some(sh) = scene.intersect_from(&ray, left, media.top(), skip, &mut self.stats) else {
                if let Some(o) = media.top() {
                    if let Some(a) = &self.material_of(o).absorption {
                        if left.is_finite() {
                            t *= (a.alpha(wl) * left).exp_neg();
                        }
                    }
                }
                return t;
            };
            let m = &scene.materials[scene.objects[sh.object as usize].material as usize];
            if !m.is_transparent() {
                if let Some(c) = self.shadow_cache.get_mut(light) {
                    *c = sh.object;
                }
                return SampledSpectrum::zero();
            }
            let si = scene.surface(&ray, &sh);
            if let Some(o) = media.top() {
                if let Some(a) = &self.material_of(o).absorption {
                    t *= (a.alpha(wl) * si.t).exp_neg();
                }
            }
            let n = if si.entering { si.n } else { -si.n };
            let cos_i = (-ray.dir.dot(n)).clamp(0.0, 1.0);
            let (n1, n2, next, dispersive) = self.interface(&si, m, media, wl);
            let rt = m.transmit.sample(wl);
            if dispersive {
                for i in 0..L {
                    let f = fresnel::reflectance(m.fresnel, cos_i, n1[i], n2[i]).unwrap_or(0.0);
                    t[i] *= rt[i] * (1.0 - f);
                }
            } else {
                // One index on each side: every lane's Fresnel term is the same number,
                // found once (whitted1980, 160×120: 308.6 M instructions against 311.7 M
                // lane by lane in spectral mode, 245.6 M against 246.4 M in RGB mode).
                let f = fresnel::reflectance(m.fresnel, cos_i, n1[0], n2[0]).unwrap_or(0.0);
                for i in 0..L {
                    t[i] *= rt[i] * (1.0 - f);
                }
            }
            if t.max_in(wl.mask) <= 0.0 {
                return SampledSpectrum::zero();
            }
            media = next;
            left -= si.t;
            skip = scene.skip_leaving(sh.object, si.n, ray.dir);
            ray = Ray::new(si.spawn(n, ray.dir), ray.dir);
        }
        SampledSpectrum::zero()
    }

    /// The refracted ray of the lanes in `group` (one direction), its radiance merged into
    /// `lt`; pruned when its share of the sample weighs less than `min_weight`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn refract_group<const L: usize>(
        &mut self,
        si: &SurfaceInteraction,
        n: Vec3,
        dir: Vec3,
        group: u64,
        wl: &SampledWavelengths<L>,
        wt: SampledSpectrum<L>,
        depth: u32,
        media_t: MediumStack,
        node: NodeId,
        lt: &mut SampledSpectrum<L>,
    ) {
        if !self.keeps(wt.max_in(group) * wl.share(group)) {
            return;
        }
        let (ray_t, skip) = self.scene.ray_leaving(si, n, dir);
        if L > 1 && group.count_ones() == 1 {
            // One wavelength on its own: trace it as a one-lane packet, so its subtree does
            // one lane's arithmetic instead of L masked lanes'.
            let i = group.trailing_zeros() as usize;
            let w1 = SampledSpectrum([wt[i]]);
            let r = self.trace(&ray_t, &wl.lane(i), RayKind::Refracted, depth + 1, w1, media_t, Some(node), skip);
            lt[i] = r[0];
        } else {
            let sub = wl.with_mask(group);
            let r = self.trace(&ray_t, &sub, RayKind::Refracted, depth + 1, wt, media_t, Some(node), skip);
            lt.merge_lanes(&r, group);
        }
    }

    /// The refracted rays of the lanes in `pending`, each lane with its own direction
    /// (`dirs`), grouped by direction (within `split_tolerance`), their radiance merged
    /// into `lt`. Out of line: the shading of a packet that does not split keeps a small
    /// frame.
    #[allow(clippy::too_many_arguments)]
    #[inline(never)]
    fn refract_lanes<const L: usize>(
        &mut self,
        si: &SurfaceInteraction,
        n: Vec3,
        dirs: &[Option<Vec3>; L],
        mut pending: u64,
        wl: &SampledWavelengths<L>,
        wt: SampledSpectrum<L>,
        depth: u32,
        media_t: MediumStack,
        node: NodeId,
        lt: &mut SampledSpectrum<L>,
    ) {
        // The lanes grouped by direction, in the order they are traced.
        let mut groups = [(0u64, Vec3::ZERO); L];
        let mut count = 0;
        while pending != 0 {
            let first = pending.trailing_zeros() as usize;
            let dir = dirs[first].expect("lanes with k_t > 0 refract");
            let mut group = 0u64;
            for i in first..L {
                if pending & (1 << i) != 0 {
                    let di = dirs[i].expect("pending lanes refract");
                    let same = di == dir
                        || (self.opts.split_tolerance > 0.0 && di.angle_between(dir) <= self.opts.split_tolerance);
                    if same {
                        group |= 1 << i;
                    }
                }
            }
            pending &= !group;
            groups[count] = (group, dir);
            count += 1;
        }
        let groups = &groups[..count];
        if !S::ENABLED && count > 1 && groups.iter().all(|g| g.0.count_ones() == 1) {
            // Every lane on its own: the one-lane rays are traced together.
            self.refract_split(si, n, groups, wl, wt, depth, media_t, lt);
        } else {
            for &(group, dir) in groups {
                self.refract_group(si, n, dir, group, wl, wt, depth, media_t, node, lt);
            }
        }
    }

    /// Local shading plus the reflected and refracted subtrees at `si`.
    #[allow(clippy::too_many_arguments)]
    fn shade<const L: usize>(
        &mut self,
        ray: &Ray,
        si: &SurfaceInteraction,
        wl: &SampledWavelengths<L>,
        depth: u32,
        weight: SampledSpectrum<L>,
        media: MediumStack,
        node: NodeId,
    ) -> SampledSpectrum<L> {
        let scene = self.scene;
        let m = &scene.materials[si.material as usize];
        // Normals on the side the ray came from.
        let (n, ns) = if si.entering { (si.n, si.shading_n) } else { (-si.n, -si.shading_n) };
        // The unit direction, found once: the viewer, the incidence and the new rays use it.
        let d = ray.dir.normalize();
        let v = -d;
        let cd = m.diffuse.at(si.uv).sample(wl);
        let mut l = self.unlit(m, cd, wl);

        // Direct light: a shadow feeler to every light.
        let has_phong = !m.diffuse.is_zero() || !m.specular.is_zero();
        if has_phong {
            let has_specular = !m.specular.is_zero();
            let ks = m.specular.sample(wl);
            let imp = SampledSpectrum(wl.importance());
            for (li, light) in scene.lights.iter().enumerate() {
                if light.emission().is_zero() {
                    continue; // a dark light adds nothing: no feeler
                }
                let ls = light.sample(si.p);
                if n.dot(ls.to_light) <= 0.0 {
                    continue; // the light is behind the surface: no feeler can reach it
                }
                // What the light adds if nothing blocks it; a feeler whose whole
                // contribution to the pixel is below the cutoff is not cast.
                let (fd, fs) = if has_specular {
                    phong_factors(ns, ls.to_light, v, m.shininess)
                } else {
                    (ns.dot(ls.to_light).max(0.0), 0.0)
                };
                let e = light.emission().sample(wl) * ls.scale;
                let unblocked = (cd * fd + ks * fs) * e;
                if (unblocked * weight * imp).max_in(wl.mask) < fp::FEELER_CUTOFF {
                    continue;
                }
                let origin = si.spawn(n, ls.to_light);
                let feeler = Ray::new(origin, ls.to_light);
                self.stats.shadow += 1;
                let sid = self.sink.open(Some(node), RayKind::Shadow, depth, &feeler, wl, &weight);
                // The feeler cannot meet the surface it leaves when that is flat, or a
                // convex solid it leaves outwards.
                let skip = scene.skip_leaving(si.object, si.n, ls.to_light);
                let transmittance = self.feeler_transmittance(&feeler, ls.distance, wl, media, li, skip);
                let blocked = transmittance.max_in(wl.mask) <= 0.0;
                self.sink.shadow(sid, li, ls.distance, blocked);
                let mut contrib = SampledSpectrum::zero();
                if !blocked {
                    contrib = unblocked * transmittance;
                    l += contrib;
                }
                self.sink.close(sid, wl, &contrib);
            }
        }

        if depth >= self.opts.max_depth {
            return l;
        }
        let reflective = m.is_reflective();
        let transparent = m.is_transparent();
        if !reflective && !transparent {
            return l;
        }

        // Indices on both sides, per lane (a mirror needs neither: `interface_if`).
        let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
        let (n1, n2, media_t, dispersive) = self.interface_if(transparent, si, m, media, wl);
        let rs = m.reflect.sample(wl);
        let rt = if transparent { m.transmit.sample(wl) } else { SampledSpectrum::zero() };

        // Per-lane Fresnel and refracted direction. Non-dispersive interfaces evaluate
        // once and share the answer (`uniform`: one direction for every lane, and no
        // per-lane directions are kept).
        // Without dispersion on either side both indices are one value in every lane
        // (`interface`), so lane 0 answers for all.
        let uniform = if dispersive {
            (0..L).all(|i| n1[i] == n1[0] && n2[i] == n2[0])
        } else {
            !n1[0].is_nan() && !n2[0].is_nan()
        };
        let mut kr = rs;
        let mut kt = SampledSpectrum::zero();
        let mut dirs: [Option<Vec3>; L] = [None; L];
        let mut shared_dir: Option<Vec3> = None;
        if transparent {
            let eval = |i: usize| fresnel_refract(m.fresnel, d, n, cos_i, n1[i], n2[i]);
            if uniform {
                shared_dir = fresnel_terms(eval(0), &rt, &mut kr, &mut kt);
            } else {
                for i in 0..L {
                    if wl.is_active(i) {
                        let (f, t) = eval(i);
                        kr[i] += rt[i] * f;
                        kt[i] = if t.is_some() { rt[i] * (1.0 - f) } else { 0.0 };
                        dirs[i] = t;
                    }
                }
            }
        }

        // Reflected ray.
        // Branches are pruned by their contribution to the pixel: a packet that split at a
        // dispersive interface carries only its lanes' share of the sample.
        let wr = weight * kr;
        if self.keeps(wr.max_in(wl.mask) * wl.share(wl.mask)) {
            let (ray_r, skip) = scene.ray_leaving(si, n, snell::reflect(d, n));
            let lr = self.trace(&ray_r, wl, RayKind::Reflected, depth + 1, wr, media, Some(node), skip);
            l += kr * lr;
        }

        // Refracted ray(s), grouped by direction.
        if transparent {
            let pending = refracting(&kt, wl.mask);
            let wt = weight * kt;
            let mut lt = SampledSpectrum::zero();
            if uniform {
                if let (Some(dir), true) = (shared_dir, pending != 0) {
                    self.refract_group(si, n, dir, pending, wl, wt, depth, media_t, node, &mut lt);
                }
            } else {
                self.refract_lanes(si, n, &dirs, pending, wl, wt, depth, media_t, node, &mut lt);
            }
            l += kt * lt;
        }
        l
    }
}

/// At an interface whose indices are one value in every lane: with `fr` the reflectance
/// and refracted direction (`fresnel_refract`), each lane's reflection `kr` gains r_t·F and
/// its transmission `kt` is r_t·(1 − F) (0 under total internal reflection), `rt` the
/// material's r_t; returns the direction.
#[inline(always)]
fn fresnel_terms<const L: usize>(
    (f, t): (f64, Option<Vec3>),
    rt: &SampledSpectrum<L>,
    kr: &mut SampledSpectrum<L>,
    kt: &mut SampledSpectrum<L>,
) -> Option<Vec3> {
    let pass = if t.is_some() { 1.0 - f } else { 0.0 };
    for i in 0..L {
        kr[i] += rt[i] * f;
        kt[i] = rt[i] * pass;
    }
    t
}

/// The lanes of `mask` that refract some light (k_t > 0).
#[inline(always)]
fn refracting<const L: usize>(kt: &SampledSpectrum<L>, mask: u64) -> u64 {
    let mut pending = mask;
    for i in 0..L {
        if kt[i] <= 0.0 {
            pending &= !(1 << i);
        }
    }
    pending
}

/// The reflectance F and the refracted direction (none under total internal reflection)
/// of unit direction `d` meeting unit normal `n` (on `d`'s side, cos θᵢ = `cos_i`) between
/// indices `n1` and `n2`; without a Fresnel term F is 1 under total internal reflection
/// and 0 otherwise.
#[inline(always)]
fn fresnel_refract(mode: FresnelMode, d: Vec3, n: Vec3, cos_i: f64, n1: f64, n2: f64) -> (f64, Option<Vec3>) {
    let t = snell::refract(d, n, n1 / n2);
    let f = match mode {
        FresnelMode::None => {
            if t.is_none() {
                1.0
            } else {
                0.0
            }
        }
        mode => fresnel::reflectance(mode, cos_i, n1, n2).unwrap_or(0.0),
    };
    (f, t)
}

#[cfg(test)]
mod tests {
    use super::MediumStack;

    /// The media entered, innermost last, as `top` and `depth` tell them.
    fn contents(mut m: MediumStack) -> Vec<u32> {
        let mut v = Vec::new();
        while let Some(o) = m.top() {
            v.push(o);
            m = m.left(o);
        }
        v.reverse();
        v
    }

    /// Leaving removes the object wherever it is in the stack (the innermost, a medium
    /// further out when volumes overlap, the outermost), keeps the order of the others,
    /// and leaves the stack as it is for an object it does not hold.
    #[test]
    fn leaving_a_medium_removes_it_wherever_it_is() {
        let m = MediumStack::default().entered(3).entered(7).entered(5);
        assert_eq!((m.depth(), m.top()), (3, Some(5)));
        assert_eq!(contents(m.left(5)), [3, 7]);
        assert_eq!(contents(m.left(7)), [3, 5]);
        assert_eq!(contents(m.left(3)), [7, 5]);
        assert_eq!(contents(m.left(9)), [3, 7, 5]);
        assert_eq!(m.left(9), m);
        // An object entered twice (a ray inside two instances of one object's volume) is
        // left once, the innermost time.
        let twice = MediumStack::default().entered(4).entered(6).entered(4);
        assert_eq!(contents(twice.left(4)), [4, 6]);
        assert_eq!(MediumStack::default().left(1), MediumStack::default());
    }
}
