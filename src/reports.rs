//! The numbers behind `prism fresnel`, `prism ior` and `prism color`: pure functions from
//! physical inputs to rows, so tests and validation can check them without the CLI.

use crate::optics::fresnel;
use crate::optics::ior::Ior;
use crate::spectrum::{cie, color, Spectrum, SpectrumKind};

/// One row of `prism fresnel`: incidence angle (degrees), R⊥, R∥, R, T = 1 − R, Schlick.
pub fn fresnel_row(n1: f64, n2: f64, angle_deg: f64) -> [f64; 6] {
    let ci = angle_deg.to_radians().cos().clamp(0.0, 1.0);
    // cos(90°) is 6e-17 in f64: grazing incidence is exactly grazing.
    let ci = if angle_deg >= 90.0 { 0.0 } else { ci };
    let f = fresnel::dielectric(ci, n1, n2);
    [angle_deg, f.rs, f.rp, f.r, 1.0 - f.r, fresnel::schlick(ci, n1, n2)]
}

/// The angles 0, step, 2·step, … up to and including 90°.
pub fn angles(step: f64) -> Vec<f64> {
    let n = (90.0 / step + 1e-9).floor() as usize;
    let mut v: Vec<f64> = (0..=n).map(|i| i as f64 * step).collect();
    if v.last().is_some_and(|&a| a < 90.0 - 1e-9) {
        v.push(90.0);
    }
    v
}

/// `prism color`'s row: X, Y, Z, linear sRGB, encoded sRGB, CIELAB (D65 white).
pub fn color_row(xyz: [f64; 3]) -> [f64; 12] {
    let lin = color::xyz_to_linear_srgb(xyz);
    let enc = lin.map(color::srgb_encode);
    let lab = color::xyz_to_lab(xyz, color::srgb_white_xyz());
    [xyz[0], xyz[1], xyz[2], lin[0], lin[1], lin[2], enc[0], enc[1], enc[2], lab[0], lab[1], lab[2]]
}

/// What `prism color` accepts.
#[derive(Clone, Debug, PartialEq)]
pub enum ColorInput {
    /// A light source spectrum, scaled so that its Y = 1.
    Light(Spectrum),
    /// A 1 nm box of height 1 at this wavelength, scaled by 1/Σȳ.
    Line(f64),
}

/// XYZ of a `prism color` input, Σ over 360..830 nm at 1 nm.
pub fn xyz_of(input: &ColorInput) -> [f64; 3] {
    match input {
        ColorInput::Light(s) => cie::xyz_of(|l| s.eval(l)),
        ColorInput::Line(nm) => cie::cmf(*nm).map(|c| c / cie::y_sum()),
    }
}

/// Parse `d65`, `a`, `e`, `blackbody:K` or `line:NM` (files are the caller's job).
pub fn parse_named(s: &str) -> Option<Result<ColorInput, String>> {
    if let Some(k) = s.strip_prefix("blackbody:") {
        return Some(match k.parse::<f64>() {
            Ok(k) if k.is_finite() && k > 0.0 => {
                Ok(ColorInput::Light(Spectrum::blackbody(k, SpectrumKind::Illuminant)))
            }
            _ => Err(format!("bad temperature in \"{s}\" (kelvin > 0)")),
        });
    }
    if let Some(nm) = s.strip_prefix("line:") {
        return Some(match nm.parse::<f64>() {
            Ok(nm) if (360.0..=830.0).contains(&nm) => Ok(ColorInput::Line(nm)),
            _ => Err(format!("bad line \"{s}\" (a wavelength in 360..830 nm)")),
        });
    }
    Spectrum::named(s, SpectrumKind::Illuminant).map(|sp| Ok(ColorInput::Light(sp)))
}

/// `prism ior`'s summary: (n_d, n_F, n_C, V_d).
pub fn ior_summary(ior: &Ior) -> (f64, f64, f64, f64) {
    (ior.n_d(), ior.n_f(), ior.n_c(), ior.abbe_vd())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_rows_hit_known_values() {
        let r = fresnel_row(1.0, 1.5, 0.0);
        assert!((r[3] - 0.04).abs() < 1e-15 && (r[4] - 0.96).abs() < 1e-15 && (r[5] - 0.04).abs() < 1e-15);
        let g = fresnel_row(1.0, 1.5, 90.0);
        assert_eq!((g[1], g[2], g[3]), (1.0, 1.0, 1.0));
        // Past the critical angle 41.81° from glass: R = 1.
        assert_eq!(fresnel_row(1.5, 1.0, 42.0)[3], 1.0);
        assert_eq!(angles(1.0).len(), 91);
        assert_eq!(angles(7.0).last(), Some(&90.0));
        assert_eq!(angles(0.5).len(), 181);
    }

    #[test]
    fn d65_chromaticity_and_white() {
        let x = xyz_of(&parse_named("d65").unwrap().unwrap());
        assert!((x[1] - 1.0).abs() < 1e-12);
        // CIE 015:2018 Table 3: D65 (2°) x = 0.31272, y = 0.32903.
        let xy = color::xyz_to_xy(x);
        assert!((xy[0] - 0.31272).abs() < 1e-5 && (xy[1] - 0.32903).abs() < 1e-5, "{xy:?}");
        let row = color_row(x);
        for c in &row[3..6] {
            assert!((c - 1.0).abs() < 2e-4, "{row:?}");
        }
    }

    #[test]
    fn illuminant_a_chromaticity() {
        // CIE 015:2018 Table 3: A (2°) x = 0.44757, y = 0.40745, to five decimals and from
        // 5 nm sums; prism sums at 1 nm over 360–830 nm, which moves y by 1.1e-5.
        let xy = color::xyz_to_xy(xyz_of(&parse_named("a").unwrap().unwrap()));
        assert!((xy[0] - 0.44757).abs() < 2e-5 && (xy[1] - 0.40745).abs() < 2e-5, "{xy:?}");
    }

    #[test]
    fn planckian_locus_points() {
        // Planckian locus (CIE 1931 2°, c2 = 1.4388e-2 m·K), from colour-science 0.4.7:
        // `sd_to_XYZ(sd_blackbody(T, SpectralShape(360, 830, 1)), cmfs, method="Integration")`
        // with the 2° functions aligned to the same 1 nm shape: 6504 K → (0.3134652,
        // 0.3235692), 2856 K → (0.4475386, 0.4074293) (to 4 decimals (0.3135, 0.3236) and
        // (0.4475, 0.4074)).
        for (k, x0, y0) in [(6504.0, 0.313_465_2, 0.323_569_2), (2856.0, 0.447_538_6, 0.407_429_3)] {
            let xy = color::xyz_to_xy(xyz_of(&parse_named(&format!("blackbody:{k}")).unwrap().unwrap()));
            assert!((xy[0] - x0).abs() < 1e-7 && (xy[1] - y0).abs() < 1e-7, "{k}: {xy:?}");
        }
    }

    #[test]
    fn spectral_lines_lie_on_the_locus() {
        // 555 nm: ȳ = 1, so Y = 1/Σȳ; chromaticity from the CMF table (0.5121, 1, 0.00575).
        let x = xyz_of(&ColorInput::Line(555.0));
        assert!((x[1] * cie::y_sum() - 1.0).abs() < 1e-12);
        let xy = color::xyz_to_xy(x);
        assert!((xy[0] - 0.5121 / 1.51785).abs() < 1e-4);
        assert!(parse_named("line:900").unwrap().is_err());
        assert!(parse_named("blackbody:-3").unwrap().is_err());
        assert!(parse_named("nothing").is_none());
    }
}
