//! Triangle mesh: shared vertex data (positions, optional per-vertex normals and uv, index
//! triples) with its own BVH, intersected by the triangle test the mesh selects.
//!
//! Triangle i is (`p[a]`, `p[b]`, `p[c]`) for indices `[a, b, c]`, counter-clockwise
//! around its geometric normal n = (`p[b]` − `p[a]`) × (`p[c]` − `p[a]`) / |…|, as Wavefront
//! OBJ files wind them. A hit carries `prim = i` and `uv` = the barycentrics (u, v) of
//! `p[b]` and `p[c]`. When
//! the file has normals and `smooth` is on, the shading normal is their barycentric
//! interpolation (Phong 1975, "Illumination for computer generated pictures"), renormalised
//! and turned to the side of n; otherwise shading is flat. Texture uv are interpolated from
//! the file's when present, else they are the barycentrics.
//!
//! The data is `Arc`-shared: a `Mesh` is (data, algorithm, smooth), a `MeshTriangle` is
//! (data, index, algorithm, smooth) for scenes that put single triangles in their top-level
//! BVH. Degenerate triangles are flagged on construction and never tested (they have no
//! plane). A mesh is *closed* when, after welding bit-identical positions, every directed
//! edge appears once and its reverse once: the watertight default then lets no ray slip
//! between two triangles (see `triangle`).
//!
//! OBJ files are read with `tobj` (`MeshData::load_obj`, in `obj.rs`: faces triangulated
//! as fans, one index per vertex, all objects merged; materials are left to the scene).
//!
//! ```toml
//! [[object]]
//! shape = "mesh"
//! file = "bunny.obj"         # Wavefront OBJ, relative to the scene file
//! algorithm = "watertight"   # or "moller_trumbore", "badouel", "segura_feito"
//! smooth = true              # interpolate the file's vertex normals when it has them
//! ```

use rayon::prelude::*;
use std::fmt;
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::triangle::{intersect_with, is_degenerate, occluded_with, watertight, ShearedRay};
use super::{Hit, LocalSurface, TriangleAlgorithm};
use crate::accel::bvh::prefetch;
use crate::accel::{all_indices, map_indices, Aabb, Bvh, PARALLEL_SETUP_MIN};
use crate::math::fp::MIN_VECTOR_LENGTH;
use crate::math::{Ray, Vec3};

/// The shared geometry of a mesh, validated, with its BVH.
#[derive(Clone)]
pub struct MeshData {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<[f64; 2]>>,
    indices: Vec<[u32; 3]>,
    degenerate: Vec<bool>,
    bounds: Aabb,
    closed: bool,
    bvh: Bvh,
    /// Wall time of the BVH build (a measurement, not part of the geometry).
    build_time: Duration,
    /// The vertices of the BVH's triangles in its leaf order (`Bvh::prim_order`), so a
    /// leaf's triangles are read from one contiguous run instead of through two indices
    /// (the walk is bound by memory latency on large meshes).
    leaf_vertices: LeafVertices,
}

/// A mesh's leaf-order triangle vertices, in f32 when every position coordinate is an f32
/// exactly (meshes from f32 formats such as glTF, or rounded to f32 on purpose): half the
/// bytes a walk fetches, and widened back to the very same f64 values, so the tests and
/// their answers are unchanged. Otherwise f64.
#[derive(Clone)]
enum LeafVertices {
    F64(Vec<[Vec3; 3]>),
    F32(Vec<[[f32; 3]; 3]>),
}

impl LeafVertices {
    fn new(tris: impl Iterator<Item = [Vec3; 3]>, exact_f32: bool) -> Self {
        if exact_f32 {
            LeafVertices::F32(tris.map(|t| t.map(|v| [v.x as f32, v.y as f32, v.z as f32])).collect())
        } else {
            LeafVertices::F64(tris.collect())
        }
    }

    fn heap_bytes(&self) -> usize {
        match self {
            LeafVertices::F64(v) => v.capacity() * std::mem::size_of::<[Vec3; 3]>(),
            LeafVertices::F32(v) => v.capacity() * std::mem::size_of::<[[f32; 3]; 3]>(),
        }
    }
}

