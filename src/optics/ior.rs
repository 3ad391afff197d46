//! Refractive-index models: how the index n of a dielectric varies with wavelength λ.
//!
//! - constant: `n(λ) = n₀`;
//! - Cauchy: `n = A + B/λ² + C/λ⁴`, λ in µm (Born & Wolf, *Principles of Optics*, §2.3.4);
//! - Sellmeier, SCHOTT form: `n² = 1 + Σᵢ Bᵢλ²/(λ² − Cᵢ)`, λ in µm, Cᵢ in µm², up to four
//!   terms (SCHOTT TIE-29 "Refractive Index and Dispersion", 2016, eq. 1; water needs four,
//!   Daimon & Masumura 2007);
//! - Abbe: `(n_d, V_d)` through the two-term Cauchy form of glTF `KHR_materials_dispersion`;
//! - table: `(λ nm, n)` pairs, linear between knots and constant beyond the ends.
//!
//! Wavelengths enter in nanometres (`lambda_nm`); the Cauchy and Sellmeier formulas convert
//! to micrometres inside their own functions only (DESIGN.md, "Numerics"). [`Ior::validate`]
//! is the loader's gate: once it passes, `n` is finite and at least 1 over 360–830 nm, so
//! the per-ray [`Ior::n`] needs no checks.

use crate::spectrum::{SampledWavelengths, DENSE_ROWS, LAMBDA_MAX_NM, LAMBDA_MIN_NM};
use std::sync::Arc;

/// Fraunhofer d line (nm), helium: the reference wavelength of n_d and V_d in the SCHOTT
/// catalogue (SCHOTT TIE-29, Table 1; ISO 7944:1998).
pub const LAMBDA_D_NM: f64 = 587.5618;
/// Fraunhofer F line (nm), hydrogen H-β (SCHOTT TIE-29, Table 1; ISO 7944:1998).
pub const LAMBDA_F_NM: f64 = 486.1327;
/// Fraunhofer C line (nm), hydrogen H-α (SCHOTT TIE-29, Table 1; ISO 7944:1998).
pub const LAMBDA_C_NM: f64 = 656.2725;
/// Sodium D line (nm), the mean of the D₁/D₂ doublet: the wavelength of the classical n_D
/// of handbooks (SCHOTT TIE-29, Table 1).
pub const LAMBDA_SODIUM_D_NM: f64 = 589.2938;

/// Most Sellmeier terms a model may have (water needs four: Daimon & Masumura 2007).
pub const SELLMEIER_TERMS: usize = 4;

/// Nanometres per micrometre, for the formulas that take λ in µm.
const NM_PER_UM: f64 = 1000.0;

/// Step (nm) at which [`Ior::validate`] samples `n` over 360–830 nm. The models it samples
/// are smooth there once their poles are known to lie outside, so 1 nm resolves them.
const VALIDATE_STEP_NM: f64 = 1.0;

/// Cauchy's `n = A + B/λ² + C/λ⁴`, with λ in µm (B in µm², C in µm⁴).
#[inline]
pub fn cauchy(a: f64, b: f64, c: f64, lambda_nm: f64) -> f64 {
    let lambda_um = lambda_nm / NM_PER_UM;
    let inv2 = 1.0 / (lambda_um * lambda_um);
    a + inv2 * (b + inv2 * c)
}

/// The two Cauchy coefficients `(A, B)` (B in µm²) of glTF `KHR_materials_dispersion` for an
/// index `nd` at the d line and an Abbe number `vd`:
/// `B = (n_d − 1) / (V_d (λ_F⁻² − λ_C⁻²))`, `A = n_d − B/λ_d²`.
///
/// The spec (Khronos, `extensions/2.0/Khronos/KHR_materials_dispersion/README.md`, ratified
/// 2024) names the lines as 486.1 nm (F), 587.6 nm (d) and 656.3 nm (C); its printed closed
/// form `n = max(n_d + (n_d − 1)/V_d · (523655/λ² − 1.5168), 1)` (λ in nm) corresponds to
/// 486.13, 587.56 and 656.27 nm. We evaluate the symbolic definition with the exact lines
/// [`LAMBDA_F_NM`], [`LAMBDA_D_NM`], [`LAMBDA_C_NM`], so the model returns its own `n_d` and
/// `V_d`; the printed closed form differs from it by less than 3.5e-6 in n for n_d ≤ 2.5,
/// V_d ≥ 20.
#[inline]
pub fn abbe_cauchy(nd: f64, vd: f64) -> (f64, f64) {
    let inv2 = |lambda_nm: f64| {
        let lambda_um = lambda_nm / NM_PER_UM;
        1.0 / (lambda_um * lambda_um)
    };
    let b = (nd - 1.0) / (vd * (inv2(LAMBDA_F_NM) - inv2(LAMBDA_C_NM)));
    let a = nd - b * inv2(LAMBDA_D_NM);
    (a, b)
}

