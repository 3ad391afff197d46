//! The command line: clap derive structs and the commands they run. Only this module and
//! `loader/` know clap, serde and toml.

use crate::error::{Error, Result};
use crate::film::{write_atomic, Format};
use crate::integrator::ray_tree::TreeNode;
use crate::integrator::{Recorder, Whitted};
use crate::math::{Ray, Vec3};
use crate::render::{self, RenderOptions};
use crate::reports;
use crate::scene::{RenderMode, Scene};
use crate::spectrum::{LambdaPdf, Mode, Placement, SampledWavelengths};
use clap::{Parser, Subcommand, ValueEnum};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The built-in showcase scene rendered when `prism render` gets no scene file.
pub const SHOWCASE: &str = include_str!("../scenes/showcase.toml");

/// prism: a spectral Whitted ray tracer.
#[derive(Debug, Parser)]
#[command(name = "prism", version, about, disable_help_subcommand = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Rendering modes on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// Wavelength packets (the default).
    Spectral,
    /// Three channels.
    Rgb,
    /// Spectral only where the scene needs it.
    Auto,
}

impl From<ModeArg> for RenderMode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Spectral => RenderMode::Spectral,
            ModeArg::Rgb => RenderMode::Rgb,
            ModeArg::Auto => RenderMode::Auto,
        }
    }
}

/// Wavelength placements on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlacementArg {
    /// Stratum midpoints, the same every sample.
    Fixed,
    /// One jittered stratum per lane (the default).
    Stratified,
    /// A random hero wavelength and its rotations (Wilkie et al. 2014).
    Hero,
}

/// Wavelength densities on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LambdaPdfArg {
    /// Uniform over 360–830 nm.
    Uniform,
    /// ∝ 1/cosh²(0.0072·(λ − 538 nm)) (Radziszewski et al. 2009; pbrt-v4; the default).
    Visible,
}

fn parse_tolerance(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(n) if n.is_finite() && n >= 0.0 => Ok(n),
        _ => Err("expected an angle >= 0 in radians".into()),
    }
}

/// Views of `prism tree` pictures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ViewArg {
    /// Through the scene's camera, over the rendered image (the default).
    Camera,
    /// Orthographic from −x: z to the right, y up.
    Side,
    /// Orthographic from +y: x to the right, z down.
    Top,
    /// Orthographic from +z: x to the right, y up.
    Front,
}

impl From<ViewArg> for crate::treeplot::View {
    fn from(v: ViewArg) -> Self {
        match v {
            ViewArg::Camera => crate::treeplot::View::Camera,
            ViewArg::Side => crate::treeplot::View::Side,
            ViewArg::Top => crate::treeplot::View::Top,
            ViewArg::Front => crate::treeplot::View::Front,
        }
    }
}

/// Overrides of the scene's `[render]` table.
#[derive(Debug, Clone, clap::Args)]
pub struct RenderOverrides {
    /// Rendering mode.
    #[arg(long, value_enum)]
    pub mode: Option<ModeArg>,
    /// Samples per pixel (stratified).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: Option<u32>,
    /// Wavelengths per sample in spectral mode.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub wavelengths: Option<u32>,
    /// Image width in pixels.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65_536))]
    pub height: Option<u32>,
    /// Maximum recursion depth (0: primary rays and shadow feelers only).
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=crate::integrator::MAX_DEPTH as i64))]
    pub depth: Option<u32>,
    /// Random seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Placement of the wavelengths of a packet.
    #[arg(long, value_enum)]
    pub wavelength_placement: Option<PlacementArg>,
    /// Density the wavelengths are drawn with.
    #[arg(long, value_enum)]
    pub wavelength_pdf: Option<LambdaPdfArg>,
    /// Refracted wavelengths whose directions differ by at most this (radians) stay in one ray.
    #[arg(long, value_parser = parse_tolerance)]
    pub split_tolerance: Option<f64>,
}

