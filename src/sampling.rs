//! Deterministic random numbers: every pixel gets its own stream from the scene seed and
//! its index, so an image does not depend on how the pixels are spread over threads.

/// SplitMix64 (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
/// generators", OOPSLA): tiny state, passes BigCrush, ideal for seeding per pixel.
#[derive(Clone, Copy, Debug)]
pub struct Rng(u64);

impl Rng {
    /// The stream for pixel `index` of a render with `seed`.
    pub fn for_pixel(seed: u64, index: u64) -> Self {
        let mut r = Rng(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03));
        r.next_u64();
        r
    }

    /// Next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        splitmix64(&mut self.0)
    }

    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        splitmix_f64(&mut self.0)
    }
}

/// One step of SplitMix64 on the state `s`: the next 64 random bits. `Rng` is this on a
/// per-pixel state; tests and benchmarks that want a plain seeded stream call it (and
/// `splitmix_f64`) on their own.
#[inline]
pub fn splitmix64(s: &mut u64) -> u64 {
    *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The next SplitMix64 value on `s` as a uniform number in [0, 1) (its top 53 bits).
#[inline]
pub fn splitmix_f64(s: &mut u64) -> f64 {
    (splitmix64(s) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// The stratification grid for `spp` samples: `(cols, rows)` with cols·rows = spp and
/// cols the largest divisor of spp not above √spp (so 16 → 4×4, 8 → 2×4, 7 → 1×7).
pub fn strata(spp: u32) -> (u32, u32) {
    let mut a = (spp as f64).sqrt() as u32;
    while a > 1 && !spp.is_multiple_of(a) {
        a -= 1;
    }
    let a = a.max(1);
    (a, spp / a)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strata_multiply_to_spp() {
        assert_eq!(strata(1), (1, 1));
        assert_eq!(strata(16), (4, 4));
        assert_eq!(strata(8), (2, 4));
        assert_eq!(strata(7), (1, 7));
        assert_eq!(strata(12), (3, 4));
    }

    #[test]
    fn uniform_mean() {
        let mut r = Rng::for_pixel(1, 2);
        let n = 100_000;
        let mean: f64 = (0..n).map(|_| r.next_f64()).sum::<f64>() / n as f64;
        // Standard error of the mean is 1/√(12n) ≈ 9e-4; 5 sigma.
        assert!((mean - 0.5).abs() < 5e-3);
    }
}
