//! The build: a binary binned-SAH tree in f64 (Wald 2007; pbrt-v4 §7.3), collapsed into
//! `LANES`-wide nodes (Wald, Benthin and Boulos 2008, "Getting rid of packets"; Embree's
//! `BVHNBuilder` does the same): a node takes its binary children and, while it has fewer
//! than `LANES`, replaces the interior one of largest surface area by that one's two children.
//!
//! Large subtrees are built in parallel with `rayon::join`. Every split is decided from the
//! items of its own subtree alone and the subtrees are concatenated in a fixed order, so the
//! tree is the same whatever the number of threads.

use super::{Bvh, Node, LANES, MAX_LEAF_PRIMS, SAH_BINS, STACK_SIZE};
use crate::accel::Aabb;
use crate::math::fp::BVH_BOX_PAD_REL;
use crate::math::Vec3;

/// Cost of visiting a node, relative to one primitive test (pbrt-v4 uses 1/2 for binary
/// nodes against triangles costed 1). A wide node costs a whole box test per child and a
/// sort, and its leaves' triangles sit in consecutive cache lines, so larger leaves pay:
/// 1 gave the fastest walks on the 1 M-triangle benchmark mesh (`benches/bvh_rays.rs`).
pub(super) const TRAVERSAL_COST: f64 = 1.0;
/// Subtrees over fewer items than this are built on the calling thread (below it the cost
/// of a rayon task outweighs the work).
const PARALLEL_MIN_ITEMS: usize = 4096;
/// Levels of the tree whose halves are built in parallel (2⁶ tasks keep many cores busy).
const PARALLEL_MAX_DEPTH: usize = 6;

/// Working state of one primitive during the build.
#[derive(Clone, Copy)]
pub(super) struct Item {
    pub bounds: Aabb,
    pub centroid: Vec3,
    pub index: u32,
}

/// A node of the binary tree: its padded f64 box and either a leaf's range of `prims`
/// (`count > 0`) or, for an interior node, its children (`left` and `right`, indices into
/// the same subtree array).
#[derive(Clone, Copy)]
struct BinNode {
    bounds: Aabb,
    left: u32,
    right: u32,
    offset: u32,
    count: u32,
}

/// A binary subtree: nodes with the root first, and its primitives in leaf order (offsets
/// and child indices are local to it until it is appended to its parent's).
struct Subtree {
    nodes: Vec<BinNode>,
    prims: Vec<u32>,
}

impl Subtree {
    /// Append `o`, shifting its node and primitive indices; returns where its root went.
    fn append(&mut self, o: Subtree) -> u32 {
        let (dn, dp) = (self.nodes.len() as u32, self.prims.len() as u32);
        self.nodes.extend(o.nodes.into_iter().map(|mut n| {
            if n.count > 0 {
                n.offset += dp;
            } else {
                n.left += dn;
                n.right += dn;
            }
            n
        }));
        self.prims.extend(o.prims);
        dn
    }
}

/// Append the binary subtree over `items` at `depth` to `out`; returns its root's index.
/// The two halves of a large set are built into subtrees of their own in parallel (the top
/// `PARALLEL_MAX_DEPTH` levels only, so the copies that join them stay few) and appended
/// left then right, the order a sequential build writes them in.
fn build_into(items: &mut [Item], depth: usize, traversal_cost: f64, out: &mut Subtree) -> u32 {
    let bounds = items.iter().fold(Aabb::EMPTY, |b, it| b.union(&it.bounds));
    let index = out.nodes.len();
    out.nodes.push(BinNode { bounds: pad(bounds), left: 0, right: 0, offset: 0, count: 0 });
    let n = items.len();
    let split = if n == 1 || depth + 1 >= STACK_SIZE { None } else { find_split(items, &bounds, traversal_cost) };
    let Some(mid) = split else {
        out.nodes[index].offset = out.prims.len() as u32;
        out.nodes[index].count = n as u32;
        out.prims.extend(items.iter().map(|it| it.index));
        return index as u32;
    };
    let (left, right) = items.split_at_mut(mid);
    let (l, r) = if n >= PARALLEL_MIN_ITEMS && depth < PARALLEL_MAX_DEPTH {
        let sub = |items: &mut [Item]| {
            let mut t = Subtree { nodes: Vec::with_capacity(2 * items.len()), prims: Vec::with_capacity(items.len()) };
            build_into(items, depth + 1, traversal_cost, &mut t);
            t
        };
        let (l, r) = rayon::join(|| sub(left), || sub(right));
        (out.append(l), out.append(r))
    } else {
        let l = build_into(left, depth + 1, traversal_cost, out);
        (l, build_into(right, depth + 1, traversal_cost, out))
    };
    out.nodes[index].left = l;
    out.nodes[index].right = r;
    index as u32
}