/// Whether `x` is an f32 exactly (so storing it as one loses nothing).
fn is_f32(x: f64) -> bool {
    x as f32 as f64 == x
}

/// The triangle at leaf slot `s` of `v`, in f64.
#[inline(always)]
fn widen(v: &[[f32; 3]; 3]) -> [Vec3; 3] {
    v.map(|p| Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
}

impl PartialEq for MeshData {
    /// The same geometry and hierarchy (the build time is ignored; the leaf-order
    /// vertices follow from the rest).
    fn eq(&self, o: &Self) -> bool {
        self.positions == o.positions
            && self.normals == o.normals
            && self.uvs == o.uvs
            && self.indices == o.indices
            && self.degenerate == o.degenerate
            && self.bounds == o.bounds
            && self.closed == o.closed
            && self.bvh == o.bvh
    }
}

impl fmt::Debug for MeshData {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("MeshData")
            .field("vertices", &self.positions.len())
            .field("triangles", &self.indices.len())
            .field("normals", &self.normals.is_some())
            .field("uvs", &self.uvs.is_some())
            .field("closed", &self.closed)
            .finish()
    }
}

impl MeshData {
    /// Validated mesh data: indices in range, attribute arrays as long as `positions`,
    /// everything finite, at least one triangle. Builds the BVH.
    pub fn new(
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        uvs: Option<Vec<[f64; 2]>>,
        indices: Vec<[u32; 3]>,
    ) -> Result<Self, String> {
        Self::build(positions, normals, uvs, indices, None)
    }

    /// As `new`, with the closedness given when the caller knows it (`Some`), which skips
    /// the edge count (hash maps as large as the mesh: see `flatten`).
    pub(crate) fn build(
        positions: Vec<Vec3>,
        normals: Option<Vec<Vec3>>,
        uvs: Option<Vec<[f64; 2]>>,
        indices: Vec<[u32; 3]>,
        closed: Option<bool>,
    ) -> Result<Self, String> {
        let nv = positions.len();
        if indices.is_empty() {
            return Err("mesh has no triangles".into());
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(format!("mesh vertex {i} is not finite"));
        }
        if let Some(n) = &normals {
            if n.len() != nv {
                return Err(format!("mesh has {} normals for {nv} vertices", n.len()));
            }
            if let Some(i) = n.iter().position(|v| !v.is_finite()) {
                return Err(format!("mesh normal {i} is not finite"));
            }
        }
        if let Some(uv) = &uvs {
            if uv.len() != nv {
                return Err(format!("mesh has {} uv pairs for {nv} vertices", uv.len()));
            }
        }
        if let Some((t, tri)) = indices.iter().enumerate().find(|(_, t)| t.iter().any(|&i| i as usize >= nv)) {
            return Err(format!("mesh triangle {t} has index {tri:?} out of range (vertices: {nv})"));
        }
        let tri = |t: &[u32; 3]| t.map(|i| positions[i as usize]);
        let degenerate: Vec<bool> = map_indices(indices.len(), |i| is_degenerate(&tri(&indices[i])));
        let boxes: Vec<Aabb> = map_indices(indices.len(), |i| {
            let [a, b, c] = tri(&indices[i]);
            if degenerate[i] {
                Aabb::EMPTY // left out of the BVH
            } else {
                Aabb::new(a, b).grow(c)
            }
        });
        let bounds = boxes.iter().fold(Aabb::EMPTY, |acc, b| acc.union(b));
        let closed = closed.unwrap_or_else(|| is_closed(&positions, &indices));
        let start = Instant::now();
        let bvh = Bvh::build(&boxes);
        let build_time = start.elapsed();
        drop(boxes);
        let exact_f32 = positions.iter().all(|p| is_f32(p.x) && is_f32(p.y) && is_f32(p.z));
        let leaf_vertices = LeafVertices::new(bvh.prim_order().iter().map(|&i| tri(&indices[i as usize])), exact_f32);
        Ok(MeshData { bvh, positions, normals, uvs, indices, degenerate, bounds, closed, build_time, leaf_vertices })
    }

