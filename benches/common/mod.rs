//! What the benchmarks share (a module of each bench target, not a target of its own).

/// A plain seeded SplitMix64 stream (`prism::sampling::splitmix_f64`), the generator of the
/// peer programs (`benches/peers/embree_rays.c`) too.
pub struct Rng(pub u64);

impl Rng {
    /// Next value in [0, 1): the top 53 bits of the next output.
    pub fn next(&mut self) -> f64 {
        prism::sampling::splitmix_f64(&mut self.0)
    }
}
