//! `prism converge`: what each render setting costs and what it gets wrong, against a
//! high-quality spectral reference of the same scene.
//!
//! The reference is spectral with many wavelengths per sample (`ref_wavelengths`, 64 by
//! default: with the scene's 4 samples per pixel, 256 stratified wavelengths a pixel 1.8 nm
//! apart) and, by default, the scene's own pixel samples at the scene's seed. Every rung of
//! the ladder then shoots its rays through exactly the same pixel positions (the render loop
//! keeps positions independent of the wavelength strategy), so the measured error is the
//! error of the colour model alone, not pixel noise: at the reduced resolution of a converge
//! run a pixel covers many checks, and a reference with more pixel samples would bury every
//! spectral difference under an antialiasing floor (ΔE00 ≈ 6 on `dispersion.toml` at 48 px
//! wide and 4 against 8 samples). `ref_spp` can ask for more samples, with that floor.
//!
//! The reference is cached as EXR under `<out>/cache/`, keyed by an FNV-1a hash of the scene
//! file's bytes and every setting that changes it; an unchanged scene reuses it. Then the
//! scene renders at a ladder of settings, at the same reduced resolution and samples per
//! pixel: RGB mode; spectral with 1, 2, 4, 8, 16, 32 wavelengths for each placement (fixed,
//! stratified, hero) and density (uniform, visible) of `spectrum::lambda`; and split
//! tolerances at the scene's own wavelength setting. Each is compared with the reference
//! (`compare`): wall time, rays, mean and 95th-percentile ΔE00, RMSE in XYZ.
//!
//! Times are wall-clock seconds of one render on however many threads were given: on a
//! shared machine they carry noise of some 10 %; the ray counts are exact.

use crate::compare::{compare, Metrics};
use crate::error::{Error, Result};
use crate::film::{write_atomic, Image};
use crate::plot::{Axis, Plot, Series};
use crate::render::{try_render, RenderOptions};
use crate::scene::{RenderMode, RenderSettings, Scene};
use crate::spectrum::{LambdaPdf, Placement, WavelengthSampling};
use std::path::{Path, PathBuf};

/// Options of one converge run.
#[derive(Clone, Debug)]
pub struct ConvergeOptions {
    /// Reduced ladder at low resolution.
    pub quick: bool,
    /// Image width of every render (height follows the scene's aspect ratio).
    pub width: u32,
    /// Wavelengths per sample of the reference.
    pub ref_wavelengths: usize,
    /// Samples per pixel of the reference (None: the scene's own, at the same positions).
    pub ref_spp: Option<u32>,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
}

impl ConvergeOptions {
    /// The defaults of the full run (`quick = false`) or of `--quick`.
    pub fn new(quick: bool) -> Self {
        if quick {
            ConvergeOptions { quick, width: 48, ref_wavelengths: 64, ref_spp: None, threads: None }
        } else {
            ConvergeOptions { quick, width: 96, ref_wavelengths: 64, ref_spp: None, threads: None }
        }
    }
}

/// One rung of the ladder.
#[derive(Clone, Debug, PartialEq)]
pub struct Setting {
    /// The curve it belongs to in the plot.
    pub curve: String,
    /// Mode (RGB or spectral).
    pub mode: RenderMode,
    /// Wavelengths per sample.
    pub wavelengths: usize,
    /// Wavelength strategy.
    pub sampling: WavelengthSampling,
    /// Split tolerance (radians).
    pub split_tolerance: f64,
    /// Samples per pixel.
    pub spp: u32,
}

impl Setting {
    /// A short description: "spectral 8 λ stratified/uniform, tol 0, 4 spp".
    pub fn describe(&self) -> String {
        if self.mode == RenderMode::Rgb {
            return format!("rgb, {} spp", self.spp);
        }
        format!(
            "spectral {} λ {}, tol {}, {} spp",
            self.wavelengths,
            strategy_name(self.sampling),
            self.split_tolerance,
            self.spp
        )
    }

