//! Image comparison: how far a render is from a reference, in numbers a viewer feels
//! (CIEDE2000) and in numbers an estimator minimises (RMSE, PSNR). Used by `prism compare`
//! and `prism converge`.
//!
//! Inputs are linear sRGB (Rec. 709 primaries, D65 white): an EXR is read as the film writes
//! it (linear float R, G, B), a PNG is decoded by the sRGB transfer curve. Per pixel:
//! - **ΔE00**: both pixels go linear sRGB → XYZ (IEC 61966-2-1 matrix) → CIELAB relative to
//!   the D65 white with Y = 1 (so a white patch of Y = 1 is L* = 100; brighter pixels of an
//!   HDR render get L* > 100), then CIEDE2000 (`color::delta_e_2000`). The table gives the
//!   mean, the 95th percentile (nearest rank: the ⌈0.95·N⌉-th smallest) and the maximum.
//! - **RMSE** in linear XYZ: √(mean over pixels and the three components of (ΔX, ΔY, ΔZ)²).
//! - **PSNR** on the *displayed* image: each channel clipped to [0, 1] and sRGB-encoded (what a
//!   PNG holds, without the 8-bit rounding), MSE over pixels and channels, peak 1:
//!   PSNR = 10·log₁₀(1 / MSE) dB; infinite for identical images.

use crate::error::{Error, Result};
use crate::film::{write_atomic, Format, Image};
use crate::spectrum::color::{delta_e_2000, linear_srgb_to_xyz, srgb_decode, srgb_encode, srgb_white_xyz, xyz_to_lab};
use std::path::Path;

/// Summary of the difference between two images.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metrics {
    /// Mean ΔE00 over pixels.
    pub mean_de: f64,
    /// 95th percentile of ΔE00 (nearest rank).
    pub p95_de: f64,
    /// Largest ΔE00.
    pub max_de: f64,
    /// Root-mean-square difference of linear XYZ (Y = 1 is the white of the scene's lights).
    pub rmse_xyz: f64,
    /// PSNR of the clipped sRGB-encoded images, dB (infinite when they are equal).
    pub psnr_db: f64,
    /// Pixels compared.
    pub pixels: usize,
}

/// The per-pixel ΔE00 map of a comparison and its summary.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// ΔE00 per pixel, row-major.
    pub delta_e: Vec<f64>,
    /// Summary.
    pub metrics: Metrics,
}

fn clean(v: f32) -> f64 {
    if v.is_finite() {
        v as f64
    } else {
        0.0
    }
}

/// CIELAB (D65, Y = 1 white) of a linear sRGB pixel.
pub fn lab_of_linear_srgb(p: [f32; 3]) -> [f64; 3] {
    xyz_to_lab(linear_srgb_to_xyz([clean(p[0]), clean(p[1]), clean(p[2])]), srgb_white_xyz())
}

