//! Bounding volume hierarchy over any primitives given by their boxes: a binned-SAH binary
//! tree collapsed into eight-wide nodes, flat depth-first node array, iterative ordered
//! traversal with a fixed stack.
//!
//! Build (`build.rs`; Wald 2007, "On fast construction of SAH-based bounding volume
//! hierarchies"; pbrt-v4 §7.3): at each node the primitives' centroids are binned into
//! `SAH_BINS` bins along each axis; the split between bins that minimises
//! C = C_trav + C_isect · (A_L·N_L + A_R·N_R) / A is taken when it beats the leaf cost
//! C_isect · N (always when N > `MAX_LEAF_PRIMS`); C_trav/C_isect is 1 for a mesh's
//! triangles and `scene::SCENE_BVH_TRAVERSAL_COST` for a scene's objects. The binary tree
//! is then collapsed into nodes of up to `LANES` = 8 children (a node opens its largest
//! interior child until it has eight), as Embree's BVH8 and Wald et al. 2008 ("Getting
//! rid of packets") do. A node is 256 bytes: the eight child boxes in f32 as structure of
//! arrays (min x of all, then max x, …), rounded outwards from the f64 boxes, and per
//! child either a node index or a leaf's primitive range. Leaves stay in the binary
//! tree's depth-first order, so the primitives of a leaf are a contiguous run of
//! `prim_order()`.
//!
//! Traversal tests a node's eight child boxes at once (the lane loops compile to SSE
//! on x86_64), visits the hit children nearest first (the scene's any-hit walk in lane
//! order), and stacks the others with their entry distance; the nearest-hit walk drops a
//! stacked child whose entry lies beyond the nearest hit found meanwhile, and the any-hit
//! walk stops at the first hit. Node boxes are
//! padded by `fp::BVH_BOX_PAD_REL`, and the f32 slab test rounds the ray origin to the safe
//! side and scales its entry and exit by `fp::SLAB_F32_ENTRY_SCALE` and
//! `fp::SLAB_F32_EXIT_SCALE`, so a ray that touches a primitive's box is never culled by
//! rounding (the watertight triangle test relies on this). The primitive test is a closure,
//! so one BVH serves a mesh's triangles and a scene's instances alike. Primitives whose box
//! is not finite (planes) cannot be binned: they are kept aside and tested on every query.

mod build;
#[cfg(test)]
mod tests;

use std::mem::MaybeUninit;

use super::Aabb;
use crate::math::fp::{SLAB_F32_ENTRY_SCALE, SLAB_F32_EXIT_SCALE};
use crate::math::{Ray, Vec3};
use crate::shapes::Hit;

/// Number of centroid bins per axis in the SAH build.
pub const SAH_BINS: usize = 12;
/// Most primitives a leaf holds when the SAH prefers a leaf; larger sets are always split
/// (unless their centroids coincide or the depth limit is reached).
pub const MAX_LEAF_PRIMS: usize = 4;
/// Children per node: 8, tested as two groups of four f32 lanes (Embree's BVH8 on AVX
/// machines; a wider node halves the depth, and so the chain of dependent cache misses a
/// walk over a large tree waits on).
pub const LANES: usize = 8;
/// Depth limit of the binary tree: the build stops splitting at depth `STACK_SIZE - 1`, so
/// the wide tree is at most as deep and the traversal stack, which holds at most
/// `LANES − 1` pending children per level, never overflows.
pub const STACK_SIZE: usize = 64;

/// `LANES` child boxes and what they hold (256 bytes, four cache lines). Lane `l` is child
/// `l`; an
/// unused lane holds the empty box (+∞ lower, −∞ upper corner), which no ray enters.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(128))]
struct Node {
    /// `bounds[2a][l]` the lower, `bounds[2a + 1][l]` the upper bound of child `l` on axis
    /// `a`, each rounded outwards to f32.
    bounds: [[f32; LANES]; 6],
    /// Leaf child: first slot in `Bvh::prims`; interior child: its node index.
    child: [u32; LANES],
    /// Leaf child: number of primitives (> 0); interior child or unused lane: 0.
    count: [u32; LANES],
}

/// `x` rounded down to an f32 (the largest f32 ≤ x), by selects, without a branch: every
/// walk rounds its ray's origin and `t_max`.
#[inline(always)]
fn f32_down(x: f64) -> f32 {
    let f = x as f32;
    let b = f.to_bits();
    // The next f32 below f, wanted when f > x (so f is not −∞ or NaN): one step of the bit
    // pattern away from zero for f < 0 (sign bit set: b + 1), towards it for f > 0
    // (b − 1; +∞ steps to f32::MAX), and the smallest negative subnormal from ±0.
    let stepped = b.wrapping_add((b >> 31) << 1).wrapping_sub(1);
    let below = if b << 1 == 0 { 0x8000_0001 } else { stepped };
    f32::from_bits(if f as f64 > x { below } else { b })
}

