//! Intersection kernels timed on seeded rays, per shape and per algorithm side by side, plus
//! a mesh BVH build and one small render per mode (DESIGN.md, "Benchmarks").
//!
//! Every shape gets `RAYS` rays from one seed: origins on a sphere of twice the bounds'
//! diagonal around their centre, each aimed at a uniform random point inside the bounds
//! (the shape test rays of `shapes::testing`). All algorithms of one shape see the same
//! rays; throughput is rays, so criterion's time per element is the time per ray.
//! Benchmark ids are `shape/algorithm` (`sphere/geometric`, `triangle/watertight`,
//! `torus/sturm`, `mesh_any_hit/watertight`, `prism/polyhedron`, `spectrum/draw8_visible`,
//! `render/rgb`, ...).
//!
//! ```text
//! cargo bench --bench kernels                                   # everything
//! cargo bench --bench kernels -- --warm-up-time 1 --measurement-time 2 torus/
//! ```

use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, Criterion, Throughput};
use prism::accel::Aabb;
use prism::math::roots::PolySolver;
use prism::math::{Ray, Vec3};
use prism::render::{render, RenderOptions};
use prism::scene::RenderMode;
use prism::shapes::{
    AaBox, FillRule, Implicit, Mesh, MeshData, Plane, Polygon, Polyhedron, Quadric, Ratioquadric, Sphere,
    SphereAlgorithm, SuperKind, Superquadric, Term, Torus, Triangle, TriangleAlgorithm,
};
use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;

/// Rays per shape.
const RAYS: usize = 4096;
/// The one seed every ray set is drawn from.
const SEED: u64 = 0x5EED_2024;

mod common;
use common::Rng;

impl Rng {
    /// A uniformly distributed unit vector.
    fn dir(&mut self) -> Vec3 {
        let z = 2.0 * self.next() - 1.0;
        let phi = std::f64::consts::TAU * self.next();
        let r = (1.0 - z * z).sqrt();
        Vec3::new(r * phi.cos(), r * phi.sin(), z)
    }
}

/// `RAYS` unit-direction rays from a shell around `b` towards random points inside it,
/// and a segment length that reaches well past the box (for any-hit queries).
fn seeded_rays(b: Aabb) -> (Vec<Ray>, f64) {
    let c = b.center();
    let size = (b.max - b.min).length().max(1e-3);
    let mut rng = Rng(SEED);
    let v = (0..RAYS)
        .map(|_| {
            let o = c + rng.dir() * 2.0 * size;
            let target = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
            Ray::new(o, (target - o).normalize())
        })
        .collect();
    (v, 4.0 * size)
}

/// A group whose throughput is one element per ray.
fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(RAYS as u64));
    g
}

/// Time `hit` over every ray (one iteration = all `RAYS` rays), after printing the hit
/// rate so the per-ray times can be read against it.
fn run(g: &mut BenchmarkGroup<WallTime>, name: &str, rays: &[Ray], hit: impl Fn(&Ray) -> bool) {
    let n = rays.iter().filter(|r| hit(r)).count();
    eprintln!("{name}: {:.1} % of {} rays hit", 100.0 * n as f64 / rays.len() as f64, rays.len());
    g.bench_function(name, |b| {
        b.iter(|| {
            let mut n = 0u32;
            for r in rays {
                n += hit(black_box(r)) as u32;
            }
            n
        })
    });
}

const TRIANGLE_NAMES: [(&str, TriangleAlgorithm); 4] = [
    ("moller_trumbore", TriangleAlgorithm::MollerTrumbore),
    ("badouel", TriangleAlgorithm::Badouel),
    ("segura_feito", TriangleAlgorithm::SeguraFeito),
    ("watertight", TriangleAlgorithm::Watertight),
];

const SOLVERS: [(&str, PolySolver); 3] =
    [("closed_form", PolySolver::ClosedForm), ("laguerre", PolySolver::Laguerre), ("sturm", PolySolver::Sturm)];

