//! Spectral quantities carried through the ray tree.
//!
//! A camera sample carries a *wavelength packet*: `L` lanes, each a wavelength in nm with its
//! sampling density. In spectral mode the lanes are stratified over 360–830 nm with one
//! random offset per sample; in RGB mode the packet has three lanes that stand for the sRGB
//! channels, with a representative wavelength each so that dispersive glass still bends them
//! apart. `L` is a const generic so that every spectral operation is a fixed-size loop the
//! compiler unrolls and vectorises.

pub mod cie;
pub mod color;
pub mod lambda;
pub mod source;
pub mod upsample;

pub use lambda::{LambdaPdf, Placement, WavelengthSampling};
pub use source::{Spectrum, SpectrumKind};

use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, MulAssign, Sub};

/// Shortest wavelength sampled in spectral mode (nm); the CIE 1931 table starts here.
pub const LAMBDA_MIN_NM: f64 = 360.0;
/// Longest wavelength sampled in spectral mode (nm); the CIE 1931 table ends here.
pub const LAMBDA_MAX_NM: f64 = 830.0;

/// Rows of the dense 1 nm tables spectra are resampled to for rendering (360..=830 nm).
pub const DENSE_ROWS: usize = 471;

/// Representative wavelengths (nm) of the R, G and B lanes in RGB mode: the dominant
/// wavelengths of the sRGB primaries seen from D65 (611.3, 549.1 and 464.3 nm, computed
/// from the primaries' chromaticities with the CIE 1931 spectrum locus).
pub const RGB_LANE_LAMBDA_NM: [f64; 3] = [611.3, 549.1, 464.3];

/// How the lanes of a packet are to be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Lanes are wavelengths; spectra are evaluated at them.
    Spectral,
    /// Three lanes are the linear sRGB channels.
    Rgb,
}

/// A wavelength packet of `L` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledWavelengths<const L: usize> {
    /// Wavelength of each lane (nm).
    pub lambda_nm: [f64; L],
    /// Per lane, 1/(pᵢ·n) (nm): pᵢ the lane's sampling density (1/nm), n the carrying
    /// lanes; what the film weighs the lane's radiance by, so that no division is left
    /// for the draw or the film. 0 for a padding lane that carries nothing; 1 for the
    /// lanes of an RGB packet, which the film does not weigh. Always finite and ≥ 0
    /// (`project_lanes` relies on it).
    pub weight: [f64; L],
    /// Bit `i` set when lane `i` travels with this ray. A packet that splits at a
    /// dispersive interface hands each child the lanes that follow its direction.
    pub mask: u64,
    /// Whether the lanes are wavelengths or RGB channels.
    pub mode: Mode,
    /// Per lane, the 1 nm table row below the wavelength (λ = 360 + knot + frac), shared by
    /// every tabulated spectrum the lane is evaluated on. Always at most `DENSE_ROWS − 2`:
    /// every write clamps it (`set_lane`, `set_lane_in_range`, the draws of `lambda.rs`,
    /// padding's 0), and the field is private to `spectrum` so that nothing else writes
    /// it; `dense_lane` reads its two rows without a clamp or bounds check on that.
    knot: [u16; L],
    /// Per lane, the fraction between `knot` and the next row.
    pub frac: [f64; L],
    /// Lanes carrying light in the pixel sample this packet came from (non-zero
    /// density when it was made); a single lane split off a packet keeps the count.
    pub lanes: u16,
    /// Per lane, [`SampledWavelengths::importance`], computed when the packet is made.
    pub imp: [f64; L],
    /// In RGB mode, the colour channel of lane 0 (lane i is channel `channel + i`): 0 for
    /// a packet of the three channels, the lane's own channel for the one-lane packet
    /// split off such a packet at a dispersive interface (only one-lane packets have
    /// another). 0 in spectral mode.
    pub channel: u8,
}

impl<const L: usize> SampledWavelengths<L> {
    /// `n` stratified wavelengths over [360, 830] nm: lane `i` at
    /// `min + (i + u)/n · (max − min)`, with one offset `u ∈ [0, 1)` for the whole sample
    /// (the `Stratified` placement with the uniform density).
    /// Lanes `n..L` are padding with zero density. Requires `1 ≤ n ≤ L ≤ 64`.
    pub fn stratified(n: usize, u: f64) -> Self {
        Self::sample(n, u, WavelengthSampling { placement: Placement::Stratified, pdf: LambdaPdf::Uniform })
    }

