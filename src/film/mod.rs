//! The film: linear sRGB pixels, and their output as PNG (8-bit, sRGB transfer curve) or
//! OpenEXR (linear 32-bit float), chosen by the file extension and written atomically: the
//! image goes to a temporary file in the same directory, which is then renamed over the
//! target, so a failed or interrupted write never leaves a partial image.

use crate::error::{Error, Result};
use crate::spectrum::color::srgb_encode;
use std::path::{Path, PathBuf};

/// A linear sRGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Row-major linear sRGB pixels, top row first.
    pub pixels: Vec<[f32; 3]>,
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit sRGB PNG.
    Png,
    /// Linear float OpenEXR.
    Exr,
}

impl Format {
    /// The format for a path's extension, if prism writes it.
    pub fn from_path(p: &Path) -> Option<Format> {
        match p.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "png" => Some(Format::Png),
            "exr" => Some(Format::Exr),
            _ => None,
        }
    }
}

/// One linear channel's 8-bit sRGB code, computed: the sRGB curve of the value clipped to
/// [0, 1], times 255, rounded half up (NaN gives 0).
fn srgb8_direct(c: f32) -> u8 {
    let e = srgb_encode((c as f64).clamp(0.0, 1.0));
    (e * 255.0 + 0.5).floor().clamp(0.0, 255.0) as u8
}

/// Buckets of `Srgb8Table`: [i/4096, (i+1)/4096) each. The steepest part of the curve
/// (12.92·255 codes per unit near 0) changes the code less than once per bucket.
const SRGB8_BUCKETS: usize = 4096;

/// `srgb8_direct` as a table. The code is a non-decreasing step function of the value, so
/// it is fixed by the 255 steps: `first[k]`, the smallest f32 whose code is at least k,
/// found by bisection on the f32 bit patterns of [0, 1] with `srgb8_direct` itself (so a
/// step sits exactly where the computed curve puts it, not where the exact one would).
/// A value's code is the number of steps at or below it: from the code at its bucket's
/// lower edge, one or two comparisons. The test compares it with `srgb8_direct` around
/// every step, ulp by ulp, and at a million other values.
struct Srgb8Table {
    /// `first[k]` for k in 1..=255 (`first[0]` is 0).
    first: [f32; 256],
    /// The code at each bucket's lower edge.
    bucket: [u8; SRGB8_BUCKETS],
}

impl Srgb8Table {
    fn get() -> &'static Srgb8Table {
        static T: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
        T.get_or_init(|| {
            let mut first = [0.0f32; 256];
            for (k, f) in first.iter_mut().enumerate().skip(1) {
                // Smallest bits in [0, 1.0f32] with code ≥ k: code(1.0) = 255 ≥ k.
                let (mut lo, mut hi) = (0u32, 1.0f32.to_bits());
                while lo < hi {
                    let mid = lo + (hi - lo) / 2;
                    if srgb8_direct(f32::from_bits(mid)) as usize >= k {
                        hi = mid;
                    } else {
                        lo = mid + 1;
                    }
                }
                *f = f32::from_bits(lo);
            }
            let mut bucket = [0u8; SRGB8_BUCKETS];
            for (i, b) in bucket.iter_mut().enumerate() {
                *b = srgb8_direct(i as f32 / SRGB8_BUCKETS as f32);
            }
            Srgb8Table { first, bucket }
        })
    }

    /// `srgb8_direct(c)`.
    #[inline]
    fn code(&self, c: f32) -> u8 {
        if c.is_nan() || c <= 0.0 {
            return 0;
        }
        if c >= 1.0 {
            return 255;
        }
        // c·4096 is exact; the cast floors it into 0..4096.
        let mut k = self.bucket[((c * SRGB8_BUCKETS as f32) as usize).min(SRGB8_BUCKETS - 1)];
        while k < 255 && c >= self.first[k as usize + 1] {
            k += 1;
        }
        k
    }
}

/// Most pixels an image may have (width·height), from a scene file or the command line:
/// 2^28, 16384×16384, whose render buffers take 6 GiB (12 bytes a pixel twice: the tiles'
/// and the image's) before the output file is encoded.
pub const MAX_PIXELS: u64 = 1 << 28;

/// Why a `width`×`height` image is refused (more than `MAX_PIXELS` pixels), if it is: the
/// one check of a scene's size, the command line's and an EXR read for comparison.
pub fn size_error(width: u64, height: u64) -> Option<String> {
    (width.saturating_mul(height) > MAX_PIXELS)
        .then(|| format!("image too large ({width}x{height}: width·height above 2^28 pixels)"))
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Image { width, height, pixels: vec![[0.0; 3]; width as usize * height as usize] }
    }

    /// The 8-bit sRGB encoding (clipped to [0, 1], rounded to nearest): `srgb8_direct` of
    /// every channel, read from `Srgb8Table` (the same bytes, without a `powf` each).
    pub fn to_srgb8(&self) -> Vec<u8> {
        let table = Srgb8Table::get();
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for &c in p {
                out.push(table.code(c));
            }
        }
        out
    }

    /// Write as PNG or EXR by the extension of `path`, atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let fail = |msg: String| Error::Write { path: path.to_path_buf(), msg };
        let format =
            Format::from_path(path).ok_or_else(|| fail("unknown image extension (use .png or .exr)".into()))?;
        let tmp = temp_path(path);
        let written = match format {
            Format::Png => self.write_png(&tmp),
            Format::Exr => self.write_exr(&tmp),
        };
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(fail(e));
        }
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            fail(e.to_string())
        })
    }

    fn write_png(&self, tmp: &Path) -> std::result::Result<(), String> {
        let buf = image::RgbImage::from_raw(self.width, self.height, self.to_srgb8()).ok_or("image size mismatch")?;
        let file = std::fs::File::create(tmp).map_err(|e| e.to_string())?;
        let mut w = std::io::BufWriter::new(file);
        buf.write_to(&mut w, image::ImageFormat::Png).map_err(|e| e.to_string())?;
        use std::io::Write;
        w.flush().map_err(|e| e.to_string())
    }

    fn write_exr(&self, tmp: &Path) -> std::result::Result<(), String> {
        use exr::prelude::{Encoding, Image as ExrImage, LineOrder, SpecificChannels, Vec2, WritableImage};
        let w = self.width as usize;
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let p = self.pixels[y * w + x];
            (p[0], p[1], p[2])
        });
        // The crate's default encoding (RLE, 64×64 tiles) with the blocks in increasing
        // order: by default their order is unspecified, and the parallel compressor writes
        // them as its threads finish, so the same pixels gave different bytes from run to
        // run.
        let encoding = Encoding { line_order: LineOrder::Increasing, ..Encoding::FAST_LOSSLESS };
        ExrImage::from_encoded_channels((w, self.height as usize), encoding, channels)
            .write()
            .to_file(tmp)
            .map_err(|e| e.to_string())
    }
}

