//! The render loop: tiles spread over a rayon pool, stratified pixel samples, a wavelength
//! packet per sample, and accumulation to linear sRGB.
//!
//! Spectral estimate of a pixel's XYZ from n lanes with densities p(λ) (`spectrum::lambda`):
//! XYZ ≈ (1/n)·Σᵢ L(λᵢ)·(x̄, ȳ, z̄)(λᵢ)/p(λᵢ), then linear sRGB by the IEC 61966-2-1 matrix.
//! Light spectra are scaled to Y = 1, so a white Lambertian patch facing a unit white light
//! gives Y = 1 in spectral mode and RGB (1, 1, 1) in RGB mode.
//!
//! Every pixel draws from its own random stream (seed, pixel index), so the image is the
//! same bytes whatever the number of threads.

use crate::camera::Camera;
use crate::film::Image;
use crate::integrator::{Levels, NoTree, PacketRays, Packets, Whitted, PACKET_LANES};
use crate::math::fp;
use crate::sampling::{strata, Rng};
use crate::scene::{RenderMode, Scene, Stats};
use crate::spectrum::{Mode, Placement, SampledWavelengths, WavelengthSampling};
use std::time::{Duration, Instant};

/// Tile side (pixels).
pub const TILE: u32 = 16;

/// Seed offset of the hero-wavelength stream of a pixel (an arbitrary odd constant).
const HERO_STREAM: u64 = 0x4845_524f_5f57_4c31;

/// Options of one render that are not part of the scene.
#[derive(Clone, Debug, Default)]
pub struct RenderOptions {
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Trace every camera sample on its own, never in pixel packets
    /// (`integrator::Packets`): the same image bits, for comparing the two.
    pub single_rays: bool,
    /// Run the shading (the pixel packets' and the split bundles') in its baseline x86-64
    /// version even on a CPU that has the features of its x86-64-v3 version
    /// (`Packets::v3`, `Whitted::baseline_if`): the same image bits, for comparing the two.
    pub baseline_code: bool,
}

/// What a render produced.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// The image, linear sRGB.
    pub image: Image,
    /// Counters summed over threads.
    pub stats: Stats,
    /// Wall time of the trace.
    pub elapsed: Duration,
    /// The mode actually used (auto resolved).
    pub mode: Mode,
    /// Wavelengths per sample (3 channels in RGB mode).
    pub lanes: usize,
    /// How the samples were traced: in pixel packets (with or without their SIMD
    /// kernels, and which) or one ray at a time (`Packets::describe`).
    pub packets: &'static str,
}

/// The mode a scene renders in once `auto` is resolved.
pub fn resolve_mode(scene: &Scene) -> Mode {
    match scene.settings.mode {
        RenderMode::Spectral => Mode::Spectral,
        RenderMode::Rgb => Mode::Rgb,
        RenderMode::Auto => {
            if scene.needs_spectral() {
                Mode::Spectral
            } else {
                Mode::Rgb
            }
        }
    }
}

/// The width of the packets a render in `mode` with `n` wavelengths traces: 3 in RGB
/// mode, else `n` (at most 64) rounded up to the next compiled width (1, 2, 4, 8, 16, 32
/// or 64), which the wavelengths beyond `n` pad.
pub fn packet_width(mode: Mode, n: usize) -> usize {
    match mode {
        Mode::Rgb => 3,
        Mode::Spectral => n.clamp(1, 64).next_power_of_two(),
    }
}

/// Render the scene: `try_render`, or, when its threads cannot be made, on the calling
/// thread (whose stack may be too small for a deep scene's recursion; the command line
/// reports that case instead, through `try_render`).
pub fn render(scene: &Scene, opts: &RenderOptions) -> RenderOutput {
    match render_pool(scene, opts) {
        Ok(pool) => pool.install(|| render_here(scene, opts)),
        Err(_) => render_here(scene, opts),
    }
}

