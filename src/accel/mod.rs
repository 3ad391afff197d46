//! Acceleration: bounding boxes and the slab test.
pub mod aabb;
pub mod bvh;
pub use aabb::Aabb;
pub use bvh::Bvh;

use rayon::prelude::*;

/// Fewest items for which the set-up of a mesh or a BVH (triangle boxes, build items, node
/// slots, the closedness check, the collapse) runs a pass on rayon's threads. Handing a
/// pass to the pool costs tens of microseconds whatever its length, more than a small
/// mesh's pass takes on the calling thread: with every pass parallel, the forest's five
/// meshes of 1–13 K triangles were set up 3 ms slower on two threads.
pub(crate) const PARALLEL_SETUP_MIN: usize = 1 << 14;

/// `(0..n).map(f).collect()`, on rayon's threads from `PARALLEL_SETUP_MIN` items: the same
/// vector, in the same order, either way.
pub(crate) fn map_indices<U: Send>(n: usize, f: impl Fn(usize) -> U + Sync + Send) -> Vec<U> {
    if n >= PARALLEL_SETUP_MIN {
        (0..n).into_par_iter().map(f).collect()
    } else {
        (0..n).map(f).collect()
    }
}

/// `(0..n).filter_map(f).collect()`, on rayon's threads from `PARALLEL_SETUP_MIN` items,
/// in index order either way.
pub(crate) fn filter_map_indices<U: Send>(n: usize, f: impl Fn(usize) -> Option<U> + Sync + Send) -> Vec<U> {
    if n >= PARALLEL_SETUP_MIN {
        (0..n).into_par_iter().filter_map(f).collect()
    } else {
        (0..n).filter_map(f).collect()
    }
}

/// `(0..n).all(f)`, on rayon's threads from `PARALLEL_SETUP_MIN` items: the same answer
/// either way (which items the parallel search looks at before a `false` may differ).
pub(crate) fn all_indices(n: usize, f: impl Fn(usize) -> bool + Sync + Send) -> bool {
    if n >= PARALLEL_SETUP_MIN {
        (0..n).into_par_iter().all(f)
    } else {
        (0..n).all(f)
    }
}
