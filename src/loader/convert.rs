//! Schema → `Scene`: defaults, range checks and the errors that name the key path.

use super::objects::{object, sphere_list};
use super::schema::*;
use crate::material::{Absorption, Material, Texture};
use crate::math::{fp, Vec3};
use crate::optics::fresnel::FresnelMode;
use crate::optics::ior::Ior;
use crate::scene::{Falloff, Light, RenderMode, RenderSettings, Scene};
use crate::shapes::MeshData;
use crate::spectrum::{Spectrum, SpectrumKind};
use std::collections::HashMap;
use std::path::Path;

/// A conversion error: the key path (`object[2].radius`) and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyError {
    /// Path segments: keys and array indices.
    pub path: Vec<Seg>,
    /// What is wrong.
    pub msg: String,
}

/// One step of a key path.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    /// A table key.
    Key(String),
    /// An array index.
    Index(usize),
}

/// Render a key path as `a.b[2].c`.
pub fn path_string(path: &[Seg]) -> String {
    let mut s = String::new();
    for seg in path {
        match seg {
            Seg::Key(k) => {
                if !s.is_empty() {
                    s.push('.');
                }
                s.push_str(k);
            }
            Seg::Index(i) => s.push_str(&format!("[{i}]")),
        }
    }
    s
}

pub(super) type R<T> = Result<T, KeyError>;

impl From<&str> for Seg {
    fn from(k: &str) -> Seg {
        Seg::Key(k.to_string())
    }
}
impl From<&String> for Seg {
    fn from(k: &String) -> Seg {
        Seg::Key(k.clone())
    }
}
impl From<usize> for Seg {
    fn from(i: usize) -> Seg {
        Seg::Index(i)
    }
}

pub(super) fn err<T>(path: &[Seg], msg: impl Into<String>) -> R<T> {
    Err(KeyError { path: path.to_vec(), msg: msg.into() })
}

/// Context for conversion: where relative files are found, and the meshes read so far
/// (one copy of the geometry serves every object that names the same file).
pub struct Ctx<'a> {
    /// Directory of the scene file.
    pub base_dir: &'a Path,
    /// Meshes loaded, by path.
    pub meshes: std::cell::RefCell<HashMap<std::path::PathBuf, std::sync::Arc<MeshData>>>,
}

fn v3(v: Vec3Value) -> Vec3 {
    Vec3::from_array(v.0)
}

pub(super) fn finite3(v: Vec3Value, path: &[Seg]) -> R<Vec3> {
    if v.0.iter().all(|c| c.is_finite()) {
        Ok(v3(v))
    } else {
        err(path, "components must be finite numbers")
    }
}

pub(super) fn unit3(v: Vec3Value, path: &[Seg]) -> R<Vec3> {
    let x = finite3(v, path)?;
    if x.length() < fp::MIN_VECTOR_LENGTH {
        return err(path, "must be a non-zero vector");
    }
    Ok(x.normalize())
}

