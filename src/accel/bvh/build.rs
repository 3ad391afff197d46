//! The build: a binary binned-SAH tree in f64 (Wald 2007; pbrt-v4 §7.3), collapsed into
//! `LANES`-wide nodes (Wald, Benthin and Boulos 2008, "Getting rid of packets"; Embree's
//! `BVHNBuilder` does the same): a node takes its binary children and, while it has fewer
//! than `LANES`, replaces the interior one of largest surface area by that one's two children.
//!
//! Large subtrees are built in parallel with `rayon::join`. Every split is decided from the
//! items of its own subtree alone and every subtree writes into slots fixed by its item
//! count, so the tree is the same whatever the number of threads.

use super::{Bvh, Node, LANES, MAX_LEAF_PRIMS, SAH_BINS, STACK_SIZE};
use crate::accel::{map_indices, Aabb, PARALLEL_SETUP_MIN};
use crate::math::fp::BVH_BOX_PAD_REL;
use crate::math::Vec3;
use rayon::prelude::*;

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
/// Sets of at least this many items are binned into two sets of bins (see `find_split`);
/// below it, clearing the second set costs more than it saves.
const PAIRED_BINNING_MIN_ITEMS: usize = 64;

/// Working state of one primitive during the build: its box (the centroid is the box's
/// centre, recomputed where it is needed: a smaller item is fewer bytes per pass over a
/// large set) and its index.
#[derive(Clone, Copy)]
pub(super) struct Item {
    pub bounds: Aabb,
    pub index: u32,
    /// The item's bin on each axis in the current node's split, kept by the binning for
    /// the partition (in what would be the struct's padding).
    pub bins: [u8; 3],
}

/// The box of a set of items and the box of their centroids: what a node's split needs.
#[derive(Clone, Copy)]
pub(super) struct Extent {
    pub bounds: Aabb,
    pub centroids: Aabb,
}

impl Extent {
    /// The boxes of `items`, in one pass.
    pub(super) fn of(items: &[Item]) -> Extent {
        items.iter().fold(Extent { bounds: Aabb::EMPTY, centroids: Aabb::EMPTY }, |e, it| Extent {
            bounds: e.bounds.union(&it.bounds),
            centroids: e.centroids.grow(it.bounds.center()),
        })
    }
}

/// A node of the binary tree: its padded f64 box and either a leaf's range of `prims`
/// (`count > 0`) or, for an interior node, its children (`left` and `right`, indices into
/// the tree's node array).
#[derive(Clone, Copy)]
struct BinNode {
    bounds: Aabb,
    left: u32,
    right: u32,
    offset: u32,
    count: u32,
}

impl BinNode {
    const UNUSED: BinNode = BinNode { bounds: Aabb::EMPTY, left: 0, right: 0, offset: 0, count: 0 };
}

/// Build the binary subtree over `items` at `depth` into `nodes`, whose first slot is the
/// tree's node `base`, and `prims`, whose first slot is the tree's primitive `prim_base`.
///
/// A subtree over n items owns 2n − 1 consecutive node slots: its root, then the
/// 2n_l − 1 of its left half, then the 2n_r − 1 of its right half, and n primitive slots,
/// the left half's first. So the halves of a large set are built in parallel into disjoint
/// slices (the top `PARALLEL_MAX_DEPTH` levels only), with no copies, and the tree is the
/// one a sequential build writes. Slots a subtree leaves unused (a leaf of k items uses one
/// of its 2k − 1) are never reached from the root.
///
/// `extent` is that of `items`: the root's is found by one pass, every other node's by
/// its parent's split, so a node reads its items twice (binning and partition).
#[allow(clippy::too_many_arguments)]
fn build_into(
    items: &mut [Item],
    extent: Extent,
    depth: usize,
    traversal_cost: f64,
    nodes: &mut [BinNode],
    base: u32,
    prims: &mut [u32],
    prim_base: u32,
) {
    let n = items.len();
    debug_assert!(nodes.len() == 2 * n - 1 && prims.len() == n);
    let (node, nodes) = nodes.split_first_mut().expect("a subtree owns 2n − 1 ≥ 1 slots");
    *node = BinNode { bounds: pad(extent.bounds), ..BinNode::UNUSED };
    let split = if n == 1 || depth + 1 >= STACK_SIZE { None } else { find_split(items, &extent, traversal_cost) };
    let Some((mid, left_extent, right_extent)) = split else {
        node.offset = prim_base;
        node.count = n as u32;
        for (p, it) in prims.iter_mut().zip(items.iter()) {
            *p = it.index;
        }
        return;
    };
    let (left, right) = items.split_at_mut(mid);
    let (left_nodes, right_nodes) = nodes.split_at_mut(2 * mid - 1);
    let (left_prims, right_prims) = prims.split_at_mut(mid);
    let (l, r) = (base + 1, base + 2 * mid as u32);
    let (pl, pr) = (prim_base, prim_base + mid as u32);
    node.left = l;
    node.right = r;
    let d = depth + 1;
    if n >= PARALLEL_MIN_ITEMS && depth < PARALLEL_MAX_DEPTH {
        rayon::join(
            || build_into(left, left_extent, d, traversal_cost, left_nodes, l, left_prims, pl),
            || build_into(right, right_extent, d, traversal_cost, right_nodes, r, right_prims, pr),
        );
    } else {
        build_into(left, left_extent, d, traversal_cost, left_nodes, l, left_prims, pl);
        build_into(right, right_extent, d, traversal_cost, right_nodes, r, right_prims, pr);
    }
}