/// Render the scene on threads whose stacks hold its deepest tree; `Err` (one line: how
/// many threads of what stack, and why) when they cannot be made, as under a tight
/// memory limit, where the calling thread would overflow its stack.
pub fn try_render(scene: &Scene, opts: &RenderOptions) -> crate::error::Result<RenderOutput> {
    Ok(render_pool(scene, opts)?.install(|| render_here(scene, opts)))
}

/// A pool of the render's own, whose threads' stacks hold the deepest tree the scene asks
/// for (rayon's default threads have 2 MiB, a few thousand levels).
fn render_pool(scene: &Scene, opts: &RenderOptions) -> crate::error::Result<rayon::ThreadPool> {
    let lanes = packet_width(resolve_mode(scene), scene.settings.wavelengths);
    let stack = crate::integrator::trace_stack_bytes(scene.settings.max_depth, lanes);
    rayon::ThreadPoolBuilder::new().num_threads(opts.threads.unwrap_or(0)).stack_size(stack).build().map_err(|e| {
        crate::error::Error::Resources(format!(
            "render: cannot start its threads with stacks of {} MiB each, which max_depth {} needs with \
             {lanes}-lane packets ({e}); lower the depth, the wavelengths or --threads",
            stack >> 20,
            scene.settings.max_depth
        ))
    })
}

/// The render on the current thread's pool, in packets of `packet_width` lanes.
fn render_here(scene: &Scene, opts: &RenderOptions) -> RenderOutput {
    let mode = resolve_mode(scene);
    let n = scene.settings.wavelengths.clamp(1, 64);
    match packet_width(mode, n) {
        1 => render_lanes::<1>(scene, n, mode, opts),
        2 => render_lanes::<2>(scene, n, mode, opts),
        3 => render_lanes::<3>(scene, 3, mode, opts),
        4 => render_lanes::<4>(scene, n, mode, opts),
        8 => render_lanes::<8>(scene, n, mode, opts),
        16 => render_lanes::<16>(scene, n, mode, opts),
        32 => render_lanes::<32>(scene, n, mode, opts),
        _ => render_lanes::<64>(scene, n, mode, opts),
    }
}

/// The packet of sample `u` in the given mode, by the scene's wavelength strategy.
#[inline]
pub fn packet<const L: usize>(mode: Mode, n: usize, u: f64, strategy: WavelengthSampling) -> SampledWavelengths<L> {
    match mode {
        Mode::Rgb => SampledWavelengths::rgb(),
        Mode::Spectral => SampledWavelengths::sample(n, u, strategy),
    }
}

/// `packet` redrawn in place for sample `u`, with its lanes' colour-matching functions
/// (of the linear sRGB primaries, [`crate::spectrum::lane_cmf`]) in `cmf` for
/// [`to_linear_srgb_with`]: an RGB packet is the same for every sample and stays as it is
/// (and needs no `cmf`).
#[inline(always)]
pub fn repacket<const L: usize>(
    wl: &mut SampledWavelengths<L>,
    cmf: &mut [crate::spectrum::LaneCmf; L],
    mode: Mode,
    n: usize,
    u: f64,
    strategy: WavelengthSampling,
) {
    if mode == Mode::Spectral {
        wl.resample_with_cmf(n, u, strategy, cmf);
    }
}

/// Radiance of a packet as linear sRGB: in spectral mode projected on the sRGB primaries'
/// colour-matching functions at its lanes, `cmf` (`repacket` finds them as it draws the
/// lanes, from the 1 nm rows it reads for their importance; [`crate::spectrum::lane_cmf`]
/// finds them for any packet), in RGB mode the three channels (`cmf` unused). Inlined
/// always, so that the tile loop's x86-64-v3 version compiles it too.
#[inline(always)]
pub fn to_linear_srgb_with<const L: usize>(
    wl: &SampledWavelengths<L>,
    l: &crate::spectrum::SampledSpectrum<L>,
    cmf: &[crate::spectrum::LaneCmf; L],
) -> [f64; 3] {
    match wl.mode {
        Mode::Rgb => [fp::sanitize(l[0]), fp::sanitize(l[1]), fp::sanitize(l[2])],
        Mode::Spectral => crate::spectrum::project_lanes(wl, l, cmf),
    }
}

