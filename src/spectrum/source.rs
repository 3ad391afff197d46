//! Spectra as a scene gives them: a constant, an RGB triple (upsampled), a named CIE
//! illuminant (`d65`, `a`, `e`), a black body, or a table. Each knows its value at any
//! wavelength (spectral mode) and its linear sRGB triple (RGB mode), fixed at load time.

use super::upsample::{self, Sigmoid};
use super::{cie, color, Mode, SampledSpectrum, SampledWavelengths, DENSE_ROWS};
use std::sync::Arc;

/// What a spectrum stands for, which decides how an RGB triple is upsampled and how a
/// named or tabulated spectrum is normalised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpectrumKind {
    /// A reflectance or transmittance: RGB in [0, 1] becomes a bounded sigmoid spectrum;
    /// a named or black-body spectrum is scaled to Y = 1.
    Reflectance,
    /// Light: RGB becomes a sigmoid spectrum times D65 (Y = 1) times a scale; a named,
    /// black-body or tabulated spectrum is scaled to its own Y = 1.
    Illuminant,
    /// A non-negative quantity without bound (absorption coefficients): RGB is fitted as
    /// `2·max · S(...)`; tables are used as they are.
    Unbounded,
}

#[derive(Clone, Debug, PartialEq)]
enum Repr {
    Constant(f64),
    Sigmoid {
        s: Sigmoid,
        scale: f64,
    },
    /// A sigmoid times D65 / Y(D65).
    SigmoidD65 {
        s: Sigmoid,
        scale: f64,
    },
    D65 {
        scale: f64,
    },
    A {
        scale: f64,
    },
    Blackbody {
        kelvin: f64,
        scale: f64,
    },
    Table {
        points: Arc<Vec<(f64, f64)>>,
        scale: f64,
    },
}

/// A spectrum of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum {
    repr: Repr,
    rgb: [f64; 3],
    /// The spectrum resampled at 1 nm over 360–830 nm, which rendering interpolates with
    /// the packet's precomputed knots (None for constants).
    dense: Option<Arc<[f64; DENSE_ROWS]>>,
}

fn y_of(f: impl Fn(f64) -> f64) -> f64 {
    cie::xyz_of(f)[1]
}

fn d65_y() -> f64 {
    y_of(cie::d65)
}

impl Spectrum {
    /// The same value at every wavelength (and in every channel).
    pub fn constant(v: f64) -> Self {
        Spectrum { repr: Repr::Constant(v), rgb: [v; 3], dense: None }
    }

    /// An RGB triple (linear sRGB), upsampled according to `kind`. Components must be
    /// finite and non-negative.
    pub fn from_rgb(rgb: [f64; 3], kind: SpectrumKind) -> Self {
        let max = rgb[0].max(rgb[1]).max(rgb[2]);
        if kind != SpectrumKind::Illuminant && rgb[0] == rgb[1] && rgb[1] == rgb[2] {
            return Self::constant(rgb[0]);
        }
        if max <= 0.0 {
            return Self::constant(0.0);
        }
        let repr = match kind {
            SpectrumKind::Reflectance if max <= 1.0 => {
                let (s, err) = upsample::fit(rgb);
                if err < 1e-6 {
                    Repr::Sigmoid { s, scale: 1.0 }
                } else {
                    // At the gamut's edge a bounded sigmoid cannot reach the colour; an
                    // unbounded one (scaled to twice the max) can.
                    let scale = 2.0 * max;
                    Repr::Sigmoid { s: upsample::fit(rgb.map(|v| v / scale)).0, scale }
                }
            }
            SpectrumKind::Reflectance | SpectrumKind::Unbounded => {
                let scale = 2.0 * max;
                Repr::Sigmoid { s: upsample::fit(rgb.map(|v| v / scale)).0, scale }
            }
            SpectrumKind::Illuminant => {
                let scale = 2.0 * max;
                Repr::SigmoidD65 { s: upsample::fit(rgb.map(|v| v / scale)).0, scale }
            }
        };
        let mut s = Spectrum { repr, rgb, dense: None };
        s.densify();
        s
    }

    fn densify(&mut self) {
        self.dense = match self.repr {
            Repr::Constant(_) => None,
            _ => Some(Arc::new(super::dense_rows(|l| self.eval(l)))),
        };
    }

    /// A named CIE spectrum: `d65`, `a` or `e`, scaled to Y = 1 (for `e`, the constant
    /// 1/Σȳ as an illuminant and 1 as a reflectance).
    pub fn named(name: &str, kind: SpectrumKind) -> Option<Self> {
        let repr = match name.to_ascii_lowercase().as_str() {
            "d65" => Repr::D65 { scale: 1.0 / d65_y() },
            "a" => Repr::A { scale: 1.0 / y_of(cie::illuminant_a) },
            "e" if kind == SpectrumKind::Illuminant => Repr::Constant(1.0 / cie::y_sum()),
            "e" => Repr::Constant(1.0),
            _ => return None,
        };
        Some(Self::finish(repr, kind))
    }