    /// A spectral packet of wavelengths with their densities and the densities'
    /// reciprocals (0 for padding lanes); knots and importance are found here.
    #[inline]
    pub(crate) fn from_lambdas(lambda_nm: [f64; L], pdf: [f64; L], inv_pdf: [f64; L], mask: u64) -> Self {
        let lanes = pdf.iter().map(|&p| (p > 0.0) as u16).sum::<u16>();
        let mut wl = Self::spectral_empty(lanes, mask);
        let rows = lane_rows();
        let inv_n = 1.0 / lanes.max(1) as f64;
        for i in 0..L {
            wl.set_lane(i, lambda_nm[i], inv_pdf[i] * inv_n, rows);
        }
        wl
    }

    /// A spectral packet whose lanes are all padding (360 nm, zero density), to be filled
    /// by `set_lane`; `lanes` is the count that will carry light.
    #[inline(always)]
    pub(crate) fn spectral_empty(lanes: u16, mask: u64) -> Self {
        SampledWavelengths {
            lambda_nm: [LAMBDA_MIN_NM; L],
            weight: [0.0; L],
            mask,
            mode: Mode::Spectral,
            knot: [0; L],
            frac: [0.0; L],
            lanes,
            imp: [0.0; L],
            channel: 0,
        }
    }

    /// Lane `i` as padding: 360 nm, zero weight, importance and fraction, as in
    /// `spectral_empty`.
    #[inline(always)]
    pub(crate) fn set_padding(&mut self, i: usize) {
        self.lambda_nm[i] = LAMBDA_MIN_NM;
        self.weight[i] = 0.0;
        self.knot[i] = 0;
        self.frac[i] = 0.0;
        self.imp[i] = 0.0;
    }

    /// Lane `i` at `lambda_nm` with weight `inv_pdf_n` = 1/(p·n), p its density and n
    /// the carrying lanes, which also scales its importance (the bound of [`LaneRow`]
    /// interpolated at the lane's knot).
    #[inline(always)]
    pub(crate) fn set_lane(&mut self, i: usize, lambda_nm: f64, inv_pdf_n: f64, rows: &[LaneRow; DENSE_ROWS]) {
        // x ∈ [0, 470] (NaN → 0 by the cast); the cast to i32, cheaper than to usize
        // on x86-64, is a floor there.
        let x = (lambda_nm - LAMBDA_MIN_NM).clamp(0.0, LAMBDA_MAX_NM - LAMBDA_MIN_NM);
        let k = ((x as i32).max(0) as usize).min(DENSE_ROWS - 2);
        self.store_lane(i, lambda_nm, x, k, inv_pdf_n, rows);
    }

    /// `set_lane` for a wavelength known to lie in [360, 830] nm (not NaN): the same
    /// values without the clamp.
    #[inline(always)]
    pub(crate) fn set_lane_in_range(&mut self, i: usize, lambda_nm: f64, inv_pdf_n: f64, rows: &[LaneRow; DENSE_ROWS]) {
        debug_assert!((LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&lambda_nm));
        let x = lambda_nm - LAMBDA_MIN_NM;
        let k = floor_index(x, DENSE_ROWS - 2);
        self.store_lane(i, lambda_nm, x, k, inv_pdf_n, rows);
    }

