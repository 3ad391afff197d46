//! How the wavelengths of a packet are chosen: where the lanes sit relative to each other
//! (`Placement`) and with which density over 360–830 nm (`LambdaPdf`).
//!
//! Every strategy gives each lane i a wavelength λᵢ and a density pᵢ such that the film's
//! estimate XYZ ≈ (1/n)·Σᵢ L(λᵢ)·x̄ȳz̄(λᵢ)/pᵢ is unbiased (except `Fixed`, a deterministic
//! midpoint rule):
//! - `Stratified` (the default): lane i at F⁻¹((i + u)/n) in the primary sample space of the
//!   density's CDF F, pᵢ = p(λᵢ). The render loop rotates u over a pixel's samples
//!   (u = frac(u₀ + k/spp)), so the n·spp wavelengths of a pixel are stratified too.
//! - `Fixed`: the same with u = ½ always: the lanes are the stratum midpoints, the same in
//!   every sample. No colour noise, but a bias that only more lanes remove.
//! - `Hero` (Wilkie, Nawaz, Droske, Weidlich & Hanika 2014, "Hero wavelength spectral
//!   sampling", EGSR): one hero λₕ = F⁻¹(u) with u fresh per sample, and the other lanes its
//!   rotations λᵢ = λmin + frac((λₕ − λmin)/Δ + i/n)·Δ over the range Δ = 470 nm. Lane i
//!   has the density p(λ − i·Δ/n) (wrapped); weighting each lane by the balance heuristic over
//!   the n rotations gives pᵢ = (1/n)·Σⱼ p(λⱼ), the same for every lane (the rotations of any
//!   lane are the packet itself). With the uniform density this is the stratified packet of
//!   one sample; the difference is that the hero is not stratified across samples.
//!
//! Densities: `Uniform` p = 1/470 nm⁻¹, and `Visible`, the density of Radziszewski, Boryczko &
//! Alda (2009, "An improved technique for full spectral rendering", JWSCG 17) as pbrt-v4
//! samples it (`SampleVisibleWavelengths`, `src/pbrt/util/spectrum.h`):
//! p(λ) ∝ 1/cosh²(0.0072·(λ − 538 nm)), normalised here over 360–830 nm (pbrt's 0.0039398),
//! tabulated: its inverse CDF is the closed form (atanh) at u = j/1024 and linear in
//! between, so the density is constant on each of the 1024 cells, equal to the closed
//! form's mean there, and drawing a lane costs two adjacent table reads instead of an atanh.

use super::{lane_mask, SampledWavelengths, LAMBDA_MAX_NM, LAMBDA_MIN_NM};
use std::sync::OnceLock;

/// Where the lanes of a packet sit relative to each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum Placement {
    /// Stratum midpoints, the same in every sample.
    Fixed,
    /// One stratum per lane, one jitter per sample, rotated over the pixel's samples.
    #[default]
    Stratified,
    /// A random hero wavelength and its equally spaced rotations (Wilkie et al. 2014).
    Hero,
}

/// The density wavelengths are drawn with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub enum LambdaPdf {
    /// Uniform over 360–830 nm.
    Uniform,
    /// ∝ 1/cosh²(0.0072·(λ − 538)): most lanes where the eye is sensitive. The default:
    /// `prism converge` measured it on the speed/error frontier where uniform is not
    /// (README, "Speed against error").
    #[default]
    Visible,
}

/// A wavelength sampling strategy: placement and density.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Hash)]
pub struct WavelengthSampling {
    /// Placement of the lanes.
    pub placement: Placement,
    /// Density.
    pub pdf: LambdaPdf,
}

/// Shape constant of the visible density (1/nm), Radziszewski et al. 2009 / pbrt-v4.
pub const VISIBLE_PDF_B_PER_NM: f64 = 0.0072;
/// Centre of the visible density (nm), Radziszewski et al. 2009 / pbrt-v4.
pub const VISIBLE_PDF_CENTER_NM: f64 = 538.0;

fn tanh_at(lambda_nm: f64) -> f64 {
    (VISIBLE_PDF_B_PER_NM * (lambda_nm - VISIBLE_PDF_CENTER_NM)).tanh()
}

/// tanh(B·(360 − 538)): the visible density's CDF offset.
const VISIBLE_TANH_MIN: f64 = -0.856910625469828;

/// ∫ over 360–830 nm of B/cosh²(B(λ − 538)) = tanh(B·292) + tanh(B·178).
const VISIBLE_NORM: f64 = 1.8275019724100978;

/// Cells of the tabulated inverse CDF of the visible density.
pub const VISIBLE_CELLS: usize = 1024;

/// Cell j of the tabulated inverse CDF: u ∈ [j/C, (j+1)/C) maps linearly onto
/// [λ_j, λ_j + w_j], so the density is 1/(C·w_j) there.
#[derive(Clone, Copy, Debug, Default)]
struct Cell {
    /// λ_j = F⁻¹(j/C) in closed form (nm).
    lambda0: f64,
    /// w_j = F⁻¹((j+1)/C) − F⁻¹(j/C) (nm).
    width: f64,
    /// The density on the cell, 1/(C·w_j) (1/nm).
    pdf: f64,
    /// Its reciprocal C·w_j (nm).
    inv_pdf: f64,
}

/// The visible density's inverse CDF F⁻¹ at the cell edges u = j/C, j = 0..=C: only the
/// edges are stored (8 KiB), and a cell's width and density are found from its two edges
/// when it is drawn. A table of whole cells (32 KiB) filled the 32 KiB L1 data cache by
/// itself: cachegrind counted 12 of a spectral sample's 38 L1 misses in its lookups
/// (whitted1980, 160×120), 3.4 with the edges alone.
struct VisibleTable {
    edge: [f64; VISIBLE_CELLS + 1],
}