/// The terms of a Sellmeier model in the SCHOTT form, `n² = 1 + Σᵢ Bᵢλ²/(λ² − Cᵢ)`, with λ in
/// µm and Cᵢ in µm². Unused terms are zero and contribute nothing.
#[derive(Clone, Debug, PartialEq)]
pub struct SellmeierTerms {
    b: [f64; SELLMEIER_TERMS],
    c_um2: [f64; SELLMEIER_TERMS],
    len: usize,
}

impl SellmeierTerms {
    /// Terms from the oscillator strengths `b` and the `c_um2` = Cᵢ (µm²) of the SCHOTT
    /// catalogue. Both lists must have the same length, between 1 and [`SELLMEIER_TERMS`].
    pub fn new(b: &[f64], c_um2: &[f64]) -> Result<Self, String> {
        if b.len() != c_um2.len() {
            return Err(format!("Sellmeier needs as many C as B terms (got {} B, {} C)", b.len(), c_um2.len()));
        }
        if b.is_empty() || b.len() > SELLMEIER_TERMS {
            return Err(format!("Sellmeier takes 1 to {SELLMEIER_TERMS} terms (got {})", b.len()));
        }
        let mut t = SellmeierTerms { b: [0.0; SELLMEIER_TERMS], c_um2: [0.0; SELLMEIER_TERMS], len: b.len() };
        t.b[..b.len()].copy_from_slice(b);
        t.c_um2[..b.len()].copy_from_slice(c_um2);
        Ok(t)
    }

    /// Terms from resonance wavelengths λᵢ (µm), as Malitson (1965) and Peter (1923) publish
    /// them: Cᵢ = λᵢ².
    pub fn from_resonances(b: &[f64], resonance_um: &[f64]) -> Result<Self, String> {
        let c: Vec<f64> = resonance_um.iter().map(|l| l * l).collect();
        Self::new(b, &c)
    }

    /// The oscillator strengths Bᵢ (dimensionless).
    pub fn b(&self) -> &[f64] {
        &self.b[..self.len]
    }

    /// The Cᵢ (µm²), squares of the resonance wavelengths.
    pub fn c_um2(&self) -> &[f64] {
        &self.c_um2[..self.len]
    }

    /// `n²` at `lambda_nm`.
    #[inline]
    pub fn n_squared(&self, lambda_nm: f64) -> f64 {
        let lambda_um = lambda_nm / NM_PER_UM;
        let l2 = lambda_um * lambda_um;
        let mut n2 = 1.0;
        // All four slots, so the loop unrolls; a zero term adds 0·λ²/λ² = 0.
        for i in 0..SELLMEIER_TERMS {
            n2 += self.b[i] * l2 / (l2 - self.c_um2[i]);
        }
        n2
    }
}

/// A refractive-index model. Cheap to clone: large coefficient sets sit behind an [`Arc`].
#[derive(Clone, Debug, PartialEq)]
pub enum Ior {
    /// The same index at every wavelength.
    Constant(f64),
    /// `n = a + b/λ² + c/λ⁴`, λ in µm (b in µm², c in µm⁴).
    Cauchy {
        /// A (dimensionless).
        a: f64,
        /// B (µm²).
        b: f64,
        /// C (µm⁴).
        c: f64,
    },
    /// SCHOTT-form Sellmeier, `n² = 1 + Σᵢ Bᵢλ²/(λ² − Cᵢ)`.
    Sellmeier(Arc<SellmeierTerms>),
    /// An index `nd` at the d line and an Abbe number `vd`, as glTF
    /// `KHR_materials_dispersion` defines them: `n(λ) = max(A + B/λ², 1)` with `(A, B)` from
    /// [`abbe_cauchy`].
    Abbe {
        /// n_d, the index at [`LAMBDA_D_NM`].
        nd: f64,
        /// V_d = (n_d − 1)/(n_F − n_C).
        vd: f64,
    },
    /// `(lambda_nm, n)` knots in ascending wavelength, linear between them and constant
    /// beyond the ends.
    Table(Arc<IorTable>),
}