impl RenderOverrides {
    /// Apply to a scene. Errors: `--width`/`--height` making an image of more than
    /// `film::MAX_PIXELS` pixels (the bound a scene file's size is held to).
    pub fn apply(&self, scene: &mut Scene) -> Result<()> {
        let (w, h) = (self.width.unwrap_or(scene.settings.width), self.height.unwrap_or(scene.settings.height));
        let flags = match (self.width, self.height) {
            (Some(_), Some(_)) => "--width/--height",
            (Some(_), None) => "--width",
            (None, Some(_)) => "--height",
            (None, None) => "",
        };
        if let Some(msg) = crate::film::size_error(w.into(), h.into()).filter(|_| !flags.is_empty()) {
            return Err(Error::Usage(format!("{flags}: {msg}")));
        }
        let s = &mut scene.settings;
        if let Some(m) = self.mode {
            s.mode = m.into();
        }
        if let Some(v) = self.spp {
            s.spp = v;
        }
        if let Some(v) = self.wavelengths {
            s.wavelengths = v as usize;
        }
        if let Some(v) = self.width {
            s.width = v;
        }
        if let Some(v) = self.height {
            s.height = v;
        }
        if let Some(v) = self.depth {
            s.max_depth = v;
        }
        if let Some(v) = self.seed {
            s.seed = v;
        }
        if let Some(v) = self.wavelength_placement {
            s.wavelength_sampling.placement = match v {
                PlacementArg::Fixed => Placement::Fixed,
                PlacementArg::Stratified => Placement::Stratified,
                PlacementArg::Hero => Placement::Hero,
            };
        }
        if let Some(v) = self.wavelength_pdf {
            s.wavelength_sampling.pdf = match v {
                LambdaPdfArg::Uniform => LambdaPdf::Uniform,
                LambdaPdfArg::Visible => LambdaPdf::Visible,
            };
        }
        if let Some(v) = self.split_tolerance {
            s.split_tolerance = v;
        }
        Ok(())
    }
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render a scene to PNG (8-bit sRGB) or EXR (linear float).
    #[command(allow_negative_numbers = true)]
    Render {
        /// Scene file (TOML); without it, the built-in showcase.
        scene: Option<PathBuf>,
        /// Output image, .png or .exr.
        #[arg(short, long)]
        output: PathBuf,
        /// Scene overrides.
        #[command(flatten)]
        overrides: RenderOverrides,
        /// Worker threads (default: all cores).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
        /// Print how the samples were traced, rays by kind, intersection tests, time and rays
        /// per second, instance and triangle counts, BVH build times, geometry and BVH
        /// memory, and peak memory.
        #[arg(long)]
        stats: bool,
        /// Copy every mesh instance's triangles into world space (one mesh and BVH per
        /// material) before rendering, to measure what instancing saves.
        #[arg(long)]
        flatten: bool,
        /// Trace every sample on its own, never in pixel packets: the same image bytes, to
        /// measure what the packets save.
        #[arg(long)]
        no_packets: bool,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Record the ray tree of one pixel or one ray as JSON, or draw it as SVG or PNG.
    #[command(allow_negative_numbers = true)]
    Tree {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Pixel "X,Y" (the ray through its centre).
        #[arg(long, value_parser = parse_pixel, conflicts_with = "ray", required_unless_present = "ray", allow_hyphen_values = true)]
        pixel: Option<(u32, u32)>,
        /// Ray "OX,OY,OZ,DX,DY,DZ" in world space.
        #[arg(long, value_parser = parse_ray, allow_hyphen_values = true)]
        ray: Option<Ray>,
        /// Trace one wavelength (nm) instead of the scene's packet.
        #[arg(long)]
        wavelength: Option<f64>,
        /// Output file: .json (the tree), .svg or .png (a picture of it).
        #[arg(short, long)]
        output: PathBuf,
        /// Where a picture sees the tree from: through the scene's camera over the render, or
        /// orthographic from a side.
        #[arg(long, value_enum)]
        view: Option<ViewArg>,
        /// Scene overrides.
        #[command(flatten)]
        overrides: RenderOverrides,
    },
    /// Fresnel reflectance of a dielectric interface against incidence angle, as CSV.
    #[command(allow_negative_numbers = true)]
    Fresnel {
        /// Index on the incident side.
        #[arg(long, value_parser = parse_index)]
        n1: f64,
        /// Index on the far side.
        #[arg(long, value_parser = parse_index)]
        n2: f64,
        /// Angle step in degrees.
        #[arg(long, default_value_t = 1.0, value_parser = parse_step)]
        step: f64,
        /// Also draw the curves as a PNG plot.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Refractive index of a catalogue glass (or a number) against wavelength, as CSV.
    #[command(allow_negative_numbers = true)]
    Ior {
        /// Catalogue name (N-BK7, N-SF11, F2, N-BAF10, fused silica, water, diamond) or a number.
        material: String,
        /// First wavelength (nm).
        #[arg(long, default_value_t = 360.0)]
        from: f64,
        /// Last wavelength (nm).
        #[arg(long, default_value_t = 830.0)]
        to: f64,
        /// Step (nm).
        #[arg(long, default_value_t = 10.0, value_parser = parse_step)]
        step: f64,
        /// Also draw n(λ) as a PNG plot.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Compare two renders (EXR linear, PNG sRGB): ΔE00, RMSE in XYZ, PSNR.
    #[command(allow_negative_numbers = true)]
    Compare {
        /// Reference image (.exr or .png).
        a: PathBuf,
        /// Image compared with it (same size).
        b: PathBuf,
        /// Write a heat map of per-pixel ΔE00 (.png).
        #[arg(long)]
        diff: Option<PathBuf>,
        /// Print JSON instead of the table.
        #[arg(long)]
        json: bool,
    },
    /// Measure error against time over a ladder of settings, against a spectral reference.
    #[command(allow_negative_numbers = true)]
    Converge {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Report directory (created; the reference is cached in its cache/).
        #[arg(short, long, default_value = "converge-report")]
        output: PathBuf,
        /// Reduced ladder at low resolution (under a minute).
        #[arg(long)]
        quick: bool,
        /// Width of every render (default 96, quick 48); the height keeps the scene's aspect.
        #[arg(long, value_parser = clap::value_parser!(u32).range(8..=4096))]
        width: Option<u32>,
        /// Wavelengths per sample of the reference (default 64).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=64))]
        ref_wavelengths: Option<u32>,
        /// Samples per pixel of the reference (default: the scene's, at the same pixel positions).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=65_536))]
        ref_spp: Option<u32>,
        /// Worker threads (default: all cores).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
        threads: Option<u32>,
        /// No progress lines.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Print what a scene uses and what the renderer will do for it.
    #[command(allow_negative_numbers = true)]
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Scene overrides.
        #[command(flatten)]
        overrides: RenderOverrides,
    },
    /// CIE XYZ, sRGB and CIELAB of a spectrum, as CSV.
    #[command(allow_negative_numbers = true)]
    Color {
        /// d65, a, e, blackbody:K, line:NM, or a CSV file lambda_nm,value.
        spectrum: String,
    },
}

fn parse_index(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(n) if n.is_finite() && n > 0.0 => Ok(n),
        _ => Err("expected a refractive index > 0".into()),
    }
}

fn parse_step(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(n) if n.is_finite() && n > 0.0 => Ok(n),
        _ => Err("expected a step > 0".into()),
    }
}

fn parse_numbers(s: &str, n: usize) -> std::result::Result<Vec<f64>, String> {
    let v: std::result::Result<Vec<f64>, _> = s.split(',').map(|x| x.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if v.len() == n && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(format!("expected {n} comma-separated numbers")),
    }
}

fn parse_pixel(s: &str) -> std::result::Result<(u32, u32), String> {
    let v = parse_numbers(s, 2)?;
    if v.iter().any(|x| *x < 0.0 || x.fract() != 0.0) {
        return Err("expected two whole numbers X,Y".into());
    }
    Ok((v[0] as u32, v[1] as u32))
}

fn parse_ray(s: &str) -> std::result::Result<Ray, String> {
    let v = parse_numbers(s, 6)?;
    let d = Vec3::new(v[3], v[4], v[5]);
    if d.length() == 0.0 {
        return Err("the direction must be non-zero".into());
    }
    Ok(Ray::new(Vec3::new(v[0], v[1], v[2]), d.normalize()))
}

/// Load a scene file, or the showcase.
pub fn load_scene(path: Option<&Path>) -> Result<Scene> {
    match path {
        Some(p) => crate::loader::load(p),
        None => crate::loader::load_str(SHOWCASE, "<showcase>", Path::new("scenes")),
    }
}

/// Fail before any work if `output` cannot be written as the given kind.
fn check_output(output: &Path, allowed: &[&str]) -> Result<()> {
    let ext = output.extension().and_then(|e| e.to_str()).map(|e| e.to_ascii_lowercase()).unwrap_or_default();
    if !allowed.contains(&ext.as_str()) {
        return Err(Error::Usage(format!(
            "--output: unsupported extension \"{}\" (use {})",
            output.display(),
            allowed.iter().map(|a| format!(".{a}")).collect::<Vec<_>>().join(" or ")
        )));
    }
    let dir = match output.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::Usage(format!("--output: directory {} does not exist", dir.display())));
    }
    Ok(())
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render { scene, output, overrides, threads, stats, flatten, no_packets, quiet } => {
            check_output(&output, &["png", "exr"])?;
            debug_assert!(Format::from_path(&output).is_some());
            let start = std::time::Instant::now();
            let mut sc = load_scene(scene.as_deref())?;
            let load = start.elapsed();
            let flatten_time = flatten.then(|| {
                let t = std::time::Instant::now();
                sc.flatten();
                t.elapsed()
            });
            overrides.apply(&mut sc)?;
            let progress = !quiet && std::io::stderr().is_terminal();
            let out = render::try_render(
                &sc,
                &RenderOptions {
                    threads: threads.map(|t| t as usize),
                    progress,
                    single_rays: no_packets,
                    ..Default::default()
                },
            )?;
            out.image.write(&output)?;
            if stats {
                let s = &out.stats;
                let secs = out.elapsed.as_secs_f64();
                eprintln!(
                    "mode {} ({} lanes), {}x{} at {} spp, {}\nrays: {} primary, {} shadow, {} reflected, {} refracted, {} total ({} reflected and refracted in split bundles)\nintersection tests: {}\ntime: {:.3} s, {:.3} Mrays/s",
                    if out.mode == Mode::Rgb { "rgb" } else { "spectral" },
                    out.lanes,
                    sc.settings.width,
                    sc.settings.height,
                    sc.settings.spp,
                    out.packets,
                    s.primary,
                    s.shadow,
                    s.reflected,
                    s.refracted,
                    s.rays(),
                    s.bundled,
                    s.tests,
                    secs,
                    s.rays() as f64 / secs.max(1e-9) / 1e6
                );
                eprint!("{}", geometry_stats(&sc, load, flatten_time));
            }
            Ok(())
        }
        Command::Tree { scene, pixel, ray, wavelength, output, view, overrides } => {
            check_output(&output, &["json", "svg", "png"])?;
            let picture = crate::treeplot::PictureFormat::from_path(&output).is_some();
            if view.is_some() && !picture {
                return Err(Error::Usage("--view: only pictures (-o with .svg or .png) have a view".into()));
            }
            let mut sc = load_scene(Some(&scene))?;
            overrides.apply(&mut sc)?;
            let s = &sc.settings;
            let ray = match (ray, pixel) {
                (Some(r), _) => r,
                (None, Some((x, y))) => {
                    if x >= s.width || y >= s.height {
                        return Err(Error::Usage(format!(
                            "--pixel: {x},{y} is outside the {}x{} image",
                            s.width, s.height
                        )));
                    }
                    match sc.camera.ray(x as f64 + 0.5, y as f64 + 0.5, s.width, s.height) {
                        Some(r) => r,
                        None => return Err(Error::Usage(format!("--pixel: the camera sees nothing at {x},{y}"))),
                    }
                }
                (None, None) => return Err(Error::Usage("give --pixel or --ray".into())),
            };
            if let Some(l) = wavelength {
                if !(crate::spectrum::LAMBDA_MIN_NM..=crate::spectrum::LAMBDA_MAX_NM).contains(&l) {
                    return Err(Error::Usage(format!(
                        "--wavelength: {} nm is outside 360..830 nm",
                        crate::math::fp::show(l)
                    )));
                }
            }
            let (rec, mode) = try_record_tree(&sc, &ray, wavelength)?;
            if picture {
                let view = view.unwrap_or(ViewArg::Camera).into();
                return crate::treeplot::write(&output, &sc, &rec, mode, view);
            }
            // Built, written and dropped on a stack that holds the tree's depth: the
            // document nests as deep as the tree, and so do the calls that make, print and
            // free it.
            let text = try_on_trace_stack(sc.settings.max_depth, tree_lanes(&sc, wavelength), || {
                tree_json_text(&tree_json(&sc, &rec, mode, pixel, &scene))
            })?
            .map_err(|e| Error::Write { path: output.clone(), msg: e.to_string() })?;
            write_atomic(&output, &text)
        }
        Command::Fresnel { n1, n2, step, output } => {
            if let Some(o) = &output {
                check_output(o, &["png"])?;
            }
            let rows: Vec<[f64; 6]> =
                reports::angles(step).into_iter().map(|a| reports::fresnel_row(n1, n2, a)).collect();
            let mut out = String::from("angle_deg,rs,rp,r,t,schlick\n");
            for r in &rows {
                out.push_str(&format!("{},{},{},{},{},{}\n", r[0], r[1], r[2], r[3], r[4], r[5]));
            }
            print!("{out}");
            if let Some(o) = &output {
                plots::fresnel(o, n1, n2, &rows)?;
            }
            Ok(())
        }
        Command::Ior { material, from, to, step, output } => {
            if let Some(o) = &output {
                check_output(o, &["png"])?;
            }
            if !(from.is_finite() && to.is_finite() && from > 0.0 && from <= to) {
                return Err(Error::Usage(format!(
                    "--from/--to: need 0 < from <= to (got {}, {})",
                    crate::math::fp::show(from),
                    crate::math::fp::show(to)
                )));
            }
            let ior = crate::loader::resolve_ior(&match material.parse::<f64>() {
                Ok(n) => crate::loader::schema::IorValue::Number(n),
                Err(_) => crate::loader::schema::IorValue::Name(material.clone()),
            })
            .map_err(|e| Error::Usage(format!("MATERIAL: {e}")))?;
            let n = ((to - from) / step + 1e-9).floor() as usize;
            let mut out = String::from("lambda_nm,n\n");
            let mut pts = Vec::new();
            for i in 0..=n {
                let l = from + i as f64 * step;
                pts.push((l, ior.n(l)));
                out.push_str(&format!("{},{}\n", l, ior.n(l)));
            }
            print!("{out}");
            let (nd, nf, nc, vd) = reports::ior_summary(&ior);
            eprintln!("n_d = {nd}\nn_F = {nf}\nn_C = {nc}\nV_d = {vd}");
            if let Some(o) = &output {
                plots::ior(o, &material, &pts)?;
            }
            Ok(())
        }
        Command::Compare { a, b, diff, json } => {
            if let Some(d) = &diff {
                check_output(d, &["png"]).map_err(|e| Error::Usage(e.to_string().replace("--output", "--diff")))?;
            }
            let (ia, ib) = (crate::compare::read_image(&a)?, crate::compare::read_image(&b)?);
            let c = crate::compare::compare(&ia, &ib).map_err(|e| Error::Usage(format!("compare: {e}")))?;
            if let Some(d) = &diff {
                crate::compare::write_heat_map(&c, d)?;
            }
            print!("{}", if json { crate::compare::json(&c.metrics) } else { crate::compare::table(&c.metrics) });
            Ok(())
        }
        Command::Converge { scene, output, quick, width, ref_wavelengths, ref_spp, threads, quiet } => {
            let mut o = crate::converge::ConvergeOptions::new(quick);
            if let Some(w) = width {
                o.width = w;
            }
            if let Some(v) = ref_wavelengths {
                o.ref_wavelengths = v as usize;
            }
            if ref_spp.is_some() {
                o.ref_spp = ref_spp;
            }
            o.threads = threads.map(|t| t as usize);
            std::fs::create_dir_all(&output)
                .map_err(|e| Error::Usage(format!("--output: cannot create {} ({e})", output.display())))?;
            let mut log = |l: &str| {
                if !quiet {
                    eprintln!("{l}");
                }
            };
            let rep = crate::converge::run(&scene, &output, &o, &mut log)?;
            crate::converge::write_report(&rep, &output)?;
            print!("{}", crate::converge::markdown_report(&rep).split("\n| setting").next().unwrap_or_default());
            Ok(())
        }
        Command::Check { scene, overrides } => {
            let mut sc = load_scene(Some(&scene))?;
            overrides.apply(&mut sc)?;
            print!("{}", crate::check::plan(&sc));
            Ok(())
        }
        Command::Color { spectrum } => {
            let input = match reports::parse_named(&spectrum) {
                Some(r) => r.map_err(|e| Error::Usage(format!("SPECTRUM: {e}")))?,
                None => {
                    let p = Path::new(&spectrum);
                    let text = std::fs::read_to_string(p).map_err(|e| {
                        Error::Usage(format!("SPECTRUM: \"{spectrum}\" is not d65, a, e, blackbody:K, line:NM or a readable CSV file ({e})"))
                    })?;
                    let pts = crate::loader::convert::parse_csv(&text)
                        .map_err(|e| Error::Usage(format!("SPECTRUM: {spectrum}: {e}")))?;
                    if pts.is_empty() || pts.windows(2).any(|w| w[1].0 <= w[0].0) {
                        return Err(Error::Usage(format!("SPECTRUM: {spectrum}: needs ascending lambda_nm rows")));
                    }
                    reports::ColorInput::Light(crate::spectrum::Spectrum::table(
                        pts,
                        crate::spectrum::SpectrumKind::Illuminant,
                    ))
                }
            };
            let r = reports::color_row(reports::xyz_of(&input));
            println!("X,Y,Z,r_lin,g_lin,b_lin,r,g,b,L,a,b_lab");
            println!("{}", r.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","));
            Ok(())
        }
    }
}