impl Ctx<'_> {
    /// An OBJ mesh, loaded once per path.
    pub fn mesh_file(&self, f: &str, path: &[Seg]) -> R<std::sync::Arc<MeshData>> {
        let p = self.base_dir.join(f);
        if let Some(m) = self.meshes.borrow().get(&p) {
            return Ok(m.clone());
        }
        let m = match super::obj::load_obj(&p) {
            Ok(m) => std::sync::Arc::new(m),
            Err(e) => return err(path, e),
        };
        self.meshes.borrow_mut().insert(p, m.clone());
        Ok(m)
    }

    /// A spectrum value.
    pub fn spectrum(&self, v: &ColorValue, kind: SpectrumKind, path: &[Seg]) -> R<Spectrum> {
        let check = |x: f64| -> R<f64> {
            if x.is_finite() && x >= 0.0 {
                Ok(x)
            } else {
                err(path, format!("values must be finite and >= 0 (got {})", crate::math::fp::show(x)))
            }
        };
        Ok(match v {
            // A number as light means that many times the white (D65 scaled to Y = 1).
            ColorValue::Constant(c) if kind == SpectrumKind::Illuminant && *c != 0.0 => {
                Spectrum::named("d65", kind).expect("d65 is built in").scaled(check(*c)?)
            }
            ColorValue::Constant(c) => Spectrum::constant(check(*c)?),
            ColorValue::Rgb(rgb) => {
                for c in rgb {
                    check(*c)?;
                }
                Spectrum::from_rgb(*rgb, kind)
            }
            ColorValue::Named(n) => match Spectrum::named(n, kind) {
                Some(s) => s,
                None => return err(path, format!("unknown spectrum \"{n}\" (named spectra: d65, a, e)")),
            },
            ColorValue::Blackbody(k) => {
                if !(k.is_finite() && *k > 0.0) {
                    return err(
                        path,
                        format!("black-body temperature must be > 0 K (got {})", crate::math::fp::show(*k)),
                    );
                }
                Spectrum::blackbody(*k, kind)
            }
            ColorValue::Table(t) => Spectrum::table(self.check_table(t.clone(), path)?, kind),
            ColorValue::File(f) => {
                let p = self.base_dir.join(f);
                let text = match std::fs::read_to_string(&p) {
                    Ok(t) => t,
                    Err(e) => return err(path, format!("cannot read spectrum file {}: {e}", p.display())),
                };
                let pts = parse_csv(&text)
                    .map_err(|m| KeyError { path: path.to_vec(), msg: format!("{}: {m}", p.display()) })?;
                Spectrum::table(self.check_table(pts, path)?, kind)
            }
            ColorValue::Checker(..) => return err(path, "a checker texture is only allowed for `diffuse`"),
        })
    }

    fn check_table(&self, t: Vec<(f64, f64)>, path: &[Seg]) -> R<Vec<(f64, f64)>> {
        if t.is_empty() {
            return err(path, "a spectrum table needs at least one row");
        }
        for w in t.windows(2) {
            if w[1].0 <= w[0].0 {
                return err(path, format!("table wavelengths must increase ({} then {})", w[0].0, w[1].0));
            }
        }
        if t.iter().any(|(l, v)| !l.is_finite() || !v.is_finite() || *v < 0.0) {
            return err(path, "table values must be finite and >= 0");
        }
        Ok(t)
    }

    fn texture(&self, v: &ColorValue, path: &[Seg]) -> R<Texture> {
        match v {
            ColorValue::Checker(a, b, scale) => {
                if !(scale.is_finite() && *scale > 0.0) {
                    return err(path, format!("checker scale must be > 0 (got {})", crate::math::fp::show(*scale)));
                }
                Ok(Texture::Checker {
                    a: self.spectrum(a, SpectrumKind::Reflectance, path)?,
                    b: self.spectrum(b, SpectrumKind::Reflectance, path)?,
                    scale: *scale,
                })
            }
            other => Ok(Texture::Solid(self.spectrum(other, SpectrumKind::Reflectance, path)?)),
        }
    }
}

/// Parse a CSV spectrum `lambda_nm,value` (a header line and `#` comments allowed).
pub fn parse_csv(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() || l.starts_with('#') {
            continue;
        }
        let parts: Vec<&str> = l.split(',').map(|s| s.trim()).collect();
        if parts.len() < 2 {
            return Err(format!("line {}: expected lambda_nm,value", i + 1));
        }
        match (parts[0].parse::<f64>(), parts[1].parse::<f64>()) {
            (Ok(a), Ok(b)) => out.push((a, b)),
            _ if out.is_empty() => continue, // the header
            _ => return Err(format!("line {}: not two numbers", i + 1)),
        }
    }
    Ok(out)
}