fn render_lanes<const L: usize>(scene: &Scene, n: usize, mode: Mode, opts: &RenderOptions) -> RenderOutput {
    use rayon::prelude::*;
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let tiles_x = w.div_ceil(TILE);
    let tiles_y = h.div_ceil(TILE);
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new((tiles_x * tiles_y) as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} eta {eta_precise}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(b)
    } else {
        None
    };
    let start = Instant::now();
    // Pixel packets wherever they serve the scene (`Packets::new`).
    let packets =
        if opts.single_rays { None } else { Packets::new(scene, L).map(|p| p.baseline_if(opts.baseline_code)) };
    // Each tile writes its pixels into a block of its own in a tile-major buffer (so the
    // jobs hold disjoint slices, and nothing is allocated per tile), copied into the
    // image's rows after. Per-tile vectors of (x, y, pixel), scattered by one thread at
    // the end, took 3 ms of a 640×480 render's 90 ms (the peers' primitives scene, two
    // threads).
    let tile_px = (TILE * TILE) as usize;
    let mut blocks = vec![[0.0f32; 3]; (tiles_x * tiles_y) as usize * tile_px];
    // Every tile is a job of its own (`with_max_len(1)`). Left to split the range as it
    // likes, rayon stops splitting a thread's share once the first halves are taken, and a
    // scene whose costly pixels lie in one part of the image leaves a thread idle: the
    // peers' dispersed glass scene on 2 threads had one thread done at 0.53 s and the
    // other at 0.72 s. A tile is 16×16 pixels, microseconds to milliseconds of work, so the
    // cost of a job each is lost in it.
    let tile_stats: Vec<Stats> = blocks
        .par_chunks_mut(tile_px)
        .with_max_len(1)
        .enumerate()
        .map(|(ti, block)| {
            let ti = ti as u32;
            let (tx, ty) = (ti % tiles_x, ti / tiles_x);
            let mut tracer = Whitted::new(scene, NoTree).baseline_if(opts.baseline_code);
            match &packets {
                Some(pk) => render_tile_packets::<L>(scene, pk, &mut tracer, mode, n, tx, ty, block),
                None => render_tile::<L>(scene, &mut tracer, mode, n, tx, ty, block),
            }
            if let Some(b) = &bar {
                b.inc(1);
            }
            tracer.stats
        })
        .collect();
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let mut image = Image::new(w, h);
    // Row y of the image is row y mod TILE of the blocks of tile row y / TILE.
    let blocks = &blocks;
    image.pixels.par_chunks_mut(w as usize).enumerate().for_each(|(y, row)| {
        let (ty, ry) = (y / TILE as usize, y % TILE as usize);
        for (tx, part) in row.chunks_mut(TILE as usize).enumerate() {
            let first = (ty * tiles_x as usize + tx) * tile_px + ry * TILE as usize;
            part.copy_from_slice(&blocks[first..first + part.len()]);
        }
    });
    let mut stats = Stats::default();
    for st in &tile_stats {
        stats.merge(st);
    }
    let packets = Packets::describe(packets.as_ref());
    RenderOutput { image, stats, elapsed: start.elapsed(), mode, lanes: if mode == Mode::Rgb { 3 } else { n }, packets }
}

/// A pixel's value from the sum `acc` of its `spp` samples' linear sRGB: their mean,
/// 0 where it is not finite.
#[inline]
fn pixel_value(acc: [f64; 3], spp: u32) -> [f32; 3] {
    let inv = 1.0 / spp as f64;
    acc.map(|v| {
        let v = v * inv;
        if v.is_finite() {
            v as f32
        } else {
            0.0
        }
    })
}