/// PNG plots of the report commands.
mod plots {
    use crate::error::{Error, Result};
    use crate::film::write_atomic;
    use crate::plot::{Axis, Plot, Series};
    use std::path::Path;

    fn save(o: &Path, p: &Plot) -> Result<()> {
        let png = p.to_png().map_err(|e| Error::Write { path: o.to_path_buf(), msg: e })?;
        write_atomic(o, &png)
    }

    /// rs, rp, r, t and Schlick against incidence angle.
    pub fn fresnel(o: &Path, n1: f64, n2: f64, rows: &[[f64; 6]]) -> Result<()> {
        let mut p = Plot::new(
            format!("Fresnel reflectance, n1 = {n1} -> n2 = {n2}"),
            Axis::linear("incidence angle (degrees)").with_range(0.0, 90.0),
            Axis::linear("reflectance / transmittance").with_range(0.0, 1.0),
        );
        let col = |k: usize| rows.iter().map(|r| (r[0], r[k])).collect::<Vec<_>>();
        p.series.push(Series::new("R_s (perpendicular)", col(1), [200, 40, 40]));
        p.series.push(Series::new("R_p (parallel)", col(2), [40, 90, 200]));
        p.series.push(Series::new("R unpolarised", col(3), [20, 20, 20]));
        p.series.push(Series::new("T = 1 - R", col(4), [30, 150, 60]));
        let mut s = Series::new("Schlick", col(5), [230, 140, 0]);
        s.dashed = true;
        p.series.push(s);
        save(o, &p)
    }

