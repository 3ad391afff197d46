//! Split bundles: the one-lane rays of a packet that split at a dispersive interface,
//! traced together.
//!
//! When every lane of a packet refracts in its own direction (the exact split of
//! `split_tolerance = 0`), the packet becomes L one-lane rays. Traced one by one, each pays
//! the whole per-ray cost: the material's spectra sampled, the interface's indices looked
//! up, the light loop walked. A bundle keeps those rays side by side, one ray per lane of
//! the original packet, and walks the Whitted recursion once for all of them: what depends
//! only on the material, the light or the wavelengths is evaluated once for the bundle,
//! and what depends on the ray (its hit, normal, feelers, Fresnel terms and directions) lane
//! by lane.
//!
//! Every lane computes exactly what its one-lane ray would (`Whitted::trace` with
//! `SampledWavelengths::lane`): the same operations in the same order on the same values,
//! so renders are the same bits with bundles or without (the tree recorder, which records
//! one ray at a time, traces the one-lane rays). Lanes that hit different objects, or the
//! same object from different sides, are shaded in separate groups; a group of one lane,
//! and a bundle reduced to one lane, goes back to the one-lane trace.

use super::{fresnel_refract, v3_versions, MediumStack, Whitted};
use crate::integrator::ray_tree::{NodeId, RayKind, RayTreeSink};
use crate::material::phong_factors;
use crate::math::{fp, Ray, Vec3};
use crate::optics::snell;
use crate::scene::{SceneHit, SurfaceInteraction};
use crate::spectrum::{SampledSpectrum, SampledWavelengths};

/// `x` if above 0, else 0: `SampledSpectrum::max_in` of one lane, which the one-lane
/// trace's cuts compare (a NaN lane counts as 0).
#[inline]
fn pos(x: f64) -> f64 {
    if x > 0.0 {
        x
    } else {
        0.0
    }
}

/// Lanes of `mask`, lowest first.
#[inline]
pub(super) fn lanes(mut mask: u64) -> impl Iterator<Item = usize> {
    std::iter::from_fn(move || {
        (mask != 0).then(|| {
            let i = mask.trailing_zeros() as usize;
            mask &= mask - 1;
            i
        })
    })
}