    /// Wall time of the BVH build.
    pub fn build_time(&self) -> Duration {
        self.build_time
    }

    /// Bytes of vertex and triangle data on the heap (by capacity), without the BVH.
    pub fn geometry_bytes(&self) -> usize {
        use std::mem::size_of;
        self.positions.capacity() * size_of::<Vec3>()
            + self.normals.as_ref().map_or(0, |n| n.capacity() * size_of::<Vec3>())
            + self.uvs.as_ref().map_or(0, |t| t.capacity() * size_of::<[f64; 2]>())
            + self.indices.capacity() * size_of::<[u32; 3]>()
            + self.leaf_vertices.heap_bytes()
            + self.degenerate.capacity()
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Per-vertex normals, if the mesh has them.
    pub fn normals(&self) -> Option<&[Vec3]> {
        self.normals.as_deref()
    }

    /// Per-vertex texture coordinates, if the mesh has them.
    pub fn uvs(&self) -> Option<&[[f64; 2]]> {
        self.uvs.as_deref()
    }

    /// Index triples, one per triangle.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The three vertices of triangle `i`.
    #[inline]
    pub fn vertices(&self, i: u32) -> [Vec3; 3] {
        self.indices[i as usize].map(|k| self.positions[k as usize])
    }

    /// Whether triangle `i` has zero area (it is never hit).
    pub fn is_degenerate(&self, i: u32) -> bool {
        self.degenerate[i as usize]
    }

    /// Whether every edge is shared by exactly two consistently wound triangles.
    pub fn is_closed(&self) -> bool {
        self.closed
    }

    /// Bounds of the non-degenerate triangles.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The BVH over the triangles.
    pub fn bvh(&self) -> &Bvh {
        &self.bvh
    }

    /// Triangle `i` hit by `alg`, with `prim = i`; degenerate triangles never hit.
    #[inline]
    fn intersect_one(&self, alg: TriangleAlgorithm, i: u32, ray: &Ray, sr: &ShearedRay, t_max: f64) -> Option<Hit> {
        if self.degenerate[i as usize] {
            return None;
        }
        intersect_with(alg, ray, sr, &self.vertices(i), t_max).map(|(t, uv)| Hit { t, uv, prim: i })
    }

    /// The surface of triangle `hit.prim` at barycentrics `hit.uv`.
    pub fn surface(&self, hit: &Hit, smooth: bool) -> LocalSurface {
        let idx = self.indices[hit.prim as usize];
        let [u, v] = hit.uv;
        let w = 1.0 - u - v;
        let [a, b, c] = idx.map(|k| self.positions[k as usize]);
        let p = a * w + b * u + c * v;
        let n = (b - a).cross(c - a).normalize();
        let shading_n = match (&self.normals, smooth) {
            (Some(ns), true) => {
                let [na, nb, nc] = idx.map(|k| ns[k as usize]);
                let s = na * w + nb * u + nc * v;
                let len = s.length();
                if len > MIN_VECTOR_LENGTH {
                    let s = s / len;
                    if s.dot(n) < 0.0 {
                        -s
                    } else {
                        s
                    }
                } else {
                    n
                }
            }
            _ => n,
        };
        let uv = match &self.uvs {
            Some(t) => {
                let [ta, tb, tc] = idx.map(|k| t[k as usize]);
                [ta[0] * w + tb[0] * u + tc[0] * v, ta[1] * w + tb[1] * u + tc[1] * v]
            }
            None => hit.uv,
        };
        LocalSurface { p, n, shading_n, uv, p_err: 0.0 }
    }
}

/// Closedness after welding bit-identical positions: each directed edge once, its reverse
/// once (an oriented 2-manifold without boundary).
///
/// Without hashing: the positions sorted by their bits (in parallel) give the weld's
/// labels; a counting sort by first point lists each point's successors, and each short
/// list, sorted, shows a repeated edge as equal neighbours and holds the points whose
/// lists must hold this one. For a closed 1 M-triangle sphere like the Embree benchmark's
/// this takes 0.07–0.08 s on 2 threads, against 0.23 s for sorting all 3 M directed edges
/// as `a << 32 | b` and binary-searching each one's reverse (and 2.1 s for the whole
/// set-up with the two SipHash `HashMap`s before that).
fn is_closed(positions: &[Vec3], indices: &[[u32; 3]]) -> bool {
    let key = |i: u32| positions[i as usize].to_array().map(f64::to_bits);
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    // A parallel sort when large: the labels depend only on which keys are equal.
    if order.len() >= PARALLEL_SETUP_MIN {
        order.par_sort_unstable_by_key(|&i| key(i));
    } else {
        order.sort_unstable_by_key(|&i| key(i));
    }
    let mut ids = vec![0u32; positions.len()];
    let mut label = 0u32;
    for (k, &i) in order.iter().enumerate() {
        if k > 0 && key(i) != key(order[k - 1]) {
            label += 1;
        }
        ids[i as usize] = label;
    }
    // The directed edges (a, b), a ≠ b, grouped by a (a counting sort: the list of each
    // point's successors, then each list sorted; points meet few edges).
    let points = label as usize + 1;
    let edge = |t: &[u32; 3], k: usize| (ids[t[k] as usize], ids[t[(k + 1) % 3] as usize]);
    let mut start = vec![0usize; points + 1];
    for t in indices {
        for k in 0..3 {
            let (a, b) = edge(t, k);
            if a != b {
                start[a as usize + 1] += 1;
            }
        }
    }
    for p in 0..points {
        start[p + 1] += start[p];
    }
    let total = start[points];
    if total == 0 {
        return false;
    }
    let mut next = start.clone();
    let mut succ = vec![0u32; total];
    for t in indices {
        for k in 0..3 {
            let (a, b) = edge(t, k);
            if a != b {
                succ[next[a as usize]] = b;
                next[a as usize] += 1;
            }
        }
    }
    let list = |a: u32| start[a as usize]..start[a as usize + 1];
    for a in 0..points as u32 {
        succ[list(a)].sort_unstable();
    }
    // Closed: no edge twice, and each one's reverse present.
    all_indices(points, |a| {
        let s = &succ[list(a as u32)];
        s.windows(2).all(|w| w[0] != w[1]) && s.iter().all(|&b| succ[list(b)].binary_search(&(a as u32)).is_ok())
    })
}

/// A triangle mesh shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    data: Arc<MeshData>,
    /// Triangle test.
    pub algorithm: TriangleAlgorithm,
    /// Interpolate vertex normals (when the data has them).
    pub smooth: bool,
}