/// The ⌈q·N⌉-th smallest value (nearest-rank percentile), 0 for no values.
pub fn percentile(values: &[f64], q: f64) -> f64 {
    if values.is_empty() {
        return 0.0;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

/// Compare `test` with `reference`; both must have the same size.
pub fn compare(reference: &Image, test: &Image) -> std::result::Result<Comparison, String> {
    if (reference.width, reference.height) != (test.width, test.height) {
        return Err(format!(
            "images differ in size: {}x{} against {}x{}",
            reference.width, reference.height, test.width, test.height
        ));
    }
    let n = reference.pixels.len();
    let mut delta_e = Vec::with_capacity(n);
    let (mut se_xyz, mut se_srgb) = (0.0, 0.0);
    for (a, b) in reference.pixels.iter().zip(&test.pixels) {
        delta_e.push(delta_e_2000(lab_of_linear_srgb(*a), lab_of_linear_srgb(*b)));
        let xa = linear_srgb_to_xyz([clean(a[0]), clean(a[1]), clean(a[2])]);
        let xb = linear_srgb_to_xyz([clean(b[0]), clean(b[1]), clean(b[2])]);
        for c in 0..3 {
            se_xyz += (xa[c] - xb[c]).powi(2);
            let enc = |v: f32| srgb_encode(clean(v).clamp(0.0, 1.0));
            se_srgb += (enc(a[c]) - enc(b[c])).powi(2);
        }
    }
    let count = (3 * n.max(1)) as f64;
    let mse_srgb = se_srgb / count;
    let metrics = Metrics {
        mean_de: delta_e.iter().sum::<f64>() / n.max(1) as f64,
        p95_de: percentile(&delta_e, 0.95),
        max_de: delta_e.iter().copied().fold(0.0, f64::max),
        rmse_xyz: (se_xyz / count).sqrt(),
        psnr_db: if mse_srgb > 0.0 { 10.0 * (1.0 / mse_srgb).log10() } else { f64::INFINITY },
        pixels: n,
    };
    Ok(Comparison { width: reference.width, height: reference.height, delta_e, metrics })
}

/// Read a render: EXR as linear sRGB floats, PNG (8 or 16 bit) decoded from sRGB.
pub fn read_image(path: &Path) -> Result<Image> {
    let fail = |msg: String| Error::Usage(format!("{}: {msg}", path.display()));
    match Format::from_path(path) {
        Some(Format::Exr) => {
            // The sizes from the headers first (any layer may be the one read): the pixels
            // are allocated before they are read.
            let meta = exr::meta::MetaData::read_from_file(path, false)
                .map_err(|e| fail(format!("not a readable EXR ({e})")))?;
            for h in meta.headers.iter() {
                if let Some(msg) = crate::film::size_error(h.layer_size.width() as u64, h.layer_size.height() as u64) {
                    return Err(fail(msg));
                }
            }
            let img = exr::prelude::read_first_rgba_layer_from_file(
                path,
                |res, _| (res.width(), vec![[0.0f32; 3]; res.width() * res.height()]),
                |px: &mut (usize, Vec<[f32; 3]>), pos, (r, g, b, _a): (f32, f32, f32, f32)| {
                    px.1[pos.y() * px.0 + pos.x()] = [r, g, b];
                },
            )
            .map_err(|e| fail(format!("not a readable EXR ({e})")))?;
            let size = img.layer_data.size;
            let (_, pixels) = img.layer_data.channel_data.pixels;
            Ok(Image { width: size.width() as u32, height: size.height() as u32, pixels })
        }
        Some(Format::Png) => {
            let dynimg = image::ImageReader::open(path)
                .map_err(|e| fail(e.to_string()))?
                .with_guessed_format()
                .map_err(|e| fail(e.to_string()))?
                .decode()
                .map_err(|e| fail(format!("not a readable PNG ({e})")))?;
            let rgb = dynimg.to_rgb32f();
            let pixels =
                rgb.pixels().map(|p| [0, 1, 2].map(|c| srgb_decode(p.0[c].clamp(0.0, 1.0) as f64) as f32)).collect();
            Ok(Image { width: rgb.width(), height: rgb.height(), pixels })
        }
        None => Err(fail("unknown image extension (use .png or .exr)".into())),
    }
}

/// The comparison as the table `prism compare` prints.
pub fn table(m: &Metrics) -> String {
    format!(
        "metric              value\n\
         mean dE00           {:.4}\n\
         p95 dE00            {:.4}\n\
         max dE00            {:.4}\n\
         RMSE XYZ            {:.6}\n\
         PSNR sRGB (dB)      {}\n\
         pixels              {}\n",
        m.mean_de,
        m.p95_de,
        m.max_de,
        m.rmse_xyz,
        if m.psnr_db.is_finite() { format!("{:.3}", m.psnr_db) } else { "inf".into() },
        m.pixels
    )
}

/// The comparison as a JSON object (PSNR `null` when infinite).
pub fn json(m: &Metrics) -> String {
    let psnr = if m.psnr_db.is_finite() { format!("{}", m.psnr_db) } else { "null".into() };
    format!(
        "{{\"mean_de00\": {}, \"p95_de00\": {}, \"max_de00\": {}, \"rmse_xyz\": {}, \"psnr_db\": {psnr}, \"pixels\": {}}}\n",
        m.mean_de, m.p95_de, m.max_de, m.rmse_xyz, m.pixels
    )
}

/// Top of the heat map's colour scale: the first of these at or above the largest ΔE00.
pub const HEAT_SCALES: [f64; 9] = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0];

/// Viridis (matplotlib's default colour map, van der Walt & Smith 2015) at five stops.
const VIRIDIS: [[f64; 3]; 5] =
    [[68.0, 1.0, 84.0], [59.0, 82.0, 139.0], [33.0, 145.0, 140.0], [94.0, 201.0, 98.0], [253.0, 231.0, 37.0]];

/// The heat-map colour of `t ∈ [0, 1]` (clipped), piecewise linear between the stops.
pub fn heat_color(t: f64) -> [u8; 3] {
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    [0, 1, 2].map(|c| (VIRIDIS[i][c] + (VIRIDIS[i + 1][c] - VIRIDIS[i][c]) * f).round() as u8)
}

/// Smallest side the heat map's image part is scaled up to (pixels, integer factor).
const HEAT_MIN_SIDE: u32 = 360;
/// Width of the legend column (pixels).
const HEAT_LEGEND_W: u32 = 130;
/// Height of the title band (pixels).
const HEAT_TITLE_H: u32 = 34;

/// Widest and tallest image the heat map draws (pixels): its buffer is 3 bytes a pixel,
/// at most 3.2 GB.
const HEAT_MAX_SIDE: u32 = 32_768;

/// Draw the per-pixel ΔE00 as a PNG heat map with a colour bar and its legend.
pub fn heat_map_png(c: &Comparison) -> std::result::Result<Vec<u8>, String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    crate::plot::register_bundled_font()?;
    let top = HEAT_SCALES.iter().copied().find(|s| *s >= c.metrics.max_de).unwrap_or(HEAT_SCALES[8]);
    let k = HEAT_MIN_SIDE.div_ceil(c.width.max(c.height).max(1)).max(1);
    let (iw, ih) = (c.width * k, c.height * k);
    if iw > HEAT_MAX_SIDE || ih > HEAT_MAX_SIDE {
        return Err(format!(
            "heat map: a {}x{} image is too large to draw (at most {HEAT_MAX_SIDE} pixels a side)",
            c.width, c.height
        ));
    }
    let w = iw + HEAT_LEGEND_W + 20;
    let h = ih.max(240) + HEAT_TITLE_H + 10;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    let (ox, oy) = (10u32, HEAT_TITLE_H);
    for y in 0..ih as usize {
        for x in 0..iw as usize {
            let d = c.delta_e[(y / k as usize) * c.width as usize + x / k as usize];
            let col = heat_color(d / top);
            let o = ((oy as usize + y) * w as usize + ox as usize + x) * 3;
            buf[o..o + 3].copy_from_slice(&col);
        }
    }
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("heat map: drawing failed: {e}");
        let m = &c.metrics;
        let title = format!("ΔE00 per pixel: mean {:.3}, p95 {:.3}, max {:.3}", m.mean_de, m.p95_de, m.max_de);
        let style = ("sans-serif", 16).into_font().color(&BLACK);
        root.draw(&Text::new(title, (10, 9), style.clone())).map_err(err)?;
        // The colour bar: bottom = 0, top = `top`.
        let (bx, by, bw, bh) = (ox + iw + 18, oy + 8, 22u32, ih.max(240) - 16);
        for j in 0..bh {
            let col = heat_color(1.0 - j as f64 / (bh - 1).max(1) as f64);
            let y = (by + j) as i32;
            root.draw(&Rectangle::new(
                [(bx as i32, y), ((bx + bw) as i32, y + 1)],
                RGBColor(col[0], col[1], col[2]).filled(),
            ))
            .map_err(err)?;
        }
        root.draw(&Rectangle::new(
            [(bx as i32, by as i32), ((bx + bw) as i32, (by + bh) as i32)],
            BLACK.stroke_width(1),
        ))
        .map_err(err)?;
        let tick_style = ("sans-serif", 13).into_font().color(&BLACK).pos(Pos::new(HPos::Left, VPos::Center));
        for i in 0..=4 {
            let v = top * i as f64 / 4.0;
            let y = (by + bh) as i32 - (bh as f64 * i as f64 / 4.0).round() as i32;
            root.draw(&PathElement::new(vec![((bx + bw) as i32, y), ((bx + bw + 5) as i32, y)], BLACK)).map_err(err)?;
            let label = if i == 4 && c.metrics.max_de > top { format!("≥ {v}") } else { format!("{v}") };
            root.draw(&Text::new(label, ((bx + bw + 8) as i32, y), tick_style.clone())).map_err(err)?;
        }
        let lab_style = ("sans-serif", 14).into_font().color(&BLACK).pos(Pos::new(HPos::Center, VPos::Bottom));
        root.draw(&Text::new("ΔE00", ((bx + bw / 2) as i32, by as i32 - 1), lab_style)).map_err(err)?;
        root.present().map_err(err)?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or("heat map: buffer size")?;
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).map_err(|e| format!("heat map: PNG encoding failed: {e}"))?;
    Ok(out.into_inner())
}