/// `x` rounded up to an f32 (the smallest f32 ≥ x).
#[inline(always)]
fn f32_up(x: f64) -> f32 {
    -f32_down(-x)
}

/// `(f32_down(x), f32_up(x))` from one conversion: the rounded f is the answer on the side
/// it did not overshoot, and its neighbour in the bit pattern on the other (as in
/// `f32_down`: away from zero for f < 0, towards it for f > 0, the smallest subnormal of
/// the wanted sign from ±0).
#[inline(always)]
fn f32_bracket(x: f64) -> (f32, f32) {
    let f = x as f32;
    let b = f.to_bits();
    let (zero, neg) = (b << 1 == 0, (b >> 31) << 1);
    let below = if zero { 0x8000_0001 } else { b.wrapping_add(neg).wrapping_sub(1) };
    let above = if zero { 0x0000_0001 } else { b.wrapping_sub(neg).wrapping_add(1) };
    let fd = f as f64;
    (f32::from_bits(if fd > x { below } else { b }), f32::from_bits(if fd < x { above } else { b }))
}

impl Node {
    const EMPTY: Node = {
        let (lo, hi) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        Node { bounds: [lo, hi, lo, hi, lo, hi], child: [0; LANES], count: [0; LANES] }
    };

    /// Lane `l` over `b` (padded by the caller), every coordinate rounded outwards to f32,
    /// so the stored box holds the f64 one. f32 halves the node (and the memory traffic of
    /// a walk); the box grows by at most an f32 ulp, which costs nothing but a rare extra
    /// visit.
    fn set_lane(&mut self, l: usize, b: &Aabb, child: u32, count: u32) {
        for a in 0..3 {
            self.bounds[2 * a][l] = f32_down(b.min[a]);
            self.bounds[2 * a + 1][l] = f32_up(b.max[a]);
        }
        self.child[l] = child;
        self.count[l] = count;
    }

    /// The node with its interior children's indices moved up by `base` (a node of a
    /// subtree collapsed on its own, numbered from its root at 0, so that an interior
    /// child is never 0; unused lanes, child 0, and leaves keep theirs).
    fn renumbered(&self, base: u32) -> Node {
        let mut n = *self;
        for l in 0..LANES {
            if n.count[l] == 0 && n.child[l] != 0 {
                n.child[l] += base;
            }
        }
        n
    }

    /// `b` rounded outwards to f32 coordinates (and back to f64).
    fn round_out(b: &Aabb) -> Aabb {
        let r = |v: Vec3, f: fn(f64) -> f32| Vec3::new(f(v.x) as f64, f(v.y) as f64, f(v.z) as f64);
        Aabb { min: r(b.min, f32_down), max: r(b.max, f32_up) }
    }
}

/// What a walk needs of the ray, computed once, in f32: per axis 1/d, the origin rounded
/// to the side that keeps each distance conservative, and which bounds the ray enters and
/// leaves by.
struct SlabRay {
    /// Origin coordinate for the entry distances: rounded up when the ray enters by the
    /// lower bound (d ≥ 0), so `lower − o` is not overestimated; down otherwise.
    o_near: [f32; 4],
    /// Origin coordinate for the exit distances, rounded the other way.
    o_far: [f32; 4],
    /// 1/d per axis. The fourth lane of these three is padding (the SSE2 constructor's
    /// width), read by nothing.
    inv_dir: [f32; 4],
    /// Row of `Node::bounds` the ray enters by on each axis (`2a` or `2a + 1`).
    near: [usize; 3],
}