impl Mesh {
    /// A mesh over shared data, smooth when the data has normals.
    pub fn new(data: Arc<MeshData>, algorithm: TriangleAlgorithm) -> Self {
        Mesh { data, algorithm, smooth: true }
    }

    /// The shared data.
    pub fn data(&self) -> &Arc<MeshData> {
        &self.data
    }

    /// Nearest hit: `prim` is the triangle, `uv` its barycentrics.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        // The default test gets walks of its own with the test inlined (no dispatch per
        // triangle); the others share them.
        use LeafVertices::{F32, F64};
        match (self.algorithm, &self.data.leaf_vertices) {
            (TriangleAlgorithm::Watertight, F64(v)) => {
                self.nearest_by(ray, t_max, v, |s| &v[s], |_, sr, t, tm| watertight(sr, t, tm))
            }
            (TriangleAlgorithm::Watertight, F32(v)) => {
                self.nearest_by(ray, t_max, v, |s| widen(&v[s]), |_, sr, t, tm| watertight(sr, t, tm))
            }
            (alg, F64(v)) => {
                self.nearest_by(ray, t_max, v, |s| &v[s], |ray, sr, t, tm| intersect_with(alg, ray, sr, t, tm))
            }
            (alg, F32(v)) => {
                self.nearest_by(ray, t_max, v, |s| widen(&v[s]), |ray, sr, t, tm| intersect_with(alg, ray, sr, t, tm))
            }
        }
    }

    /// The nearest hit by `test` over the leaf-order triangles `verts` (slot `s` is
    /// `get(s)`).
    #[inline(always)]
    fn nearest_by<V, T: std::borrow::Borrow<[Vec3; 3]>>(
        &self,
        ray: &Ray,
        t_max: f64,
        verts: &[V],
        get: impl Fn(usize) -> T,
        test: impl Fn(&Ray, &ShearedRay, &[Vec3; 3], f64) -> Option<(f64, [f64; 2])>,
    ) -> Option<Hit> {
        // The shear is set up at the first leaf: a ray that misses every box never pays it.
        let mut sr = None;
        let bvh = &self.data.bvh;
        let order = bvh.prim_order();
        // Degenerate triangles are not in the BVH.
        bvh.traverse_nearest_slots_fetching(
            ray,
            t_max,
            |s, n| prefetch(&verts[s..s + n]),
            |s, tm| {
                let sr = sr.get_or_insert_with(|| ShearedRay::new(ray));
                test(ray, sr, get(s).borrow(), tm).map(|(t, uv)| Hit { t, uv, prim: order[s] })
            },
        )
        .map(|(_, h)| h)
    }

    /// Any hit (shadow feelers), stopping at the first triangle found.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        use LeafVertices::{F32, F64};
        match (self.algorithm, &self.data.leaf_vertices) {
            (TriangleAlgorithm::Watertight, F64(v)) => {
                self.any_by(ray, t_max, v, |s| &v[s], |_, sr, t, tm| watertight(sr, t, tm).is_some())
            }
            (TriangleAlgorithm::Watertight, F32(v)) => {
                self.any_by(ray, t_max, v, |s| widen(&v[s]), |_, sr, t, tm| watertight(sr, t, tm).is_some())
            }
            (alg, F64(v)) => self.any_by(ray, t_max, v, |s| &v[s], |ray, sr, t, tm| occluded_with(alg, ray, sr, t, tm)),
            (alg, F32(v)) => {
                self.any_by(ray, t_max, v, |s| widen(&v[s]), |ray, sr, t, tm| occluded_with(alg, ray, sr, t, tm))
            }
        }
    }

    /// Whether `test` finds any of the leaf-order triangles `verts` hit (slot `s` is
    /// `get(s)`).
    #[inline(always)]
    fn any_by<V, T: std::borrow::Borrow<[Vec3; 3]>>(
        &self,
        ray: &Ray,
        t_max: f64,
        verts: &[V],
        get: impl Fn(usize) -> T,
        test: impl Fn(&Ray, &ShearedRay, &[Vec3; 3], f64) -> bool,
    ) -> bool {
        let mut sr = None;
        self.data.bvh.traverse_any_slots_fetching(
            ray,
            t_max,
            |s, n| prefetch(&verts[s..s + n]),
            |s, tm| test(ray, sr.get_or_insert_with(|| ShearedRay::new(ray)), get(s).borrow(), tm),
        )
    }

    /// Surface record of a hit.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &Hit) -> LocalSurface {
        self.data.surface(hit, self.smooth)
    }

    /// Bounds of the triangles.
    pub fn bounds(&self) -> Aabb {
        self.data.bounds
    }

    /// The triangles of this mesh as separate shapes, for a scene's flat BVH (degenerate
    /// ones left out).
    pub fn triangles(&self) -> impl Iterator<Item = MeshTriangle> + '_ {
        (0..self.data.indices.len() as u32).filter(|&i| !self.data.degenerate[i as usize]).map(|index| MeshTriangle {
            mesh: self.data.clone(),
            index,
            algorithm: self.algorithm,
            smooth: self.smooth,
        })
    }
}