    /// The lane's fields from its offset x = λ − 360 nm and the row k below it.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn store_lane(&mut self, i: usize, lambda_nm: f64, x: f64, k: usize, inv_pdf_n: f64, rows: &[LaneRow; DENSE_ROWS]) {
        let f = x - k as f64;
        self.lambda_nm[i] = lambda_nm;
        self.weight[i] = inv_pdf_n;
        self.knot[i] = k as u16;
        self.frac[i] = f;
        self.imp[i] = row_bound(rows, k, f) * inv_pdf_n;
    }

    /// Lanes for RGB mode (`L` must be 3).
    pub fn rgb() -> Self {
        debug_assert_eq!(L, 3);
        // Knots as for a spectral lane; every RGB lane has importance 1.
        let mut wl = Self::spectral_empty(L as u16, lane_mask(L));
        let rows = lane_rows();
        for (i, &l) in RGB_LANE_LAMBDA_NM.iter().enumerate().take(L) {
            wl.set_lane(i, l, 1.0, rows);
        }
        wl.mode = Mode::Rgb;
        wl.imp = [1.0; L];
        wl
    }

    /// One wavelength only, in lane 0 (for `prism tree --wavelength`).
    pub fn single(lambda_nm: f64) -> Self {
        let mut l = [lambda_nm; L];
        l[0] = lambda_nm;
        let mut pdf = [0.0; L];
        pdf[0] = 1.0 / (LAMBDA_MAX_NM - LAMBDA_MIN_NM);
        let mut inv_pdf = [0.0; L];
        inv_pdf[0] = LAMBDA_MAX_NM - LAMBDA_MIN_NM;
        Self::from_lambdas(l, pdf, inv_pdf, 1)
    }

    /// Number of lanes carrying light (non-zero density) in the pixel sample, before any
    /// split.
    #[inline]
    pub fn carrying(&self) -> usize {
        self.lanes as usize
    }

    /// Lane `i` alone, as a one-lane packet (the ray of one wavelength after a split);
    /// it keeps the sample's lane count, so its share and importance stay those of one
    /// lane of the sample.
    #[inline]
    pub fn lane(&self, i: usize) -> SampledWavelengths<1> {
        SampledWavelengths {
            lambda_nm: [self.lambda_nm[i]],
            weight: [self.weight[i]],
            mask: 1,
            mode: self.mode,
            knot: [self.knot[i]],
            frac: [self.frac[i]],
            lanes: self.lanes,
            imp: [self.imp[i]],
            channel: self.channel + i as u8,
        }
    }

    /// The share of the pixel sample that the lanes of `group` carry: their count over
    /// the packet's carrying lanes (1 for an unsplit packet, 1/n for one lane of n).
    #[inline]
    pub fn share(&self, group: u64) -> f64 {
        group.count_ones() as f64 / self.carrying().max(1) as f64
    }

    /// Per lane, an upper bound on how much one unit of the lane's radiance moves any
    /// linear sRGB channel of the pixel sample: 1 for RGB lanes; for a wavelength λ,
    /// b(λ)/(p(λ)·n) with n the carrying lanes and b the bound of [`LaneRow`]
    /// interpolated between the 1 nm rows. 0 for padding lanes.
    #[inline]
    pub fn importance(&self) -> [f64; L] {
        self.imp
    }

    /// Whether lane `i` travels with this ray.
    #[inline]
    pub fn is_active(&self, i: usize) -> bool {
        self.mask & (1 << i) != 0
    }

    /// The same packet restricted to the lanes in `mask`.
    #[inline]
    pub fn with_mask(&self, mask: u64) -> Self {
        SampledWavelengths { mask, ..*self }
    }

    /// The wavelengths of the active lanes (nm), for the ray tree.
    pub fn active_lambdas(&self) -> Vec<f64> {
        (0..L).filter(|&i| self.is_active(i)).map(|i| self.lambda_nm[i]).collect()
    }
}

/// What a lane needs of the 1 nm row k (λ = 360 + k nm), in one 32-byte record so that
/// two rows share a cache line and the packet's draw reads a lane's importance bound and
/// the film's weights for it from the same lines: the colour-matching functions of the
/// linear sRGB primaries r̄, ḡ, b̄ = M·(x̄, ȳ, z̄) (M the XYZ → sRGB matrix, x̄ȳz̄ the CIE 1931
/// functions as `cie::cmf_row`), so that the film weighs a lane straight into linear
/// sRGB with no matrix a sample, and the importance bound, max_j Σ_c |M_jc|·c̄_c(λ_k):
/// how much a unit of radiance at that wavelength moves any linear sRGB channel. Each channel's
/// bound is linear in c̄ and their maximum is convex, so the linear interpolation of the
/// rows bounds it from above between rows too. (In separate tables the two lookups took
/// 579 K first-level read misses in cachegrind, whitted1980 at 160×120; merged, 378 K.)
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct LaneRow {
    /// r̄, ḡ, b̄ at the row: M·(x̄, ȳ, z̄).
    pub rgb: [f64; 3],
    /// The importance bound at the row.
    pub bound: f64,
}