impl SlabRay {
    /// The walk's ray. On x86-64 the three axes are done at once in SSE2 (baseline there):
    /// the same conversions, comparisons and bit steps as `new_scalar`, so the same bits
    /// (test: `simd_slab_ray_equals_the_scalar_one_bit_for_bit`), in about a third of the
    /// instructions, which a small scene's walks (two or three node visits) feel.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn new(ray: &Ray) -> Self {
        // SAFETY: SSE2 is part of the x86-64 baseline; the stores write four f32s into
        // arrays four long.
        unsafe {
            use std::arch::x86_64::*;
            let (o, d) = (ray.origin, ray.dir);
            let (o_xy, o_z) = (_mm_set_pd(o.y, o.x), _mm_set_sd(o.z));
            let one = _mm_set1_pd(1.0);
            let (inv_xy, inv_z) = (_mm_div_pd(one, _mm_set_pd(d.y, d.x)), _mm_div_sd(one, _mm_set_sd(d.z)));
            // f = o rounded to nearest f32 (lanes x, y, z, 0), and back in f64.
            let f = _mm_movelh_ps(_mm_cvtpd_ps(o_xy), _mm_cvtpd_ps(o_z));
            let (f_xy, f_z) = (_mm_cvtps_pd(f), _mm_cvtps_pd(_mm_movehl_ps(f, f)));
            // Per lane, f > o and f < o, the f64 masks narrowed to the f32 lanes.
            let narrow = |xy: __m128d, z: __m128d| _mm_shuffle_ps::<0b10_00_10_00>(_mm_castpd_ps(xy), _mm_castpd_ps(z));
            let over = _mm_castps_si128(narrow(_mm_cmpgt_pd(f_xy, o_xy), _mm_cmpgt_sd(f_z, o_z)));
            let under = _mm_castps_si128(narrow(_mm_cmplt_pd(f_xy, o_xy), _mm_cmplt_sd(f_z, o_z)));
            // `f32_bracket`'s neighbours of f in the bit pattern.
            let b = _mm_castps_si128(f);
            let zero = _mm_cmpeq_epi32(_mm_slli_epi32::<1>(b), _mm_setzero_si128());
            let neg = _mm_slli_epi32::<1>(_mm_srli_epi32::<31>(b));
            let step = _mm_set1_epi32(1);
            let sel = |m: __m128i, a: __m128i, b: __m128i| _mm_or_si128(_mm_and_si128(m, a), _mm_andnot_si128(m, b));
            let below = sel(zero, _mm_set1_epi32(0x8000_0001u32 as i32), _mm_sub_epi32(_mm_add_epi32(b, neg), step));
            let above = sel(zero, step, _mm_add_epi32(_mm_sub_epi32(b, neg), step));
            let (lo, hi) = (sel(over, below, b), sel(under, above, b));
            // 1/d in f32; its sign (that of the f64, −0 and −∞ included) picks the side.
            let inv = _mm_movelh_ps(_mm_cvtpd_ps(inv_xy), _mm_cvtpd_ps(inv_z));
            let back = _mm_srai_epi32::<31>(_mm_castps_si128(inv));
            let mut r = SlabRay { o_near: [0.0; 4], o_far: [0.0; 4], inv_dir: [0.0; 4], near: [0; 3] };
            _mm_storeu_ps(r.o_near.as_mut_ptr(), _mm_castsi128_ps(sel(back, lo, hi)));
            _mm_storeu_ps(r.o_far.as_mut_ptr(), _mm_castsi128_ps(sel(back, hi, lo)));
            _mm_storeu_ps(r.inv_dir.as_mut_ptr(), inv);
            let signs = _mm_movemask_ps(_mm_castsi128_ps(back)) as usize;
            r.near = [signs & 1, 2 + ((signs >> 1) & 1), 4 + ((signs >> 2) & 1)];
            r
        }
    }

    /// `new` where SSE2 is not the baseline.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    fn new(ray: &Ray) -> Self {
        Self::new_scalar(ray)
    }

    /// The walk's ray, axis by axis.
    #[inline(always)]
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    fn new_scalar(ray: &Ray) -> Self {
        let inv = Vec3::ONE / ray.dir;
        let (mut r, o) = (SlabRay { o_near: [0.0; 4], o_far: [0.0; 4], inv_dir: [0.0; 4], near: [0; 3] }, ray.origin);
        for a in 0..3 {
            // The sign bit decides, so d = −0 (1/d = −∞) enters by the upper bound too.
            let neg = inv[a].is_sign_negative();
            let (lo, hi) = f32_bracket(o[a]);
            (r.o_near[a], r.o_far[a]) = if neg { (lo, hi) } else { (hi, lo) };
            r.inv_dir[a] = inv[a] as f32;
            r.near[a] = 2 * a + neg as usize;
        }
        r
    }

    /// Conservative slab test of the `LANES` child boxes (Williams et al. 2005 with pbrt-v4's
    /// rounding bound): a bit mask of the children the ray meets within `[0, t_max]` and
    /// their entry distances. An axis the ray is parallel to has 1/d = ±∞: from a point
    /// strictly inside the slab its distances are −∞ and +∞ (no constraint), from outside
    /// both have one sign (a miss), and from a point on a face plane the face's distance is
    /// 0·∞ = NaN, which the comparisons below ignore (`x > t0` is false for NaN, as in SSE's
    /// `maxps`), so the plane of a face counts as inside, like a closed interval.
    ///
    /// On x86-64 it is written in SSE (baseline there), four children at a time: left to
    /// the auto-vectoriser, the same loops compiled to clean `subps/mulps/maxps` in the
    /// scene's walk but to scattered single-lane loads and shuffles in the mesh walk
    /// (callgrind over `benches/bvh_rays.rs --nphi 300`: 14.0 G instructions before, 12.1 G
    /// after).
    /// `enter_scalar` is the same test lane by lane (elsewhere, and the reference of a
    /// test).
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn enter(&self, n: &Node, t_max: f32) -> (u32, [f32; LANES]) {
        // SAFETY: SSE is part of the x86-64 baseline, so every x86-64 target has these
        // intrinsics; the loads read and the store writes four f32s inside the slices
        // they are given (each four long).
        unsafe {
            use std::arch::x86_64::*;
            let mut t = [0.0f32; LANES];
            let mut mask = 0u32;
            let (entry, exit) = (_mm_set1_ps(SLAB_F32_ENTRY_SCALE), _mm_set1_ps(SLAB_F32_EXIT_SCALE));
            for g in (0..LANES).step_by(4) {
                let mut t0 = _mm_setzero_ps();
                let mut t1 = _mm_set1_ps(t_max);
                for a in 0..3 {
                    let (bn, bf) = (&n.bounds[self.near[a]][g..g + 4], &n.bounds[self.near[a] ^ 1][g..g + 4]);
                    let (bn, bf) = (_mm_loadu_ps(bn.as_ptr()), _mm_loadu_ps(bf.as_ptr()));
                    let inv = _mm_set1_ps(self.inv_dir[a]);
                    let near = _mm_mul_ps(_mm_sub_ps(bn, _mm_set1_ps(self.o_near[a])), inv);
                    let far = _mm_mul_ps(_mm_sub_ps(bf, _mm_set1_ps(self.o_far[a])), inv);
                    // maxps(x, y) = x > y ? x : y and minps(x, y) = x < y ? x : y: the
                    // scalar selects of `enter_scalar`, NaN (in x) keeping y.
                    t0 = _mm_max_ps(near, t0);
                    t1 = _mm_min_ps(far, t1);
                }
                t0 = _mm_mul_ps(t0, entry);
                let hit = _mm_cmple_ps(t0, _mm_mul_ps(t1, exit));
                mask |= (_mm_movemask_ps(hit) as u32) << g;
                _mm_storeu_ps(t[g..g + 4].as_mut_ptr(), t0);
            }
            (mask, t)
        }
    }

    /// `enter` with AVX: each row's eight lanes in one 256-bit register. The same
    /// operations on each lane as `enter` (`vmaxps`/`vminps` keep the second operand for
    /// NaN as `maxps`/`minps` do, and `_CMP_LE_OS` is `cmpleps`), so the same mask and
    /// distances, bit for bit (a test compares them).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[inline]
    unsafe fn enter8(&self, n: &Node, t_max: f32) -> (u32, [f32; LANES]) {
        use std::arch::x86_64::*;
        const _: () = assert!(LANES == 8);
        let mut t = [0.0f32; LANES];
        let mut t0 = _mm256_setzero_ps();
        let mut t1 = _mm256_set1_ps(t_max);
        for a in 0..3 {
            // SAFETY: each row holds LANES = 8 f32s.
            let (bn, bf) = unsafe {
                (_mm256_loadu_ps(n.bounds[self.near[a]].as_ptr()), _mm256_loadu_ps(n.bounds[self.near[a] ^ 1].as_ptr()))
            };
            let inv = _mm256_set1_ps(self.inv_dir[a]);
            let near = _mm256_mul_ps(_mm256_sub_ps(bn, _mm256_set1_ps(self.o_near[a])), inv);
            let far = _mm256_mul_ps(_mm256_sub_ps(bf, _mm256_set1_ps(self.o_far[a])), inv);
            t0 = _mm256_max_ps(near, t0);
            t1 = _mm256_min_ps(far, t1);
        }
        t0 = _mm256_mul_ps(t0, _mm256_set1_ps(SLAB_F32_ENTRY_SCALE));
        let hit = _mm256_cmp_ps::<_CMP_LE_OS>(t0, _mm256_mul_ps(t1, _mm256_set1_ps(SLAB_F32_EXIT_SCALE)));
        // SAFETY: `t` holds 8 f32s.
        unsafe { _mm256_storeu_ps(t.as_mut_ptr(), t0) };
        (_mm256_movemask_ps(hit) as u32, t)
    }

    /// `enter` where SSE is not the baseline: lane by lane.
    #[cfg(not(target_arch = "x86_64"))]
    #[inline(always)]
    fn enter(&self, n: &Node, t_max: f32) -> (u32, [f32; LANES]) {
        self.enter_scalar(n, t_max)
    }

    /// `enter`, lane by lane.
    #[inline(always)]
    #[cfg_attr(target_arch = "x86_64", allow(dead_code))]
    fn enter_scalar(&self, n: &Node, t_max: f32) -> (u32, [f32; LANES]) {
        let mut t0 = [0.0f32; LANES];
        let mut t1 = [t_max; LANES];
        for a in 0..3 {
            let (bn, bf) = (&n.bounds[self.near[a]], &n.bounds[self.near[a] ^ 1]);
            for l in 0..LANES {
                let near = (bn[l] - self.o_near[a]) * self.inv_dir[a];
                let far = (bf[l] - self.o_far[a]) * self.inv_dir[a];
                t0[l] = if near > t0[l] { near } else { t0[l] };
                t1[l] = if far < t1[l] { far } else { t1[l] };
            }
        }
        let mut mask = 0;
        for l in 0..LANES {
            t0[l] *= SLAB_F32_ENTRY_SCALE;
            mask |= ((t0[l] <= t1[l] * SLAB_F32_EXIT_SCALE) as u32) << l;
        }
        (mask, t0)
    }
}