/// Write the heat map to `path` atomically.
pub fn write_heat_map(c: &Comparison, path: &Path) -> Result<()> {
    let png = heat_map_png(c).map_err(|msg| Error::Write { path: path.to_path_buf(), msg })?;
    write_atomic(path, &png)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::color::SRGB_TO_XYZ;

    fn flat(w: u32, h: u32, p: [f32; 3]) -> Image {
        Image { width: w, height: h, pixels: vec![p; (w * h) as usize] }
    }

    #[test]
    fn an_exr_too_large_to_hold_is_refused_from_its_header() {
        // A 1×1 EXR whose header is edited to claim 20000×20000 pixels (4·10^8, above
        // 2^28): one error line from the header, before 4.8 GB of pixels are allocated.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.exr");
        flat(1, 1, [0.5; 3]).write(&path).unwrap();
        let mut bytes = std::fs::read(&path).unwrap();
        let key = b"dataWindow\0box2i\0";
        let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
        for (k, v) in [(8, 19_999i32), (12, 19_999)] {
            bytes[at + k..at + k + 4].copy_from_slice(&v.to_le_bytes());
        }
        std::fs::write(&path, bytes).unwrap();
        let msg = read_image(&path).err().unwrap().to_string();
        assert!(msg.ends_with("huge.exr: image too large (20000x20000: width·height above 2^28 pixels)"), "{msg}");
    }

    #[test]
    fn a_heat_map_wider_than_it_can_draw_is_refused() {
        let a = flat(HEAT_MAX_SIDE + 1, 1, [0.5; 3]);
        let c = compare(&a, &a).unwrap();
        let msg = heat_map_png(&c).err().unwrap();
        assert_eq!(msg, "heat map: a 32769x1 image is too large to draw (at most 32768 pixels a side)");
        assert!(heat_map_png(&compare(&flat(HEAT_MAX_SIDE, 1, [0.5; 3]), &flat(HEAT_MAX_SIDE, 1, [0.5; 3])).unwrap())
            .is_ok());
    }

    #[test]
    fn identical_images_are_zero_and_psnr_infinite() {
        let a = flat(4, 3, [0.2, 0.5, 0.9]);
        let m = compare(&a, &a).unwrap().metrics;
        assert_eq!((m.mean_de, m.p95_de, m.max_de, m.rmse_xyz), (0.0, 0.0, 0.0, 0.0));
        assert!(m.psnr_db.is_infinite());
        assert_eq!(m.pixels, 12);
    }

    #[test]
    fn rmse_in_xyz_of_a_grey_step_on_half_the_pixels() {
        // Half the pixels differ by linear grey g: ΔXYZ = g·(row sums of the sRGB → XYZ
        // matrix) = g·(0.9505, 1.0000, 1.0890).
        let g = 0.2;
        let a = flat(4, 2, [0.0; 3]);
        let mut b = a.clone();
        for p in &mut b.pixels[..4] {
            *p = [g as f32; 3];
        }
        let rows: Vec<f64> = SRGB_TO_XYZ.iter().map(|r| r.iter().sum::<f64>()).collect();
        assert!((rows[0] - 0.9505).abs() < 1e-12 && (rows[1] - 1.0).abs() < 1e-12 && (rows[2] - 1.089).abs() < 1e-12);
        let want = (0.5 * (g as f32 as f64).powi(2) * (0.9505f64.powi(2) + 1.0 + 1.089f64.powi(2)) / 3.0).sqrt();
        let m = compare(&a, &b).unwrap().metrics;
        assert!((m.rmse_xyz - want).abs() < 1e-9, "{} against {want}", m.rmse_xyz);
    }

    #[test]
    fn psnr_of_a_known_encoded_step() {
        // Encoded 0.5 against encoded 0.6 in every channel: MSE = 0.01, PSNR = 20 dB; a
        // quarter of the pixels only: MSE = 0.0025, PSNR = 26.0206 dB.
        let lin = |e: f64| srgb_decode(e) as f32;
        let a = flat(2, 2, [lin(0.5); 3]);
        let b = flat(2, 2, [lin(0.6); 3]);
        assert!((compare(&a, &b).unwrap().metrics.psnr_db - 20.0).abs() < 1e-5);
        let mut c = a.clone();
        c.pixels[3] = [lin(0.6); 3];
        let want = 10.0 * (1.0f64 / 0.0025).log10();
        assert!((compare(&a, &c).unwrap().metrics.psnr_db - want).abs() < 1e-5);
        assert!((want - 26.0206).abs() < 1e-4);
        // Values above 1 are clipped, as a PNG would show them.
        let d = flat(2, 2, [7.0; 3]);
        let e = flat(2, 2, [1.0; 3]);
        assert!(compare(&d, &e).unwrap().metrics.psnr_db.is_infinite());
    }

    #[test]
    fn mean_percentile_and_max_of_a_few_changed_pixels() {
        // 3 of 100 pixels changed: mean = 3d/100, p95 (the 95th smallest) = 0, max = d.
        let base = [0.3f32, 0.3, 0.3];
        let other = [0.35f32, 0.28, 0.3];
        let d = delta_e_2000(lab_of_linear_srgb(base), lab_of_linear_srgb(other));
        assert!(d > 1.0, "{d}");
        let a = flat(10, 10, base);
        let mut b = a.clone();
        for i in [5, 50, 99] {
            b.pixels[i] = other;
        }
        let c = compare(&a, &b).unwrap();
        assert!((c.metrics.mean_de - 3.0 * d / 100.0).abs() < 1e-12);
        assert_eq!(c.metrics.p95_de, 0.0);
        assert_eq!(c.metrics.max_de, d);
        assert_eq!(c.delta_e[50], d);
        // With 6 changed the 95th smallest is one of them.
        for i in [1, 2, 3] {
            b.pixels[i] = other;
        }
        assert_eq!(compare(&a, &b).unwrap().metrics.p95_de, d);
    }

    #[test]
    fn lab_of_white_and_percentile_ranks() {
        let w = lab_of_linear_srgb([1.0, 1.0, 1.0]);
        // The 4-decimal sRGB matrix maps RGB white within 2e-4 of D65.
        assert!((w[0] - 100.0).abs() < 0.02 && w[1].abs() < 0.05 && w[2].abs() < 0.05, "{w:?}");
        let v: Vec<f64> = (1..=20).map(|i| i as f64).collect();
        assert_eq!(percentile(&v, 0.95), 19.0);
        assert_eq!(percentile(&v, 1.0), 20.0);
        assert_eq!(percentile(&[], 0.95), 0.0);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let e = compare(&flat(2, 2, [0.0; 3]), &flat(3, 2, [0.0; 3])).unwrap_err();
        assert_eq!(e, "images differ in size: 2x2 against 3x2");
    }

    #[test]
    fn exr_and_png_round_trip_through_the_film() {
        let dir = tempfile::tempdir().unwrap();
        let img =
            Image { width: 3, height: 2, pixels: [[0.0, 0.18, 1.5], [0.5, 0.25, 1.0], [0.01, 0.9, 0.3]].repeat(2) };
        let exr = dir.path().join("a.exr");
        img.write(&exr).unwrap();
        assert_eq!(read_image(&exr).unwrap(), img);
        let png = dir.path().join("a.png");
        img.write(&png).unwrap();
        let back = read_image(&png).unwrap();
        assert_eq!((back.width, back.height), (3, 2));
        // 8-bit quantisation: 0.18 → 118/255 → 0.1812; 1.5 is clipped to 1.
        assert!((back.pixels[0][1] - 0.181164).abs() < 1e-5, "{:?}", back.pixels[0]);
        assert_eq!(back.pixels[0][2], 1.0);
        let c = compare(&img, &img).unwrap();
        let heat = dir.path().join("heat.png");
        write_heat_map(&c, &heat).unwrap();
        let h = image::open(&heat).unwrap();
        assert!(h.width() > 360 && h.height() > 240);
        assert_eq!(heat_color(0.0), [68, 1, 84]);
        assert_eq!(heat_color(1.0), [253, 231, 37]);
        assert_eq!(heat_color(0.5), [33, 145, 140]);
    }
}