/// `f` at the 1 nm rows 360..=830 nm: a dense table for [`SampledWavelengths::dense_lane`].
pub(crate) fn dense_rows(f: impl Fn(f64) -> f64) -> [f64; DENSE_ROWS] {
    std::array::from_fn(|k| f(LAMBDA_MIN_NM + k as f64))
}

impl<const L: usize> SampledWavelengths<L> {
    /// A dense 1 nm table (`DENSE_ROWS` rows from 360 nm) at lane `i`: rows `knot` and
    /// `knot + 1` interpolated linearly by the lane's fraction. Spectra and index tables
    /// are read this way. The knot is in range by the field's invariant, so the two reads
    /// take neither a clamp nor a bounds check. With the clamp, two of a lane's eight
    /// instructions, whitted1980 (160×120, spectral) took 318.3 M instructions; without,
    /// 311.7 M.
    #[inline(always)]
    pub(crate) fn dense_lane(&self, d: &[f64; DENSE_ROWS], i: usize) -> f64 {
        let k = self.knot[i] as usize;
        debug_assert!(k <= DENSE_ROWS - 2);
        // SAFETY: k ≤ DENSE_ROWS − 2 (the `knot` field's invariant: every write clamps
        // it, and only this module and its children write it), so rows k and k + 1 lie
        // in the table.
        let (a, b) = unsafe { (*d.get_unchecked(k), *d.get_unchecked(k + 1)) };
        a + (b - a) * self.frac[i]
    }

    /// `dense_lane` at every lane (which the compiler pairs into SSE2 vectors). An AVX2
    /// version, four lanes an instruction behind a CPU check, took whitted1980 (160×120,
    /// spectral) from 312.7 M to 314.6 M instructions: the check, the call and the copy
    /// of its result cost more than the two instructions a lane it saved.
    #[inline(always)]
    pub(crate) fn dense_lanes(&self, d: &[f64; DENSE_ROWS]) -> [f64; L] {
        std::array::from_fn(|i| self.dense_lane(d, i))
    }
}

/// What the film weighs a lane by: r̄, ḡ, b̄ (the sRGB primaries' colour-matching
/// functions) at the lane's wavelength, then the importance bound there: the lane's two
/// 32-byte [`LaneRow`]s interpolated whole. The film reads the first three; with the
/// fourth the draw stores a lane's interpolated row in one write instead of two
/// (`fill_visible_full_avx2`).
pub type LaneCmf = [f64; 4];

/// [`LaneCmf`] at the knot and fraction of a lane: the 1 nm rows `knot` and `knot + 1`
/// interpolated linearly. A lane's knot is in range by its field's invariant, so it is
/// not clamped again (as `SampledWavelengths::dense_lane` does not).
#[inline(always)]
pub(crate) fn row_cmf(rows: &[LaneRow; DENSE_ROWS], knot: u16, frac: f64) -> LaneCmf {
    debug_assert!(knot as usize <= DENSE_ROWS - 2);
    row_cmf_at(rows, knot as usize, frac)
}

/// `row_cmf` at a row `k ≤ DENSE_ROWS − 2` already in range; its fourth value is
/// `row_bound`'s, to the bit.
#[inline(always)]
pub(crate) fn row_cmf_at(rows: &[LaneRow; DENSE_ROWS], k: usize, frac: f64) -> LaneCmf {
    let (a, b) = (rows[k].rgb, rows[k + 1].rgb);
    [a[0] + (b[0] - a[0]) * frac, a[1] + (b[1] - a[1]) * frac, a[2] + (b[2] - a[2]) * frac, row_bound(rows, k, frac)]
}

/// The importance bound at row `k ≤ DENSE_ROWS − 2` and fraction `frac` of a lane: rows
/// `k` and `k + 1` interpolated linearly.
#[inline(always)]
pub(crate) fn row_bound(rows: &[LaneRow; DENSE_ROWS], k: usize, frac: f64) -> f64 {
    let (b0, b1) = (rows[k].bound, rows[k + 1].bound);
    b0 + (b1 - b0) * frac
}