    /// n against wavelength.
    pub fn ior(o: &Path, name: &str, pts: &[(f64, f64)]) -> Result<()> {
        let mut p =
            Plot::new(format!("Refractive index of {name}"), Axis::linear("wavelength (nm)"), Axis::linear("n"));
        p.series.push(Series::new(name, pts.to_vec(), [40, 90, 200]));
        save(o, &p)
    }
}

/// The geometry lines of `--stats`: instances, triangles, build times, memory.
fn geometry_stats(sc: &Scene, load: std::time::Duration, flatten: Option<std::time::Duration>) -> String {
    const MIB: f64 = 1024.0 * 1024.0;
    let g = sc.geometry_report();
    let mut out = format!(
        "objects: {}, mesh instances: {} of {} meshes{}\ntriangles: {} unique, {} instanced\n",
        g.objects,
        g.mesh_instances,
        g.unique_meshes,
        if flatten.is_some() { " (flattened)" } else { "" },
        g.unique_triangles,
        g.instanced_triangles
    );
    out += &format!(
        "load: {:.3} s (parse, OBJ files, BVHs); BVH build: meshes {:.3} s, top level {:.3} s",
        load.as_secs_f64(),
        g.mesh_build.as_secs_f64(),
        g.top_build.as_secs_f64()
    );
    if let Some(f) = flatten {
        out += &format!("; flatten {:.3} s (copy and BVH)", f.as_secs_f64());
    }
    out += &format!(
        "\nmemory: geometry {:.1} MiB, BVH {:.1} MiB, total {:.1} MiB (from the data structures)",
        g.geometry_bytes as f64 / MIB,
        g.bvh_bytes as f64 / MIB,
        g.total_bytes() as f64 / MIB
    );
    match crate::scene::peak_rss_bytes() {
        Some(b) => out += &format!("; peak RSS {:.1} MiB\n", b as f64 / MIB),
        None => out += "\n",
    }
    out
}