fn sphere(c: &mut Criterion) {
    let s = Sphere::new(Vec3::new(0.3, -0.2, 0.1), 1.0);
    let (rays, _) = seeded_rays(s.bounds());
    let mut g = group(c, "sphere");
    for (name, algorithm) in [("geometric", SphereAlgorithm::Geometric), ("algebraic", SphereAlgorithm::Algebraic)] {
        let s = Sphere { algorithm, ..s };
        run(&mut g, name, &rays, |r| s.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
}

fn triangle(c: &mut Criterion) {
    let t = Triangle::new(Vec3::new(-1.0, -0.8, -0.3), Vec3::new(1.1, -0.5, 0.4), Vec3::new(-0.2, 1.0, 0.2));
    let (rays, seg) = seeded_rays(t.bounds());
    let mut g = group(c, "triangle");
    for (name, alg) in TRIANGLE_NAMES {
        let t = t.with_algorithm(alg);
        run(&mut g, name, &rays, |r| t.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
    let mut g = group(c, "triangle_occluded");
    for (name, alg) in TRIANGLE_NAMES {
        let t = t.with_algorithm(alg);
        run(&mut g, name, &rays, |r| t.occluded(r, seg));
    }
    g.finish();
}

fn aabox(c: &mut Criterion) {
    let b = AaBox { min: Vec3::new(-1.0, -0.5, -0.7), max: Vec3::new(0.8, 0.6, 1.0) };
    // Aim at a box twice as large, so that a fair share of rays miss.
    let big = Aabb::new(b.min * 2.0, b.max * 2.0);
    let (rays, _) = seeded_rays(big);
    let mut g = group(c, "box");
    run(&mut g, "slab", &rays, |r| b.intersect(r, f64::INFINITY).is_some());
    g.finish();
}

fn plane(c: &mut Criterion) {
    let p = Plane::new(Vec3::new(0.2, 1.0, 0.1).normalize(), Vec3::ZERO);
    let (rays, _) = seeded_rays(Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0)));
    let mut g = group(c, "plane");
    run(&mut g, "plane", &rays, |r| p.intersect(r, f64::INFINITY).is_some());
    g.finish();
}

/// The peers' glass prism (`scenes/peers/glass.toml`) as five half-spaces and as the
/// closed 8-triangle mesh it used to be, on the same rays.
fn polyhedron(c: &mut Criterion) {
    let h = 0.6 * 3f64.sqrt();
    let s3 = 3f64.sqrt() / 2.0;
    let p = Polyhedron::new(&[
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.5, -s3, 0.6 * s3],
        [0.0, 0.5, s3, 0.6 * s3],
        [1.0, 0.0, 0.0, 0.9],
        [-1.0, 0.0, 0.0, 0.9],
    ])
    .expect("a bounded prism");
    let pos = vec![
        Vec3::new(-0.9, 0.0, 0.6),
        Vec3::new(-0.9, 0.0, -0.6),
        Vec3::new(-0.9, h, 0.0),
        Vec3::new(0.9, 0.0, 0.6),
        Vec3::new(0.9, 0.0, -0.6),
        Vec3::new(0.9, h, 0.0),
    ];
    let tris = vec![[2, 1, 0], [3, 4, 5], [0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4], [2, 0, 3], [2, 3, 5]];
    let data = Arc::new(MeshData::new(pos, None, None, tris).expect("a valid mesh"));
    let m = Mesh::new(data, TriangleAlgorithm::Watertight);
    let (rays, _) = seeded_rays(p.bounds());
    let mut g = group(c, "prism");
    run(&mut g, "polyhedron", &rays, |r| p.intersect(r, f64::INFINITY).is_some());
    run(&mut g, "mesh_watertight", &rays, |r| m.intersect(r, f64::INFINITY).is_some());
    g.finish();
}

/// A five-point star {5/2} (every second vertex of a pentagon) in a tilted plane.
fn star() -> Vec<Vec3> {
    let n = Vec3::new(0.3, 0.4, 0.87).normalize();
    let u = n.cross(Vec3::Y).normalize();
    let w = n.cross(u);
    (0..5)
        .map(|k| {
            let a = (144.0 * k as f64).to_radians();
            Vec3::new(0.1, 0.2, -0.1) + u * a.sin() + w * a.cos()
        })
        .collect()
}

fn polygon(c: &mut Criterion) {
    let pts = star();
    let even_odd = Polygon::new(&pts, FillRule::EvenOdd).expect("a valid star");
    let (rays, _) = seeded_rays(even_odd.bounds());
    let mut g = group(c, "polygon");
    for (name, rule) in [("even_odd", FillRule::EvenOdd), ("nonzero", FillRule::NonZero)] {
        let p = Polygon::new(&pts, rule).expect("a valid star");
        run(&mut g, name, &rays, |r| p.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
}

fn torus(c: &mut Criterion) {
    let ring = Torus::new(1.0, 0.3);
    let (rays, _) = seeded_rays(ring.bounds());
    let mut g = group(c, "torus");
    for (name, solver) in SOLVERS {
        let t = ring.with_solver(solver);
        run(&mut g, name, &rays, |r| t.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
}

/// The tanglecube x⁴ − 5x² + y⁴ − 5y² + z⁴ − 5z² + 11.8 = 0 (scenes/implicit.toml).
fn tanglecube(solver: PolySolver) -> Implicit {
    let mut terms = vec![Term::new(11.8, 0, 0, 0)];
    for e in [[1, 0, 0], [0, 1, 0], [0, 0, 1]] {
        terms.push(Term::new(1.0, 4 * e[0], 4 * e[1], 4 * e[2]));
        terms.push(Term::new(-5.0, 2 * e[0], 2 * e[1], 2 * e[2]));
    }
    Implicit::new(&terms, Aabb::new(Vec3::splat(-2.3), Vec3::splat(2.3)), solver).expect("a valid quartic")
}

/// Taubin's heart (x² + 9/4·z² + y² − 1)³ − x²y³ − 9/80·z²y³ = 0, y up (scenes/implicit.toml).
fn heart(solver: PolySolver) -> Implicit {
    #[rustfmt::skip]
    let t: [(f64, u8, u8, u8); 22] = [
        (11.390625, 0, 0, 6), (15.1875, 0, 2, 4), (6.75, 0, 4, 2), (1.0, 0, 6, 0), (15.1875, 2, 0, 4),
        (13.5, 2, 2, 2), (3.0, 2, 4, 0), (6.75, 4, 0, 2), (3.0, 4, 2, 0), (1.0, 6, 0, 0), (-0.1125, 0, 3, 2),
        (-1.0, 2, 3, 0), (-15.1875, 0, 0, 4), (-13.5, 0, 2, 2), (-3.0, 0, 4, 0), (-13.5, 2, 0, 2),
        (-6.0, 2, 2, 0), (-3.0, 4, 0, 0), (6.75, 0, 0, 2), (3.0, 0, 2, 0), (3.0, 2, 0, 0), (-1.0, 0, 0, 0),
    ];
    let terms: Vec<Term> = t.iter().map(|&(c, i, j, k)| Term::new(c, i, j, k)).collect();
    let b = Aabb::new(Vec3::new(-1.15, -1.0, -0.7), Vec3::new(1.15, 1.25, 0.7));
    Implicit::new(&terms, b, solver).expect("a valid sextic")
}

fn implicit(c: &mut Criterion) {
    let (rays, _) = seeded_rays(tanglecube(PolySolver::Sturm).bounds());
    let mut g = group(c, "implicit_quartic");
    for (name, solver) in SOLVERS {
        let s = tanglecube(solver);
        run(&mut g, name, &rays, |r| s.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
    // closed_form is Sturm above degree 4, so only two solvers differ here.
    let (rays, _) = seeded_rays(heart(PolySolver::Sturm).bounds());
    let mut g = group(c, "implicit_sextic");
    for (name, solver) in [("laguerre", PolySolver::Laguerre), ("sturm", PolySolver::Sturm)] {
        let s = heart(solver);
        run(&mut g, name, &rays, |r| s.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
}

fn quadrics(c: &mut Criterion) {
    let kinds = [
        ("cylinder", Quadric::cylinder(0.5)),
        ("cone", Quadric::cone_half_angle(25f64.to_radians())),
        ("paraboloid", Quadric::paraboloid(0.2)),
        ("hyperboloid_1", Quadric::hyperboloid_one_sheet(0.35, 0.6)),
        ("hyperboloid_2", Quadric::hyperboloid_two_sheets(0.3, 0.3)),
        ("general", Quadric::general([2.0, 2.0, 4.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0])),
    ];
    let mut g = group(c, "quadric");
    for (name, q) in kinds {
        // Clipped to |y| ≤ 1 (and a box of half-width 2), as in scenes/quadrics.toml.
        let q = q.clip_y(-1.0, 1.0).clip_box(Aabb::new(Vec3::splat(-2.0), Vec3::splat(2.0)));
        let (rays, _) = seeded_rays(q.bounds());
        run(&mut g, name, &rays, |r| q.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
}

/// Barr's power against Blanc & Schlick's pseudo-power on the same shapes and rays.
fn superquadrics(c: &mut Criterion) {
    let shapes = [
        ("ellipsoid_e0.1", SuperKind::Ellipsoid, 0.1, 0.1),
        ("ellipsoid_e1", SuperKind::Ellipsoid, 1.0, 1.0),
        ("ellipsoid_e3", SuperKind::Ellipsoid, 3.0, 3.0),
        ("toroid_e0.3", SuperKind::Toroid { ring: 2.2 }, 0.3, 0.3),
    ];
    for (name, kind, e1, e2) in shapes {
        let radii = Vec3::new(1.0, 0.8, 0.6);
        let barr: Superquadric = Superquadric::new(kind, radii, e1, e2);
        let ratio = Ratioquadric::new(kind, radii, e1, e2);
        let (rays, _) = seeded_rays(barr.bounds());
        let mut g = group(c, &format!("superquadric_{name}"));
        run(&mut g, "power", &rays, |r| barr.intersect(r, f64::INFINITY).is_some());
        run(&mut g, "ratio", &rays, |r| ratio.intersect(r, f64::INFINITY).is_some());
        g.finish();
    }
}

/// A closed UV sphere of radius 1: `slices` around, `stacks` from pole to pole, wound
/// counter-clockwise seen from outside; 2·slices·(stacks − 1) triangles.
fn uv_sphere(slices: u32, stacks: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut pos = vec![Vec3::Y, -Vec3::Y];
    for i in 1..stacks {
        let theta = std::f64::consts::PI * i as f64 / stacks as f64;
        for j in 0..slices {
            let phi = std::f64::consts::TAU * j as f64 / slices as f64;
            pos.push(Vec3::new(theta.sin() * phi.cos(), theta.cos(), -theta.sin() * phi.sin()));
        }
    }
    let ring = |i: u32, j: u32| 2 + (i - 1) * slices + j % slices;
    let mut tris = Vec::new();
    for j in 0..slices {
        tris.push([0, ring(1, j), ring(1, j + 1)]);
        tris.push([1, ring(stacks - 1, j + 1), ring(stacks - 1, j)]);
    }
    for i in 1..stacks - 1 {
        for j in 0..slices {
            let (a, b, c, d) = (ring(i, j), ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
            tris.push([a, d, c]);
            tris.push([a, c, b]);
        }
    }
    (pos, tris)
}

fn mesh(c: &mut Criterion) {
    let (pos, tris) = uv_sphere(100, 100);
    let data = Arc::new(MeshData::new(pos.clone(), None, None, tris.clone()).expect("a valid mesh"));
    eprintln!("mesh: {} triangles, closed: {}", data.triangle_count(), data.is_closed());
    let (rays, seg) = seeded_rays(data.bounds());
    let mut g = group(c, "mesh_nearest");
    for (name, alg) in TRIANGLE_NAMES {
        let m = Mesh::new(data.clone(), alg);
        run(&mut g, name, &rays, |r| m.intersect(r, f64::INFINITY).is_some());
    }
    g.finish();
    let mut g = group(c, "mesh_any_hit");
    for (name, alg) in TRIANGLE_NAMES {
        let m = Mesh::new(data.clone(), alg);
        run(&mut g, name, &rays, |r| m.occluded(r, seg));
    }
    g.finish();
    let mut g = c.benchmark_group("bvh_build");
    g.sample_size(10);
    g.throughput(Throughput::Elements(tris.len() as u64));
    g.bench_function("mesh_20k", |b| {
        b.iter(|| MeshData::new(black_box(pos.clone()), None, None, tris.clone()).expect("a valid mesh"))
    });
    g.finish();
}

fn whole_render(c: &mut Criterion) {
    let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/whitted1980.toml"));
    let (w, h) = (64, 48);
    let mut g = c.benchmark_group("render");
    g.sample_size(10);
    g.throughput(Throughput::Elements(w as u64 * h as u64));
    for (name, mode) in [("spectral", RenderMode::Spectral), ("rgb", RenderMode::Rgb)] {
        let mut scene = prism::loader::load(path).expect("scenes/whitted1980.toml loads");
        scene.settings.width = w;
        scene.settings.height = h;
        scene.settings.spp = 1;
        scene.settings.mode = mode;
        // One thread: steadier timings on a shared machine, and per-ray cost is the point.
        let opts = RenderOptions { threads: Some(1), progress: false, single_rays: false, ..Default::default() };
        g.bench_function(name, |b| b.iter(|| render(black_box(&scene), &opts).stats));
    }
    g.finish();
}

/// A sample's wavelength packet: eight lanes drawn in place, stratified by the visible
/// density (the default) with their colour-matching functions, as the render loop draws
/// one per sample; one element is one draw. By `perf`, the draw is a tenth of a spectral
/// render of whitted1980.
fn wavelength_draw(c: &mut Criterion) {
    use prism::spectrum::{LambdaPdf, Placement, SampledWavelengths, WavelengthSampling};
    const DRAWS: usize = 4096;
    let s = WavelengthSampling { placement: Placement::Stratified, pdf: LambdaPdf::Visible };
    let mut rng = Rng(SEED);
    let us: Vec<f64> = (0..DRAWS).map(|_| rng.next()).collect();
    let mut g = c.benchmark_group("spectrum");
    g.throughput(Throughput::Elements(DRAWS as u64));
    let mut wl = SampledWavelengths::<8>::sample(8, 0.5, s);
    let mut cmf = [[0.0; 4]; 8];
    g.bench_function("draw8_visible", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for &u in &us {
                wl.resample_with_cmf(8, black_box(u), s, &mut cmf);
                sum += wl.imp[3] + cmf[5][1];
            }
            sum
        })
    });
    g.finish();
}

criterion_group! {
    name = kernels;
    // No plots: criterion's plotters backend panics on machines without fonts
    // (`FontUnavailable`), and the numbers are what a table needs.
    config = Criterion::default().sample_size(20).without_plots();
    targets = sphere, triangle, aabox, plane, polyhedron, polygon, torus, implicit, quadrics, superquadrics, mesh, wavelength_draw, whole_render
}
criterion_main!(kernels);