/// Ask the cache for the lines of `data` (at most `PREFETCH_MAX_LINES` of them) ahead of
/// their use: a walk over a large tree is bound by memory latency, and fetching the
/// children and leaves it will visit next in parallel hides some of it. Only a hint: it
/// changes no result.
#[inline(always)]
pub fn prefetch<T>(data: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = data.as_ptr() as *const i8;
        let bytes = std::mem::size_of_val(data);
        let mut off = 0;
        while off < bytes && off < 64 * PREFETCH_MAX_LINES {
            // SAFETY: `prefetcht0` is a hint: it reads nothing into the program and never
            // faults, and the address lies inside `data`.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(off)) };
            off += 64;
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = data;
}

/// Most cache lines `prefetch` asks for (a leaf of four f64 triangles spans five).
const PREFETCH_MAX_LINES: usize = 8;

/// Bits of a lane index, below the entry distance in the traversal's sort keys.
const LANE_BITS: u32 = LANES.trailing_zeros();
const LANE_MASK: u64 = (1 << LANE_BITS) - 1;

/// A child to visit: a node (`count == 0`) or a leaf, with its entry distance.
#[derive(Clone, Copy)]
struct Pending {
    child: u32,
    count: u32,
    t: f32,
}

/// A BVH over primitive indices `0..n`.
#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    prims: Vec<u32>,
    /// Primitives with non-finite bounds, tested on every query.
    unbounded: Vec<u32>,
    /// Box of the tree's primitives, padded and rounded outwards like the nodes' boxes.
    bounds: Aabb,
}