/// One triangle of a shared mesh: (mesh, index).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshTriangle {
    /// The mesh.
    pub mesh: Arc<MeshData>,
    /// Triangle index.
    pub index: u32,
    /// Triangle test.
    pub algorithm: TriangleAlgorithm,
    /// Interpolate vertex normals (when the data has them).
    pub smooth: bool,
}

impl MeshTriangle {
    /// Nearest hit (`prim` is the triangle index).
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        let sr = ShearedRay::new(ray);
        self.mesh.intersect_one(self.algorithm, self.index, ray, &sr, t_max)
    }

    /// Any hit.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        let sr = ShearedRay::new(ray);
        !self.mesh.is_degenerate(self.index)
            && occluded_with(self.algorithm, ray, &sr, &self.mesh.vertices(self.index), t_max)
    }

    /// Surface record.
    #[inline]
    pub fn surface(&self, _ray: &Ray, hit: &Hit) -> LocalSurface {
        self.mesh.surface(hit, self.smooth)
    }

    /// Bounds.
    pub fn bounds(&self) -> Aabb {
        let [a, b, c] = self.mesh.vertices(self.index);
        Aabb::new(a, b).grow(c)
    }
}

#[cfg(test)]
mod watertight;

#[cfg(test)]
mod tests {
    use super::watertight::icosphere;
    use super::*;
    use crate::shapes::testing::{random_rays_stay_in_bounds, Rng};
    use crate::shapes::Shape;