/// One tile (`tx`, `ty`) of a render, one ray at a time, into its `block` (row y of the
/// tile is row y − ty·TILE of the block, TILE pixels from x = tx·TILE).
#[allow(clippy::too_many_arguments)]
fn render_tile<const L: usize>(
    scene: &Scene,
    tracer: &mut Whitted<NoTree>,
    mode: Mode,
    n: usize,
    tx: u32,
    ty: u32,
    block: &mut [[f32; 3]],
) {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let strata = strata(s.spp.max(1));
    // One packet per tile, redrawn in place for every sample.
    let mut wl = packet::<L>(mode, n, 0.5, s.wavelength_sampling);
    let mut cmf = [[0.0; 4]; L];
    let (x0, x1) = (tx * TILE, ((tx + 1) * TILE).min(w));
    for (y, block_row) in (ty * TILE..((ty + 1) * TILE).min(h)).zip(block.chunks_exact_mut(TILE as usize)) {
        for (x, slot) in (x0..x1).zip(block_row.iter_mut()) {
            let mut acc = [0.0f64; 3];
            for (px, py, u) in PixelSamples::new(scene, mode, strata, x, y) {
                repacket(&mut wl, &mut cmf, mode, n, u, s.wavelength_sampling);
                let rgb = match scene.camera.ray(px, py, w, h) {
                    Some(ray) => to_linear_srgb_with(&wl, &tracer.radiance(&ray, &wl), &cmf),
                    None => to_linear_srgb_with(&wl, &scene.settings.background.sample(&wl), &cmf),
                };
                for c in 0..3 {
                    acc[c] += rgb[c];
                }
            }
            *slot = pixel_value(acc, s.spp.max(1));
        }
    }
}

/// The samples of pixel (x, y), in order: each one's continuous image position (one per
/// stratum of `strata(spp)`, jittered, or the pixel's centre at 1 spp) and wavelength
/// offset u. Every pixel draws from its own streams (seed, pixel index), so the samples
/// are the same whatever thread or loop takes the pixel.
struct PixelSamples {
    rng: Rng,
    /// Hero wavelengths come from a stream of their own, so that pixel positions are the
    /// same under every wavelength strategy.
    hero_rng: Rng,
    hero: bool,
    /// Wavelength offsets of the pixel's samples are stratified too: a random rotation
    /// (Cranley-Patterson) of k/spp by u0.
    u0: f64,
    k: u32,
    spp: u32,
    jitter: bool,
    cols: u32,
    rows: u32,
    x: f64,
    y: f64,
}

impl PixelSamples {
    /// The samples of pixel (x, y) of `scene` rendered in `mode`; `(cols, rows)` is
    /// `strata(spp)`.
    fn new(scene: &Scene, mode: Mode, (cols, rows): (u32, u32), x: u32, y: u32) -> Self {
        let s = &scene.settings;
        let index = (y as u64) * (s.width as u64) + x as u64;
        let mut rng = Rng::for_pixel(s.seed, index);
        let u0 = rng.next_f64();
        PixelSamples {
            rng,
            hero_rng: Rng::for_pixel(s.seed ^ HERO_STREAM, index),
            // A hero wavelength is drawn afresh for every sample (Wilkie et al. 2014); the
            // other placements use the pixel's rotated offset.
            hero: s.wavelength_sampling.placement == Placement::Hero && mode == Mode::Spectral,
            u0,
            k: 0,
            spp: s.spp.max(1),
            jitter: s.spp > 1,
            cols,
            rows,
            x: x as f64,
            y: y as f64,
        }
    }
}

impl Iterator for PixelSamples {
    type Item = (f64, f64, f64);

    #[inline]
    fn next(&mut self) -> Option<(f64, f64, f64)> {
        if self.k == self.spp {
            return None;
        }
        let k = self.k;
        self.k += 1;
        let (jx, jy) = if self.jitter { (self.rng.next_f64(), self.rng.next_f64()) } else { (0.5, 0.5) };
        let (cx, cy) = (k % self.cols, k / self.cols);
        let px = self.x + (cx as f64 + jx) / self.cols as f64;
        let py = self.y + (cy as f64 + jy) / self.rows as f64;
        let u = if self.hero { self.hero_rng.next_f64() } else { (self.u0 + k as f64 / self.spp as f64).fract() };
        Some((px, py, u))
    }
}