impl<S: RayTreeSink> Whitted<'_, S> {
    /// The refracted rays of `groups` (each one lane, with its direction) from `si`, their
    /// radiance written into `lt`: `refract_group` of each group, the rays traced as one
    /// bundle.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn refract_split<const L: usize>(
        &mut self,
        si: &SurfaceInteraction,
        n: Vec3,
        groups: &[(u64, Vec3)],
        wl: &SampledWavelengths<L>,
        wt: SampledSpectrum<L>,
        depth: u32,
        media_t: MediumStack,
        lt: &mut SampledSpectrum<L>,
    ) {
        let mut rays = [Ray::new(Vec3::ZERO, Vec3::ZERO); L];
        let mut skips = [u32::MAX; L];
        let mut bundle = 0u64;
        for &(group, dir) in groups {
            // `refract_group`'s cut, for one lane.
            if !self.keeps(wt.max_in(group) * wl.share(group)) {
                continue;
            }
            let i = group.trailing_zeros() as usize;
            (rays[i], skips[i]) = self.scene.ray_leaving(si, n, dir);
            bundle |= group;
        }
        let r = self.trace_split(&rays, bundle, wl, RayKind::Refracted, depth + 1, wt, media_t, &skips);
        lt.merge_lanes(&r, bundle);
    }

    v3_versions! {
        /// For each lane `i` of `bundle`, what `trace` returns for the one-lane ray
        /// `rays[i]` of wavelength `wl.lane(i)`, weight `weight[i]` and skipped object
        /// `skips[i]`; the other lanes are zero. In its version for x86-64-v3 where the CPU
        /// has the features (`Whitted::v3`), as the pixel packets' shading is.
        fn trace_split / trace_split_v3 = trace_split_body<const L: usize>(
            &mut self,
            rays: &[Ray; L],
            bundle: u64,
            wl: &SampledWavelengths<L>,
            kind: RayKind,
            depth: u32,
            weight: SampledSpectrum<L>,
            media: MediumStack,
            skips: &[u32; L],
        ) -> SampledSpectrum<L>, if self.v3;
    }

    /// The body of `trace_split`, inlined into each version.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn trace_split_body<const L: usize>(
        &mut self,
        rays: &[Ray; L],
        bundle: u64,
        wl: &SampledWavelengths<L>,
        kind: RayKind,
        depth: u32,
        weight: SampledSpectrum<L>,
        media: MediumStack,
        skips: &[u32; L],
    ) -> SampledSpectrum<L> {
        let mut out = SampledSpectrum::zero();
        if bundle.count_ones() <= 1 {
            if bundle != 0 {
                let i = bundle.trailing_zeros() as usize;
                let w1 = SampledSpectrum([weight[i]]);
                out[i] = self.trace(&rays[i], &wl.lane(i), kind, depth, w1, media, None, skips[i])[0];
            }
            return out;
        }
        let count = u64::from(bundle.count_ones());
        self.count_rays(kind, count);
        self.stats.bundled += count;
        let scene = self.scene;
        let mut hits: [Option<SceneHit>; L] = [None; L];
        let mut pending = 0u64;
        let mut background = None;
        for i in lanes(bundle) {
            hits[i] = scene.intersect_from(&rays[i], f64::INFINITY, media.top(), skips[i], &mut self.stats);
            if hits[i].is_some() {
                pending |= 1 << i;
            } else {
                out[i] = background.get_or_insert_with(|| scene.settings.background.sample(wl))[i];
            }
        }
        // The medium's absorption, per lane, if the bundle travels in an absorbing one.
        let alpha = media.top().and_then(|o| self.material_of(o).absorption.as_ref()).map(|a| a.alpha(wl));
        let mut sis = [SurfaceInteraction::default(); L];
        while pending != 0 {
            let first = pending.trailing_zeros() as usize;
            let object = hits[first].map(|h| h.object);
            let mut group = 0u64;
            for i in lanes(pending) {
                if hits[i].map(|h| h.object) == object {
                    group |= 1 << i;
                }
            }
            pending &= !group;
            for i in lanes(group) {
                scene.surface_into(&rays[i], hits[i].as_ref().expect("grouped lanes hit"), &mut sis[i]);
            }
            // Lanes meeting the object from the other side than the first are a group of
            // their own (their media differ beyond it).
            let entering = sis[first].entering;
            let mut from_side = [0u64; 2];
            for i in lanes(group) {
                from_side[usize::from(sis[i].entering != entering)] |= 1 << i;
            }
            for side in from_side {
                let l = match side.count_ones() {
                    0 => continue,
                    1 => {
                        let i = side.trailing_zeros() as usize;
                        let w1 = SampledSpectrum([weight[i]]);
                        let l1 = self.shade(&rays[i], &sis[i], &wl.lane(i), depth, w1, media, NodeId(0));
                        let mut l = SampledSpectrum::zero();
                        l[i] = l1[0];
                        l
                    }
                    _ => self.shade_split(rays, side, &sis, wl, depth, weight, media),
                };
                for i in lanes(side) {
                    let mut li = SampledSpectrum([l[i]]);
                    if let Some(alpha) = &alpha {
                        li *= SampledSpectrum([alpha[i] * (sis[i].t * rays[i].dir.length())]).exp_neg();
                    }
                    out[i] = fp::sanitize(li[0]);
                }
            }
        }
        out
    }

    /// For each lane `i` of `group` (rays meeting one object from one side at `sis[i]`),
    /// what `shade` returns for the one-lane ray `rays[i]`; the other lanes are zero.
    /// Inlined always, so that it is compiled into each version of `trace_split`
    /// (left to itself it stayed out of line, in the baseline version only).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn shade_split<const L: usize>(
        &mut self,
        rays: &[Ray; L],
        group: u64,
        sis: &[SurfaceInteraction; L],
        wl: &SampledWavelengths<L>,
        depth: u32,
        weight: SampledSpectrum<L>,
        media: MediumStack,
    ) -> SampledSpectrum<L> {
        let scene = self.scene;
        let s0 = &sis[group.trailing_zeros() as usize];
        let m = &scene.materials[s0.material as usize];
        // Per lane: normals on the side the ray came from, and the unit direction.
        let mut nv = [Vec3::ZERO; L];
        let mut nsv = [Vec3::ZERO; L];
        let mut dv = [Vec3::ZERO; L];
        for i in lanes(group) {
            let s = &sis[i];
            (nv[i], nsv[i]) = if s0.entering { (s.n, s.shading_n) } else { (-s.n, -s.shading_n) };
            dv[i] = rays[i].dir.normalize();
        }
        // The diffuse colour: one lookup for a solid, per lane for a texture.
        let mut cd = m.diffuse.at(s0.uv).sample(wl);
        if m.diffuse.is_textured() {
            for i in lanes(group) {
                cd[i] = m.diffuse.at(sis[i].uv).sample(&wl.lane(i))[0];
            }
        }
        let mut l = SampledSpectrum::zero();
        if !m.ambient.is_zero() {
            let a = m.ambient.sample(wl) * cd * scene.settings.ambient.sample(wl);
            l.merge_lanes(&a, group);
        }
        if !m.emission.is_zero() {
            let e = m.emission.sample(wl);
            for i in lanes(group) {
                l[i] += e[i];
            }
        }

        // Direct light: a shadow feeler per lane to every light.
        if !m.diffuse.is_zero() || !m.specular.is_zero() {
            let has_specular = !m.specular.is_zero();
            let ks = m.specular.sample(wl);
            let imp = wl.importance();
            for (li, light) in scene.lights.iter().enumerate() {
                if light.emission().is_zero() {
                    continue;
                }
                let emitted = light.emission().sample(wl);
                for i in lanes(group) {
                    let s = &sis[i];
                    let ls = light.sample(s.p);
                    if nv[i].dot(ls.to_light) <= 0.0 {
                        continue;
                    }
                    let (fd, fs) = if has_specular {
                        phong_factors(nsv[i], ls.to_light, -dv[i], m.shininess)
                    } else {
                        (nsv[i].dot(ls.to_light).max(0.0), 0.0)
                    };
                    let e = emitted[i] * ls.scale;
                    let unblocked = (cd[i] * fd + ks[i] * fs) * e;
                    if pos(unblocked * weight[i] * imp[i]) < fp::FEELER_CUTOFF {
                        continue;
                    }
                    let feeler = Ray::new(s.spawn(nv[i], ls.to_light), ls.to_light);
                    self.stats.shadow += 1;
                    let skip = scene.skip_leaving(s.object, s.n, ls.to_light);
                    let transmittance =
                        self.feeler_transmittance(&feeler, ls.distance, &wl.lane(i), media, li, skip)[0];
                    if pos(transmittance) > 0.0 {
                        l[i] += unblocked * transmittance;
                    }
                }
            }
        }

        if depth >= self.opts.max_depth {
            return l;
        }
        let transparent = m.is_transparent();
        if !m.is_reflective() && !transparent {
            return l;
        }
        // A mirror needs no indices (`interface_if`).
        let (n1, n2, media_t, _) = self.interface_if(transparent, s0, m, media, wl);
        let rs = m.reflect.sample(wl);
        let rt = if transparent { m.transmit.sample(wl) } else { SampledSpectrum::zero() };
        let share = wl.share(1);
        let mut kr = rs;
        let mut kt = SampledSpectrum::zero();
        let mut reflected = 0u64;
        let mut refracted = 0u64;
        let mut rays_r = [Ray::new(Vec3::ZERO, Vec3::ZERO); L];
        let mut rays_t = rays_r;
        let mut skips_r = [u32::MAX; L];
        let mut skips_t = skips_r;
        for i in lanes(group) {
            let s = &sis[i];
            let (d, n) = (dv[i], nv[i]);
            let mut dir_t = None;
            if transparent {
                // A one-lane packet's interface is uniform.
                let cos_i = (-d.dot(n)).clamp(0.0, 1.0);
                let (f, t) = fresnel_refract(m.fresnel, d, n, cos_i, n1[i], n2[i]);
                let pass = if t.is_some() { 1.0 - f } else { 0.0 };
                kr[i] += rt[i] * f;
                kt[i] = rt[i] * pass;
                dir_t = t;
            }
            if self.keeps(pos(weight[i] * kr[i]) * share) {
                let r = snell::reflect(d, n);
                rays_r[i] = Ray::new(s.spawn(n, r), r);
                skips_r[i] = scene.skip_leaving(s.object, s.n, r);
                reflected |= 1 << i;
            }
            if let Some(dir) = dir_t {
                if (kt[i] > 0.0 || kt[i].is_nan()) && self.keeps(pos(weight[i] * kt[i]) * share) {
                    rays_t[i] = Ray::new(s.spawn(n, dir), dir);
                    skips_t[i] = scene.skip_leaving(s.object, s.n, dir);
                    refracted |= 1 << i;
                }
            }
        }
        if reflected != 0 {
            let lr =
                self.trace_split(&rays_r, reflected, wl, RayKind::Reflected, depth + 1, weight * kr, media, &skips_r);
            for i in lanes(reflected) {
                l[i] += kr[i] * lr[i];
            }
        }
        if transparent {
            let lt =
                self.trace_split(&rays_t, refracted, wl, RayKind::Refracted, depth + 1, weight * kt, media_t, &skips_t);
            for i in lanes(group) {
                l[i] += kt[i] * lt[i];
            }
        }
        l
    }
}
