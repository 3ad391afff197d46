//! Rays per second of prism's mesh BVH (binned-SAH BVH + watertight triangle test, the
//! kernel a render uses) on a ~1 M-triangle UV sphere, with the same mesh and the same rays
//! the Embree peer program `benches/peers/embree_rays.c` reads (`--dump FILE` writes them).
//!
//! The workload copies `shared/peers/embree/embree_bench.c`: a unit UV sphere of NPHI × NPHI/2
//! segments (998,000 triangles for NPHI = 1000) and four ray sets, every number rounded to
//! f32 once and used as exactly that value by both sides (prism then computes in f64):
//! - `primary`: a 640×480 pinhole camera at (0, 0, 2.2) looking down −z, 40° vertical field
//!   of view, in 8×8 pixel tiles (coherent; 94% hit);
//! - `incoh_in`: 1 M rays from uniform points in the ball r < 0.9 in uniform directions
//!   (incoherent, every ray hits: the glass case);
//! - `incoh_box`: 1 M rays from uniform points in the cube [−2, 2]³ (incoherent, mixed);
//! - `occl_in`: the `incoh_in` rays as any-hit (shadow) queries.
//!
//! The peer's sphere leaves out the valid triangle of every north-cap quad and keeps the
//! degenerate one (a hole at the pole); here each cap keeps its valid triangle.
//!
//! ```text
//! cargo bench --bench bvh_rays -- [--nphi 1000] [--reps 3] [--threads 1,2] [--dump rays.bin]
//!                                   [--sets primary,incoh_in,incoh_box,occl_in]
//! ```
//! Output: one line per (threads, set) with the median Mrays/s of `reps` runs after a
//! warm-up, and the hit count and Σt as a check that both programs see the same hits.

use prism::math::{Ray, Vec3};
use prism::shapes::{Mesh, MeshData, TriangleAlgorithm};
use rayon::prelude::*;
use std::io::Write;
use std::sync::Arc;
use std::time::Instant;

const W: usize = 640;
const H: usize = 480;
const NRAYS: usize = 1 << 20;
/// Rays handed to a worker at a time (one 8×8 tile of primary rays).
const CHUNK: usize = 64;

mod common;
/// splitmix64 → [0, 1), the peer program's generator.
use common::Rng;

impl Rng {
    fn dir(&mut self) -> [f32; 3] {
        let z = 2.0 * self.next() - 1.0;
        let p = 2.0 * std::f64::consts::PI * self.next();
        let r = (1.0 - z * z).max(0.0).sqrt();
        [(r * p.cos()) as f32, (r * p.sin()) as f32, z as f32]
    }
}

type R32 = ([f32; 3], [f32; 3]);

struct Workload {
    verts: Vec<[f32; 3]>,
    tris: Vec<[u32; 3]>,
    primary: Vec<R32>,
    incoh_in: Vec<R32>,
    incoh_box: Vec<R32>,
}

fn workload(nphi: usize) -> Workload {
    let nth = nphi / 2;
    let mut verts = Vec::with_capacity((nphi + 1) * (nth + 1));
    for i in 0..=nth {
        for j in 0..=nphi {
            let t = std::f64::consts::PI * i as f64 / nth as f64;
            let p = 2.0 * std::f64::consts::PI * j as f64 / nphi as f64;
            verts.push([(t.sin() * p.cos()) as f32, t.cos() as f32, (-t.sin() * p.sin()) as f32]);
        }
    }
    let mut tris = Vec::with_capacity(2 * nphi * nth);
    for i in 0..nth {
        for j in 0..nphi {
            let a = (i * (nphi + 1) + j) as u32;
            let b = ((i + 1) * (nphi + 1) + j) as u32;
            let (c, d) = (b + 1, a + 1);
            if i != nth - 1 {
                tris.push([a, b, c]); // (a, b, c) collapses at the south pole
            }
            if i != 0 {
                tris.push([a, c, d]); // (a, c, d) collapses at the north pole
            }
        }
    }
    let th = (40f64.to_radians() / 2.0).tan() as f32;
    let asp = W as f32 / H as f32;
    let mut primary = Vec::with_capacity(W * H);
    for tile in 0..(W / 8) * (H / 8) {
        let (tx, ty) = (tile % (W / 8), tile / (W / 8));
        for j in 0..8 {
            for i in 0..8 {
                let (x, y) = (tx * 8 + i, ty * 8 + j);
                let sx = (2.0 * (x as f32 + 0.5) / W as f32 - 1.0) * th * asp;
                let sy = (1.0 - 2.0 * (y as f32 + 0.5) / H as f32) * th;
                let n = (sx * sx + sy * sy + 1.0).sqrt();
                primary.push(([0.0, 0.0, 2.2], [sx / n, sy / n, -1.0 / n]));
            }
        }
    }
    let mut rng = Rng(0x853c_49e6_748f_ea9b);
    let (mut incoh_in, mut incoh_box) = (Vec::with_capacity(NRAYS), Vec::with_capacity(NRAYS));
    for _ in 0..NRAYS {
        let p = loop {
            let p = [2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0];
            if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0 {
                break p;
            }
        };
        incoh_in.push((p.map(|c| (0.9 * c) as f32), rng.dir()));
        let o = [0; 3].map(|_| (4.0 * rng.next() - 2.0) as f32);
        incoh_box.push((o, rng.dir()));
    }
    Workload { verts, tris, primary, incoh_in, incoh_box }
}