    /// A black body at `kelvin`, scaled to Y = 1.
    pub fn blackbody(kelvin: f64, kind: SpectrumKind) -> Self {
        let y = y_of(|l| cie::blackbody(l, kelvin));
        Self::finish(Repr::Blackbody { kelvin, scale: 1.0 / y }, kind)
    }

    /// A table of `(lambda_nm, value)` points, ascending, linearly interpolated and held
    /// at its end values outside. As an illuminant it is scaled to Y = 1.
    pub fn table(points: Vec<(f64, f64)>, kind: SpectrumKind) -> Self {
        let points = Arc::new(points);
        let mut repr = Repr::Table { points: points.clone(), scale: 1.0 };
        if kind == SpectrumKind::Illuminant {
            let y = y_of(|l| eval_table(&points, l));
            if y > 0.0 {
                repr = Repr::Table { points, scale: 1.0 / y };
            }
        }
        Self::finish(repr, kind)
    }

    fn finish(repr: Repr, kind: SpectrumKind) -> Self {
        let mut s = Spectrum { repr, rgb: [0.0; 3], dense: None };
        s.rgb = match kind {
            SpectrumKind::Illuminant => color::xyz_to_linear_srgb(cie::xyz_of(|l| s.eval(l))),
            _ => upsample::reflectance_to_rgb(|l| s.eval(l)),
        };
        if let Repr::Constant(v) = s.repr {
            s.rgb = [v; 3];
        }
        s.densify();
        s
    }

    /// This spectrum times `k`.
    pub fn scaled(mut self, k: f64) -> Self {
        match &mut self.repr {
            Repr::Constant(v) => *v *= k,
            Repr::Sigmoid { scale, .. }
            | Repr::SigmoidD65 { scale, .. }
            | Repr::D65 { scale }
            | Repr::A { scale }
            | Repr::Blackbody { scale, .. }
            | Repr::Table { scale, .. } => *scale *= k,
        }
        self.rgb = self.rgb.map(|v| v * k);
        self.densify();
        self
    }

    /// The value at `lambda_nm`.
    pub fn eval(&self, lambda_nm: f64) -> f64 {
        match &self.repr {
            Repr::Constant(v) => *v,
            Repr::Sigmoid { s, scale } => scale * s.eval(lambda_nm),
            Repr::SigmoidD65 { s, scale } => scale * s.eval(lambda_nm) * cie::d65(lambda_nm) / d65_y_cached(),
            Repr::D65 { scale } => scale * cie::d65(lambda_nm),
            Repr::A { scale } => scale * cie::illuminant_a(lambda_nm),
            Repr::Blackbody { kelvin, scale } => scale * cie::blackbody(lambda_nm, *kelvin),
            Repr::Table { points, scale } => scale * eval_table(points, lambda_nm),
        }
    }

    /// The value in each lane of `wl`: at its wavelengths in spectral mode, the RGB triple in
    /// RGB mode. Constants and RGB mode are inlined at every call; spectral lookups are
    /// `sample_spectral`.
    #[inline(always)]
    pub fn sample<const L: usize>(&self, wl: &SampledWavelengths<L>) -> SampledSpectrum<L> {
        if let Repr::Constant(v) = self.repr {
            return SampledSpectrum::splat(v);
        }
        match wl.mode {
            Mode::Rgb => {
                // A lane split off at a dispersive interface, the only packet whose
                // `channel` is not 0, reads its own channel, not the first.
                let mut out = [0.0; L];
                if L == 1 {
                    out[0] = self.rgb[(wl.channel as usize).min(2)];
                } else {
                    for (i, o) in out.iter_mut().enumerate().take(3) {
                        *o = self.rgb[i];
                    }
                }
                SampledSpectrum(out)
            }
            Mode::Spectral => self.sample_spectral(wl),
        }
    }

    /// `sample` in spectral mode for a spectrum that is not a constant. Not forced inline:
    /// inlined at every lookup it saves 3.5 M of 454 M instructions (whitted1980, 160×120)
    /// but the larger trace code takes 2.6 times the instruction-cache misses (cachegrind:
    /// 1.26 M against 0.49 M), which cost more than the instructions saved.
    #[inline]
    fn sample_spectral<const L: usize>(&self, wl: &SampledWavelengths<L>) -> SampledSpectrum<L> {
        match &self.dense {
            Some(d) => SampledSpectrum(wl.dense_lanes(d)),
            None => self.eval_lanes(wl),
        }
    }

    /// `sample_spectral` of a spectrum without a dense table, lane by lane through `eval`:
    /// out of line, so that the table lookups, the common case, keep a small frame.
    #[cold]
    #[inline(never)]
    fn eval_lanes<const L: usize>(&self, wl: &SampledWavelengths<L>) -> SampledSpectrum<L> {
        let mut out = [0.0; L];
        for i in 0..L {
            out[i] = self.eval(wl.lambda_nm[i]);
        }
        SampledSpectrum(out)
    }

    /// The linear sRGB triple used in RGB mode.
    pub fn rgb(&self) -> [f64; 3] {
        self.rgb
    }