/// Per lane of a packet, the sRGB primaries' colour-matching functions r̄, ḡ, b̄ at its
/// wavelength (padding lanes included): what the film weighs the lane's radiance by.
pub fn lane_cmf<const L: usize>(wl: &SampledWavelengths<L>) -> [LaneCmf; L] {
    let rows = lane_rows();
    std::array::from_fn(|i| row_cmf(rows, wl.knot[i], wl.frac[i]))
}

/// Linear sRGB of a spectral packet's radiance `l`, given its lanes' colour-matching
/// functions `cmf` ([`lane_cmf`], or as a redraw found them): Σ over carrying lanes of
/// sanitize(Lᵢ)·wᵢ · (r̄, ḡ, b̄)(λᵢ), wᵢ = 1/(pᵢ·n) the lane's weight, n the carrying
/// lanes; the same as M·XYZ of the CIE projection, M applied to the rows instead of to
/// every sample. A padding lane (weight 0, finite `cmf`) adds ±0 to each sum, which
/// changes none of them (a sum that starts at +0 stays +0 under ±0).
#[inline(always)]
pub fn project_lanes<const L: usize>(
    wl: &SampledWavelengths<L>,
    l: &SampledSpectrum<L>,
    cmf: &[LaneCmf; L],
) -> [f64; 3] {
    // Without branches (`sanitize` is two selects) and without a test of the weight:
    // sanitize(Lᵢ) is finite, every weight finite and ≥ 0 and every `cmf` entry finite,
    // so a padding lane's terms are ±0. (Selecting +0 for them, as before, cost 2.4 M of
    // 329 M instructions, whitted1980 at 160×120; the sums are the same bits.)
    // Four sums, the fourth (the rows' importance bound) thrown away: one vector of four
    // where the CPU has 256-bit registers; the first three are the same bits.
    let mut rgb = [0.0; 4];
    for i in 0..L {
        debug_assert!(wl.weight[i] >= 0.0 && wl.weight[i].is_finite() && cmf[i].iter().all(|c| c.is_finite()));
        let w = crate::math::fp::sanitize(l[i]) * wl.weight[i];
        let c = cmf[i];
        for k in 0..4 {
            rgb[k] += w * c[k];
        }
    }
    [rgb[0], rgb[1], rgb[2]]
}

/// The rows of [`LaneRow`], 360..=830 nm.
pub(crate) fn lane_rows() -> &'static [LaneRow; DENSE_ROWS] {
    static B: std::sync::OnceLock<[LaneRow; DENSE_ROWS]> = std::sync::OnceLock::new();
    B.get_or_init(|| {
        let mut rows = [LaneRow::default(); DENSE_ROWS];
        for (k, r) in rows.iter_mut().enumerate() {
            let c = cie::cmf_row(k);
            r.rgb = color::xyz_to_linear_srgb(c);
            r.bound = color::XYZ_TO_SRGB
                .iter()
                .map(|m| m[0].abs() * c[0] + m[1].abs() * c[1] + m[2].abs() * c[2])
                .fold(0.0, f64::max);
        }
        rows
    })
}

/// ⌊x⌋ as an index, at most `max`, for an `x` known to lie in [0, 2³¹) (not NaN): the
/// truncation without the saturating cast's NaN and range fix-ups (about 12 instructions
/// a lane: whitted1980 at 160×120 went from 395.2 M to 388.0 M). Callers derive `x` from
/// values clamped to a table's range.
#[inline(always)]
pub(crate) fn floor_index(x: f64, max: usize) -> usize {
    debug_assert!((0.0..2147483648.0).contains(&x), "{x}");
    // SAFETY: x is finite and in [0, 2³¹) (the callers' invariant, asserted in debug
    // builds), so its truncation is an i32 and `to_int_unchecked` is defined.
    let t = unsafe { x.to_int_unchecked::<i32>() };
    (t as usize).min(max)
}

/// The mask with the lowest `n` bits set.
#[inline]
pub fn lane_mask(n: usize) -> u64 {
    if n >= 64 {
        u64::MAX
    } else {
        (1u64 << n) - 1
    }
}