impl Default for Bvh {
    /// The empty hierarchy.
    fn default() -> Self {
        Bvh { nodes: Vec::new(), prims: Vec::new(), unbounded: Vec::new(), bounds: Aabb::EMPTY }
    }
}

impl Bvh {
    /// Build over `bounds[i]` for primitive `i`. Primitives whose box is empty (min > max,
    /// e.g. a degenerate triangle the caller wants skipped) are left out; those with
    /// infinite or NaN extents are tested on every query.
    pub fn build(bounds: &[Aabb]) -> Bvh {
        Self::build_with_traversal_cost(bounds, build::TRAVERSAL_COST)
    }

    /// `build` with the SAH's cost of a node visit given relative to one primitive test
    /// (`build` uses 1, measured for triangles). A scene's objects cost many box tests
    /// each (a mesh instance is a transform and a walk of its own), so the scene's tree
    /// takes a smaller one: the SAH splits sooner, so objects get leaves of their own
    /// unless their boxes overlap heavily, each culled by its own box in the eight-wide
    /// node test before its test is paid.
    pub fn build_with_traversal_cost(bounds: &[Aabb], traversal_cost: f64) -> Bvh {
        let unbounded = bounds
            .iter()
            .enumerate()
            .filter(|(_, b)| !b.is_finite() && (!(b.min.cmpgt(b.max).any()) || b.min.is_nan() || b.max.is_nan()))
            .map(|(i, _)| i as u32)
            .collect();
        // Finite, non-empty boxes, in index order.
        let mut items = super::filter_map_indices(bounds.len(), |i| {
            let b = &bounds[i];
            (b.is_finite() && !b.min.cmpgt(b.max).any()).then_some(build::Item {
                bounds: *b,
                index: i as u32,
                bins: [0; 3],
            })
        });
        let mut bvh = Bvh { unbounded, ..Bvh::default() };
        if !items.is_empty() {
            build::build(&mut bvh, &mut items, traversal_cost);
        }
        bvh
    }

