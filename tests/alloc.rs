//! No allocation per ray: a counting global allocator shows that tracing rays (camera,
//! shadow, reflected, refracted and split dispersive rays, through instanced meshes,
//! tori, implicit surfaces and glass) allocates nothing, and that a render's allocations
//! grow with its tiles, not with its pixels.
//!
//! One test function, so no other test of this binary allocates while it counts.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use prism::integrator::{NoTree, Whitted};
use prism::render::{self, RenderOptions};
use prism::scene::{Scene, Stats};
use prism::spectrum::SampledWavelengths;

struct Counting;

/// Allocations (and reallocations) by every thread.
static ALL: AtomicU64 = AtomicU64::new(0);
thread_local! {
    /// Allocations by this thread.
    static MINE: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    ALL.fetch_add(1, Ordering::Relaxed);
    MINE.with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn mine() -> u64 {
    MINE.with(|c| c.get())
}

fn load(name: &str) -> Scene {
    prism::loader::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
}

/// Trace every pixel centre of a w×h view with L lanes; returns the allocations and the
/// rays counted.
fn trace_all<const L: usize>(sc: &Scene, wl: SampledWavelengths<L>, w: u32, h: u32) -> (u64, Stats) {
    let mut t = Whitted::new(sc, NoTree);
    let before = mine();
    let mut sum = 0.0;
    for y in 0..h {
        for x in 0..w {
            if let Some(ray) = sc.camera.ray(x as f64 + 0.5, y as f64 + 0.5, w, h) {
                sum += t.radiance(&ray, &wl).0.iter().sum::<f64>();
            }
        }
    }
    assert!(sum.is_finite() && sum > 0.0);
    (mine() - before, t.stats)
}

#[test]
fn rays_do_not_allocate_and_renders_allocate_per_tile() {
    // Per ray: exactly zero, on this thread, over every kind of ray.
    let mut kinds = Stats::default();
    for name in [
        "dispersion.toml",
        "showcase.toml",
        "tori.toml",
        "implicit.toml",
        "quadrics.toml",
        "superquadrics.toml",
        "ratioquadrics.toml",
        "forest.toml",
        "cameras/fisheye.toml",
    ] {
        let sc = load(name);
        let (a, st) = trace_all(&sc, SampledWavelengths::<8>::stratified(8, 0.5), 48, 32);
        assert_eq!(a, 0, "{name}: {a} allocations over {} spectral rays", st.rays());
        kinds.merge(&st);
        let (a, st) = trace_all(&sc, SampledWavelengths::<3>::rgb(), 48, 32);
        assert_eq!(a, 0, "{name}: {a} allocations over {} RGB rays", st.rays());
    }
    // The scenes above exercised shadow, reflected and refracted rays.
    assert!(kinds.shadow > 0 && kinds.reflected > 0 && kinds.refracted > 0, "{kinds:?}");

    // Per render: allocations grow with the tiles (rayon's jobs), not with the rays. 4×
    // the pixels adds 12 tiles of 16×16 and some 20 000 rays in the dispersion scene (one
    // ray at a time); the same in pixel packets (the peers' Scene A: glass over a
    // checkerboard, at 4 spp), whose levels are made once per thread, in both modes. The
    // rays an added pixel brings, at least: in the dispersion scene its camera ray and
    // the two feelers of most of the image; in Scene A 4 samples × (a camera ray and the
    // two feelers to the lights above the floor that fills most of the image).
    let mut scene_a = load("peers/scene_a.toml");
    scene_a.settings.spp = 4;
    assert!(
        prism::integrator::Packets::new(&scene_a, 3).is_some()
            && prism::integrator::Packets::new(&scene_a, 8).is_some()
    );
    let mut spectral_a = scene_a.clone();
    spectral_a.settings.mode = prism::scene::RenderMode::Spectral;
    scene_a.settings.mode = prism::scene::RenderMode::Rgb;
    for (name, mut sc, rays_per_pixel) in [
        ("dispersion", load("dispersion.toml"), 3),
        ("Scene A, RGB", scene_a, 12),
        ("Scene A, spectral", spectral_a, 12),
    ] {
        let opts = RenderOptions { threads: Some(1), progress: false, single_rays: false, ..Default::default() };
        let mut allocs = |w: u32, h: u32| {
            sc.settings.width = w;
            sc.settings.height = h;
            let before = ALL.load(Ordering::Relaxed);
            let out = render::render(&sc, &opts);
            (ALL.load(Ordering::Relaxed) - before, out.stats.rays())
        };
        let (small, rays_small) = allocs(32, 32);
        let (large, rays_large) = allocs(64, 64);
        let extra_tiles = 16 - 4;
        assert!(rays_large - rays_small > rays_per_pixel * 3072, "{name}: {rays_small} {rays_large}");
        assert!(
            large - small <= 4 * extra_tiles,
            "{name}: {small} allocations for 4 tiles, {large} for 16 (rays: {rays_small}, {rays_large})"
        );
    }
}