    fn apply(&self, s: &mut RenderSettings) {
        s.mode = self.mode;
        s.wavelengths = self.wavelengths;
        s.wavelength_sampling = self.sampling;
        s.split_tolerance = self.split_tolerance;
        s.spp = self.spp;
    }
}

/// "stratified/uniform" and so on.
pub fn strategy_name(s: WavelengthSampling) -> String {
    let p = match s.placement {
        Placement::Fixed => "fixed",
        Placement::Stratified => "stratified",
        Placement::Hero => "hero",
    };
    let d = match s.pdf {
        LambdaPdf::Uniform => "uniform",
        LambdaPdf::Visible => "visible",
    };
    format!("{p}/{d}")
}

/// The ladder for a scene whose own settings are `own`.
pub fn ladder(own: &RenderSettings, quick: bool) -> Vec<Setting> {
    let spp = own.spp.max(1);
    let own_wl = own.wavelengths.clamp(1, 64);
    let mut v = vec![Setting {
        curve: "rgb".into(),
        mode: RenderMode::Rgb,
        wavelengths: 3,
        sampling: WavelengthSampling::default(),
        split_tolerance: own.split_tolerance,
        spp,
    }];
    let counts: &[usize] = if quick { &[1, 4, 16] } else { &[1, 2, 4, 8, 16, 32] };
    let placements: &[Placement] = if quick {
        &[Placement::Stratified, Placement::Hero]
    } else {
        &[Placement::Fixed, Placement::Stratified, Placement::Hero]
    };
    for &placement in placements {
        for pdf in [LambdaPdf::Uniform, LambdaPdf::Visible] {
            let sampling = WavelengthSampling { placement, pdf };
            for &n in counts {
                v.push(Setting {
                    curve: strategy_name(sampling),
                    mode: RenderMode::Spectral,
                    wavelengths: n,
                    sampling,
                    split_tolerance: own.split_tolerance,
                    spp,
                });
            }
        }
    }
    let tols: &[f64] = if quick { &[1e-3] } else { &[1e-4, 1e-3, 1e-2, 3e-2] };
    for &t in tols {
        v.push(Setting {
            curve: format!("split tolerance ({own_wl} λ {})", strategy_name(own.wavelength_sampling)),
            mode: RenderMode::Spectral,
            wavelengths: own_wl,
            sampling: own.wavelength_sampling,
            split_tolerance: t,
            spp,
        });
    }
    v
}

/// One measured rung.
#[derive(Clone, Debug)]
pub struct Row {
    /// The setting.
    pub setting: Setting,
    /// Wall time of the render (s).
    pub time_s: f64,
    /// Rays traced.
    pub rays: u64,
    /// Error against the reference.
    pub metrics: Metrics,
    /// No other row is both faster and has a lower mean ΔE00.
    pub frontier: bool,
    /// The scene's own settings.
    pub is_default: bool,
}

/// A converge run's results.
#[derive(Clone, Debug)]
pub struct Report {
    /// Scene file.
    pub scene: PathBuf,
    /// Render size.
    pub size: (u32, u32),
    /// The reference settings, described.
    pub reference: String,
    /// Whether the reference came from the cache.
    pub cached: bool,
    /// Rows in ladder order.
    pub rows: Vec<Row>,
}

/// FNV-1a, 64 bit (Fowler, Noll & Vo): a hash that is the same on every platform and
/// toolchain, for cache keys.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn sized(scene: &Scene, width: u32) -> (u32, u32) {
    let s = &scene.settings;
    let h = ((width as f64) * s.height as f64 / s.width.max(1) as f64).round().max(1.0) as u32;
    (width, h)
}

fn render_setting(
    base: &Scene,
    setting: &Setting,
    size: (u32, u32),
    threads: Option<usize>,
) -> Result<(Image, f64, u64)> {
    let mut sc = base.clone();
    setting.apply(&mut sc.settings);
    (sc.settings.width, sc.settings.height) = size;
    let out = try_render(&sc, &RenderOptions { threads, progress: false, single_rays: false, ..Default::default() })?;
    Ok((out.image, out.elapsed.as_secs_f64(), out.stats.rays()))
}