    /// A "hierarchy" with no nodes over primitives `0..n`: every query tests them all, in
    /// index order, as it tests unbounded primitives. For a handful of cheap primitives
    /// that is less work than a walk, whose set-up and first eight-wide node test alone
    /// cost more than several sphere tests.
    pub fn linear(n: usize) -> Bvh {
        Bvh { unbounded: (0..n as u32).collect(), ..Bvh::default() }
    }

    /// Whether the hierarchy has no nodes, so that a query only tests `always_tested()`
    /// (a `linear` one, or one whose primitives are all unbounded or empty).
    pub fn is_flat(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The primitives every query tests, in the order it tests them: those with
    /// non-finite bounds, or all of them in a `linear` hierarchy.
    pub fn always_tested(&self) -> &[u32] {
        &self.unbounded
    }

    /// Bytes the hierarchy holds on the heap (nodes and primitive indices, by capacity).
    pub fn heap_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + (self.prims.capacity() + self.unbounded.capacity()) * std::mem::size_of::<u32>()
    }

    /// Number of (eight-wide) nodes: 0 for an empty hierarchy, else at least 1 (the root).
    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    /// Number of primitives in the tree (those with finite bounds).
    pub fn prim_count(&self) -> usize {
        self.prims.len()
    }

    /// The box of everything in the tree (empty when there is nothing; unbounded
    /// primitives are not included).
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The nearest hit in `(0, t_max)`: `test(prim, t_max_so_far)` is called for each
    /// primitive whose box the ray meets, and returns its hit nearer than `t_max_so_far`,
    /// if any. Returns the winning primitive and its hit.
    #[inline]
    pub fn traverse_nearest<F>(&self, ray: &Ray, t_max: f64, mut test: F) -> Option<(u32, Hit)>
    where
        F: FnMut(u32, f64) -> Option<Hit>,
    {
        let mut best: Option<(u32, Hit)> = None;
        let mut t_max = t_max;
        let mut leaf = |_: usize, prims: &[u32], t_max: &mut f64| {
            for &p in prims {
                if let Some(h) = test(p, *t_max) {
                    debug_assert!(h.t < *t_max);
                    *t_max = h.t;
                    best = Some((p, h));
                }
            }
            false
        };
        leaf(0, &self.unbounded, &mut t_max);
        self.walk::<true>(ray, &mut t_max, |_, _| {}, leaf);
        best
    }

    /// Whether any primitive is hit in `(0, t_max)`: `test(prim, t_max)` answers for one
    /// primitive, and the walk stops at the first `true` (shadow feelers).
    #[inline]
    pub fn traverse_any<F>(&self, ray: &Ray, t_max: f64, mut test: F) -> bool
    where
        F: FnMut(u32, f64) -> bool,
    {
        if self.unbounded.iter().any(|&p| test(p, t_max)) {
            return true;
        }
        let mut t_max = t_max;
        self.walk::<false>(ray, &mut t_max, |_, _| {}, |_, prims, t| prims.iter().any(|&p| test(p, *t)))
    }

    /// The primitives of the tree in leaf order: a leaf holds a contiguous run of it, so
    /// per-primitive data stored in this order (`traverse_nearest_slots`) is read
    /// sequentially by a walk instead of through an index.
    pub fn prim_order(&self) -> &[u32] {
        &self.prims
    }

    /// `traverse_nearest` with the primitive given by its slot `s` in `prim_order()`
    /// (`test(s, t_max_so_far)`); returns the winning slot and its hit. Primitives with
    /// unbounded boxes are not in the tree and not visited (meshes have none).
    #[inline]
    pub fn traverse_nearest_slots<F>(&self, ray: &Ray, t_max: f64, test: F) -> Option<(usize, Hit)>
    where
        F: FnMut(usize, f64) -> Option<Hit>,
    {
        self.traverse_nearest_slots_fetching(ray, t_max, |_, _| {}, test)
    }