/// Trace one ray with a recorder: the same `Whitted::trace` the renderer runs. On a
/// thread whose stack holds the deepest tree the scene asks for, or, when none can be
/// made, on the calling thread (`try_record_tree` reports that case instead).
pub fn record_tree(sc: &Scene, ray: &Ray, wavelength: Option<f64>) -> (Recorder, Mode) {
    let lanes = tree_lanes(sc, wavelength);
    match try_on_trace_stack(sc.settings.max_depth, lanes, || record_tree_here(sc, ray, wavelength)) {
        Ok(r) => r,
        Err(_) => record_tree_here(sc, ray, wavelength),
    }
}

/// `record_tree`, or `Err` (one line) when no thread with the stack it needs can be made.
pub fn try_record_tree(sc: &Scene, ray: &Ray, wavelength: Option<f64>) -> Result<(Recorder, Mode)> {
    try_on_trace_stack(sc.settings.max_depth, tree_lanes(sc, wavelength), || record_tree_here(sc, ray, wavelength))
}

/// The packet width a recorded tree traces.
fn tree_lanes(sc: &Scene, wavelength: Option<f64>) -> usize {
    match wavelength {
        Some(_) => 1,
        None => render::packet_width(render::resolve_mode(sc), sc.settings.wavelengths),
    }
}