/// The knots of [`Ior::Table`], and, when every knot lies on a whole nanometre, the index
/// at each 1 nm row of 360–830 nm (`DENSE_ROWS`), which a packet's lanes interpolate at
/// their precomputed knot and fraction ([`Ior::n_lane`]). Between two whole nanometres
/// such a table has no knot, so it is linear there and the row interpolation is the
/// table's own, to rounding (a few ulps); other tables are searched at every lookup.
#[derive(Clone, Debug, PartialEq)]
pub struct IorTable {
    points: Vec<(f64, f64)>,
    dense: Option<Box<[f64; DENSE_ROWS]>>,
}

impl IorTable {
    fn new(points: Vec<(f64, f64)>) -> Self {
        let on_rows = !points.is_empty() && points.iter().all(|&(l, _)| l.is_finite() && l.fract() == 0.0);
        let dense = on_rows.then(|| Box::new(crate::spectrum::dense_rows(|l| table_n(&points, l))));
        IorTable { points, dense }
    }

    /// Whether lookups interpolate the 1 nm rows (every knot on a whole nanometre).
    pub fn has_rows(&self) -> bool {
        self.dense.is_some()
    }
}

impl std::ops::Deref for IorTable {
    type Target = [(f64, f64)];
    fn deref(&self) -> &[(f64, f64)] {
        &self.points
    }
}

impl Ior {
    /// A Sellmeier model.
    pub fn sellmeier(terms: SellmeierTerms) -> Self {
        Ior::Sellmeier(Arc::new(terms))
    }

    /// A tabulated model from `(lambda_nm, n)` knots.
    pub fn table(points: Vec<(f64, f64)>) -> Self {
        Ior::Table(Arc::new(IorTable::new(points)))
    }

    /// The index at `lambda_nm`.
    #[inline]
    pub fn n(&self, lambda_nm: f64) -> f64 {
        match self {
            Ior::Constant(n) => *n,
            Ior::Cauchy { a, b, c } => cauchy(*a, *b, *c, lambda_nm),
            Ior::Sellmeier(t) => t.n_squared(lambda_nm).sqrt(),
            Ior::Abbe { nd, vd } => {
                let (a, b) = abbe_cauchy(*nd, *vd);
                cauchy(a, b, 0.0, lambda_nm).max(1.0)
            }
            Ior::Table(p) => table_n(p, lambda_nm),
        }
    }

    /// The index at lane `i` of `wl`: [`Ior::n`] at the lane's wavelength, or for a table
    /// on whole nanometres ([`IorTable`]) its 1 nm rows interpolated at the lane's knot
    /// and fraction (the same value to a few ulps, without the search and two divisions).
    #[inline]
    pub fn n_lane<const L: usize>(&self, wl: &SampledWavelengths<L>, i: usize) -> f64 {
        match self {
            Ior::Table(t) if let Some(d) = &t.dense => wl.dense_lane(d, i),
            _ => self.n(wl.lambda_nm[i]),
        }
    }

    /// Whether the index varies with wavelength, i.e. whether a refracted ray must split its
    /// wavelengths. False for a constant and for any model whose dispersive terms vanish.
    pub fn is_dispersive(&self) -> bool {
        match self {
            Ior::Constant(_) => false,
            Ior::Cauchy { b, c, .. } => *b != 0.0 || *c != 0.0,
            // A term with Cᵢ = 0 is the constant Bᵢ.
            Ior::Sellmeier(t) => t.b().iter().zip(t.c_um2()).any(|(b, c)| *b != 0.0 && *c != 0.0),
            Ior::Abbe { nd, vd } => (nd - 1.0) / vd != 0.0,
            Ior::Table(p) => p.windows(2).any(|w| w[0].1 != w[1].1),
        }
    }

    /// n_d, the index at the helium d line [`LAMBDA_D_NM`].
    pub fn n_d(&self) -> f64 {
        self.n(LAMBDA_D_NM)
    }

    /// n_F, the index at the hydrogen F line [`LAMBDA_F_NM`].
    pub fn n_f(&self) -> f64 {
        self.n(LAMBDA_F_NM)
    }

    /// n_C, the index at the hydrogen C line [`LAMBDA_C_NM`].
    pub fn n_c(&self) -> f64 {
        self.n(LAMBDA_C_NM)
    }

