//! CIE data: the 1931 2° colour matching functions (1 nm, 360–830 nm), illuminant D65
//! (5 nm table), illuminant A and Planck's law (both analytic). The tables are
//! `include_str!`'d from `spectra/`, which names their source.

use std::sync::OnceLock;

/// CIE 1931 2° colour matching functions, `spectra/cie1931_2deg_1nm.csv`.
const CMF_CSV: &str = include_str!("../../spectra/cie1931_2deg_1nm.csv");
/// CIE illuminant D65, `spectra/cie_d65_5nm.csv`.
const D65_CSV: &str = include_str!("../../spectra/cie_d65_5nm.csv");

/// First wavelength of the CMF table (nm).
pub const CMF_FIRST_NM: usize = 360;
/// Number of 1 nm rows in the CMF table (360..=830).
pub const CMF_ROWS: usize = 471;

/// Planck constant h (J·s), exact in SI 2019.
pub const PLANCK_H: f64 = 6.626_070_15e-34;
/// Speed of light in vacuum c (m/s), exact.
pub const LIGHT_C: f64 = 299_792_458.0;
/// Boltzmann constant k (J/K), exact in SI 2019.
pub const BOLTZMANN_K: f64 = 1.380_649e-23;
/// Second radiation constant used by CIE 015:2004 for illuminant A (m·K), c₂ = 1.435e-2.
pub const CIE_A_C2: f64 = 1.435e-2;
/// Second radiation constant c₂ = hc/k of the Planckian radiator as CIE 015:2004
/// (Appendix E) states it, following ITS-90 (m·K): 1.4388e-2, not the CODATA 1.438777e-2.
/// Black bodies are normalised to Y = 1, so only c₂ matters for their colour.
pub const CIE_PLANCK_C2: f64 = 1.4388e-2;

/// A table sampled at uniform steps, interpolated linearly and held constant outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Uniform {
    /// First wavelength (nm).
    pub first_nm: f64,
    /// Step (nm).
    pub step_nm: f64,
    /// Values.
    pub values: Vec<f64>,
}