/// A spectral value per lane of a packet.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledSpectrum<const L: usize>(pub [f64; L]);

impl<const L: usize> SampledSpectrum<L> {
    /// Every lane `v`.
    #[inline]
    pub fn splat(v: f64) -> Self {
        SampledSpectrum([v; L])
    }

    /// Zero.
    #[inline]
    pub fn zero() -> Self {
        Self::splat(0.0)
    }

    /// The largest lane among those in `mask`.
    #[inline]
    pub fn max_in(&self, mask: u64) -> f64 {
        // Branch-free (selects the compiler can vectorise); a NaN lane is skipped, as by
        // `f64::max`.
        if mask & lane_mask(L) == lane_mask(L) {
            // Every lane: no mask to test; for an even width, two running maxima (the even
            // and the odd lanes), which packed selects keep. The maximum does not depend on
            // the order it is taken in.
            let mut a = [0.0f64; 2];
            for i in (0..L - L % 2).step_by(2) {
                for j in 0..2 {
                    let v = self.0[i + j];
                    a[j] = crate::math::fp::greater(v, a[j]);
                }
            }
            if L % 2 == 1 {
                let v = self.0[L - 1];
                a[0] = crate::math::fp::greater(v, a[0]);
            }
            return crate::math::fp::greater(a[1], a[0]);
        }
        let mut m = 0.0f64;
        for i in 0..L {
            let v = if (mask >> i) & 1 != 0 { self.0[i] } else { 0.0 };
            m = crate::math::fp::greater(v, m);
        }
        m
    }

    /// Whether every lane is zero.
    #[inline]
    pub fn is_black(&self) -> bool {
        self.0.iter().all(|&v| v == 0.0)
    }