/// The wide tree over `items` (not empty), into `bvh.nodes` and `bvh.prims`.
/// `traversal_cost` is the cost of a node visit relative to one primitive test.
pub(super) fn build(bvh: &mut Bvh, items: &mut [Item], traversal_cost: f64) {
    let n = items.len();
    // Filled on every thread when large: the 2n − 1 slots are 128 MB for a million
    // triangles.
    let mut nodes: Vec<BinNode> = map_indices(2 * n - 1, |_| BinNode::UNUSED);
    let mut prims = vec![0u32; n];
    build_into(items, Extent::of(items), 0, traversal_cost, &mut nodes, 0, &mut prims, 0);
    bvh.bounds = Node::round_out(&nodes[0].bounds);
    bvh.prims = prims;
    // The root's lanes are its binary children (or the root itself when it is a leaf).
    let root = &nodes[0];
    let kids: &[u32] = if root.count > 0 { &[0] } else { &[root.left, root.right] };
    bvh.nodes = if n >= PARALLEL_SETUP_MIN {
        collapse_root(&nodes, kids)
    } else {
        let mut out = Vec::new();
        collapse(&nodes, kids, &mut out);
        out.shrink_to_fit();
        out
    };
}

/// The lanes of the wide node over the binary nodes `kids` (one or two of them): while
/// there are fewer than `LANES`, the interior lane of largest area (the first on ties)
/// gives way to its two children.
fn open_lanes(bin: &[BinNode], kids: &[u32]) -> ([u32; LANES], usize) {
    let mut lanes = [0u32; LANES];
    lanes[..kids.len()].copy_from_slice(kids);
    let mut n = kids.len();
    while n < LANES {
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
    (lanes, n)
}

/// Append the wide node over the binary nodes `kids` and its subtrees, depth first;
/// returns its index.
fn collapse(bin: &[BinNode], kids: &[u32], out: &mut Vec<Node>) -> u32 {
    let (lanes, n) = open_lanes(bin, kids);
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

/// The wide tree over the binary root's `kids`, as `collapse` writes it from an empty
/// vector, with the root's interior lanes collapsed in parallel: each into a vector of its
/// own (its nodes numbered from 0, its root first), appended after the root in lane order
/// with its interior children renumbered by where it lands. The walk over the binary nodes
/// waits on memory (a node's right child lies far from it), so two threads halve it, and
/// the nodes are written once into a vector of their exact number: one sequential
/// collapse into a guessed capacity, shrunk after, took 0.095 s for a million triangles,
/// and this takes 0.055–0.063 s on two threads.
fn collapse_root(bin: &[BinNode], kids: &[u32]) -> Vec<Node> {
    let (lanes, n) = open_lanes(bin, kids);
    let blocks: Vec<Vec<Node>> = lanes[..n]
        .par_iter()
        .map(|&k| {
            let b = &bin[k as usize];
            let mut block = Vec::new();
            if b.count == 0 {
                collapse(bin, &[b.left, b.right], &mut block);
            }
            block
        })
        .collect();
    let mut out = Vec::with_capacity(1 + blocks.iter().map(Vec::len).sum::<usize>());
    out.push(Node::EMPTY);
    for (lane, (&k, block)) in lanes[..n].iter().zip(&blocks).enumerate() {
        let b = &bin[k as usize];
        if b.count > 0 {
            out[0].set_lane(lane, &b.bounds, b.offset, b.count);
        } else {
            let base = out.len() as u32;
            out[0].set_lane(lane, &b.bounds, base, 0);
            out.extend(block.iter().map(|node| node.renumbered(base)));
        }
    }
    out
}

/// The box grown by the relative pad, so rounding in the primitive tests never lands a hit
/// outside it.
fn pad(b: Aabb) -> Aabb {
    let scale = BVH_BOX_PAD_REL * (1.0 + b.min.abs().max(b.max.abs()).max_element());
    Aabb { min: b.min - Vec3::splat(scale), max: b.max + Vec3::splat(scale) }
}

// `Item::bins` holds a bin in a byte.
const _: () = assert!(SAH_BINS <= 256);

/// Items per bin, per axis.
type Counts = [[usize; SAH_BINS]; 3];
/// Box of each bin's items, per axis.
type Boxes = [[Aabb; SAH_BINS]; 3];

/// The bin of centroid coordinate `c` in a centroid box from `lo` of extent `size` on its
/// axis. The quotient lies in [0, SAH_BINS] (the centroid is in the box), or is NaN on an
/// axis of zero extent (0/0); the cast to i32 (cheaper than to usize on x86-64) takes NaN
/// to 0 as that one does, and is a floor here.
#[inline(always)]
fn bin_on(c: f64, lo: f64, size: f64) -> usize {
    let f = (c - lo) / size * SAH_BINS as f64;
    (f as i32).clamp(0, SAH_BINS as i32 - 1) as usize
}

/// Count `it` and grow its bin's box on each axis, and note its bins in it (an axis of
/// zero extent bins everything into bin 0; `find_split` skips it).
#[inline(always)]
fn bin_item(counts: &mut Counts, boxes: &mut Boxes, it: &mut Item, lo: &[f64; 3], size: &[f64; 3]) {
    let c = it.bounds.center().to_array();
    for axis in 0..3 {
        let b = bin_on(c[axis], lo[axis], size[axis]);
        counts[axis][b] += 1;
        boxes[axis][b] = boxes[axis][b].union(&it.bounds);
        it.bins[axis] = b as u8;
    }
}

/// The best binned SAH split of `items`, partitioning them in place: `mid` with
/// `items[..mid]` left, and the extents of the two sides; or `None` when a leaf is cheaper
/// (or no split separates them).
///
/// One pass bins every item on all three axes at once, and the partition finds the
/// sides' centroid boxes as it moves the items; their boxes are the unions of their bins'.
/// The split is the one that three passes, one an axis, would choose: the same bins, the
/// same sweeps in the same order.
fn find_split(items: &mut [Item], extent: &Extent, traversal_cost: f64) -> Option<(usize, Extent, Extent)> {
    let n = items.len();
    let cb = extent.centroids;
    // Arrays: a `DVec3` indexed by a run-time axis is a chain of branches per read.
    let (lo, size) = (cb.min.to_array(), (cb.max - cb.min).to_array());
    let bin = |counts: &mut Counts, boxes: &mut Boxes, it: &mut Item| bin_item(counts, boxes, it, &lo, &size);
    let mut counts: Counts = [[0; SAH_BINS]; 3];
    let mut boxes: Boxes = [[Aabb::EMPTY; SAH_BINS]; 3];
    if n < PAIRED_BINNING_MIN_ITEMS {
        items.iter_mut().for_each(|it| bin(&mut counts, &mut boxes, it));
    } else {
        // Neighbouring items of a coherent set often fall in one bin, and each union then
        // waits for the previous one's store: alternate items go to two sets of bins,
        // merged after (counts add, and unions are exact whatever their order, so the
        // bins are the same).
        let mut counts2: Counts = [[0; SAH_BINS]; 3];
        let mut boxes2: Boxes = [[Aabb::EMPTY; SAH_BINS]; 3];
        let mut pairs = items.chunks_exact_mut(2);
        for pair in pairs.by_ref() {
            let (a, b) = pair.split_at_mut(1);
            bin(&mut counts, &mut boxes, &mut a[0]);
            bin(&mut counts2, &mut boxes2, &mut b[0]);
        }
        pairs.into_remainder().iter_mut().for_each(|it| bin(&mut counts, &mut boxes, it));
        for axis in 0..3 {
            for b in 0..SAH_BINS {
                counts[axis][b] += counts2[axis][b];
                boxes[axis][b] = boxes[axis][b].union(&boxes2[axis][b]);
            }
        }
    }
    // (cost, axis, bins to the left of the split)
    let mut best: Option<(f64, usize, usize)> = None;
    for axis in 0..3 {
        if size[axis] <= 0.0 {
            continue;
        }
        let (counts, boxes) = (&counts[axis], &boxes[axis]);
        // Right-to-left sweep of areas·counts, then left-to-right to combine. An empty bin
        // changes neither side's box (a union with the empty box is exact) nor its count,
        // so the split after it costs the same bits as the one before it: the sweeps skip
        // it (the right sweep copies its neighbour's cost; the left sweep's strict `<`
        // would keep the earlier of the two anyway).
        let mut right_cost = [0.0f64; SAH_BINS + 1];
        let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0usize);
        for i in (1..SAH_BINS).rev() {
            if counts[i] == 0 {
                right_cost[i] = right_cost[i + 1];
                continue;
            }
            acc_box = acc_box.union(&boxes[i]);
            acc_n += counts[i];
            right_cost[i] = acc_box.area() * acc_n as f64;
        }
        let (mut acc_box, mut acc_n) = (Aabb::EMPTY, 0usize);
        for i in 1..SAH_BINS {
            if counts[i - 1] == 0 {
                continue;
            }
            acc_box = acc_box.union(&boxes[i - 1]);
            acc_n += counts[i - 1];
            if acc_n == n {
                break;
            }
            let cost = acc_box.area() * acc_n as f64 + right_cost[i];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i));
            }
        }
    }
    let (cost, axis, split_bin) = best?;
    let area = extent.bounds.area();
    // Compare in units of one primitive test, as A·(C_trav + (A_L N_L + A_R N_R)/A).
    let split_cost = traversal_cost * area + cost;
    let leaf_cost = n as f64 * area;
    if n <= MAX_LEAF_PRIMS && split_cost >= leaf_cost {
        return None;
    }
    let side = |bins: std::ops::Range<usize>| boxes[axis][bins].iter().fold(Aabb::EMPTY, |b, o| b.union(o));
    let (mut left, mut right) = (
        Extent { bounds: side(0..split_bin), centroids: Aabb::EMPTY },
        Extent { bounds: side(split_bin..SAH_BINS), centroids: Aabb::EMPTY },
    );
    // Partition in place (unstable), left = bins below the split.
    let mut mid = 0;
    for i in 0..n {
        let c = items[i].bounds.center();
        if (items[i].bins[axis] as usize) < split_bin {
            left.centroids = left.centroids.grow(c);
            items.swap(i, mid);
            mid += 1;
        } else {
            right.centroids = right.centroids.grow(c);
        }
    }
    debug_assert!(mid > 0 && mid < n);
    Some((mid, left, right))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::splitmix_f64;

    /// The split `find_split` should choose, by the definition: every boundary between
    /// bins on every axis of non-zero centroid extent, each side's box and count taken from
    /// its items directly, the first of the lowest costs (axis, then boundary order).
    fn naive_split(items: &[Item], cb: &Aabb) -> Option<(usize, usize)> {
        let (lo, size) = (cb.min.to_array(), (cb.max - cb.min).to_array());
        let mut best: Option<(f64, usize, usize)> = None;
        for axis in 0..3 {
            if size[axis] <= 0.0 {
                continue;
            }
            for i in 1..SAH_BINS {
                let left = |it: &&Item| bin_on(it.bounds.center()[axis], lo[axis], size[axis]) < i;
                let l: Vec<&Item> = items.iter().filter(left).collect();
                let r: Vec<&Item> = items.iter().filter(|it| !left(it)).collect();
                if l.is_empty() || r.is_empty() {
                    continue;
                }
                let area = |s: &[&Item]| s.iter().fold(Aabb::EMPTY, |b, it| b.union(&it.bounds)).area();
                let cost = area(&l) * l.len() as f64 + area(&r) * r.len() as f64;
                if best.is_none_or(|(c, _, _)| cost < c) {
                    best = Some((cost, axis, i));
                }
            }
        }
        best.map(|(_, axis, i)| (axis, i))
    }

    #[test]
    fn the_parallel_collapse_writes_the_sequential_one() {
        let mut s = 3u64;
        // One item (the root a leaf), a few (one wide node), and thousands (blocks).
        for n in [1usize, 3, 9, 40, 5000] {
            let mut items: Vec<Item> = (0..n)
                .map(|i| {
                    let c = Vec3::new(splitmix_f64(&mut s), splitmix_f64(&mut s), splitmix_f64(&mut s)) * 10.0;
                    let h = Vec3::splat(0.01 + 0.1 * splitmix_f64(&mut s));
                    Item { bounds: Aabb { min: c - h, max: c + h }, index: i as u32, bins: [0; 3] }
                })
                .collect();
            let mut nodes = vec![BinNode::UNUSED; 2 * n - 1];
            let mut prims = vec![0u32; n];
            let extent = Extent::of(&items);
            build_into(&mut items, extent, 0, TRAVERSAL_COST, &mut nodes, 0, &mut prims, 0);
            let root = &nodes[0];
            let kids: &[u32] = if root.count > 0 { &[0] } else { &[root.left, root.right] };
            let mut sequential = Vec::new();
            collapse(&nodes, kids, &mut sequential);
            let parallel = collapse_root(&nodes, kids);
            assert_eq!(parallel, sequential, "{n} items");
            assert!(n < 5000 || parallel.len() > 100, "{n} items: {} nodes", parallel.len());
        }
    }

    #[test]
    fn the_split_is_the_cheapest_boundary_and_the_sides_extents_are_their_items() {
        let mut s = 7u64;
        for case in 0..60 {
            // Sets of every size around the paired-binning threshold; clustered ones leave
            // most bins empty (the sweeps skip those), flat ones have an axis of zero
            // centroid extent, and duplicated ones tie costs.
            let n = [2, 3, 5, 17, 63, 64, 65, 200][case % 8];
            let mut items: Vec<Item> = (0..n)
                .map(|i| {
                    let mut c = Vec3::new(splitmix_f64(&mut s), splitmix_f64(&mut s), splitmix_f64(&mut s));
                    if case % 3 == 1 {
                        c = (c * 4.0).floor() * 0.25; // clustered on a coarse grid
                    }
                    if case % 5 == 2 {
                        c.y = 0.5; // flat
                    }
                    let h = Vec3::splat(0.01 + 0.2 * splitmix_f64(&mut s));
                    Item { bounds: Aabb { min: c - h, max: c + h }, index: i as u32, bins: [0; 3] }
                })
                .collect();
            let extent = Extent::of(&items);
            let want = naive_split(&items, &extent.centroids);
            let before = items.clone();
            // Traversal cost 0 with more than MAX_LEAF_PRIMS items: a split whenever one
            // separates the items.
            let got = find_split(&mut items, &extent, if n > MAX_LEAF_PRIMS { 0.0 } else { -1e300 });
            let Some((axis, split_bin)) = want else {
                assert!(got.is_none(), "case {case}: no boundary separates the items, yet a split");
                continue;
            };
            let (mid, left, right) = got.unwrap_or_else(|| panic!("case {case}: no split"));
            let (lo, size) =
                (extent.centroids.min.to_array(), (extent.centroids.max - extent.centroids.min).to_array());
            let is_left = |it: &Item| bin_on(it.bounds.center()[axis], lo[axis], size[axis]) < split_bin;
            assert!(items[..mid].iter().all(is_left) && !items[mid..].iter().any(is_left), "case {case}");
            // The same items, each once.
            let mut a: Vec<u32> = items.iter().map(|it| it.index).collect();
            a.sort_unstable();
            assert_eq!(a, before.iter().map(|it| it.index).collect::<Vec<_>>(), "case {case}");
            for (side, e) in [(&items[..mid], left), (&items[mid..], right)] {
                let want = Extent::of(side);
                assert_eq!((e.bounds, e.centroids), (want.bounds, want.centroids), "case {case}");
            }
        }
    }
}