    /// The Abbe number `V_d = (n_d − 1)/(n_F − n_C)`; infinite when `n_F = n_C`.
    pub fn abbe_vd(&self) -> f64 {
        let (f, c) = (self.n_f(), self.n_c());
        if f == c {
            f64::INFINITY
        } else {
            (self.n_d() - 1.0) / (f - c)
        }
    }

    /// Check that the model is physical over the spectral range 360–830 nm: coefficients
    /// finite, Sellmeier poles outside the range, table knots ascending, and `n` finite and
    /// at least 1 (sampled every nanometre, and exactly at a Cauchy model's minimum).
    pub fn validate(&self) -> Result<(), String> {
        match self {
            Ior::Constant(n) => {
                if !n.is_finite() {
                    return Err(format!("constant index {n} is not finite"));
                }
            }
            Ior::Cauchy { a, b, c } => {
                if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                    return Err(format!("Cauchy coefficients ({a}, {b}, {c}) are not finite"));
                }
                // n is a parabola in x = 1/λ²; its vertex may fall between samples.
                if *c > 0.0 {
                    let x = -b / (2.0 * c);
                    let lambda_nm = NM_PER_UM / x.sqrt();
                    if x > 0.0 && (LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&lambda_nm) {
                        check_index(cauchy(*a, *b, *c, lambda_nm), lambda_nm)?;
                    }
                }
            }
            Ior::Sellmeier(t) => {
                for (i, (b, c)) in t.b().iter().zip(t.c_um2()).enumerate() {
                    if !(b.is_finite() && c.is_finite()) {
                        return Err(format!("Sellmeier term {} ({b}, {c}) is not finite", i + 1));
                    }
                    let pole_nm = c.sqrt() * NM_PER_UM;
                    if *b != 0.0 && (LAMBDA_MIN_NM..=LAMBDA_MAX_NM).contains(&pole_nm) {
                        return Err(format!(
                            "Sellmeier term {} has its pole at {pole_nm:.1} nm, inside \
                             {LAMBDA_MIN_NM}–{LAMBDA_MAX_NM} nm",
                            i + 1
                        ));
                    }
                }
            }
            Ior::Abbe { nd, vd } => {
                if !(nd.is_finite() && *nd >= 1.0) {
                    return Err(format!("Abbe model: n_d = {nd} must be finite and ≥ 1"));
                }
                if !(vd.is_finite() && *vd > 0.0) {
                    return Err(format!("Abbe model: V_d = {vd} must be finite and > 0"));
                }
                // With B > 0 the unclamped index is least at the red end; below 1 there the
                // glTF clamp would bend the model, so the numbers are not a real glass.
                let (a, b) = abbe_cauchy(*nd, *vd);
                let n_red = cauchy(a, b, 0.0, LAMBDA_MAX_NM);
                if n_red < 1.0 {
                    return Err(format!(
                        "Abbe model (n_d {nd}, V_d {vd}) falls to n = {n_red:.4} < 1 at \
                         {LAMBDA_MAX_NM} nm; raise V_d"
                    ));
                }
            }
            Ior::Table(p) => {
                if p.is_empty() {
                    return Err("index table is empty".into());
                }
                for (i, (l, n)) in p.iter().enumerate() {
                    if !(l.is_finite() && n.is_finite()) {
                        return Err(format!("index table row {} ({l}, {n}) is not finite", i + 1));
                    }
                }
                if let Some(w) = p.windows(2).find(|w| w[1].0 <= w[0].0) {
                    return Err(format!(
                        "index table wavelengths must ascend strictly ({} nm then {} nm)",
                        w[0].0, w[1].0
                    ));
                }
            }
        }
        let mut lambda_nm = LAMBDA_MIN_NM;
        while lambda_nm <= LAMBDA_MAX_NM {
            check_index(self.n(lambda_nm), lambda_nm)?;
            lambda_nm += VALIDATE_STEP_NM;
        }
        check_index(self.n(LAMBDA_MAX_NM), LAMBDA_MAX_NM)
    }
}

/// `Ok` when `n` is a physical index (finite, at least 1).
fn check_index(n: f64, lambda_nm: f64) -> Result<(), String> {
    if n.is_finite() && n >= 1.0 {
        Ok(())
    } else {
        Err(format!("index n = {n} at {lambda_nm} nm is not finite and ≥ 1"))
    }
}