impl Uniform {
    /// Linear interpolation at `lambda_nm`, constant beyond the ends.
    #[inline]
    pub fn eval(&self, lambda_nm: f64) -> f64 {
        let x = (lambda_nm - self.first_nm) / self.step_nm;
        let last = self.values.len() - 1;
        if x <= 0.0 || x.is_nan() {
            return self.values[0];
        }
        if x >= last as f64 {
            return self.values[last];
        }
        let i = x as usize;
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Parse the numeric rows of one of our CSV files (comment lines start with `#`, one
/// header line of names).
pub(crate) fn parse_rows(csv: &str) -> Vec<Vec<f64>> {
    csv.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .map(|l| l.split(',').map(|v| v.trim().parse::<f64>().expect("bundled table")).collect())
        .collect()
}

struct Cmf {
    xyz: Box<[[f64; 3]; CMF_ROWS]>,
    y_sum: f64,
}

fn cmf_table() -> &'static Cmf {
    static T: OnceLock<Cmf> = OnceLock::new();
    T.get_or_init(|| {
        let rows = parse_rows(CMF_CSV);
        assert_eq!(rows.len(), CMF_ROWS);
        let mut xyz = Box::new([[0.0; 3]; CMF_ROWS]);
        for (x, r) in xyz.iter_mut().zip(&rows) {
            *x = [r[1], r[2], r[3]];
        }
        let y_sum = xyz.iter().map(|v| v[1]).sum();
        Cmf { xyz, y_sum }
    })
}

fn d65_table() -> &'static Uniform {
    static T: OnceLock<Uniform> = OnceLock::new();
    T.get_or_init(|| {
        let rows = parse_rows(D65_CSV);
        Uniform { first_nm: rows[0][0], step_nm: rows[1][0] - rows[0][0], values: rows.iter().map(|r| r[1]).collect() }
    })
}

/// The colour matching functions (x̄, ȳ, z̄) at the 1 nm row `i` (λ = 360 + i nm).
#[inline]
pub fn cmf_row(i: usize) -> [f64; 3] {
    cmf_table().xyz[i]
}

/// The colour matching functions at any wavelength, linearly interpolated, zero outside
/// 360–830 nm.
#[inline]
pub fn cmf(lambda_nm: f64) -> [f64; 3] {
    let t = cmf_table();
    let x = lambda_nm - CMF_FIRST_NM as f64;
    if !(0.0..=(CMF_ROWS - 1) as f64).contains(&x) {
        return [0.0; 3];
    }
    let i = (x as usize).min(CMF_ROWS - 2);
    let f = x - i as f64;
    let (a, b) = (t.xyz[i], t.xyz[i + 1]);
    [a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f]
}

/// Σ ȳ over the 1 nm table (= ∫ȳ dλ in nm, 106.857 for CIE 1931).
pub fn y_sum() -> f64 {
    cmf_table().y_sum
}

/// CIE illuminant D65 relative power (100 at 560 nm).
#[inline]
pub fn d65(lambda_nm: f64) -> f64 {
    d65_table().eval(lambda_nm)
}

/// CIE illuminant A relative power, CIE 015:2004 eq. (1):
/// S_A(λ) = 100·(560/λ)⁵·(e^(c₂/(2848·560 nm)) − 1)/(e^(c₂/(2848·λ)) − 1), c₂ = 1.435e7 nm·K.
#[inline]
pub fn illuminant_a(lambda_nm: f64) -> f64 {
    let c2 = CIE_A_C2 * 1e9; // nm·K
    100.0 * (560.0 / lambda_nm).powi(5) * ((c2 / (2848.0 * 560.0)).exp_m1() / (c2 / (2848.0 * lambda_nm)).exp_m1())
}

/// Planck's law, spectral radiance of a black body at `kelvin` (W·sr⁻¹·m⁻²·m⁻¹):
/// c₁/λ⁵ / (e^(c₂/(λT)) − 1) with c₁ = 2hc² and c₂ = `CIE_PLANCK_C2` (CIE 015).
#[inline]
pub fn blackbody(lambda_nm: f64, kelvin: f64) -> f64 {
    let l = lambda_nm * 1e-9;
    2.0 * PLANCK_H * LIGHT_C * LIGHT_C / (l.powi(5) * (CIE_PLANCK_C2 / (l * kelvin)).exp_m1())
}

/// XYZ of a spectral function, Σ f(λ)·(x̄, ȳ, z̄)(λ) over λ = 360..830 nm at 1 nm (Δλ = 1).
pub fn xyz_of(f: impl Fn(f64) -> f64) -> [f64; 3] {
    let t = cmf_table();
    let mut acc = [0.0; 3];
    for (i, c) in t.xyz.iter().enumerate() {
        let v = f((CMF_FIRST_NM + i) as f64);
        acc[0] += v * c[0];
        acc[1] += v * c[1];
        acc[2] += v * c[2];
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cmf_table_values() {
        // CIE 1931 at 555 nm: ȳ = 1, x̄ = 0.5121, z̄ = 0.00575.
        let c = cmf(555.0);
        assert_eq!(c[1], 1.0);
        assert!((c[0] - 0.5120501).abs() < 1e-7);
        assert_eq!(cmf(300.0), [0.0; 3]);
        // Σȳ of the 1 nm table (CIE 015:2018 gives k = 683/Σȳ style sums near 106.857).
        assert!((y_sum() - 106.857).abs() < 1e-2, "{}", y_sum());
    }

    #[test]
    fn illuminants() {
        assert!((d65(560.0) - 100.0).abs() < 1e-9);
        // CIE 015:2004 table of D65: S(300) = 0.0341, S(460) = 117.812, S(760) = 46.4182
        // (the O₂ band's dip).
        assert!((d65(300.0) - 0.0341).abs() < 1e-9);
        assert!((d65(460.0) - 117.812).abs() < 1e-9);
        assert!((d65(760.0) - 46.4182).abs() < 1e-9);
        assert!((d65(562.5) - (d65(560.0) + d65(565.0)) / 2.0).abs() < 1e-9);
        assert!((illuminant_a(560.0) - 100.0).abs() < 1e-12);
        // CIE 015:2004 table: S_A(300) = 0.930483, S_A(780) = 241.675.
        assert!((illuminant_a(300.0) - 0.930483).abs() < 5e-6);
        assert!((illuminant_a(780.0) - 241.675).abs() < 5e-3);
    }

    #[test]
    fn wien_peak() {
        // Wien's displacement law: λ_max = b/T, b = 2.897771955e-3 m·K.
        let t = 5000.0;
        let peak = 2.897771955e-3 / t * 1e9;
        assert!(blackbody(peak, t) > blackbody(peak - 1.0, t));
        assert!(blackbody(peak, t) > blackbody(peak + 1.0, t));
    }
}