/// Run the ladder on the scene at `path`, with the cache under `out/cache`. `log` gets one
/// line per finished render.
pub fn run(path: &Path, out: &Path, opts: &ConvergeOptions, log: &mut dyn FnMut(&str)) -> Result<Report> {
    let bytes = std::fs::read(path).map_err(|e| Error::Read { path: path.to_path_buf(), source: e })?;
    let scene = crate::loader::load(path)?;
    let size = sized(&scene, opts.width);
    let own = scene.settings.clone();

    // The reference: stratified, uniform, no split tolerance, the scene's seed.
    let reference = Setting {
        curve: "reference".into(),
        mode: RenderMode::Spectral,
        wavelengths: opts.ref_wavelengths.clamp(1, 64),
        sampling: WavelengthSampling::default(),
        split_tolerance: 0.0,
        spp: opts.ref_spp.unwrap_or(own.spp).max(1),
    };
    let ref_scene = scene.clone();
    let key = format!(
        "{:016x}-{}x{}-{}-{}-{}-{}-{}",
        fnv1a(&bytes),
        size.0,
        size.1,
        reference.wavelengths,
        reference.spp,
        ref_scene.settings.seed,
        own.max_depth,
        own.min_weight
    );
    let cache_dir = out.join("cache");
    std::fs::create_dir_all(&cache_dir).map_err(|e| Error::Write { path: cache_dir.clone(), msg: e.to_string() })?;
    let cache = cache_dir.join(format!("reference-{:016x}.exr", fnv1a(key.as_bytes())));
    let (ref_img, cached) = match crate::compare::read_image(&cache) {
        Ok(img) if (img.width, img.height) == size => (img, true),
        _ => {
            let (img, t, _) = render_setting(&ref_scene, &reference, size, opts.threads)?;
            img.write(&cache)?;
            log(&format!("reference ({}) in {t:.1} s", reference.describe()));
            (img, false)
        }
    };
    ref_img.write(&out.join("reference.png"))?;

    let mut rows = Vec::new();
    for setting in ladder(&own, opts.quick) {
        let (img, time_s, rays) = render_setting(&scene, &setting, size, opts.threads)?;
        let metrics = compare(&ref_img, &img).map_err(Error::Usage)?.metrics;
        log(&format!("{}: {time_s:.2} s, mean ΔE00 {:.3}", setting.describe(), metrics.mean_de));
        let is_default = setting.mode == own.mode
            && setting.wavelengths == own.wavelengths
            && setting.sampling == own.wavelength_sampling
            && setting.split_tolerance == own.split_tolerance
            && setting.spp == own.spp;
        rows.push(Row { setting, time_s, rays, metrics, frontier: false, is_default });
    }
    mark_frontier(&mut rows);
    Ok(Report { scene: path.to_path_buf(), size, reference: reference.describe(), cached, rows })
}

/// Mark the rows no other row beats on both time and mean ΔE00.
pub fn mark_frontier(rows: &mut [Row]) {
    let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.time_s, r.metrics.mean_de)).collect();
    for (i, r) in rows.iter_mut().enumerate() {
        let (t, e) = pts[i];
        r.frontier = !pts.iter().enumerate().any(|(j, &(tj, ej))| j != i && tj <= t && ej <= e && (tj < t || ej < e));
    }
}

/// The fastest row whose mean ΔE00 is below `limit`.
pub fn cheapest_below(rows: &[Row], limit: f64) -> Option<&Row> {
    cheapest_by(rows, limit, |m| m.mean_de)
}

/// The fastest row whose `metric` is below `limit`.
pub fn cheapest_by(rows: &[Row], limit: f64, metric: impl Fn(&Metrics) -> f64) -> Option<&Row> {
    rows.iter().filter(|r| metric(&r.metrics) < limit).min_by(|a, b| a.time_s.total_cmp(&b.time_s))
}