/// `f` run on a thread whose stack is `trace_stack_bytes(max_depth, lanes)`, for work that
/// recurses once or a few times per level of a ray tree; `Err` when the thread cannot be
/// made (the calling thread's stack may not hold the recursion).
fn try_on_trace_stack<R: Send>(max_depth: u32, lanes: usize, f: impl FnOnce() -> R + Send) -> Result<R> {
    let stack = crate::integrator::trace_stack_bytes(max_depth, lanes);
    std::thread::scope(|s| match std::thread::Builder::new().stack_size(stack).spawn_scoped(s, f) {
        Ok(h) => Ok(h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))),
        Err(e) => Err(Error::Resources(format!(
            "tree: cannot start a thread with a stack of {} MiB, which max_depth {max_depth} needs with \
             {lanes}-lane packets ({e}); lower the depth or the wavelengths",
            stack >> 20
        ))),
    })
}

/// Nesting levels of a tree's JSON printed one value to a line and indented (a node at
/// depth k opens level 2k + 2, so nodes to depth 14 are); deeper levels are printed
/// compactly. Indenting every level made a chain of n levels O(n²) bytes: a chain 2000
/// deep (6001 nodes) took 1 GB.
pub const TREE_JSON_INDENTED_LEVELS: usize = 31;

/// `json` as text: serde_json's pretty layout (two spaces a level) for the first
/// `TREE_JSON_INDENTED_LEVELS` levels of nesting, compact below them, so the size is
/// linear in the nodes whatever the depth.
pub fn tree_json_text(json: &serde_json::Value) -> std::io::Result<Vec<u8>> {
    use serde::Serialize;
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, TreeFormatter { level: 0, has_value: false });
    json.serialize(&mut ser).map_err(std::io::Error::other)?;
    out.push(b'\n');
    Ok(out)
}