impl VisibleTable {
    /// Cell `j < C`: the same values, to the bit, as tabulating whole cells
    /// (w = b − a, 1/p = C·w, p = 1/(1/p)).
    #[inline(always)]
    fn cell(&self, j: usize) -> Cell {
        let (a, b) = (self.edge[j], self.edge[j + 1]);
        let inv_pdf = VISIBLE_CELLS as f64 * (b - a);
        Cell { lambda0: a, width: b - a, pdf: 1.0 / inv_pdf, inv_pdf }
    }

    /// Every cell, in order.
    #[cfg(test)]
    fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (0..VISIBLE_CELLS).map(|j| self.cell(j))
    }
}

/// The visible density's inverse CDF F⁻¹ tabulated at u = j/1024 in closed form (atanh)
/// and linear in between: the density is constant on each cell, equal to the closed form's
/// mean over it, and drawing a lane is one lookup instead of an atanh.
fn visible_cells() -> &'static VisibleTable {
    static T: OnceLock<VisibleTable> = OnceLock::new();
    T.get_or_init(|| {
        let mut edge = [0.0; VISIBLE_CELLS + 1];
        for (j, e) in edge.iter_mut().enumerate() {
            *e = if j == 0 {
                LAMBDA_MIN_NM
            } else if j == VISIBLE_CELLS {
                LAMBDA_MAX_NM
            } else {
                let t = VISIBLE_TANH_MIN + j as f64 / VISIBLE_CELLS as f64 * VISIBLE_NORM;
                (VISIBLE_PDF_CENTER_NM + t.atanh() / VISIBLE_PDF_B_PER_NM).clamp(LAMBDA_MIN_NM, LAMBDA_MAX_NM)
            };
        }
        VisibleTable { edge }
    })
}

/// `u` in [0, 1], NaN taken to 0 (`f64::clamp` keeps NaN).
#[inline(always)]
fn unit_interval(u: f64) -> f64 {
    if u > 0.0 {
        u.min(1.0)
    } else {
        0.0
    }
}

/// F⁻¹(u) of the visible table at `u ∈ [0, 1]` (not NaN: callers map it to 0 first), and
/// its cell.
#[inline(always)]
fn visible_at(cells: &VisibleTable, u: f64) -> (f64, Cell) {
    debug_assert!(!u.is_nan());
    visible_at_cell_position(cells, (u * VISIBLE_CELLS as f64).clamp(0.0, VISIBLE_CELLS as f64))
}

/// F⁻¹ of the visible table at the cell position `x = C·u ∈ [0, C]` (not NaN: both
/// callers derive it from a `u` already in [0, 1]), and its cell: the truncation is a
/// floor there, and only its top needs a clamp. The table's λ lies in [360, 830] nm.
#[inline(always)]
fn visible_at_cell_position(cells: &VisibleTable, x: f64) -> (f64, Cell) {
    let j = super::floor_index(x, VISIBLE_CELLS - 1);
    let c = cells.cell(j);
    ((c.lambda0 + (x - j as f64) * c.width).min(LAMBDA_MAX_NM), c)
}

/// The cell of the visible table that holds `lambda_nm` (in range).
fn visible_cell_of(lambda_nm: f64) -> usize {
    let cells = visible_cells();
    let u = (tanh_at(lambda_nm) - VISIBLE_TANH_MIN) / VISIBLE_NORM;
    let mut j = ((u * VISIBLE_CELLS as f64) as usize).min(VISIBLE_CELLS - 1);
    // The closed form and the table's rounded edges may disagree by one cell.
    while j > 0 && lambda_nm < cells.edge[j] {
        j -= 1;
    }
    while j + 1 < VISIBLE_CELLS && lambda_nm >= cells.edge[j + 1] {
        j += 1;
    }
    j
}

const RANGE_NM: f64 = LAMBDA_MAX_NM - LAMBDA_MIN_NM;

impl LambdaPdf {
    /// The density at `lambda_nm` (1/nm); 0 outside 360–830 nm.
    pub fn pdf(self, lambda_nm: f64) -> f64 {
        if !(LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&lambda_nm) {
            return 0.0;
        }
        match self {
            LambdaPdf::Uniform => 1.0 / RANGE_NM,
            LambdaPdf::Visible => visible_cells().cell(visible_cell_of(lambda_nm)).pdf,
        }
    }

    /// The cumulative distribution at `lambda_nm`, in [0, 1].
    pub fn cdf(self, lambda_nm: f64) -> f64 {
        let l = lambda_nm.clamp(LAMBDA_MIN_NM, LAMBDA_MAX_NM);
        match self {
            LambdaPdf::Uniform => (l - LAMBDA_MIN_NM) / RANGE_NM,
            LambdaPdf::Visible => {
                let j = visible_cell_of(l);
                let c = visible_cells().cell(j);
                ((j as f64 + ((l - c.lambda0) / c.width).clamp(0.0, 1.0)) / VISIBLE_CELLS as f64).min(1.0)
            }
        }
    }

    /// The wavelength (nm) whose CDF is `u ∈ [0, 1]`: F⁻¹(u).
    pub fn sample(self, u: f64) -> f64 {
        self.sample_with_inverse_pdf(u).0
    }