/// The table as CSV.
pub fn csv(rep: &Report) -> String {
    let mut s = String::from(
        "curve,mode,wavelengths,placement,pdf,split_tolerance,spp,time_s,rays,mean_de00,p95_de00,max_de00,rmse_xyz,psnr_db,frontier,scene_default\n",
    );
    for r in &rep.rows {
        let st = &r.setting;
        let (p, d) = strategy_name(st.sampling).split_once('/').map(|(a, b)| (a.to_string(), b.to_string())).unwrap();
        let rgb = st.mode == RenderMode::Rgb;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{:.4},{},{:.4},{:.4},{:.4},{:.6},{:.3},{},{}\n",
            st.curve,
            if rgb { "rgb" } else { "spectral" },
            st.wavelengths,
            if rgb { "-" } else { &p },
            if rgb { "-" } else { &d },
            st.split_tolerance,
            st.spp,
            r.time_s,
            r.rays,
            r.metrics.mean_de,
            r.metrics.p95_de,
            r.metrics.max_de,
            r.metrics.rmse_xyz,
            r.metrics.psnr_db,
            r.frontier,
            r.is_default
        ));
    }
    s
}

/// The table as markdown.
pub fn markdown_table(rep: &Report) -> String {
    let mut s = String::from(
        "| setting | time (s) | rays | mean ΔE00 | p95 ΔE00 | RMSE XYZ | frontier |\n|---|---:|---:|---:|---:|---:|:---:|\n",
    );
    for r in &rep.rows {
        let name =
            if r.is_default { format!("**{}** (scene default)", r.setting.describe()) } else { r.setting.describe() };
        s.push_str(&format!(
            "| {name} | {:.3} | {} | {:.3} | {:.3} | {:.5} | {} |\n",
            r.time_s,
            r.rays,
            r.metrics.mean_de,
            r.metrics.p95_de,
            r.metrics.rmse_xyz,
            if r.frontier { "●" } else { "" }
        ));
    }
    s
}

/// The short markdown report: reference, cheapest settings, the scene default's standing,
/// then the table.
pub fn markdown_report(rep: &Report) -> String {
    let mut s = format!(
        "# Convergence of {}\n\n{}×{} pixels; reference: {}{}. Error is mean ΔE00 against the reference; time is wall-clock seconds of one render.\n\n![error against time](error_vs_time.png)\n\n",
        rep.scene.display(),
        rep.size.0,
        rep.size.1,
        rep.reference,
        if rep.cached { " (from the cache)" } else { "" }
    );
    type Metric = fn(&Metrics) -> f64;
    let by: [(&str, Metric); 2] = [("mean", |m| m.mean_de), ("p95", |m| m.p95_de)];
    for (what, metric) in by {
        for limit in [1.0, 2.0] {
            match cheapest_by(&rep.rows, limit, metric) {
                Some(r) => s.push_str(&format!(
                    "- cheapest setting with {what} ΔE00 < {limit}: **{}** ({:.3} s, mean ΔE00 {:.3}, p95 {:.3})\n",
                    r.setting.describe(),
                    r.time_s,
                    r.metrics.mean_de,
                    r.metrics.p95_de
                )),
                None => s.push_str(&format!("- no setting of the ladder reaches {what} ΔE00 < {limit}\n")),
            }
        }
    }
    if let Some(d) = rep.rows.iter().find(|r| r.is_default) {
        s.push_str(&format!(
            "- the scene's own setting ({}) takes {:.3} s for mean ΔE00 {:.3}: {}\n",
            d.setting.describe(),
            d.time_s,
            d.metrics.mean_de,
            if d.frontier {
                "on the speed/error frontier".to_string()
            } else {
                let better: Vec<String> = rep
                    .rows
                    .iter()
                    .filter(|r| r.time_s <= d.time_s && r.metrics.mean_de <= d.metrics.mean_de && r.frontier)
                    .map(|r| format!("{} ({:.3} s, {:.3})", r.setting.describe(), r.time_s, r.metrics.mean_de))
                    .collect();
                format!("not on the frontier; faster and better: {}", better.join("; "))
            }
        ));
    }
    s.push('\n');
    s.push_str(&markdown_table(rep));
    s
}