/// serde_json's `PrettyFormatter` (its code, two-space indent) that stops breaking lines
/// and indenting below `TREE_JSON_INDENTED_LEVELS` levels of nesting.
struct TreeFormatter {
    /// Nesting level: arrays and objects open and not yet closed.
    level: usize,
    /// Whether the innermost open array or object has a value yet.
    has_value: bool,
}

impl TreeFormatter {
    /// A line break and the indent of the current level, if it is indented.
    fn newline<W: ?Sized + std::io::Write>(&self, w: &mut W, level: usize) -> std::io::Result<()> {
        if self.level <= TREE_JSON_INDENTED_LEVELS {
            w.write_all(b"\n")?;
            for _ in 0..level {
                w.write_all(b"  ")?;
            }
        }
        Ok(())
    }

    fn open<W: ?Sized + std::io::Write>(&mut self, w: &mut W, c: &[u8]) -> std::io::Result<()> {
        self.level += 1;
        self.has_value = false;
        w.write_all(c)
    }

    fn close<W: ?Sized + std::io::Write>(&mut self, w: &mut W, c: &[u8]) -> std::io::Result<()> {
        if self.has_value {
            self.newline(w, self.level - 1)?;
        }
        self.level -= 1;
        w.write_all(c)
    }

    fn item<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        if !first {
            w.write_all(b",")?;
        }
        self.newline(w, self.level)
    }
}

impl serde_json::ser::Formatter for TreeFormatter {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"[")
    }
    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"]")
    }
    fn begin_array_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.open(w, b"{")
    }
    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"}")
    }
    fn begin_object_key<W: ?Sized + std::io::Write>(&mut self, w: &mut W, first: bool) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        w.write_all(if self.level <= TREE_JSON_INDENTED_LEVELS { b": " } else { b":" })
    }
    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// `record_tree` on the calling thread.
fn record_tree_here(sc: &Scene, ray: &Ray, wavelength: Option<f64>) -> (Recorder, Mode) {
    fn go<const L: usize>(sc: &Scene, ray: &Ray, wl: SampledWavelengths<L>) -> Recorder {
        let mut t = Whitted::new(sc, Recorder::default());
        t.radiance(ray, &wl);
        t.sink
    }
    if let Some(l) = wavelength {
        return (go::<1>(sc, ray, SampledWavelengths::single(l)), Mode::Spectral);
    }
    let mode = render::resolve_mode(sc);
    let n = sc.settings.wavelengths.clamp(1, 64);
    // The tree uses the packet's centred offset (u = 0.5), so wavelengths are reproducible.
    // The packet widths the render traces (`render::packet_width`).
    let rec = match render::packet_width(mode, n) {
        3 => go::<3>(sc, ray, SampledWavelengths::rgb()),
        1 => go::<1>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        2 => go::<2>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        4 => go::<4>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        8 => go::<8>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        16 => go::<16>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        32 => go::<32>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
        _ => go::<64>(sc, ray, SampledWavelengths::stratified(n, 0.5)),
    };
    (rec, mode)
}