/// A sibling temporary path: same directory, hidden, unique per process, same extension
/// (the EXR writer picks its encoding by the extension).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned()).unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
}

/// Write bytes to `path` atomically (temporary file, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path);
    let fail = |e: std::io::Error| Error::Write { path: path.to_path_buf(), msg: e.to_string() };
    if let Err(e) = std::fs::write(&tmp, bytes) {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        fail(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_srgb8_table_is_the_computed_encoding() {
        let t = Srgb8Table::get();
        // Every step ulp by ulp around it, so a step misplaced by the bisection, or a
        // computed curve that is not monotone there, shows.
        for k in 1..256 {
            let b = t.first[k].to_bits() as i64;
            for bits in (b - 3000).max(0)..=(b + 3000).min(1.0f32.to_bits() as i64) {
                let c = f32::from_bits(bits as u32);
                assert_eq!(t.code(c), srgb8_direct(c), "{c:e} (step {k})");
            }
        }
        // Between the steps, and what is not in (0, 1).
        let mut x = 0x2545_f491u64;
        for _ in 0..1_000_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let c = f32::from_bits((x >> 32) as u32 % 1.0f32.to_bits());
            assert_eq!(t.code(c), srgb8_direct(c), "{c:e}");
        }
        for c in [0.0, -0.0, -1.0, 1.0, 1.5, f32::MIN_POSITIVE, 1e-45, f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
            assert_eq!(t.code(c), srgb8_direct(c), "{c:e}");
        }
        // The steps of the exact curve: code 1 from 0.5/255 encoded, code 255 just below 1.
        assert!((t.first[1] as f64 * 12.92 * 255.0 - 0.5).abs() < 1e-4);
        assert_eq!(t.code(1.0f32.next_down()), 255);
    }

    #[test]
    fn srgb8_encoding() {
        let img =
            Image { width: 3, height: 1, pixels: vec![[0.0, 1.0, 2.0], [0.18, 0.5, -1.0], [f32::NAN, 0.0031308, 1.0]] };
        let b = img.to_srgb8();
        assert_eq!(&b[0..3], &[0, 255, 255]);
        // 0.18 → 0.4614 → 118; 0.5 → 0.7354 → 188.
        assert_eq!(&b[3..6], &[118, 188, 0]);
        assert_eq!(b[7], 10); // 0.0404 · 255 = 10.3
    }

    #[test]
    fn exr_bytes_depend_on_the_pixels_only() {
        // Many tiles, so that the writer compresses in parallel: its blocks must still be
        // in increasing order (the header says so), and two writes of the same pixels the
        // same bytes. With the crate's unspecified order the blocks came in the order the
        // compressing threads finished.
        let dir = tempfile::tempdir().unwrap();
        let (w, h) = (640u32, 480u32);
        let pixels =
            (0..w * h).map(|i| [(i % 7) as f32 * 0.1, (i % 13) as f32 * 0.05, (i / w) as f32 / h as f32]).collect();
        let img = Image { width: w, height: h, pixels };
        let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
        img.write(&a).unwrap();
        let meta = exr::meta::MetaData::read_from_file(&a, false).unwrap();
        assert_eq!(meta.headers[0].line_order, exr::meta::attribute::LineOrder::Increasing);
        for _ in 0..4 {
            img.write(&b).unwrap();
            assert!(std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap());
        }
        let back = exr::prelude::read_first_rgba_layer_from_file(
            &a,
            |r, _| vec![[0.0f32; 3]; r.width() * r.height()],
            move |px: &mut Vec<[f32; 3]>, p: exr::prelude::Vec2<usize>, (r, g, b, _): (f32, f32, f32, f32)| {
                px[p.y() * w as usize + p.x()] = [r, g, b]
            },
        )
        .unwrap();
        assert!(back.layer_data.channel_data.pixels == img.pixels);
    }

    #[test]
    fn writes_png_and_exr_atomically() {
        let dir = tempfile::tempdir().unwrap();
        let img = Image { width: 2, height: 2, pixels: vec![[0.5, 0.25, 1.0]; 4] };
        for name in ["a.png", "a.exr"] {
            let p = dir.path().join(name);
            img.write(&p).unwrap();
            assert!(p.exists());
        }
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names.len(), 2, "no temporary files left: {names:?}");
        let bad = dir.path().join("missing/dir/a.png");
        assert!(img.write(&bad).is_err());
        assert!(img.write(&dir.path().join("a.jpg")).is_err());
    }
}