    /// Lane-wise map.
    #[inline]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut o = self.0;
        for v in &mut o {
            *v = f(*v);
        }
        SampledSpectrum(o)
    }

    /// `e^(−x)` lane-wise (Beer-Lambert transmittance of an optical depth).
    #[inline]
    pub fn exp_neg(self) -> Self {
        self.map(|x| (-x).exp())
    }

    /// Copy the lanes selected by `mask` from `other` into `self`.
    #[inline]
    pub fn merge_lanes(&mut self, other: &Self, mask: u64) {
        if mask & lane_mask(L) == lane_mask(L) {
            *self = *other; // every lane: a plain copy, no mask to test
            return;
        }
        for i in 0..L {
            if mask & (1 << i) != 0 {
                self.0[i] = other.0[i];
            }
        }
    }
}

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const L: usize> $tr for SampledSpectrum<L> {
            type Output = Self;
            #[inline]
            #[allow(clippy::assign_op_pattern)]
            fn $f(self, o: Self) -> Self {
                let mut r = self.0;
                for i in 0..L {
                    r[i] = r[i] $op o.0[i];
                }
                SampledSpectrum(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl<const L: usize> Mul<f64> for SampledSpectrum<L> {
    type Output = Self;
    #[inline]
    fn mul(self, s: f64) -> Self {
        self.map(|v| v * s)
    }
}

impl<const L: usize> AddAssign for SampledSpectrum<L> {
    #[inline]
    fn add_assign(&mut self, o: Self) {
        for i in 0..L {
            self.0[i] += o.0[i];
        }
    }
}

impl<const L: usize> MulAssign for SampledSpectrum<L> {
    #[inline]
    fn mul_assign(&mut self, o: Self) {
        for i in 0..L {
            self.0[i] *= o.0[i];
        }
    }
}

impl<const L: usize> Index<usize> for SampledSpectrum<L> {
    type Output = f64;
    #[inline]
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}

impl<const L: usize> IndexMut<usize> for SampledSpectrum<L> {
    #[inline]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_split_lane_keeps_its_share_and_importance() {
        let wl = SampledWavelengths::<8>::stratified(8, 0.5);
        let one = wl.lane(3);
        assert_eq!((one.lambda_nm[0], one.weight[0], one.mask), (wl.lambda_nm[3], wl.weight[3], 1));
        assert_eq!(one.carrying(), 8);
        assert_eq!(one.share(1), 1.0 / 8.0);
        assert_eq!(wl.share(wl.mask), 1.0);
        assert_eq!(one.importance()[0], wl.importance()[3]);
        // Lane 3 of 8 sits at 360 + 3.5/8·470 = 565.625 nm: the bound is the largest
        // Σ_k |M_jk|·c̄_k over the sRGB rows, times 470 nm / 8.
        // The table interpolates the bound between the rows at 565 and 566 nm, and bounds
        // the exact one at 565.625 nm from above, within 0.1 %.
        let m = color::XYZ_TO_SRGB;
        let bound = |c: [f64; 3]| {
            m.iter().map(|r| r[0].abs() * c[0] + r[1].abs() * c[1] + r[2].abs() * c[2]).fold(0.0, f64::max) * 470.0
                / 8.0
        };
        let want = bound(cie::cmf(565.0)) * 0.375 + bound(cie::cmf(566.0)) * 0.625;
        let exact = bound(cie::cmf(565.625));
        assert!((wl.importance()[3] - want).abs() < 1e-12 * want, "{} {want}", wl.importance()[3]);
        assert!(want >= exact && want < 1.001 * exact, "{want} {exact}");
        assert_eq!(SampledWavelengths::<3>::rgb().importance(), [1.0; 3]);
        assert_eq!(SampledWavelengths::<4>::stratified(2, 0.5).importance()[3], 0.0);
    }

    #[test]
    fn stratified_lanes_cover_the_range() {
        let wl = SampledWavelengths::<8>::stratified(8, 0.5);
        let step = 470.0 / 8.0;
        for i in 0..8 {
            assert!((wl.lambda_nm[i] - (360.0 + (i as f64 + 0.5) * step)).abs() < 1e-12);
            assert!((wl.weight[i] - 470.0 / 8.0).abs() < 1e-12);
        }
        let padded = SampledWavelengths::<8>::stratified(5, 0.0);
        assert_eq!(padded.carrying(), 5);
        assert_eq!(padded.mask, 0b11111);
        assert_eq!(padded.lambda_nm[0], 360.0);
    }

    /// `max_in` against its definition (the largest positive lane in the mask, NaN lanes
    /// skipped, 0 if none), for every mask of a few widths and lanes drawn from zeros,
    /// negatives, NaN, infinities and ordinary values.
    fn max_in_is_its_definition<const L: usize>() {
        let pool = [0.0, -0.0, 1.5, -2.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 3.25, 1e-300, 7.0];
        let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ L as u64;
        for _ in 0..4000 {
            let mut v = [0.0; L];
            for x in v.iter_mut() {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                *x = pool[(state >> 33) as usize % pool.len()];
            }
            let s = SampledSpectrum(v);
            for mask in 0..(1u64 << L) {
                let want = (0..L).filter(|&i| mask & (1 << i) != 0 && v[i] > 0.0).map(|i| v[i]).fold(0.0f64, f64::max);
                let got = s.max_in(mask);
                assert_eq!(got.to_bits(), want.to_bits(), "{v:?} {mask:b}");
            }
            // Bits above the width do not matter.
            assert_eq!(s.max_in(u64::MAX).to_bits(), s.max_in(lane_mask(L)).to_bits());
        }
    }

    #[test]
    fn max_in_takes_the_largest_positive_lane_of_the_mask() {
        max_in_is_its_definition::<1>();
        max_in_is_its_definition::<3>();
        max_in_is_its_definition::<4>();
        max_in_is_its_definition::<8>();
    }

    #[test]
    fn spectrum_ops() {
        let a = SampledSpectrum([1.0, 2.0, 3.0]);
        let b = SampledSpectrum([2.0, 2.0, 2.0]);
        assert_eq!((a * b).0, [2.0, 4.0, 6.0]);
        assert_eq!((a + b * 0.5).0, [2.0, 3.0, 4.0]);
        assert_eq!(a.max_in(0b011), 2.0);
        let mut c = SampledSpectrum::zero();
        c.merge_lanes(&a, 0b100);
        assert_eq!(c.0, [0.0, 0.0, 3.0]);
        c.merge_lanes(&b, 0b011);
        assert_eq!(c.0, [2.0, 2.0, 3.0]);
        c.merge_lanes(&a, u64::MAX);
        assert_eq!(c.0, a.0);
    }
}