fn settings(r: &RenderSection, ctx: &Ctx) -> R<RenderSettings> {
    let d = RenderSettings::default();
    let pos = |name: &str, v: Option<u32>, default: u32| -> R<u32> {
        match v {
            None => Ok(default),
            Some(0) => err(&kp!["render", name], "must be at least 1"),
            Some(x) => Ok(x),
        }
    };
    let width = pos("width", r.width, d.width)?;
    let height = pos("height", r.height, d.height)?;
    if let Some(msg) = crate::film::size_error(width.into(), height.into()) {
        return err(&kp!["render", "width"], msg);
    }
    let spp = pos("spp", r.spp, d.spp)?;
    let wavelengths = pos("wavelengths", r.wavelengths, d.wavelengths as u32)? as usize;
    if wavelengths > 64 {
        return err(&kp!["render", "wavelengths"], format!("at most 64 wavelengths per sample (got {wavelengths})"));
    }
    let min_weight = r.min_weight.unwrap_or(d.min_weight);
    if !(min_weight.is_finite() && (0.0..1.0).contains(&min_weight)) {
        return err(
            &kp!["render", "min_weight"],
            format!("must be in [0, 1) (got {})", crate::math::fp::show(min_weight)),
        );
    }
    let max_depth = r.max_depth.unwrap_or(d.max_depth);
    if max_depth > crate::integrator::MAX_DEPTH {
        return err(&kp!["render", "max_depth"], format!("at most {} (got {max_depth})", crate::integrator::MAX_DEPTH));
    }
    let split_tolerance = r.split_tolerance.unwrap_or(d.split_tolerance);
    if !(split_tolerance.is_finite() && split_tolerance >= 0.0) {
        return err(&kp!["render", "split_tolerance"], "must be >= 0 radians");
    }
    Ok(RenderSettings {
        width,
        height,
        spp,
        mode: match r.mode {
            None | Some(ModeName::Spectral) => RenderMode::Spectral,
            Some(ModeName::Rgb) => RenderMode::Rgb,
            Some(ModeName::Auto) => RenderMode::Auto,
        },
        wavelengths,
        max_depth,
        min_weight,
        background: match &r.background {
            None => d.background,
            Some(v) => ctx.spectrum(v, SpectrumKind::Illuminant, &kp!["render", "background"])?,
        },
        ambient: match &r.ambient {
            None => d.ambient,
            Some(v) => ctx.spectrum(v, SpectrumKind::Illuminant, &kp!["render", "ambient"])?,
        },
        seed: r.seed.unwrap_or(d.seed),
        split_tolerance,
        opaque_shadows: r.opaque_shadows.unwrap_or(d.opaque_shadows),
        wavelength_sampling: crate::spectrum::WavelengthSampling {
            placement: match r.wavelength_placement {
                None => d.wavelength_sampling.placement,
                Some(PlacementName::Fixed) => crate::spectrum::Placement::Fixed,
                Some(PlacementName::Stratified) => crate::spectrum::Placement::Stratified,
                Some(PlacementName::Hero) => crate::spectrum::Placement::Hero,
            },
            pdf: match r.wavelength_pdf {
                None => d.wavelength_sampling.pdf,
                Some(LambdaPdfName::Uniform) => crate::spectrum::LambdaPdf::Uniform,
                Some(LambdaPdfName::Visible) => crate::spectrum::LambdaPdf::Visible,
            },
        },
    })
}

fn light(i: usize, l: &LightSection, ctx: &Ctx) -> R<Light> {
    let intensity = l.intensity.unwrap_or(1.0);
    if !(intensity.is_finite() && intensity >= 0.0) {
        return err(&kp!["light", i, "intensity"], format!("must be >= 0 (got {})", crate::math::fp::show(intensity)));
    }
    let emission = match &l.color {
        None => Spectrum::named("d65", SpectrumKind::Illuminant).expect("d65 is built in"),
        Some(c) => ctx.spectrum(c, SpectrumKind::Illuminant, &kp!["light", i, "color"])?,
    }
    .scaled(intensity);
    match l.kind {
        LightKind::Point => {
            if l.direction.is_some() {
                return err(&kp!["light", i, "direction"], "a point light has a position, not a direction");
            }
            let Some(p) = l.position else { return err(&kp!["light", i], "a point light needs `position`") };
            Ok(Light::Point {
                position: finite3(p, &kp!["light", i, "position"])?,
                emission,
                falloff: match l.falloff {
                    None | Some(FalloffName::InverseSquare) => Falloff::InverseSquare,
                    Some(FalloffName::None) => Falloff::None,
                },
            })
        }
        LightKind::Directional => {
            if l.position.is_some() {
                return err(&kp!["light", i, "position"], "a directional light has a direction, not a position");
            }
            if l.falloff.is_some() {
                return err(&kp!["light", i, "falloff"], "only point lights fall off");
            }
            let Some(d) = l.direction else { return err(&kp!["light", i], "a directional light needs `direction`") };
            Ok(Light::Directional { direction: unit3(d, &kp!["light", i, "direction"])?, emission })
        }
    }
}

/// Resolves `ior = ...` values; the glass catalogue plugs in here.
pub type IorResolver<'a> = &'a dyn Fn(&IorValue) -> Result<Ior, String>;