thread_local! {
    /// The thread's packet levels (`Levels`), kept from tile to tile: made once per thread
    /// and packet width, not cleared per tile.
    static LEVELS: std::cell::RefCell<Option<Box<dyn std::any::Any>>> = const { std::cell::RefCell::new(None) };
}

/// This thread's `Levels` of width `L` (new ones if it has none of that width).
fn take_levels<const L: usize>() -> Levels<L> {
    LEVELS.with(|c| c.borrow_mut().take()).and_then(|b| b.downcast::<Levels<L>>().ok()).map(|b| *b).unwrap_or_default()
}

/// Keep `levels` for the thread's next tile.
fn give_levels<const L: usize>(levels: Levels<L>) {
    LEVELS.with(|c| *c.borrow_mut() = Some(Box::new(levels)));
}

crate::integrator::v3_versions! {
    /// One tile of a render in pixel packets: the loop of `render_lanes` (the same samples
    /// and wavelengths, drawn in the same order from the same streams, and summed per pixel in
    /// the same order), the camera rays of `PACKET_LANES` consecutive samples (of one pixel,
    /// or of neighbouring pixels in a row) traced as one packet, each with its own
    /// wavelengths.
    ///
    /// In the version for the CPU: compiled for x86-64-v3 where it has the features
    /// (`Packets::v3`), like the shading, for the wavelengths' draw and the film's projection.
    fn render_tile_packets = render_tile_packets_body<const L: usize>(
        scene: &Scene,
        pk: &Packets,
        tracer: &mut Whitted<NoTree>,
        mode: Mode,
        n: usize,
        tx: u32,
        ty: u32,
        block: &mut [[f32; 3]],
    ) if pk.v3();
}