fn v3(v: Vec3) -> serde_json::Value {
    serde_json::json!([v.x, v.y, v.z])
}

fn node_json(sc: &Scene, rec: &Recorder, i: u32) -> serde_json::Value {
    let n: &TreeNode = &rec.nodes[i as usize];
    let hit = match &n.hit {
        None => serde_json::Value::Null,
        Some(h) => serde_json::json!({
            "t": h.t,
            "point": v3(h.point),
            "normal": v3(h.normal),
            "object": h.object,
            "object_name": sc.object_names.get(h.object as usize).cloned().unwrap_or_default(),
            "entering": h.entering,
        }),
    };
    let mut o = serde_json::json!({
        "kind": n.kind.name(),
        "depth": n.depth,
        "origin": v3(n.origin),
        "direction": v3(n.direction),
        "wavelengths_nm": n.wavelengths_nm,
        "weight": n.weight,
        "hit": hit,
        "occluded": n.shadow.map(|s| s.2),
        "radiance": n.radiance,
    });
    // Moved in, not through `json!`, which would copy each subtree into its parent
    // (`to_value`): a copy per level, O(n²) for a chain.
    o["children"] = serde_json::Value::Array(n.children.iter().map(|&c| node_json(sc, rec, c)).collect());
    if let Some((light, dist, _)) = n.shadow {
        o["light"] = serde_json::json!(light);
        o["light_distance"] =
            serde_json::json!(if dist.is_finite() { serde_json::json!(dist) } else { serde_json::Value::Null });
    }
    o
}

/// The JSON document of a recorded tree.
pub fn tree_json(sc: &Scene, rec: &Recorder, mode: Mode, pixel: Option<(u32, u32)>, scene: &Path) -> serde_json::Value {
    let mut doc = serde_json::json!({
        "scene": scene.display().to_string(),
        "mode": if mode == Mode::Rgb { "rgb" } else { "spectral" },
        "pixel": pixel.map(|(x, y)| vec![x, y]),
        "nodes": rec.nodes.len(),
        "root": serde_json::Value::Null,
    });
    doc["root"] = node_json(sc, rec, rec.roots[0]);
    doc
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain `levels` objects deep, each `{"k": [1.5, -2], "name": "n", "children": [...]}`.
    fn chain(levels: usize) -> serde_json::Value {
        let mut v = serde_json::json!({"k": [1.5, -2], "name": "n", "children": []});
        for _ in 1..levels {
            let mut up = serde_json::json!({"k": [1.5, -2], "name": "n"});
            up["children"] = serde_json::Value::Array(vec![v]);
            v = up;
        }
        v
    }

    #[test]
    fn tree_json_is_pretty_where_shallow_and_compact_where_deep() {
        // Within the indented levels, serde_json's own pretty text (and a line break).
        let shallow = chain(TREE_JSON_INDENTED_LEVELS / 2);
        let text = tree_json_text(&shallow).unwrap();
        assert_eq!(text, format!("{}\n", serde_json::to_string_pretty(&shallow).unwrap()).into_bytes());
        // Deeper: the same document (it parses back equal; 60 levels nest 120 deep, under
        // serde_json's limit of 128), no line indented past the last indented level, and
        // each level past it printed compactly, with no space.
        let deep = chain(60);
        let text = String::from_utf8(tree_json_text(&deep).unwrap()).unwrap();
        assert_eq!(serde_json::from_str::<serde_json::Value>(&text).unwrap(), deep);
        let widest = text.lines().map(|l| l.len() - l.trim_start().len()).max().unwrap();
        assert_eq!(widest, 2 * TREE_JSON_INDENTED_LEVELS);
        let compact = r#"{"children":[],"k":[1.5,-2],"name":"n"}"#;
        assert!(text.contains(compact), "{text}");
        let per_level = r#"{"children":[{"#;
        let (bytes, deeper) = (text.len(), tree_json_text(&chain(61)).unwrap().len());
        assert_eq!(deeper - bytes, per_level.len() + r#"],"k":[1.5,-2],"name":"n"}"#.len() - 1);
    }
}