fn material(name: &str, m: &MaterialSection, ctx: &Ctx, ior: IorResolver) -> R<Material> {
    let d = Material::default_matte();
    let kerr = |k: &'static str, msg: String| KeyError { path: kp!["materials", name, k].to_vec(), msg };
    let path = |k: &'static str| -> Vec<Seg> { kp!["materials", name, k].to_vec() };
    let spec = |k: &'static str, v: &Option<ColorValue>, default: Spectrum, kind| -> R<Spectrum> {
        match v {
            None => Ok(default),
            Some(v) => ctx.spectrum(v, kind, &path(k)),
        }
    };
    let transmit = spec("transmit", &m.transmit, d.transmit.clone(), SpectrumKind::Reflectance)?;
    let transparent = !transmit.is_zero();
    let diffuse = match &m.diffuse {
        None => {
            if transparent || m.reflect.is_some() {
                Texture::Solid(Spectrum::constant(0.0))
            } else {
                d.diffuse.clone()
            }
        }
        Some(v) => ctx.texture(v, &path("diffuse"))?,
    };
    let shininess = m.shininess.unwrap_or(d.shininess);
    if !(shininess.is_finite() && shininess >= 0.0) {
        return Err(kerr("shininess", format!("must be >= 0 (got {})", crate::math::fp::show(shininess))));
    }
    let ior_v = match &m.ior {
        None => Ior::Constant(if transparent { 1.5 } else { 1.0 }),
        Some(v) => ior(v).map_err(|e| kerr("ior", e))?,
    };
    let absorption = match &m.absorption {
        None => None,
        Some(AbsorptionValue::Coefficient(c)) => {
            let parts = path("absorption");
            Some(Absorption::Coefficient(ctx.spectrum(c, SpectrumKind::Unbounded, &parts)?))
        }
        Some(AbsorptionValue::Transmittance { color, distance }) => {
            if !(distance.is_finite() && *distance > 0.0) {
                return Err(kerr(
                    "absorption",
                    format!("distance must be > 0 (got {})", crate::math::fp::show(*distance)),
                ));
            }
            let parts = path("absorption");
            let c = ctx.spectrum(color, SpectrumKind::Reflectance, &parts)?;
            Some(Absorption::Transmittance { color: c, distance: *distance })
        }
    };
    let absorption = absorption.filter(|a| !a.is_zero());
    Ok(Material {
        name: name.to_string(),
        diffuse,
        ambient: spec(
            "ambient",
            &m.ambient,
            if m.diffuse.is_none() && transparent { Spectrum::constant(0.0) } else { d.ambient.clone() },
            SpectrumKind::Unbounded,
        )?,
        specular: spec("specular", &m.specular, d.specular.clone(), SpectrumKind::Unbounded)?,
        shininess,
        reflect: spec("reflect", &m.reflect, d.reflect.clone(), SpectrumKind::Reflectance)?,
        transmit,
        ior: ior_v,
        fresnel: match m.fresnel {
            None => {
                if transparent {
                    FresnelMode::Exact
                } else {
                    FresnelMode::None
                }
            }
            Some(FresnelName::Exact) => FresnelMode::Exact,
            Some(FresnelName::Schlick) => FresnelMode::Schlick,
            Some(FresnelName::None) => FresnelMode::None,
        },
        absorption,
        emission: spec("emission", &m.emission, Spectrum::constant(0.0), SpectrumKind::Illuminant)?,
    })
}

/// Build the scene.
pub fn scene(f: &SceneFile, ctx: &Ctx, ior: IorResolver) -> R<Scene> {
    let settings = settings(&f.render, ctx)?;
    let camera = super::camera::camera(&f.camera)?;
    let lights = f.light.iter().enumerate().map(|(i, l)| light(i, l, ctx)).collect::<R<Vec<_>>>()?;
    // Material 0 is the default matte one, for objects without a material.
    let mut materials = vec![Material::default_matte()];
    let mut ids = HashMap::new();
    for (name, m) in &f.materials {
        ids.insert(name.clone(), materials.len() as u32);
        materials.push(material(name, m, ctx, ior)?);
    }
    let mut objects = Vec::new();
    let mut names = Vec::new();
    for (i, o) in f.object.iter().enumerate() {
        if o.shape == "spheres" {
            let list = sphere_list(i, o, &ids, ctx)?;
            let name = o.name.clone().unwrap_or_default();
            names.extend(std::iter::repeat_n(name, list.len()));
            objects.extend(list);
        } else {
            let (obj, name) = object(i, o, &ids, ctx)?;
            objects.push(obj);
            names.push(name);
        }
    }
    let mut scene = Scene {
        objects,
        object_names: names,
        materials,
        lights,
        camera,
        settings,
        bvh: Default::default(),
        top_build_time: Default::default(),
        enclosing: Vec::new(),
        alone: Vec::new(),
        absorbed: Vec::new(),
    };
    scene.absorb_transforms();
    scene.build_accel();
    Ok(scene)
}