    /// F⁻¹(u) and 1/p there.
    #[inline]
    fn sample_with_inverse_pdf(self, u: f64) -> (f64, f64) {
        // `clamp` would keep a NaN, and give λ = NaN, or 830 nm with cell 0's density.
        let u = unit_interval(u);
        match self {
            LambdaPdf::Uniform => (LAMBDA_MIN_NM + u * RANGE_NM, RANGE_NM),
            LambdaPdf::Visible => {
                let (l, c) = visible_at(visible_cells(), u);
                (l, c.inv_pdf)
            }
        }
    }
}

impl<const L: usize> SampledWavelengths<L> {
    /// The stratified packet of `n ≤ L` lanes at offset `u`: lanes n..L are padding.
    #[inline(always)]
    fn stratified_in(n: usize, u: f64, p: LambdaPdf) -> Self {
        let mut wl = Self::spectral_empty(n as u16, lane_mask(n));
        wl.fill_stratified::<false>(n, u, p, &mut [[0.0; 4]; L]);
        wl
    }

    /// Every field of this packet rewritten in place as the stratified packet of `n ≤ L`
    /// lanes at offset `u`. Every lane below n has a non-zero density, so the packet
    /// carries n lanes; each is written in one pass, with the values `from_lambdas`
    /// gives, and lanes n..L are padding as in `spectral_empty`. In place, the render
    /// loop's packet is neither built in a temporary and copied (288 bytes for eight
    /// lanes, a `memcpy` call a sample) nor cleared before it is filled.
    ///
    /// With `CMF`, `cmf` receives each carrying lane's colour-matching functions as
    /// [`super::lane_cmf`] finds them, read from the rows the lane's importance bound was
    /// just read from (padding lanes' entries are left as they are).
    #[inline(always)]
    fn fill_stratified<const CMF: bool>(&mut self, n: usize, u: f64, p: LambdaPdf, cmf: &mut [super::LaneCmf; L]) {
        // u in [0, 1] once (NaN → 0), so that each lane's position (i + u)/n lies in
        // [0, 1] without a clamp of its own.
        let u = unit_interval(u);
        let inv_n = 1.0 / n as f64;
        self.mask = lane_mask(n);
        self.mode = super::Mode::Spectral;
        self.lanes = n as u16;
        self.channel = 0;
        let rows = super::lane_rows();
        match p {
            LambdaPdf::Uniform => {
                for i in 0..n {
                    let l = LAMBDA_MIN_NM + (i as f64 + u) * inv_n * RANGE_NM;
                    self.set_lane_in_range(i, l.min(LAMBDA_MAX_NM), RANGE_NM * inv_n, rows);
                    if CMF {
                        cmf[i] = super::row_cmf(rows, self.knot[i], self.frac[i]);
                    }
                }
            }
            LambdaPdf::Visible if n == L => {
                self.fill_visible_full::<CMF>(u, cmf);
                return;
            }
            LambdaPdf::Visible => {
                // The table is fetched once for all lanes.
                let cells = visible_cells();
                for i in 0..n {
                    // (i + u)/n ∈ [0, 1] already: no clamp.
                    let x = (i as f64 + u) * inv_n * VISIBLE_CELLS as f64;
                    let (l, c) = visible_at_cell_position(cells, x);
                    self.set_lane_in_range(i, l, c.inv_pdf * inv_n, rows);
                    if CMF {
                        cmf[i] = super::row_cmf(rows, self.knot[i], self.frac[i]);
                    }
                }
            }
        }
        for i in n..L {
            self.set_padding(i);
        }
    }