/// Linear interpolation in ascending `(lambda_nm, n)` knots, constant beyond the ends
/// (vacuum for an empty table, which `validate` rejects).
#[inline]
fn table_n(p: &[(f64, f64)], lambda_nm: f64) -> f64 {
    let (Some(first), Some(last)) = (p.first(), p.last()) else {
        return 1.0;
    };
    if lambda_nm <= first.0 || lambda_nm.is_nan() {
        return first.1;
    }
    if lambda_nm >= last.0 {
        return last.1;
    }
    let i = table_interval(p, lambda_nm);
    let ((l0, n0), (l1, n1)) = (p[i - 1], p[i]);
    n0 + (n1 - n0) * (lambda_nm - l0) / (l1 - l0)
}

/// The `i` with `p[i − 1].0 ≤ λ < p[i].0`, for `first < λ < last` (so `p` has at least two
/// knots): `partition_point`'s answer. Tables are mostly on an even grid (every 5 or 10 nm),
/// so the knot the grid predicts, or a neighbour, is tried first, with no branch that
/// depends on the search; the binary search is the fallback for uneven tables.
#[inline]
fn table_interval(p: &[(f64, f64)], lambda_nm: f64) -> usize {
    let n = p.len();
    let (first, last) = (p[0].0, p[n - 1].0);
    // The grid position is in (0, n − 1) here; the cast to i32, cheaper than to usize on
    // x86-64, floors it the same.
    let g = ((((lambda_nm - first) / (last - first) * (n - 1) as f64) as i32).max(0) as usize + 1).clamp(1, n - 1);
    let inside = |i: usize| p[i - 1].0 <= lambda_nm && lambda_nm < p[i].0;
    if inside(g) {
        g
    } else if g + 1 < n && inside(g + 1) {
        g + 1
    } else if g >= 2 && inside(g - 1) {
        g - 1
    } else {
        p.partition_point(|q| q.0 <= lambda_nm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::fp::{CLOSED_FORM_REL, GLTF_CLOSED_FORM_AGREEMENT};

    fn close_rel(x: f64, want: f64) -> bool {
        (x - want).abs() <= CLOSED_FORM_REL * want.abs().max(1.0)
    }

    #[test]
    fn a_table_on_whole_nanometres_is_looked_up_in_rows_to_a_few_ulps() {
        // The peers' glass table (10 nm knots, 360–830 nm) and one with knots outside the
        // range: each lane's index from the 1 nm rows is the table's at its wavelength to
        // 4 ulps. A knot off the whole nanometres (404.66 nm, the mercury h line) keeps the
        // search, bit for bit.
        let glass: Vec<(f64, f64)> =
            (0..48).map(|k| (360.0 + 10.0 * k as f64, 1.533627 - 8.67e-5 * k as f64)).collect();
        let wide = vec![(300.0, 1.7), (420.0, 1.62), (421.0, 1.61), (900.0, 1.55)];
        let mut rng = crate::sampling::Rng::for_pixel(3, 1);
        for points in [glass, wide] {
            let m = Ior::table(points);
            let Ior::Table(t) = &m else { unreachable!() };
            assert!(t.has_rows());
            for _ in 0..2000 {
                let wl = SampledWavelengths::<8>::stratified(8, rng.next_f64());
                for i in 0..8 {
                    let (got, want) = (m.n_lane(&wl, i), m.n(wl.lambda_nm[i]));
                    assert!((got - want).abs() <= 4.0 * f64::EPSILON * want, "{} nm: {got} {want}", wl.lambda_nm[i]);
                }
            }
        }
        let off = Ior::table(vec![(404.66, 1.53), (700.0, 1.51)]);
        let Ior::Table(t) = &off else { unreachable!() };
        assert!(!t.has_rows());
        let wl = SampledWavelengths::<8>::stratified(8, 0.37);
        for i in 0..8 {
            assert_eq!(off.n_lane(&wl, i).to_bits(), off.n(wl.lambda_nm[i]).to_bits());
        }
    }

    #[test]
    fn table_interval_is_the_binary_search_answer() {
        // Even grids (the fast path), uneven ones, repeated knots and a two-knot table:
        // the interval found is partition_point's, so the index is bit for bit the same.
        let mut seed = 17u64;
        let mut next = move || crate::sampling::splitmix_f64(&mut seed);
        let mut tables: Vec<Vec<(f64, f64)>> = vec![
            (0..48).map(|i| (360.0 + 10.0 * i as f64, 1.5 - 1e-4 * i as f64)).collect(),
            (0..95).map(|i| (380.0 + 5.0 * i as f64, 1.33 + 1e-5 * i as f64)).collect(),
            vec![(400.0, 1.5), (700.0, 1.4)],
            vec![(400.0, 1.5), (401.0, 1.45), (401.0, 1.44), (700.0, 1.4)],
        ];
        for _ in 0..20 {
            let mut l = 300.0 + 100.0 * next();
            let mut t = Vec::new();
            for k in 0..(2 + (next() * 60.0) as usize) {
                l += if next() < 0.1 { 0.0 } else { 50.0 * next() * next() };
                t.push((l, 1.3 + 0.01 * k as f64));
            }
            if t.last().unwrap().0 > t[0].0 {
                tables.push(t);
            }
        }
        let mut fast = 0;
        for t in &tables {
            let (a, b) = (t[0].0, t[t.len() - 1].0);
            for k in 0..20_000 {
                let mut lambda = a + (b - a) * next();
                if k % 10 == 0 {
                    lambda = t[1 + k % (t.len() - 1)].0; // on a knot
                }
                if lambda <= a || lambda >= b {
                    continue;
                }
                let want = t.partition_point(|q| q.0 <= lambda);
                assert_eq!(table_interval(t, lambda), want, "{lambda} in {t:?}");
                let n = t.len();
                let g = (((lambda - a) / (b - a) * (n - 1) as f64) as usize + 1).clamp(1, n - 1);
                fast += (want.abs_diff(g) <= 1) as usize;
            }
        }
        assert!(fast > 100_000, "{fast}");
        // And the index between knots is the straight line through them.
        let t = &tables[0];
        assert_eq!(table_n(t, 365.0), t[0].1 + (t[1].1 - t[0].1) * 0.5);
    }

    #[test]
    fn variants_stay_small() {
        // clippy::large_enum_variant: Sellmeier and Table coefficients live behind an Arc.
        assert!(std::mem::size_of::<Ior>() <= 32);
    }

    #[test]
    fn abbe_reproduces_its_nd_and_vd() {
        for (nd, vd) in [(1.5168, 64.17), (1.78472, 25.68), (2.4175, 55.0), (1.333, 55.7)] {
            let m = Ior::Abbe { nd, vd };
            assert!(close_rel(m.n_d(), nd), "{nd} {vd}: n_d {}", m.n_d());
            assert!(close_rel(m.abbe_vd(), vd), "{nd} {vd}: V_d {}", m.abbe_vd());
            assert!(m.is_dispersive());
            m.validate().unwrap();
        }
    }

    #[test]
    fn cauchy_from_abbe_coefficients_reproduces_nd_and_vd() {
        let (nd, vd) = (1.62004, 36.37);
        let (a, b) = abbe_cauchy(nd, vd);
        let m = Ior::Cauchy { a, b, c: 0.0 };
        assert!(close_rel(m.n_d(), nd));
        assert!(close_rel(m.abbe_vd(), vd));
        assert_eq!(m.n(500.0), Ior::Abbe { nd, vd }.n(500.0));
    }

    #[test]
    fn cauchy_evaluates_in_micrometres() {
        // At λ = 1 µm every power of λ is 1, and at 0.5 µm 1/λ² = 4, 1/λ⁴ = 16.
        let m = Ior::Cauchy { a: 1.5, b: 0.01, c: 0.001 };
        assert!(close_rel(m.n(1000.0), 1.511));
        assert!(close_rel(m.n(500.0), 1.5 + 0.04 + 0.016));
    }

    #[test]
    fn abbe_matches_the_gltf_closed_form() {
        // KHR_materials_dispersion, "Overview": n = n_d + (n_d − 1)/V_d (523655/λ² − 1.5168).
        for (nd, vd) in [(1.5, 20.0), (1.5, 60.0), (2.4175, 55.0), (2.5, 20.0)] {
            let m = Ior::Abbe { nd, vd };
            let mut lambda_nm = LAMBDA_MIN_NM;
            while lambda_nm <= LAMBDA_MAX_NM {
                let spec = nd + (nd - 1.0) / vd * (523655.0 / (lambda_nm * lambda_nm) - 1.5168);
                let d = (m.n(lambda_nm) - spec.max(1.0)).abs();
                assert!(d < GLTF_CLOSED_FORM_AGREEMENT, "{nd} {vd} {lambda_nm}: {d}");
                lambda_nm += 10.0;
            }
        }
    }

    #[test]
    fn sellmeier_terms_and_resonances() {
        // One term with C = 0 is the constant n² = 1 + B.
        let flat = Ior::sellmeier(SellmeierTerms::new(&[1.25], &[0.0]).unwrap());
        assert!(close_rel(flat.n(400.0), 1.5));
        assert!(close_rel(flat.n(800.0), 1.5));
        assert!(!flat.is_dispersive());
        // λ = 1 µm, C = 0.5 µm²: n² = 1 + 1·1/(1 − 0.5) = 3.
        let t = SellmeierTerms::from_resonances(&[1.0], &[0.5f64.sqrt()]).unwrap();
        assert!(close_rel(Ior::sellmeier(t.clone()).n(1000.0), 3f64.sqrt()));
        assert_eq!(t.b(), &[1.0]);
        assert!(SellmeierTerms::new(&[1.0, 2.0], &[0.1]).is_err());
        assert!(SellmeierTerms::new(&[1.0; 5], &[0.0; 5]).is_err());
        assert!(SellmeierTerms::new(&[], &[]).is_err());
    }

    #[test]
    fn table_interpolates_and_clamps() {
        let m = Ior::table(vec![(400.0, 1.6), (500.0, 1.5), (700.0, 1.4)]);
        assert!(close_rel(m.n(450.0), 1.55));
        assert!(close_rel(m.n(650.0), 1.425));
        assert_eq!(m.n(500.0), 1.5);
        assert_eq!(m.n(300.0), 1.6);
        assert_eq!(m.n(900.0), 1.4);
        assert_eq!(m.n(f64::NAN), 1.6);
        assert!(m.is_dispersive());
        m.validate().unwrap();
        assert!(!Ior::table(vec![(400.0, 1.5), (700.0, 1.5)]).is_dispersive());
    }

    #[test]
    fn constant_is_not_dispersive() {
        let m = Ior::Constant(1.5);
        assert!(!m.is_dispersive());
        assert_eq!(m.n(360.0), 1.5);
        assert_eq!(m.abbe_vd(), f64::INFINITY);
        m.validate().unwrap();
        assert!(!Ior::Cauchy { a: 1.5, b: 0.0, c: 0.0 }.is_dispersive());
        assert!(!Ior::Abbe { nd: 1.0, vd: 50.0 }.is_dispersive());
    }

    #[test]
    fn validate_rejects_bad_models() {
        let bad = [
            Ior::Constant(0.9),
            Ior::Constant(f64::NAN),
            Ior::Cauchy { a: 0.9, b: 0.01, c: 0.0 },
            // Above 1 at both ends, below 1 at its vertex (x = 1/λ² = 5 µm⁻², λ ≈ 447 nm).
            Ior::Cauchy { a: 1.2, b: -0.1, c: 0.01 },
            Ior::Cauchy { a: 1.5, b: f64::INFINITY, c: 0.0 },
            // Pole at 500 nm, inside the range.
            Ior::sellmeier(SellmeierTerms::new(&[1.0], &[0.25]).unwrap()),
            Ior::sellmeier(SellmeierTerms::new(&[f64::NAN], &[0.01]).unwrap()),
            // n² < 1 everywhere in range.
            Ior::sellmeier(SellmeierTerms::new(&[-0.5], &[0.0]).unwrap()),
            Ior::Abbe { nd: 0.8, vd: 50.0 },
            Ior::Abbe { nd: 1.5, vd: 0.0 },
            Ior::Abbe { nd: 1.5, vd: -30.0 },
            // So dispersive that the unclamped index drops below 1 in the red.
            Ior::Abbe { nd: 1.05, vd: 0.5 },
            Ior::table(vec![]),
            Ior::table(vec![(500.0, 1.5), (400.0, 1.6)]),
            Ior::table(vec![(400.0, 1.5), (400.0, 1.6)]),
            Ior::table(vec![(400.0, 1.5), (500.0, 0.99)]),
            Ior::table(vec![(400.0, f64::NAN)]),
        ];
        for m in bad {
            assert!(m.validate().is_err(), "accepted {m:?}");
        }
        // The vertex of this one lies below the range: fine.
        Ior::Cauchy { a: 1.2, b: -0.001, c: 0.01 }.validate().unwrap();
    }
}