/// The wide tree over `items` (not empty), into `bvh.nodes` and `bvh.prims`.
/// `traversal_cost` is the cost of a node visit relative to one primitive test.
pub(super) fn build(bvh: &mut Bvh, items: &mut [Item], traversal_cost: f64) {
    let mut tree = Subtree { nodes: Vec::with_capacity(2 * items.len()), prims: Vec::with_capacity(items.len()) };
    build_into(items, 0, traversal_cost, &mut tree);
    bvh.bounds = Node::round_out(&tree.nodes[0].bounds);
    bvh.prims = tree.prims;
    bvh.nodes = Vec::with_capacity(tree.nodes.len() / 2 + 1);
    // The root's lanes are its binary children (or the root itself when it is a leaf).
    let root = &tree.nodes[0];
    let kids: &[u32] = if root.count > 0 { &[0] } else { &[root.left, root.right] };
    collapse(&tree.nodes, kids, &mut bvh.nodes);
    bvh.nodes.shrink_to_fit();
}

/// Append the wide node over the binary nodes `kids` (one or two of them), opened up
/// to `LANES`, and its subtrees depth first; returns its index.
fn collapse(bin: &[BinNode], kids: &[u32], out: &mut Vec<Node>) -> u32 {
    let mut lanes = [0u32; LANES];
    lanes[..kids.len()].copy_from_slice(kids);
    let mut n = kids.len();
    while n < LANES {
        // The interior lane of largest area (the first on ties) gives way to its children.
        let mut best: Option<(usize, f64)> = None;
        for (i, &k) in lanes[..n].iter().enumerate() {
            let b = &bin[k as usize];
            if b.count == 0 && best.is_none_or(|(_, a)| b.bounds.area() > a) {
                best = Some((i, b.bounds.area()));
            }
        }
        let Some((i, _)) = best else { break };
        let b = &bin[lanes[i] as usize];
        (lanes[i], lanes[n]) = (b.left, b.right);
        n += 1;
    }
    let index = out.len();
    out.push(Node::EMPTY);
    for (lane, &k) in lanes[..n].iter().enumerate() {
        let b = &bin[k as usize];
        let (child, count) =
            if b.count > 0 { (b.offset, b.count) } else { (collapse(bin, &[b.left, b.right], out), 0) };
        out[index].set_lane(lane, &b.bounds, child, count);
    }
    index as u32
}

/// The box grown by the relative pad, so rounding in the primitive tests never lands a hit
/// outside it.
fn pad(b: Aabb) -> Aabb {
    let scale = BVH_BOX_PAD_REL * (1.0 + b.min.abs().max(b.max.abs()).max_element());
    Aabb { min: b.min - Vec3::splat(scale), max: b.max + Vec3::splat(scale) }
}

/// The best binned SAH split of `items`, partitioning them in place: `mid` with
/// `items[..mid]` left, or `None` when a leaf is cheaper (or no split separates them).
fn find_split(items: &mut [Item], node_bounds: &Aabb, traversal_cost: f64) -> Option<usize> {
    let n = items.len();
    let cb = items.iter().fold(Aabb::EMPTY, |b, it| b.grow(it.centroid));
    // Arrays: a `DVec3` indexed by a run-time axis is a chain of branches per read.
    let (lo, extent) = (cb.min.to_array(), (cb.max - cb.min).to_array());
    let bin_of = |c: Vec3, axis: usize| -> usize {
        let f = (c.to_array()[axis] - lo[axis]) / extent[axis] * SAH_BINS as f64;
        (f as usize).min(SAH_BINS - 1)
    };
    // (cost, axis, bins to the left of the split)
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let mut counts = [0usize; SAH_BINS];
        let mut boxes = [Aabb::EMPTY; SAH_BINS];
        for it in items.iter() {
            let b = bin_of(it.centroid, axis);
            counts[b] += 1;
            boxes[b] = boxes[b].union(&it.bounds);
        }
        // Right-to-left sweep of areas·counts, then left-to-right to combine.
        let mut right_cost = [0.0f64; SAH_BINS];
        let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0usize);
        for i in (1..SAH_BINS).rev() {
            acc_box = acc_box.union(&boxes[i]);
            acc_n += counts[i];
            right_cost[i] = if acc_n > 0 { acc_box.area() * acc_n as f64 } else { 0.0 };
        }
        let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0usize);
        for i in 1..SAH_BINS {
            acc_box = acc_box.union(&boxes[i - 1]);
            acc_n += counts[i - 1];
            if acc_n == 0 || acc_n == n {
                continue;
            }
            let cost = acc_box.area() * acc_n as f64 + right_cost[i];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i));
            }
        }
    }
    let (cost, axis, split_bin) = best?;
    let area = node_bounds.area();
    // Compare in units of one primitive test, as A·(C_trav + (A_L N_L + A_R N_R)/A).
    let split_cost = traversal_cost * area + cost;
    let leaf_cost = n as f64 * area;
    if n <= MAX_LEAF_PRIMS && split_cost >= leaf_cost {
        return None;
    }
    // Partition in place (unstable), left = bins below the split.
    let mut mid = 0;
    for i in 0..n {
        if bin_of(items[i].centroid, axis) < split_bin {
            items.swap(i, mid);
            mid += 1;
        }
    }
    debug_assert!(mid > 0 && mid < n);
    Some(mid)
}