    const INF: f64 = f64::INFINITY;

    /// `n` separate random triangles in [−5, 5]³ (each with its own three vertices), of
    /// size up to about 0.55, and 3.05 for every `big_every`-th one (0: none).
    fn triangle_soup(rng: &mut Rng, n: u32, big_every: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = Vec::new();
        let mut tris = Vec::new();
        for i in 0..n {
            let c = Vec3::new(rng.next(), rng.next(), rng.next()) * 10.0 - Vec3::splat(5.0);
            let big = big_every > 0 && i % big_every == 0;
            let s = 0.05 + rng.next() * (if big { 3.0 } else { 0.5 });
            p.extend([c + rng.dir() * s, c + rng.dir() * s, c + rng.dir() * s]);
            tris.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        (p, tris)
    }

    #[test]
    fn bvh_matches_brute_force_on_a_triangle_soup() {
        let mut rng = Rng(99);
        let (p, tris) = triangle_soup(&mut rng, 2000, 50);
        let data = Arc::new(MeshData::new(p, None, None, tris).unwrap());
        for alg in TriangleAlgorithm::ALL {
            let mesh = Mesh::new(data.clone(), alg);
            let rays = if alg == TriangleAlgorithm::default() { 10_000 } else { 2_500 };
            for _ in 0..rays {
                let ray = Ray::new(rng.dir() * 8.0 * rng.next(), rng.dir());
                let t_max = if rng.next() < 0.8 { INF } else { 6.0 * rng.next() };
                let sr = ShearedRay::new(&ray);
                let mut brute: Option<Hit> = None;
                for i in 0..data.triangle_count() as u32 {
                    let tm = brute.map_or(t_max, |h| h.t);
                    if let Some(h) = data.intersect_one(alg, i, &ray, &sr, tm) {
                        brute = Some(h);
                    }
                }
                assert_eq!(mesh.intersect(&ray, t_max), brute, "{alg:?}");
                assert_eq!(mesh.occluded(&ray, t_max), brute.is_some(), "{alg:?}");
            }
        }
    }

    #[test]
    fn f32_exact_positions_are_stored_compact_with_the_same_answers() {
        // The soup's positions rounded to f32: the leaf vertices go to f32 storage, half
        // the bytes, and every nearest and any hit is the one the f64 copy gives, bit for
        // bit (widening an f32 is exact).
        let mut rng = Rng(5);
        let (p, tris) = triangle_soup(&mut rng, 3000, 0);
        let p32: Vec<Vec3> = p.iter().map(|v| v.as_vec3().as_dvec3()).collect();
        let exact = MeshData::new(p32.clone(), None, None, tris.clone()).unwrap();
        assert!(matches!(exact.leaf_vertices, LeafVertices::F32(_)));
        assert!(matches!(MeshData::new(p, None, None, tris).unwrap().leaf_vertices, LeafVertices::F64(_)));
        let mut wide = exact.clone();
        let order = wide.bvh.prim_order().to_vec();
        wide.leaf_vertices =
            LeafVertices::F64(order.iter().map(|&i| wide.indices[i as usize].map(|k| p32[k as usize])).collect());
        assert_eq!(2 * exact.leaf_vertices.heap_bytes(), wide.leaf_vertices.heap_bytes());
        let (exact, wide) = (Arc::new(exact), Arc::new(wide));
        let mut hits = 0;
        for alg in TriangleAlgorithm::ALL {
            let (a, b) = (Mesh::new(exact.clone(), alg), Mesh::new(wide.clone(), alg));
            for _ in 0..5000 {
                let ray = Ray::new(rng.dir() * 8.0 * rng.next(), rng.dir());
                let t_max = if rng.next() < 0.8 { INF } else { 6.0 * rng.next() };
                let h = a.intersect(&ray, t_max);
                assert_eq!(h, b.intersect(&ray, t_max), "{alg:?}");
                assert_eq!(a.occluded(&ray, t_max), b.occluded(&ray, t_max), "{alg:?}");
                hits += h.is_some() as usize;
            }
        }
        assert!(hits > 2000, "{hits}");
    }

    #[test]
    fn icosphere_normals_random_rays_and_reintersection() {
        let data = Arc::new(icosphere(2));
        let mesh = Mesh::new(data.clone(), TriangleAlgorithm::default());
        let shape = Shape::Mesh(mesh.clone());
        assert!(shape.is_closed());
        assert!(random_rays_stay_in_bounds(&shape, 5, 3000) > 1000);
        let mut rng = Rng(8);
        for _ in 0..2000 {
            let o = rng.dir() * 3.0;
            let target = Vec3::new(rng.next(), rng.next(), rng.next()) * 0.5;
            let ray = Ray::new(o, (target - o) * 0.5);
            let h = mesh.intersect(&ray, INF).expect("aimed inside");
            let s = mesh.surface(&ray, &h);
            assert!((s.n.length() - 1.0).abs() < 1e-12 && s.n.dot(s.p) > 0.0, "outward");
            assert!((s.shading_n.length() - 1.0).abs() < 1e-12 && s.shading_n.dot(s.n) > 0.9);
            assert!((s.p - ray.at(h.t)).length() < 1e-12);
            // Smooth normal = the sphere's normal at the vertices, close in between.
            assert!((s.shading_n - s.p.normalize()).length() < 0.02);
            // Leaving from the hit point outwards misses; inwards it hits the far side.
            let out = crate::math::fp::offset_origin(s.p, s.n, s.n);
            assert!(mesh.intersect(&Ray::new(out, s.n), INF).is_none());
            let inw = crate::math::fp::offset_origin(s.p, s.n, -s.n);
            let far = mesh.intersect(&Ray::new(inw, -s.n), INF).unwrap();
            assert!(far.t > 1.0);
        }
        // Flat when asked, or when there are no normals.
        let flat = Mesh { smooth: false, ..mesh.clone() };
        let ray = Ray::new(Vec3::new(0.1, 0.2, 5.0), -Vec3::Z);
        let h = flat.intersect(&ray, INF).unwrap();
        let s = flat.surface(&ray, &h);
        assert_eq!(s.shading_n, s.n);
        // (mesh, index) triangles agree with the mesh.
        let tri = mesh.triangles().find(|t| t.index == h.prim).unwrap();
        assert_eq!(tri.intersect(&ray, INF), Some(h));
        assert!(tri.occluded(&ray, INF));
        assert_eq!(tri.surface(&ray, &h), mesh.surface(&ray, &h));
        assert!(std::mem::size_of::<Shape>() <= 96, "{}", std::mem::size_of::<Shape>());
    }

    #[test]
    fn validation_and_degenerate_triangles() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0];
        assert!(MeshData::new(p.clone(), None, None, vec![]).is_err());
        let e = MeshData::new(p.clone(), None, None, vec![[0, 1, 4]]).unwrap_err();
        assert!(e.contains("out of range"), "{e}");
        let e = MeshData::new(p.clone(), Some(vec![Vec3::Z]), None, vec![[0, 1, 2]]).unwrap_err();
        assert!(e.contains("normals"), "{e}");
        // A degenerate triangle (collinear) beside a good one: flagged, never hit.
        let d = MeshData::new(p, None, None, vec![[0, 1, 2], [0, 1, 3]]).unwrap();
        assert!(!d.is_degenerate(0) && d.is_degenerate(1) && !d.is_closed());
        let m = Mesh::new(Arc::new(d), TriangleAlgorithm::default());
        assert_eq!(m.triangles().count(), 1);
        let r = Ray::new(Vec3::new(1.5, 0.0, -1.0), Vec3::Z);
        assert!(m.intersect(&r, INF).is_none() && !m.occluded(&r, INF));
    }

    #[test]
    fn closedness_welds_equal_positions_and_wants_each_edge_once_each_way() {
        // A tetrahedron, faces wound outwards: every directed edge once, its reverse once.
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert!(is_closed(&p, &faces));
        // Open: one face missing.
        assert!(!is_closed(&p, &faces[..3]));
        // One face flipped: its edges run the same way as their neighbours'.
        let mut flipped = faces.clone();
        flipped[3] = [1, 3, 2];
        assert!(!is_closed(&p, &flipped));
        // A face twice: its edges twice.
        let mut twice = faces.clone();
        twice.push(faces[3]);
        assert!(!is_closed(&p, &twice));
        // Every face with vertices of its own, the same positions bit for bit: welded,
        // closed; with one position moved by one ulp, open.
        let mut own = Vec::new();
        let mut split = Vec::new();
        for f in &faces {
            let base = own.len() as u32;
            own.extend(f.iter().map(|&i| p[i as usize]));
            split.push([base, base + 1, base + 2]);
        }
        assert!(is_closed(&own, &split));
        own[0].x = f64::from_bits(own[0].x.to_bits() + 1);
        assert!(!is_closed(&own, &split));
        // No edges at all (every triangle collapsed onto one position): not closed.
        assert!(!is_closed(&[Vec3::ONE; 3], &[[0, 1, 2]]));
    }

    /// The definition itself, with a map: the welded directed edges, each counted; closed
    /// when there are some, each once, and each one's reverse once.
    fn closed_by_definition(p: &[Vec3], faces: &[[u32; 3]]) -> bool {
        use std::collections::HashMap;
        let weld = |i: u32| p[i as usize].to_array().map(f64::to_bits);
        let mut count: HashMap<_, u32> = HashMap::new();
        for f in faces {
            for k in 0..3 {
                let (a, b) = (weld(f[k]), weld(f[(k + 1) % 3]));
                if a != b {
                    *count.entry((a, b)).or_default() += 1;
                }
            }
        }
        !count.is_empty() && count.iter().all(|(&(a, b), &n)| n == 1 && count.get(&(b, a)) == Some(&1))
    }

    #[test]
    fn closedness_agrees_with_its_definition_on_random_meshes() {
        use crate::sampling::splitmix_f64;
        let mut s = 11u64;
        let mut closed = 0;
        // A tetrahedron or an octahedron, with faces dropped, flipped or repeated and
        // points duplicated (welded) at random.
        for case in 0..400 {
            let mut p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
            let mut faces: Vec<[u32; 3]> = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
            if case % 2 == 1 {
                // An octahedron: 6 points, 8 faces.
                p = vec![Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z];
                faces = vec![[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]];
            }
            let mut r = || splitmix_f64(&mut s);
            for f in faces.iter_mut() {
                for i in f.iter_mut() {
                    if r() < 0.2 {
                        p.push(p[*i as usize]); // a copy of the point: welded
                        *i = p.len() as u32 - 1;
                    }
                }
                if r() < 0.04 {
                    f.swap(0, 1);
                }
            }
            if r() < 0.1 {
                faces.remove((r() * faces.len() as f64) as usize);
            }
            if r() < 0.1 {
                faces.push(faces[0]);
            }
            let want = closed_by_definition(&p, &faces);
            closed += want as u32;
            assert_eq!(is_closed(&p, &faces), want, "case {case}: {faces:?}");
        }
        // Both answers occur often enough to mean something.
        assert!(closed > 100 && closed < 350, "{closed} of 400 closed");
    }
}