/// The file `embree_rays.c` reads, little-endian: u32 nv, nt, n_primary, n_incoherent;
/// nv × 3 f32 vertices; nt × 3 u32 indices; then the primary, incoh_in and incoh_box rays
/// as 6 f32 each (origin, direction).
fn dump(w: &Workload, path: &str) -> std::io::Result<()> {
    let mut b: Vec<u8> = Vec::new();
    for n in [w.verts.len(), w.tris.len(), w.primary.len(), w.incoh_in.len()] {
        b.extend((n as u32).to_le_bytes());
    }
    w.verts.iter().flatten().for_each(|x| b.extend(x.to_le_bytes()));
    w.tris.iter().flatten().for_each(|x| b.extend(x.to_le_bytes()));
    for set in [&w.primary, &w.incoh_in, &w.incoh_box] {
        for (o, d) in set.iter() {
            o.iter().chain(d).for_each(|x| b.extend(x.to_le_bytes()));
        }
    }
    let tmp = format!("{path}.tmp");
    std::fs::File::create(&tmp)?.write_all(&b)?;
    std::fs::rename(tmp, path)
}

fn rays(set: &[R32]) -> Vec<Ray> {
    let v = |a: [f32; 3]| Vec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    set.iter().map(|&(o, d)| Ray::new(v(o), v(d))).collect()
}

/// One pass over `rays`: (seconds, hits, Σt over hits).
fn pass(mesh: &Mesh, rays: &[Ray], occluded: bool) -> (f64, u64, f64) {
    let t0 = Instant::now();
    let (hits, tsum) = rays
        .par_chunks(CHUNK)
        .with_max_len(1)
        .map(|c| {
            let mut n = 0u64;
            let mut s = 0.0f64;
            for r in c {
                if occluded {
                    n += mesh.occluded(r, f64::INFINITY) as u64;
                } else if let Some(h) = mesh.intersect(r, f64::INFINITY) {
                    n += 1;
                    s += h.t;
                }
            }
            (n, s)
        })
        .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    (t0.elapsed().as_secs_f64(), hits, tsum)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let get = |name: &str| args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned();
    let nphi: usize = get("--nphi").map_or(1000, |s| s.parse().expect("--nphi: an integer"));
    let reps: usize = get("--reps").map_or(3, |s| s.parse().expect("--reps: an integer"));
    if reps == 0 {
        eprintln!("bvh_rays: --reps must be at least 1 (the timed passes after the warm-up)");
        std::process::exit(2);
    }
    // Which ray sets to run (all by default), e.g. `--sets primary` under a profiler.
    let only: Option<Vec<String>> = get("--sets").map(|s| s.split(',').map(str::to_owned).collect());
    let threads: Vec<usize> = get("--threads")
        .unwrap_or_else(|| "1,2".into())
        .split(',')
        .map(|s| s.parse().expect("--threads: a list like 1,2"))
        .collect();
    let w = workload(nphi);
    if let Some(path) = get("--dump") {
        dump(&w, &path).unwrap_or_else(|e| panic!("--dump {path}: {e}"));
    }
    let positions = w.verts.iter().map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64)).collect();
    let tb = Instant::now();
    let data = MeshData::new(positions, None, None, w.tris.clone()).expect("valid mesh");
    let tb = tb.elapsed().as_secs_f64();
    println!(
        "prism: sphere {nphi} x {}, {} triangles, {} vertices; mesh + BVH build (rayon, all threads): {tb:.3} s, {} eight-wide nodes",
        nphi / 2,
        data.triangle_count(),
        data.positions().len(),
        data.bvh().node_count()
    );
    let mesh = Mesh::new(Arc::new(data), TriangleAlgorithm::Watertight);
    let sets = [
        ("primary", rays(&w.primary), false),
        ("incoh_in", rays(&w.incoh_in), false),
        ("incoh_box", rays(&w.incoh_box), false),
        ("occl_in", rays(&w.incoh_in), true),
    ];
    for &nt in &threads {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(nt).build().expect("thread pool");
        for (name, rs, occ) in &sets {
            if only.as_ref().is_some_and(|o| !o.iter().any(|n| n == name)) {
                continue;
            }
            let mut v = Vec::new();
            let mut check = (0, 0.0);
            for rep in 0..=reps {
                let (dt, hits, tsum) = pool.install(|| pass(&mesh, rs, *occ));
                check = (hits, tsum);
                if rep > 0 {
                    v.push(rs.len() as f64 / dt / 1e6);
                }
            }
            v.sort_by(f64::total_cmp);
            println!(
                "threads={nt} {name:<10} median {:8.3} Mrays/s (min {:.3} max {:.3}; hits {} of {}, sum t {:.6e})",
                v[v.len() / 2],
                v[0],
                v[v.len() - 1],
                check.0,
                rs.len(),
                check.1
            );
        }
    }
}