    /// `traverse_nearest_slots` that also calls `fetch(slot, count)` for a leaf of `count`
    /// primitives from `slot` on as soon as the ray is found to enter it, before it is
    /// tested, so the caller can `prefetch` the leaf's data in its own arrays.
    #[inline]
    pub fn traverse_nearest_slots_fetching<F>(
        &self,
        ray: &Ray,
        t_max: f64,
        fetch: impl Fn(usize, usize),
        mut test: F,
    ) -> Option<(usize, Hit)>
    where
        F: FnMut(usize, f64) -> Option<Hit>,
    {
        debug_assert!(self.unbounded.is_empty());
        let mut best: Option<(usize, Hit)> = None;
        let mut t_max = t_max;
        self.walk_with::<false, true>(ray, &mut t_max, fetch, |start, prims, t_max| {
            for s in start..start + prims.len() {
                if let Some(h) = test(s, *t_max) {
                    debug_assert!(h.t < *t_max);
                    *t_max = h.t;
                    best = Some((s, h));
                }
            }
            false
        });
        best
    }

    /// `traverse_any` with primitives given by their slots in `prim_order()`; unbounded
    /// primitives are not visited.
    #[inline]
    pub fn traverse_any_slots<F>(&self, ray: &Ray, t_max: f64, test: F) -> bool
    where
        F: FnMut(usize, f64) -> bool,
    {
        self.traverse_any_slots_fetching(ray, t_max, |_, _| {}, test)
    }

    /// `traverse_any_slots` with the leaf hook of `traverse_nearest_slots_fetching`.
    #[inline]
    pub fn traverse_any_slots_fetching<F>(
        &self,
        ray: &Ray,
        t_max: f64,
        fetch: impl Fn(usize, usize),
        mut test: F,
    ) -> bool
    where
        F: FnMut(usize, f64) -> bool,
    {
        debug_assert!(self.unbounded.is_empty());
        let mut t_max = t_max;
        self.walk_with::<false, true>(ray, &mut t_max, fetch, |start, prims, t| {
            (start..start + prims.len()).any(|s| test(s, *t))
        })
    }

    /// Stack the pending child `p` of a walk, and ask the cache for what visiting it will
    /// read: the node, or (through `fetch`) the leaf's data.
    #[inline(always)]
    fn push(&self, stack: &mut [MaybeUninit<Pending>], top: &mut usize, p: Pending, fetch: &impl Fn(usize, usize)) {
        if p.count == 0 {
            prefetch(std::slice::from_ref(&self.nodes[p.child as usize]));
        } else {
            fetch(p.child as usize, p.count as usize);
        }
        stack[*top].write(p);
        *top += 1;
    }

    /// The one walk of both queries: depth first from the root, testing a node's eight
    /// child boxes together so a missed child is never fetched. It descends into the
    /// nearest child the ray enters and stacks the others, farthest first, with their entry
    /// distances; a stacked child is dropped when popped beyond the nearest hit found
    /// meanwhile. Unless `ORDERED`, it takes the children in lane order instead, unsorted:
    /// the scene's any-hit walk (`traverse_any`), whose answer no order changes and which
    /// most shadow feelers finish without a hit, having visited every child they enter
    /// whatever the order (the sphereflake at 320×240, RGB: 654.1 M instructions against
    /// 661.4 M sorted; the meshes' walks keep the order).
    /// `leaf(slot, prims, t_max)` tests a leaf's primitives
    /// (`prims = prim_order()[slot..slot + prims.len()]`), may lower `t_max`, and returns
    /// `true` to stop the walk (which then returns `true`).
    ///
    /// On a CPU with AVX the walk is a copy compiled for it, whose node test takes the
    /// eight lanes in one 256-bit register per row (`SlabRay::enter8`) instead of two
    /// 128-bit halves: the same operations on each lane, so the same answers. Only the
    /// scenes' walks (`traverse_nearest`, `traverse_any`) take it: on the Embree
    /// benchmark's mesh the AVX copy ran primary rays 7–9 % faster but incoherent ones
    /// 8–13 % slower (with 11 % fewer instructions), so the meshes' walks
    /// (`*_slots_fetching`) keep the 128-bit test.
    #[inline(always)]
    fn walk<const ORDERED: bool>(
        &self,
        ray: &Ray,
        t_max: &mut f64,
        fetch: impl Fn(usize, usize),
        leaf: impl FnMut(usize, &[u32], &mut f64) -> bool,
    ) -> bool {
        // A tree without nodes (a flat scene's) is answered here, before the dispatch and
        // its call: feelers in such scenes come this way.
        if self.nodes.is_empty() {
            return false;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX, just checked.
            return unsafe { self.walk_avx::<ORDERED>(ray, t_max, fetch, leaf) };
        }
        self.walk_with::<false, ORDERED>(ray, t_max, fetch, leaf)
    }