    /// Whether the spectrum is one value at every wavelength.
    pub fn constant_value(&self) -> Option<f64> {
        match self.repr {
            Repr::Constant(v) => Some(v),
            _ => None,
        }
    }

    /// Whether the spectrum carries wavelength-dependent data that RGB mode cannot
    /// represent (a table, a black body, illuminant A). RGB triples, constants and D65
    /// (the sRGB white) do not count.
    pub fn is_spectral_data(&self) -> bool {
        matches!(self.repr, Repr::A { .. } | Repr::Blackbody { .. } | Repr::Table { .. })
    }

    /// Whether every value is zero.
    pub fn is_zero(&self) -> bool {
        self.constant_value() == Some(0.0)
    }
}

fn d65_y_cached() -> f64 {
    static Y: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *Y.get_or_init(d65_y)
}

fn eval_table(p: &[(f64, f64)], l: f64) -> f64 {
    if p.is_empty() {
        return 0.0;
    }
    if l <= p[0].0 {
        return p[0].1;
    }
    let last = p[p.len() - 1];
    if l >= last.0 {
        return last.1;
    }
    let i = p.partition_point(|q| q.0 <= l);
    let (a, b) = (p[i - 1], p[i]);
    a.1 + (b.1 - a.1) * (l - a.0) / (b.0 - a.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn d65_illuminant_is_srgb_white_within_2e4() {
        let s = Spectrum::named("d65", SpectrumKind::Illuminant).unwrap();
        for c in s.rgb() {
            assert!((c - 1.0).abs() < 2e-4, "{:?}", s.rgb());
        }
        let xyz = cie::xyz_of(|l| s.eval(l));
        assert!((xyz[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rgb_illuminant_round_trip() {
        let s = Spectrum::from_rgb([2.0, 1.0, 0.5], SpectrumKind::Illuminant);
        let back = color::xyz_to_linear_srgb(cie::xyz_of(|l| s.eval(l)));
        for k in 0..3 {
            assert!((back[k] - s.rgb()[k]).abs() < 1e-3, "{back:?}");
        }
    }

    #[test]
    fn a_lane_split_off_a_packet_reads_every_spectrum_as_the_packet_does() {
        // After a dispersive interface each lane travels as a one-lane packet: whatever it
        // meets must give it its own lane's value. In RGB mode that is its own channel:
        // before `channel`, a lane split off an RGB packet read channel 0 (red) of every
        // colour, so the green and blue lanes through a prism saw a blue wall as black.
        let spectra = [
            Spectrum::from_rgb([0.1, 0.5, 0.9], SpectrumKind::Reflectance),
            Spectrum::from_rgb([2.0, 1.0, 0.5], SpectrumKind::Illuminant),
            Spectrum::named("d65", SpectrumKind::Illuminant).unwrap(),
            Spectrum::table(vec![(400.0, 1.0), (500.0, 3.0), (700.0, 0.5)], SpectrumKind::Unbounded),
            Spectrum::constant(0.25),
        ];
        let rgb = SampledWavelengths::<3>::rgb();
        let spectral = SampledWavelengths::<8>::stratified(8, 0.37);
        for s in &spectra {
            let whole = s.sample(&rgb);
            for i in 0..3 {
                let lane = rgb.lane(i);
                assert_eq!(lane.channel as usize, i);
                assert_eq!(s.sample(&lane)[0], whole[i], "RGB lane {i} of {:?}", s.rgb());
                // A lane split off a masked packet (a group that split first) too.
                assert_eq!(s.sample(&rgb.with_mask(0b110).lane(i))[0], whole[i]);
            }
            let whole = s.sample(&spectral);
            for i in 0..8 {
                assert_eq!(s.sample(&spectral.lane(i))[0], whole[i], "spectral lane {i}");
            }
        }
        // The blue lane of an RGB colour is its blue value.
        assert_eq!(spectra[0].sample(&rgb.lane(2))[0], spectra[0].rgb()[2]);
    }

    #[test]
    fn table_interpolates() {
        let t = Spectrum::table(vec![(400.0, 1.0), (500.0, 3.0)], SpectrumKind::Unbounded);
        assert_eq!(t.eval(450.0), 2.0);
        assert_eq!(t.eval(300.0), 1.0);
        assert_eq!(t.eval(900.0), 3.0);
        assert!(t.is_spectral_data());
    }

    #[test]
    fn sample_by_mode() {
        let s = Spectrum::from_rgb([0.8, 0.2, 0.1], SpectrumKind::Reflectance);
        let rgb = s.sample(&SampledWavelengths::<3>::rgb());
        assert_eq!(rgb.0, [0.8, 0.2, 0.1]);
        let wl = SampledWavelengths::<4>::stratified(4, 0.3);
        let sp = s.sample(&wl);
        for i in 0..4 {
            // Linear interpolation of the 1 nm resampling errs by at most h²/8·max|s″|
            // (h = 1 nm): up to 1.5e-5 for this saturated red, 250× below an 8-bit step.
            let e = (sp[i] - s.eval(wl.lambda_nm[i])).abs();
            assert!(e < 5e-5, "lane {i}: {e}");
        }
    }
}