/// The body of `render_tile_packets`, inlined into each version.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn render_tile_packets_body<const L: usize>(
    scene: &Scene,
    pk: &Packets,
    tracer: &mut Whitted<NoTree>,
    mode: Mode,
    n: usize,
    tx: u32,
    ty: u32,
    block: &mut [[f32; 3]],
) {
    let s = &scene.settings;
    let (w, h) = (s.width, s.height);
    let spp = s.spp.max(1);
    let strata = strata(spp);
    let (x0, x1) = (tx * TILE, ((tx + 1) * TILE).min(w));
    let (y0, y1) = (ty * TILE, ((ty + 1) * TILE).min(h));
    // Per pixel of the tile (row-major in its block), the running sum of its samples.
    let mut acc = [[0.0f64; 3]; (TILE * TILE) as usize];
    // The samples waiting to be traced: their pixel's slot, wavelengths and camera ray
    // (none where the projection does not cover the sample).
    let mut slots = [0usize; PACKET_LANES];
    let mut wls = [packet::<L>(mode, n, 0.5, s.wavelength_sampling); PACKET_LANES];
    let mut cmfs = [[[0.0; 4]; L]; PACKET_LANES];
    let mut rays = PacketRays::zero();
    let (mut xs, mut ys) = ([0.0; PACKET_LANES], [0.0; PACKET_LANES]);
    let mut mask;
    let mut count = 0usize;
    let mut levels = take_levels::<L>();
    // The camera rays of the first `count` samples, and the lanes that have one.
    let camera_rays = |xs: &[f64; PACKET_LANES], ys: &[f64; PACKET_LANES], count: usize, rays: &mut PacketRays| {
        let all = (1u32 << count) - 1;
        if let Camera::Pinhole(c) = &scene.camera {
            pk.pinhole_rays(c, xs, ys, w, h, rays);
            return all;
        }
        let mut mask = 0;
        for k in 0..count {
            if let Some(ray) = scene.camera.ray(xs[k], ys[k], w, h) {
                rays.set(k, &ray);
                mask |= 1 << k;
            }
        }
        mask
    };
    // Inlined, so that it is compiled in each version of the tile loop (a nested function
    // does not take its enclosing function's target features).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn flush<const L: usize>(
        scene: &Scene,
        pk: &Packets,
        tracer: &mut Whitted<NoTree>,
        levels: &mut Levels<L>,
        acc: &mut [[f64; 3]],
        slots: &[usize; PACKET_LANES],
        wls: &[SampledWavelengths<L>; PACKET_LANES],
        cmfs: &[[crate::spectrum::LaneCmf; L]; PACKET_LANES],
        rays: &PacketRays,
        mask: u32,
        count: usize,
    ) {
        let mut l = [crate::spectrum::SampledSpectrum::zero(); PACKET_LANES];
        if mask != 0 {
            tracer.radiance_packet(pk, levels, rays, mask, wls, &mut l);
        }
        for k in 0..count {
            let rgb = if mask & (1 << k) != 0 {
                to_linear_srgb_with(&wls[k], &l[k], &cmfs[k])
            } else {
                to_linear_srgb_with(&wls[k], &scene.settings.background.sample(&wls[k]), &cmfs[k])
            };
            for c in 0..3 {
                acc[slots[k]][c] += rgb[c];
            }
        }
    }
    for y in y0..y1 {
        for x in x0..x1 {
            let slot = ((y - y0) * TILE + (x - x0)) as usize;
            for (px, py, u) in PixelSamples::new(scene, mode, strata, x, y) {
                repacket(&mut wls[count], &mut cmfs[count], mode, n, u, s.wavelength_sampling);
                slots[count] = slot;
                (xs[count], ys[count]) = (px, py);
                count += 1;
                if count == PACKET_LANES {
                    mask = camera_rays(&xs, &ys, count, &mut rays);
                    flush(scene, pk, tracer, &mut levels, &mut acc, &slots, &wls, &cmfs, &rays, mask, count);
                    count = 0;
                }
            }
        }
    }
    mask = camera_rays(&xs, &ys, count, &mut rays);
    flush(scene, pk, tracer, &mut levels, &mut acc, &slots, &wls, &cmfs, &rays, mask, count);
    give_levels(levels);
    for y in y0..y1 {
        for x in x0..x1 {
            let slot = ((y - y0) * TILE + (x - x0)) as usize;
            block[slot] = pixel_value(acc[slot], spp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `packet_width`, which `render` and `prism tree` dispatch on and size their threads'
    /// stacks by, is the compiled width for every count of wavelengths: the count rounded
    /// up to 1, 2, 4, 8, 16, 32 or 64, and 3 in RGB mode.
    #[test]
    fn packet_width_is_the_dispatched_width() {
        let dispatched = |n: usize| match n {
            1 => 1,
            2 => 2,
            3 | 4 => 4,
            5..=8 => 8,
            9..=16 => 16,
            17..=32 => 32,
            _ => 64,
        };
        for n in 1..=64 {
            assert_eq!(packet_width(Mode::Spectral, n), dispatched(n), "{n} wavelengths");
        }
        assert_eq!(packet_width(Mode::Spectral, 200), 64);
        assert_eq!(packet_width(Mode::Rgb, 8), 3);
    }

    /// Pixel packets change no bit of an image and no ray count: the peers' Scene A
    /// (glass over a checkerboard, opaque shadows) and whitted1980 (transparent shadows),
    /// with kernels, and the sphereflake (a BVH) and the peers' primitives (tori,
    /// quadrics, a mesh), with the scene's own queries, in RGB and in spectral mode, at 1,
    /// 2, 3 and 16 samples per pixel (packets across pixels, partial packets, two packets
    /// a pixel), with 5 stratified, 4 hero and 8 wavelengths, on one and two threads; and
    /// the packets are used for them. Scene A's glass also with Schlick's Fresnel term and
    /// with none.
    #[test]
    fn pixel_packets_render_the_same_bits_as_single_rays() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        for (file, spp, mode, n, hero, fresnel) in [
            ("scenes/peers/scene_a.toml", 16, RenderMode::Rgb, 3, false, "exact"),
            ("scenes/peers/scene_a.toml", 3, RenderMode::Spectral, 5, false, "exact"),
            ("scenes/peers/scene_a.toml", 2, RenderMode::Rgb, 3, false, "schlick"),
            ("scenes/peers/scene_a.toml", 2, RenderMode::Spectral, 8, false, "none"),
            ("scenes/whitted1980.toml", 1, RenderMode::Rgb, 3, false, ""),
            ("scenes/whitted1980.toml", 3, RenderMode::Spectral, 4, true, ""),
            ("scenes/sphereflake.toml", 1, RenderMode::Rgb, 3, false, ""),
            ("scenes/peers/primitives.toml", 2, RenderMode::Spectral, 8, false, ""),
        ] {
            let path = dir.join(file);
            let text = std::fs::read_to_string(&path).unwrap();
            let text = if fresnel.is_empty() {
                text
            } else {
                assert!(text.contains("fresnel = \"exact\""), "{file}");
                text.replace("fresnel = \"exact\"", &format!("fresnel = \"{fresnel}\""))
            };
            let mut sc = crate::loader::load_str(&text, file, path.parent().unwrap()).unwrap();
            (sc.settings.width, sc.settings.height, sc.settings.spp, sc.settings.mode) = (45, 29, spp, mode);
            sc.settings.wavelengths = n;
            if hero {
                sc.settings.wavelength_sampling.placement = Placement::Hero;
            }
            let lanes = packet_width(resolve_mode(&sc), n);
            assert!(Packets::new(&sc, lanes).is_some(), "{file}: packets cover it");
            for threads in [1, 2] {
                let opts = |single_rays, baseline_code| RenderOptions {
                    threads: Some(threads),
                    progress: false,
                    single_rays,
                    baseline_code,
                };
                let (a, b) = (render(&sc, &opts(false, false)), render(&sc, &opts(true, false)));
                let bits = |o: &RenderOutput| o.image.pixels.iter().map(|p| p.map(f32::to_bits)).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{file} {fresnel} {mode:?} {spp} spp, {threads} threads");
                // The packets' baseline version, which a CPU with x86-64-v3 would not run.
                let c = render(&sc, &opts(false, true));
                assert_eq!(bits(&c), bits(&b), "{file} {fresnel} {mode:?} {spp} spp, {threads} threads, baseline");
                let rays = |s: &Stats| (s.primary, s.shadow, s.reflected, s.refracted);
                assert_eq!(rays(&a.stats), rays(&b.stats), "{file}");
                assert!(a.stats.reflected > 0, "{file}: secondary rays traced");
            }
        }
    }

    /// Every pixel of a one-sample RGB render is the radiance of the camera ray through
    /// its centre: the tiles' blocks land where they belong, partial tiles at the right
    /// and bottom edges included (37×23 is no multiple of the 16-pixel tile).
    #[test]
    fn each_pixel_is_the_radiance_of_its_own_camera_ray() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/whitted1980.toml");
        let mut sc = crate::loader::load(&path).unwrap();
        let (w, h) = (37u32, 23u32);
        (sc.settings.width, sc.settings.height, sc.settings.spp) = (w, h, 1);
        sc.settings.mode = RenderMode::Rgb;
        for threads in [1, 2] {
            let out = render(
                &sc,
                &RenderOptions { threads: Some(threads), progress: false, single_rays: false, ..Default::default() },
            );
            assert_eq!((out.image.width, out.image.height, out.mode), (w, h, Mode::Rgb));
            let wl = SampledWavelengths::<3>::rgb();
            let mut tracer = Whitted::new(&sc, NoTree);
            let mut distinct = std::collections::HashSet::new();
            for y in 0..h {
                for x in 0..w {
                    let ray = sc.camera.ray(x as f64 + 0.5, y as f64 + 0.5, w, h).unwrap();
                    let rgb = to_linear_srgb_with(&wl, &tracer.radiance(&ray, &wl), &[[0.0; 4]; 3]);
                    let want = rgb.map(|v| v as f32);
                    assert_eq!(out.image.pixels[(y * w + x) as usize], want, "pixel ({x}, {y}), {threads} threads");
                    distinct.insert(want.map(f32::to_bits));
                }
            }
            // The picture varies, so a misplaced block could not go unseen.
            assert!(distinct.len() > 100, "{}", distinct.len());
        }
    }
}