    /// `walk_with::<true>` compiled for AVX (the leaf tests the walk inlines too).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn walk_avx<const ORDERED: bool>(
        &self,
        ray: &Ray,
        t_max: &mut f64,
        fetch: impl Fn(usize, usize),
        leaf: impl FnMut(usize, &[u32], &mut f64) -> bool,
    ) -> bool {
        self.walk_with::<true, ORDERED>(ray, t_max, fetch, leaf)
    }

    /// The walk, testing nodes with `SlabRay::enter8` when `WIDE` (only inside `walk_avx`)
    /// and `SlabRay::enter` otherwise.
    #[inline(always)]
    fn walk_with<const WIDE: bool, const ORDERED: bool>(
        &self,
        ray: &Ray,
        t_max: &mut f64,
        fetch: impl Fn(usize, usize),
        mut leaf: impl FnMut(usize, &[u32], &mut f64) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let r = SlabRay::new(ray);
        // Slots at and above `top` are never read, so the stack needs no initialising.
        let mut stack = [const { MaybeUninit::<Pending>::uninit() }; (LANES - 1) * STACK_SIZE];
        let mut top = 0usize;
        let mut current = Pending { child: 0, count: 0, t: 0.0 };
        loop {
            if current.count > 0 {
                let start = current.child as usize;
                if leaf(start, &self.prims[start..start + current.count as usize], t_max) {
                    return true;
                }
            } else {
                let node = &self.nodes[current.child as usize];
                #[cfg(target_arch = "x86_64")]
                // SAFETY: `WIDE` is true only in `walk_avx`, which runs on CPUs with AVX.
                let (mask, t) =
                    if WIDE { unsafe { r.enter8(node, f32_up(*t_max)) } } else { r.enter(node, f32_up(*t_max)) };
                #[cfg(not(target_arch = "x86_64"))]
                let (mask, t) = r.enter(node, f32_up(*t_max));
                let lane = |l: usize| Pending { child: node.child[l], count: node.count[l], t: t[l] };
                if mask != 0 {
                    if mask & (mask - 1) == 0 {
                        current = lane(mask.trailing_zeros() as usize);
                        continue;
                    }
                    if !ORDERED {
                        // Any order will do: the first child now, the others stacked.
                        current = lane(mask.trailing_zeros() as usize);
                        let mut m = mask & (mask - 1);
                        while m != 0 {
                            let l = m.trailing_zeros() as usize;
                            m &= m - 1;
                            self.push(&mut stack, &mut top, lane(l), &fetch);
                        }
                        continue;
                    }
                    let rest = mask & (mask - 1);
                    if rest & (rest - 1) == 0 {
                        // Two children, the most common case after one: the nearer first,
                        // the lower lane on a tie, as the sort below orders them.
                        let (a, b) = (mask.trailing_zeros() as usize, rest.trailing_zeros() as usize);
                        let (near, far) = if t[b] < t[a] { (b, a) } else { (a, b) };
                        current = lane(near);
                        if current.count > 0 {
                            fetch(current.child as usize, current.count as usize);
                        }
                        self.push(&mut stack, &mut top, lane(far), &fetch);
                        continue;
                    }

                    // Sort the hit lanes by entry distance: distances are ≥ +0, so their
                    // bits order like the floats, and the lane in the low bits breaks ties.
                    let mut keys = [0u64; LANES];
                    let (mut n, mut m) = (0, mask);
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        keys[n] = (t[l].to_bits() as u64) << LANE_BITS | l as u64;
                        n += 1;
                    }
                    for i in 1..n {
                        let mut j = i;
                        while j > 0 && keys[j - 1] > keys[j] {
                            keys.swap(j - 1, j);
                            j -= 1;
                        }
                    }
                    // Ask for every child the walk will visit soon, the nearest's leaf data
                    // too (its triangles span several lines).
                    current = lane((keys[0] & LANE_MASK) as usize);
                    if current.count > 0 {
                        fetch(current.child as usize, current.count as usize);
                    }
                    for &k in keys[1..n].iter().rev() {
                        self.push(&mut stack, &mut top, lane((k & LANE_MASK) as usize), &fetch);
                    }
                    continue;
                }
            }
            // Pop the next pending child the ray can still reach before the nearest hit.
            loop {
                if top == 0 {
                    return false;
                }
                top -= 1;
                // SAFETY: every slot below the old `top` was written by the push above.
                let p = unsafe { stack[top].assume_init() };
                if p.t as f64 <= *t_max {
                    current = p;
                    break;
                }
            }
        }
    }
}