    /// `fill_stratified` with the visible density for a packet whose every lane carries
    /// (n = L), the render loop's common case, after the packet's header is written: on
    /// a CPU with AVX2, for widths that are multiples of four, `fill_visible_full_avx2`
    /// (intrinsics, four lanes an instruction), and otherwise `fill_visible_full_lanes`
    /// compiled for the baseline. Both give the values of the lane-by-lane draw, bit for
    /// bit: the same operations on each lane, in the same order (a test compares them).
    #[inline(always)]
    fn fill_visible_full<const CMF: bool>(&mut self, u: f64, cmf: &mut [super::LaneCmf; L]) {
        #[cfg(target_arch = "x86_64")]
        {
            if L.is_multiple_of(4) && std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2, just checked; L is a multiple of four.
                unsafe { self.fill_visible_full_avx2::<CMF>(u, cmf) };
                return;
            }
        }
        self.fill_visible_full_lanes::<CMF>(u, cmf);
    }

    /// `fill_visible_full_lanes` in AVX2 intrinsics, four lanes an instruction: the lanes'
    /// cell positions, cells, wavelengths, rows and fractions as 256-bit vectors (each
    /// lane's pair of cell edges one 16-byte read), then per lane one interpolation of its
    /// two 32-byte 1 nm rows (r̄, ḡ, b̄ and the importance bound at once). Each lane gets
    /// the operations of the lane-by-lane draw in its order, so the values are the same
    /// bits (`_mm256_min_pd` keeps its second operand for NaN as `f64::min` keeps the
    /// number; no NaN arises). The lane-by-lane loops compiled for AVX2, which this
    /// replaces, left the compiler moving every index between vector and scalar registers:
    /// 32 ns a draw of eight lanes against 24 ns (criterion `spectrum/draw8_visible`), and
    /// the spectral render of whitted1980 took 0.97 of its time (one thread, three sets of
    /// 11 alternated runs).
    ///
    /// # Safety
    /// The CPU must have AVX2, and L must be a multiple of four.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn fill_visible_full_avx2<const CMF: bool>(&mut self, u: f64, cmf: &mut [super::LaneCmf; L]) {
        use std::arch::x86_64::*;
        let cells = visible_cells();
        let rows = super::lane_rows();
        let inv_n = 1.0 / L as f64;
        let edge = cells.edge.as_ptr();
        let row0 = rows.as_ptr() as *const f64;
        let cell_max = _mm_set1_epi32((VISIBLE_CELLS - 1) as i32);
        let row_max = _mm_set1_epi32((super::DENSE_ROWS - 2) as i32);
        let (vu, vinv, vcells) = (_mm256_set1_pd(u), _mm256_set1_pd(inv_n), _mm256_set1_pd(VISIBLE_CELLS as f64));
        let (vmin, vmax) = (_mm256_set1_pd(LAMBDA_MIN_NM), _mm256_set1_pd(LAMBDA_MAX_NM));
        debug_assert!(L.is_multiple_of(4));
        for q in 0..L / 4 {
            let i = 4 * q;
            let lane = _mm256_set_pd((i + 3) as f64, (i + 2) as f64, (i + 1) as f64, i as f64);
            // x = (i + u)/n · C ∈ [0, C], j = ⌊x⌋ ≤ C − 1 (`visible_at_cell_position`).
            let x = _mm256_mul_pd(_mm256_mul_pd(_mm256_add_pd(lane, vu), vinv), vcells);
            let j = _mm_min_epi32(_mm256_cvttpd_epi32(x), cell_max);
            let mut jj = [0i32; 4];
            // SAFETY: jj holds four i32; j ≤ C − 1, so edges j and j + 1 lie in the
            // table's C + 1, read as one pair per lane.
            let (a, b) = unsafe {
                _mm_storeu_si128(jj.as_mut_ptr() as *mut __m128i, j);
                let e = |t: usize| _mm_loadu_pd(edge.add(jj[t] as usize));
                let (lo, hi) = (_mm256_set_m128d(e(2), e(0)), _mm256_set_m128d(e(3), e(1)));
                (_mm256_unpacklo_pd(lo, hi), _mm256_unpackhi_pd(lo, hi))
            };
            let width = _mm256_sub_pd(b, a);
            let inv_pdf = _mm256_mul_pd(vcells, width);
            let x_in = _mm256_sub_pd(x, _mm256_cvtepi32_pd(j));
            let l = _mm256_min_pd(_mm256_add_pd(a, _mm256_mul_pd(x_in, width)), vmax);
            // The lane's row k = ⌊λ − 360⌋ ≤ DENSE_ROWS − 2 and its fraction.
            let xl = _mm256_sub_pd(l, vmin);
            let k = _mm_min_epi32(_mm256_cvttpd_epi32(xl), row_max);
            let frac = _mm256_sub_pd(xl, _mm256_cvtepi32_pd(k));
            let weight = _mm256_mul_pd(inv_pdf, vinv);
            let mut kk = [0i32; 4];
            // SAFETY: lanes i..i + 4 lie in every L-lane array (i + 4 ≤ L); kk holds four.
            unsafe {
                _mm256_storeu_pd(self.lambda_nm.as_mut_ptr().add(i), l);
                _mm256_storeu_pd(self.weight.as_mut_ptr().add(i), weight);
                _mm256_storeu_pd(self.frac.as_mut_ptr().add(i), frac);
                // k ≤ 469 fits a u16: the saturating pack is exact.
                _mm_storel_epi64(self.knot.as_mut_ptr().add(i) as *mut __m128i, _mm_packus_epi32(k, k));
                _mm_storeu_si128(kk.as_mut_ptr() as *mut __m128i, k);
            }
            // Each lane's fraction is broadcast from the register, not read back from
            // the array just stored (a 32-byte store read as 8-byte loads): the read-backs,
            // and those of the weights, were the draw's slowest instructions (`perf`).
            let fr = [
                _mm256_permute4x64_pd::<0x00>(frac),
                _mm256_permute4x64_pd::<0x55>(frac),
                _mm256_permute4x64_pd::<0xAA>(frac),
                _mm256_permute4x64_pd::<0xFF>(frac),
            ];
            let mut hi = [_mm_setzero_pd(); 4];
            for t in 0..4 {
                // SAFETY: row k ≤ DENSE_ROWS − 2, so rows k and k + 1 lie in the table;
                // rows are 32 bytes, aligned to 32 (`LaneRow`).
                let (r0, r1) = unsafe {
                    let r = row0.add(4 * kk[t] as usize);
                    (_mm256_load_pd(r), _mm256_load_pd(r.add(4)))
                };
                // (r̄, ḡ, b̄, bound) at the lane: one interpolation for all four.
                let v = _mm256_add_pd(r0, _mm256_mul_pd(_mm256_sub_pd(r1, r0), fr[t]));
                hi[t] = _mm256_extractf128_pd::<1>(v);
                if CMF {
                    // SAFETY: a `LaneCmf` holds four f64, the row's four values.
                    unsafe { _mm256_storeu_pd(cmf[i + t].as_mut_ptr(), v) };
                }
            }
            // The four lanes' bounds (each row's fourth value) as one vector, times the
            // weights: the importance, one product a lane as before.
            let bounds = _mm256_set_m128d(_mm_unpackhi_pd(hi[2], hi[3]), _mm_unpackhi_pd(hi[0], hi[1]));
            // SAFETY: lanes i..i + 4 lie in the L-lane array.
            unsafe { _mm256_storeu_pd(self.imp.as_mut_ptr().add(i), _mm256_mul_pd(bounds, weight)) };
        }
    }

    /// The body of `fill_visible_full`: each step for all L lanes before the next, on
    /// arrays, with `u` already in [0, 1].
    #[inline(always)]
    fn fill_visible_full_lanes<const CMF: bool>(&mut self, u: f64, cmf: &mut [super::LaneCmf; L]) {
        let cells = visible_cells();
        let rows = super::lane_rows();
        let inv_n = 1.0 / L as f64;
        let mut k = [0usize; L];
        for i in 0..L {
            // (i + u)/n ∈ [0, 1] already: no clamp.
            let x = (i as f64 + u) * inv_n * VISIBLE_CELLS as f64;
            let (l, c) = visible_at_cell_position(cells, x);
            // `set_lane_in_range` without its importance, which the next pass finds.
            let xl = l - LAMBDA_MIN_NM;
            k[i] = super::floor_index(xl, super::DENSE_ROWS - 2);
            self.lambda_nm[i] = l;
            self.weight[i] = c.inv_pdf * inv_n;
            self.frac[i] = xl - k[i] as f64;
            self.knot[i] = k[i] as u16;
        }
        for i in 0..L {
            let f = self.frac[i];
            self.imp[i] = super::row_bound(rows, k[i], f) * self.weight[i];
            if CMF {
                // From the row itself: `row_cmf` would read the stored knot back, which
                // (with the clamp it then had) made a loop of draws about a tenth slower.
                cmf[i] = super::row_cmf_at(rows, k[i], f);
            }
        }
    }

    /// This packet redrawn in place as [`SampledWavelengths::sample`] would return it.
    #[inline(always)]
    pub fn resample(&mut self, n: usize, u: f64, strategy: WavelengthSampling) {
        self.resample_into::<false>(n, u, strategy, &mut [[0.0; 4]; L]);
    }

    /// `resample`, and `cmf` set to [`super::lane_cmf`] of the new packet for its carrying
    /// lanes (the film's weights, found while the draw has the lanes' 1 nm rows at hand;
    /// see [`super::project_lanes`]).
    #[inline(always)]
    pub fn resample_with_cmf(&mut self, n: usize, u: f64, strategy: WavelengthSampling, cmf: &mut [super::LaneCmf; L]) {
        self.resample_into::<true>(n, u, strategy, cmf);
    }

    #[inline(always)]
    fn resample_into<const CMF: bool>(
        &mut self,
        n: usize,
        u: f64,
        strategy: WavelengthSampling,
        cmf: &mut [super::LaneCmf; L],
    ) {
        debug_assert!(n >= 1 && n <= L && L <= 64);
        match strategy.placement {
            Placement::Fixed => self.fill_stratified::<CMF>(n.min(L), 0.5, strategy.pdf, cmf),
            Placement::Stratified => self.fill_stratified::<CMF>(n.min(L), u, strategy.pdf, cmf),
            Placement::Hero => {
                *self = Self::sample(n, u, strategy);
                if CMF {
                    *cmf = super::lane_cmf(self);
                }
            }
        }
    }

    /// `n` lanes by `strategy` from the sample's random number `u ∈ [0, 1)` (ignored by
    /// `Fixed`). Lanes `n..L` are padding with zero density. Requires `1 ≤ n ≤ L ≤ 64`.
    #[inline]
    pub fn sample(n: usize, u: f64, strategy: WavelengthSampling) -> Self {
        debug_assert!(n >= 1 && n <= L && L <= 64);
        let p = strategy.pdf;
        match strategy.placement {
            Placement::Fixed | Placement::Stratified => {
                let u = if strategy.placement == Placement::Fixed { 0.5 } else { u };
                Self::stratified_in(n.min(L), u, p)
            }
            Placement::Hero => {
                let mut lambda_nm = [LAMBDA_MIN_NM; L];
                let mut pdf = [0.0; L];
                let mut inv_pdf = [0.0; L];
                let h = (p.sample(u) - LAMBDA_MIN_NM) / RANGE_NM;
                let mut sum = 0.0;
                for i in 0..n {
                    lambda_nm[i] = LAMBDA_MIN_NM + (h + i as f64 / n as f64).fract() * RANGE_NM;
                    sum += p.pdf(lambda_nm[i]);
                }
                let d = sum / n as f64;
                pdf[..n].fill(d);
                inv_pdf[..n].fill(1.0 / d);
                Self::from_lambdas(lambda_nm, pdf, inv_pdf, lane_mask(n))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_visible_table_is_the_cell_mean_of_the_closed_form() {
        assert!((VISIBLE_TANH_MIN - tanh_at(LAMBDA_MIN_NM)).abs() < 1e-15);
        assert!((VISIBLE_NORM - (tanh_at(LAMBDA_MAX_NM) - tanh_at(LAMBDA_MIN_NM))).abs() < 1e-15);
        let closed_cdf = |l: f64| (tanh_at(l) - VISIBLE_TANH_MIN) / VISIBLE_NORM;
        let closed_pdf = |l: f64| {
            let c = (VISIBLE_PDF_B_PER_NM * (l - VISIBLE_PDF_CENTER_NM)).cosh();
            VISIBLE_PDF_B_PER_NM / (VISIBLE_NORM * c * c)
        };
        let cells = visible_cells();
        assert_eq!(cells.cell(0).lambda0, LAMBDA_MIN_NM);
        let last = cells.cell(VISIBLE_CELLS - 1);
        assert!((last.lambda0 + last.width - LAMBDA_MAX_NM).abs() < 1e-12);
        for (j, c) in cells.cells().enumerate() {
            // The CDF at the cell edges is the closed form's: j/C.
            assert!((closed_cdf(c.lambda0) - j as f64 / VISIBLE_CELLS as f64).abs() < 1e-13, "{j}");
            // The cell's density is the closed form's mean, within p''/(24p)·w² ≤ B²w²/6
            // of its value at the centre (sech²'' = sech²·(6 tanh² − 2), tanh² < 1); the
            // widest cell, in the red tail, is 4.3 nm.
            let mid = c.lambda0 + 0.5 * c.width;
            let (got, want) = (LambdaPdf::Visible.pdf(mid), closed_pdf(mid));
            let tol = VISIBLE_PDF_B_PER_NM.powi(2) * c.width * c.width / 6.0 + 1e-12;
            assert!(c.width < 4.4 && (got - want).abs() < tol * want, "{j}: {got} {want}");
            assert_eq!(visible_cell_of(mid), j);
        }
    }

    #[test]
    fn inverse_cdf_takes_nan_and_out_of_range_u_to_the_ends() {
        // NaN (from a broken sampler) is 0, so λ is 360 nm and the density is the one at
        // 360 nm; u below 0 or above 1 is clamped. Before, NaN gave λ = NaN (uniform) or
        // 830 nm with the density of the 360 nm cell (visible).
        for p in [LambdaPdf::Uniform, LambdaPdf::Visible] {
            for (u, want) in
                [(f64::NAN, LAMBDA_MIN_NM), (-0.5, LAMBDA_MIN_NM), (-0.0, LAMBDA_MIN_NM), (1.5, LAMBDA_MAX_NM)]
            {
                let (l, inv_pdf) = p.sample_with_inverse_pdf(u);
                assert_eq!(l, want, "{p:?} at u = {u}");
                // The density is the reciprocal of 1/p (two roundings: x·(1/x) is within
                // two ulps of 1).
                let one = inv_pdf * p.pdf(l);
                assert!((one - 1.0).abs() <= 2.0 * f64::EPSILON, "{p:?} at u = {u}: 1/p {inv_pdf}, p {}", p.pdf(l));
            }
        }
        // The hero placement draws its first lane by `sample`: a NaN offset gives the
        // packet of offset 0.
        for pdf in [LambdaPdf::Uniform, LambdaPdf::Visible] {
            let s = WavelengthSampling { placement: Placement::Hero, pdf };
            assert_eq!(SampledWavelengths::<8>::sample(8, f64::NAN, s), SampledWavelengths::<8>::sample(8, 0.0, s));
        }
    }

    use crate::sampling::Rng;
    use crate::spectrum::cie;

    const ALL: [WavelengthSampling; 6] = [
        WavelengthSampling { placement: Placement::Fixed, pdf: LambdaPdf::Uniform },
        WavelengthSampling { placement: Placement::Fixed, pdf: LambdaPdf::Visible },
        WavelengthSampling { placement: Placement::Stratified, pdf: LambdaPdf::Uniform },
        WavelengthSampling { placement: Placement::Stratified, pdf: LambdaPdf::Visible },
        WavelengthSampling { placement: Placement::Hero, pdf: LambdaPdf::Uniform },
        WavelengthSampling { placement: Placement::Hero, pdf: LambdaPdf::Visible },
    ];

    /// ȳ at a lane, interpolated in the 1 nm table as the film does.
    fn ybar<const L: usize>(wl: &SampledWavelengths<L>, i: usize) -> f64 {
        let k = wl.knot[i] as usize;
        let (a, b) = (cie::cmf_row(k)[1], cie::cmf_row(k + 1)[1]);
        a + (b - a) * wl.frac[i]
    }

    /// ∫ȳ dλ of the piecewise-linear 1 nm table over 360–830 nm (trapezoids).
    fn ybar_integral() -> f64 {
        let rows = crate::spectrum::DENSE_ROWS;
        (0..rows - 1).map(|k| 0.5 * (cie::cmf_row(k)[1] + cie::cmf_row(k + 1)[1])).sum()
    }

    /// One packet's estimate of ∫ȳ for a constant spectrum 1: (1/n)·Σ ȳ(λᵢ)/pᵢ, the
    /// lanes' weights being 1/(pᵢ·n).
    fn estimate<const L: usize>(n: usize, u: f64, s: WavelengthSampling) -> f64 {
        let wl = SampledWavelengths::<L>::sample(n, u, s);
        (0..n).map(|i| ybar(&wl, i) * wl.weight[i]).sum::<f64>()
    }

    #[test]
    fn densities_integrate_to_one_and_invert_their_cdf() {
        for p in [LambdaPdf::Uniform, LambdaPdf::Visible] {
            // Exact for a piecewise-constant density: the sum over its pieces (the cells,
            // for the visible density) of the density at the piece's middle times its width.
            let pieces: Vec<(f64, f64)> = match p {
                LambdaPdf::Uniform => vec![(LAMBDA_MIN_NM, RANGE_NM)],
                LambdaPdf::Visible => visible_cells().cells().map(|c| (c.lambda0, c.width)).collect(),
            };
            let integral: f64 = pieces.iter().map(|&(a, w)| p.pdf(a + 0.5 * w) * w).sum();
            assert!((integral - 1.0).abs() < 1e-12, "{p:?}: {integral}");
            // And a Riemann sum on 0.01 nm agrees to the few cells it straddles.
            let m = 47_000;
            let h = RANGE_NM / m as f64;
            let riemann: f64 = (0..m).map(|i| p.pdf(LAMBDA_MIN_NM + (i as f64 + 0.5) * h)).sum::<f64>() * h;
            assert!((riemann - 1.0).abs() < 1e-6, "{p:?}: {riemann}");
            for k in 0..=1000 {
                let u = k as f64 / 1000.0;
                let l = p.sample(u);
                assert!((LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&l));
                assert!((p.cdf(l) - u).abs() < 1e-12, "{p:?} u = {u}");
                // The sampler's density is the density at the sample (cell edges aside).
                let (l2, inv) = p.sample_with_inverse_pdf(u);
                let d = p.pdf(l);
                assert!(l2 == l && ((inv * d - 1.0).abs() < 1e-12 || k % 1000 == 0), "{p:?} u = {u}");
            }
        }
        // pbrt-v4's normalisation constant of the same density.
        let pbrt = VISIBLE_PDF_B_PER_NM / VISIBLE_NORM;
        assert!((pbrt - 0.0039398042).abs() < 1e-9, "{pbrt}");
        assert!(
            (LambdaPdf::Visible.sample(0.5) - 538.0 - (0.85691062 - 1.82750197 * 0.5f64).atanh() / -0.0072).abs()
                < 1e-3
        );
    }

    #[test]
    fn every_strategy_estimates_the_integral_of_ybar() {
        let want = ybar_integral();
        // CIE 1931 2°: ∫ȳ dλ ≈ 106.86 nm over the 1 nm table.
        assert!((want - 106.857).abs() < 0.01, "{want}");
        for s in ALL {
            for n in [1usize, 3, 8] {
                if s.placement == Placement::Fixed {
                    // Deterministic midpoint rule: converges with n, no noise.
                    let e = estimate::<8>(n, 0.0, s);
                    assert_eq!(e, estimate::<8>(n, 0.7, s));
                    if n == 8 {
                        assert!((e - want).abs() / want < 0.05, "{s:?} n = {n}: {e}");
                    }
                    continue;
                }
                let mut rng = Rng::for_pixel(42, n as u64);
                let count = 200_000;
                let (mut sum, mut sum2) = (0.0, 0.0);
                for _ in 0..count {
                    let e = estimate::<8>(n, rng.next_f64(), s);
                    sum += e;
                    sum2 += e * e;
                }
                let mean = sum / count as f64;
                let se = ((sum2 / count as f64 - mean * mean) / count as f64).sqrt();
                // The test has teeth: its standard error is below 0.5 % of the integral.
                assert!(se < 5e-3 * want, "{s:?} n = {n}: se {se}");
                assert!((mean - want).abs() < 5.0 * se, "{s:?} n = {n}: {mean} ± {se} against {want}");
            }
        }
    }

    /// The stratified and fixed packets as `from_lambdas` builds them from the lanes'
    /// wavelengths and densities: the reference for the one-pass construction.
    fn through_from_lambdas<const L: usize>(n: usize, u: f64, s: WavelengthSampling) -> SampledWavelengths<L> {
        let u = if s.placement == Placement::Fixed { 0.5 } else { u };
        let (mut lambda_nm, mut pdf, mut inv_pdf) = ([LAMBDA_MIN_NM; L], [0.0; L], [0.0; L]);
        for i in 0..n {
            let v = (i as f64 + u) * (1.0 / n as f64);
            (lambda_nm[i], pdf[i], inv_pdf[i]) = match s.pdf {
                LambdaPdf::Uniform => (LAMBDA_MIN_NM + v * RANGE_NM, 1.0 / RANGE_NM, RANGE_NM),
                LambdaPdf::Visible => {
                    let (l, c) = visible_at(visible_cells(), v);
                    (l, c.pdf, c.inv_pdf)
                }
            };
        }
        SampledWavelengths::from_lambdas(lambda_nm, pdf, inv_pdf, lane_mask(n))
    }

    /// The sample offset of draw `k` of a test: the ends of [0, 1] and the largest value
    /// below 1 first, then random ones.
    fn edge_or_random_u(k: usize, rng: &mut Rng) -> f64 {
        match k {
            0 => 0.0,
            1 => 1.0 - f64::EPSILON / 2.0,
            2 => 1.0,
            _ => rng.next_f64(),
        }
    }

    #[test]
    fn one_pass_packets_are_the_packets_of_their_lanes_bit_for_bit() {
        let mut rng = Rng::for_pixel(7, 0);
        for s in &ALL[..4] {
            for n in 1..=8usize {
                for k in 0..2000 {
                    let u = edge_or_random_u(k, &mut rng);
                    assert_eq!(
                        SampledWavelengths::<8>::sample(n, u, *s),
                        through_from_lambdas::<8>(n, u, *s),
                        "{s:?} {n} {u}"
                    );
                }
                let u = rng.next_f64();
                assert_eq!(SampledWavelengths::<16>::sample(n, u, *s), through_from_lambdas::<16>(n, u, *s));
            }
        }
    }

    /// `the_full_packet_draw_is_the_lane_by_lane_draw_in_both_compilations` for packets
    /// of `L` lanes, all carrying.
    fn full_draws_match_lane_by_lane<const L: usize>(draws: usize) {
        let mut rng = Rng::for_pixel(11, L as u64);
        for k in 0..draws {
            let u = edge_or_random_u(k, &mut rng);
            let want = through_from_lambdas::<L>(L, u, ALL[3]);
            let want_cmf = crate::spectrum::lane_cmf(&want);
            let mut wl = SampledWavelengths::<L>::sample(1, 0.4, ALL[1]);
            let mut cmf = [[-1.0; 4]; L];
            wl.resample_with_cmf(L, u, ALL[3], &mut cmf);
            assert_eq!((wl, cmf), (want, want_cmf), "L = {L}, u = {u}");
            let mut base = SampledWavelengths::<L>::sample(L, 0.4, ALL[1]);
            let mut base_cmf = [[-1.0; 4]; L];
            base.fill_visible_full_lanes::<true>(u, &mut base_cmf);
            assert_eq!((base, base_cmf), (want, want_cmf), "L = {L}, u = {u}");
            // Without the colour-matching functions the packet is the same.
            let mut plain = SampledWavelengths::<L>::sample(1, 0.4, ALL[1]);
            plain.resample(L, u, ALL[3]);
            assert_eq!(plain, want, "L = {L}, u = {u}");
        }
    }

    #[test]
    fn the_full_packet_draw_is_the_lane_by_lane_draw_in_both_compilations() {
        // A packet whose every lane carries, by the visible density, takes
        // `fill_visible_full` (on AVX2 machines its intrinsics for widths that are
        // multiples of four, four lanes at a time; the baseline body for the others): its
        // baseline body, called directly, and the dispatched draw both give the packet
        // built lane by lane, and the colour-matching functions `lane_cmf` finds for it,
        // bit for bit (edges of u included). Widths 4, 8 and 16 take the intrinsics with
        // one, two and four groups of four; 1, 3 and 6 the dispatch's baseline path.
        full_draws_match_lane_by_lane::<8>(5000);
        full_draws_match_lane_by_lane::<1>(500);
        full_draws_match_lane_by_lane::<3>(500);
        full_draws_match_lane_by_lane::<4>(1000);
        full_draws_match_lane_by_lane::<6>(1000);
        full_draws_match_lane_by_lane::<16>(1000);
    }

    #[test]
    fn a_packet_redrawn_in_place_is_the_packet_drawn_afresh() {
        // The render loop keeps one packet per tile and redraws it for every sample: after
        // any earlier draw (more lanes, fewer, another strategy) it must equal, field for
        // field, the packet `sample` returns, padding lanes included.
        let mut rng = Rng::for_pixel(7, 3);
        let mut wl = SampledWavelengths::<8>::sample(8, 0.3, ALL[3]);
        for _ in 0..200 {
            let s = ALL[(rng.next_f64() * ALL.len() as f64) as usize];
            let n = 1 + (rng.next_f64() * 8.0) as usize;
            let u = rng.next_f64();
            wl.resample(n, u, s);
            assert_eq!(wl, SampledWavelengths::<8>::sample(n, u, s), "{s:?} n = {n} u = {u}");
            // And drawn with the film's CIE functions: the same packet, and for every
            // carrying lane the functions the film would look up itself, to the bit.
            let mut cmf = [[-1.0; 4]; 8];
            let mut again = SampledWavelengths::<8>::sample(8, 0.6, ALL[1]);
            again.resample_with_cmf(n, u, s, &mut cmf);
            assert_eq!(again, wl);
            assert_eq!(cmf[..n], crate::spectrum::lane_cmf(&wl)[..n], "{s:?} n = {n} u = {u}");
        }
        // Above all from eight lanes to three: lanes 3..8 are padding again.
        wl.resample(8, 0.9, ALL[3]);
        wl.resample(3, 0.2, ALL[3]);
        assert_eq!((wl.lanes, wl.mask), (3, 0b111));
        assert_eq!(
            (&wl.weight[3..], &wl.imp[3..], &wl.lambda_nm[3..]),
            (&[0.0; 5][..], &[0.0; 5][..], &[LAMBDA_MIN_NM; 5][..])
        );
    }

    #[test]
    fn hero_with_the_uniform_density_is_a_rotated_stratified_packet() {
        let hero = WavelengthSampling { placement: Placement::Hero, pdf: LambdaPdf::Uniform };
        let wl = SampledWavelengths::<4>::sample(4, 0.9, hero);
        // Hero at 360 + 0.9·470 = 783; the others 117.5 nm apart, wrapped.
        let want = [783.0, 430.5, 548.0, 665.5];
        for i in 0..4 {
            assert!((wl.lambda_nm[i] - want[i]).abs() < 1e-9, "{:?}", wl.lambda_nm);
            assert!((wl.weight[i] - 470.0 / 4.0).abs() < 1e-12);
        }
        let strat = WavelengthSampling { placement: Placement::Stratified, pdf: LambdaPdf::Uniform };
        let s = SampledWavelengths::<4>::sample(4, 0.6, strat);
        assert_eq!(s, SampledWavelengths::<4>::stratified(4, 0.6));
        let mut a: Vec<f64> = s.lambda_nm.to_vec();
        let mut b: Vec<f64> = SampledWavelengths::<4>::sample(4, 0.6 / 4.0, hero).lambda_nm.to_vec();
        a.sort_by(f64::total_cmp);
        b.sort_by(f64::total_cmp);
        for i in 0..4 {
            assert!((a[i] - b[i]).abs() < 1e-9);
        }
        // Hero lanes share the balance-heuristic density; padding lanes carry nothing.
        let v = SampledWavelengths::<8>::sample(5, 0.3, WavelengthSampling { pdf: LambdaPdf::Visible, ..hero });
        let mean: f64 = (0..5).map(|i| LambdaPdf::Visible.pdf(v.lambda_nm[i])).sum::<f64>() / 5.0;
        assert!((0..5).all(|i| (1.0 / (v.weight[i] * 5.0) - mean).abs() < 1e-15));
        assert!(v.weight[5] == 0.0 && v.carrying() == 5);
    }
}