/// Colours of the plot's curves, in order.
const PALETTE: [[u8; 3]; 10] = [
    [20, 20, 20],
    [31, 119, 180],
    [174, 199, 232],
    [255, 127, 14],
    [255, 187, 120],
    [44, 160, 44],
    [152, 223, 138],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
];

/// Log–log plot of mean ΔE00 against time, one curve per strategy.
pub fn plot_png(rep: &Report) -> std::result::Result<Vec<u8>, String> {
    let mut p = Plot::new(
        format!("{}: error against time", rep.scene.file_name().map(|n| n.to_string_lossy()).unwrap_or_default()),
        Axis::log("time (s)"),
        Axis::log("mean ΔE00"),
    );
    p.width = 1000;
    p.height = 700;
    let mut curves: Vec<String> = Vec::new();
    for r in &rep.rows {
        if !curves.contains(&r.setting.curve) {
            curves.push(r.setting.curve.clone());
        }
    }
    for (i, c) in curves.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> =
            rep.rows.iter().filter(|r| &r.setting.curve == c).map(|r| (r.time_s, r.metrics.mean_de)).collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut s = Series::new(c.clone(), pts, PALETTE[i % PALETTE.len()]);
        s.markers = true;
        s.dashed = c.starts_with("split");
        p.series.push(s);
    }
    p.to_png()
}

/// Write `table.csv`, `table.md`, `report.md` and `error_vs_time.png` into `out`.
pub fn write_report(rep: &Report, out: &Path) -> Result<()> {
    write_atomic(&out.join("table.csv"), csv(rep).as_bytes())?;
    write_atomic(&out.join("table.md"), markdown_table(rep).as_bytes())?;
    write_atomic(&out.join("report.md"), markdown_report(rep).as_bytes())?;
    let png = plot_png(rep).map_err(|msg| Error::Write { path: out.join("error_vs_time.png"), msg })?;
    write_atomic(&out.join("error_vs_time.png"), &png)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, e: f64) -> Row {
        let setting = ladder(&RenderSettings::default(), true)[0].clone();
        let metrics = Metrics { mean_de: e, p95_de: e, max_de: e, rmse_xyz: 0.0, psnr_db: 0.0, pixels: 1 };
        Row { setting, time_s: t, rays: 0, metrics, frontier: false, is_default: false }
    }

    #[test]
    fn frontier_and_cheapest() {
        let mut rows = vec![row(1.0, 5.0), row(2.0, 1.5), row(3.0, 2.0), row(4.0, 0.8), row(2.0, 1.5)];
        mark_frontier(&mut rows);
        let f: Vec<bool> = rows.iter().map(|r| r.frontier).collect();
        // (3, 2.0) is beaten by (2, 1.5); ties do not beat each other.
        assert_eq!(f, [true, true, false, true, true]);
        assert_eq!(cheapest_below(&rows, 2.0).unwrap().time_s, 2.0);
        assert_eq!(cheapest_below(&rows, 1.0).unwrap().time_s, 4.0);
        assert!(cheapest_below(&rows, 0.5).is_none());
    }

    #[test]
    fn ladders_and_hash() {
        let own = RenderSettings::default();
        let full = ladder(&own, false);
        // rgb + 3 placements × 2 densities × 6 counts + 4 tolerances.
        assert_eq!(full.len(), 1 + 36 + 4);
        assert_eq!(ladder(&own, true).len(), 1 + 12 + 1);
        assert!(full.iter().all(|s| s.spp == own.spp));
        // FNV-1a test vectors (Fowler/Noll/Vo reference: "" and "a").
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
    }
}
