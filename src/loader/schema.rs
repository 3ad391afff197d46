//! The scene file's schema as serde structs. Every table denies unknown keys, so a typo
//! is an error that names the key, its path and its line. Values that several keys share
//! (colours and spectra, indices of refraction, vectors) have their own types with
//! hand-written visitors, so that their error messages say what forms are accepted.
//!
//! The documentation of every key, its default and its unit is in `scenes/README.md`.

#![allow(missing_docs)] // fields are the scene keys, documented in scenes/README.md

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// `[render]`.
    #[serde(default)]
    pub render: RenderSection,
    /// `[camera]`.
    pub camera: CameraSection,
    /// `[[light]]`.
    #[serde(default)]
    pub light: Vec<LightSection>,
    /// `[materials.NAME]`.
    #[serde(default)]
    pub materials: BTreeMap<String, MaterialSection>,
    /// `[[object]]`.
    #[serde(default)]
    pub object: Vec<ObjectSection>,
}

/// `[render]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderSection {
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub spp: Option<u32>,
    pub mode: Option<ModeName>,
    pub wavelengths: Option<u32>,
    pub max_depth: Option<u32>,
    pub min_weight: Option<f64>,
    pub background: Option<ColorValue>,
    pub ambient: Option<ColorValue>,
    pub seed: Option<u64>,
    pub split_tolerance: Option<f64>,
    pub opaque_shadows: Option<bool>,
    pub wavelength_placement: Option<PlacementName>,
    pub wavelength_pdf: Option<LambdaPdfName>,
}

/// `wavelength_placement = ...`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum PlacementName {
    Fixed,
    Stratified,
    Hero,
}

/// `wavelength_pdf = ...`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LambdaPdfName {
    Uniform,
    Visible,
}

/// `mode = ...`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ModeName {
    Spectral,
    Rgb,
    Auto,
}

/// `[camera]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraSection {
    #[serde(rename = "type", default = "pinhole")]
    pub kind: String,
    pub eye: Vec3Value,
    pub look_at: Vec3Value,
    pub up: Option<Vec3Value>,
    pub fov_deg: Option<f64>,
    pub height: Option<f64>,
    pub projection: Option<String>,
}

fn pinhole() -> String {
    "pinhole".into()
}

/// `[[light]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightSection {
    #[serde(rename = "type")]
    pub kind: LightKind,
    pub position: Option<Vec3Value>,
    pub direction: Option<Vec3Value>,
    pub color: Option<ColorValue>,
    pub intensity: Option<f64>,
    pub falloff: Option<FalloffName>,
}

/// Light `type`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Point,
    Directional,
}

/// Light `falloff`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FalloffName {
    InverseSquare,
    None,
}

/// `[materials.NAME]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSection {
    pub diffuse: Option<ColorValue>,
    pub ambient: Option<ColorValue>,
    pub specular: Option<ColorValue>,
    pub shininess: Option<f64>,
    pub reflect: Option<ColorValue>,
    pub transmit: Option<ColorValue>,
    pub ior: Option<IorValue>,
    pub fresnel: Option<FresnelName>,
    pub absorption: Option<AbsorptionValue>,
    pub emission: Option<ColorValue>,
}

/// Material `fresnel`.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum FresnelName {
    Exact,
    Schlick,
    None,
}

/// `absorption = spectrum` or `{ color = ..., distance = d }`.
#[derive(Debug, Clone)]
pub enum AbsorptionValue {
    Coefficient(ColorValue),
    Transmittance { color: ColorValue, distance: f64 },
}

impl<'de> Deserialize<'de> for AbsorptionValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct T {
            color: ColorValue,
            distance: f64,
        }
        match ColorOrTable::deserialize(d)? {
            ColorOrTable::Color(c) => Ok(AbsorptionValue::Coefficient(c)),
            ColorOrTable::Table(t) => {
                let t: T = T::deserialize(de::value::MapDeserializer::new(t.into_iter())).map_err(de::Error::custom)?;
                Ok(AbsorptionValue::Transmittance { color: t.color, distance: t.distance })
            }
        }
    }
}

/// Either a colour or the keys of a table that is not a colour form.
enum ColorOrTable {
    Color(ColorValue),
    Table(BTreeMap<String, toml::Value>),
}

impl<'de> Deserialize<'de> for ColorOrTable {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        if let toml::Value::Table(t) = &v {
            if t.contains_key("color") || t.contains_key("distance") {
                return Ok(ColorOrTable::Table(t.clone().into_iter().collect()));
            }
        }
        ColorValue::from_value(v).map(ColorOrTable::Color).map_err(de::Error::custom)
    }
}

/// `[[object]]`: `shape` picks the kind; the other keys are the union of every shape's
/// keys, and the converter rejects those that do not belong to the chosen shape.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSection {
    pub shape: String,
    pub name: Option<String>,
    pub material: Option<String>,
    #[serde(default)]
    pub transform: Vec<TransformStep>,
    // sphere
    pub center: Option<Vec3Value>,
    pub radius: Option<f64>,
    pub algorithm: Option<String>,
    // plane
    pub normal: Option<Vec3Value>,
    pub point: Option<Vec3Value>,
    pub offset: Option<f64>,
    // triangle
    pub vertices: Option<Vec<Vec3Value>>,
    // polyhedron
    pub planes: Option<Vec<[f64; 4]>>,
    // box
    pub min: Option<Vec3Value>,
    pub max: Option<Vec3Value>,
    // polygon
    pub rule: Option<String>,
    // mesh
    pub file: Option<String>,
    pub positions: Option<Vec<Vec3Value>>,
    pub faces: Option<Vec<Vec<u32>>>,
    pub smooth: Option<bool>,
    // torus
    pub major_radius: Option<f64>,
    pub minor_radius: Option<f64>,
    pub solver: Option<String>,
    // implicit: [coefficient, i, j, k] for coefficient·x^i·y^j·z^k
    pub terms: Option<Vec<[f64; 4]>>,
    // quadrics
    pub half_angle: Option<f64>,
    pub slope: Option<f64>,
    pub focal_length: Option<f64>,
    pub sheets: Option<i64>,
    pub a: Option<f64>,
    pub c: Option<f64>,
    pub coefficients: Option<[f64; 10]>,
    pub y_min: Option<f64>,
    pub y_max: Option<f64>,
    pub clip_min: Option<Vec3Value>,
    pub clip_max: Option<Vec3Value>,
    // superquadrics and ratioquadrics
    pub radii: Option<Vec3Value>,
    pub e1: Option<f64>,
    pub e2: Option<f64>,
    pub half_height: Option<f64>,
    pub ring: Option<f64>,
}

/// One step of an object's `transform` list, applied in order (the first step acts on
/// the object first).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformStep {
    pub translate: Option<Vec3Value>,
    /// `[axis_x, axis_y, axis_z, degrees]`.
    pub rotate: Option<[f64; 4]>,
    /// A number (uniform) or `[sx, sy, sz]`.
    pub scale: Option<ScaleValue>,
    /// A 3×4 row-major affine matrix `[[a, b, c, tx], [d, e, f, ty], [g, h, i, tz]]`.
    pub matrix: Option<[[f64; 4]; 3]>,
}

/// Uniform or per-axis scale.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum ScaleValue {
    Uniform(f64),
    Axes([f64; 3]),
}

/// `[x, y, z]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Vec3Value(pub [f64; 3]);

impl<'de> Deserialize<'de> for Vec3Value {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Vec3Value;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a vector of three numbers [x, y, z]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut s: A) -> Result<Vec3Value, A::Error> {
                let mut v = [0.0; 3];
                for (i, c) in v.iter_mut().enumerate() {
                    *c = s.next_element::<Number>()?.ok_or_else(|| de::Error::invalid_length(i, &self))?.0;
                }
                if s.next_element::<de::IgnoredAny>()?.is_some() {
                    return Err(de::Error::invalid_length(4, &self));
                }
                Ok(Vec3Value(v))
            }
        }
        d.deserialize_seq(V)
    }
}

/// A number written as an integer or a float.
#[derive(Debug, Clone, Copy)]
pub struct Number(pub f64);

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Number;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Number, E> {
                Ok(Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Number, E> {
                Ok(Number(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// A colour, spectrum or texture as written in the file.
#[derive(Debug, Clone, PartialEq)]
pub enum ColorValue {
    /// A number: the same at every wavelength.
    Constant(f64),
    /// `[r, g, b]`, linear sRGB.
    Rgb([f64; 3]),
    /// `"d65"`, `"a"`, `"e"`.
    Named(String),
    /// `{ blackbody = K }` or `"blackbody:K"`.
    Blackbody(f64),
    /// `{ file = "spectra/x.csv" }`: CSV `lambda_nm,value`.
    File(String),
    /// `{ table = [[lambda_nm, value], ...] }`.
    Table(Vec<(f64, f64)>),
    /// `{ checker = [a, b], scale = s }` (textures only).
    Checker(Box<ColorValue>, Box<ColorValue>, f64),
}

/// The accepted forms, for error messages.
pub const COLOR_FORMS: &str = "a number, [r, g, b], \"d65\" | \"a\" | \"e\", \"blackbody:K\", { blackbody = K }, { file = \"path.csv\" }, { table = [[nm, v], ...] } or { checker = [a, b], scale = s }";

impl ColorValue {
    /// Convert a parsed TOML value.
    pub fn from_value(v: toml::Value) -> Result<Self, String> {
        use toml::Value as V;
        let num = |v: &V| -> Option<f64> {
            match v {
                V::Float(f) => Some(*f),
                V::Integer(i) => Some(*i as f64),
                _ => None,
            }
        };
        match v {
            V::Float(_) | V::Integer(_) => Ok(ColorValue::Constant(num(&v).unwrap_or(0.0))),
            V::Array(a) => {
                let n: Option<Vec<f64>> = a.iter().map(num).collect();
                match n {
                    Some(n) if n.len() == 3 => Ok(ColorValue::Rgb([n[0], n[1], n[2]])),
                    _ => Err(format!("a colour array must be three numbers [r, g, b]; expected {COLOR_FORMS}")),
                }
            }
            V::String(s) => {
                if let Some(k) = s.strip_prefix("blackbody:") {
                    k.trim()
                        .parse::<f64>()
                        .map(ColorValue::Blackbody)
                        .map_err(|_| format!("bad temperature in \"{s}\""))
                } else {
                    Ok(ColorValue::Named(s))
                }
            }
            V::Table(t) => {
                let keys: Vec<&str> = t.keys().map(|k| k.as_str()).collect();
                match keys.as_slice() {
                    ["blackbody"] => num(&t["blackbody"])
                        .map(ColorValue::Blackbody)
                        .ok_or_else(|| "blackbody must be a temperature in kelvin".into()),
                    ["file"] => match &t["file"] {
                        V::String(s) => Ok(ColorValue::File(s.clone())),
                        _ => Err("file must be a path string".into()),
                    },
                    ["table"] => {
                        let V::Array(rows) = &t["table"] else {
                            return Err("table must be an array of [nm, value] pairs".into());
                        };
                        rows.iter()
                            .map(|r| match r {
                                V::Array(p) if p.len() == 2 => match (num(&p[0]), num(&p[1])) {
                                    (Some(a), Some(b)) => Ok((a, b)),
                                    _ => Err("table rows must be [nm, value] numbers".to_string()),
                                },
                                _ => Err("table rows must be [nm, value] pairs".to_string()),
                            })
                            .collect::<Result<Vec<_>, _>>()
                            .map(ColorValue::Table)
                    }
                    k if k.contains(&"checker") => {
                        let scale = match t.get("scale") {
                            None => 1.0,
                            Some(s) => num(s).ok_or("checker scale must be a number")?,
                        };
                        if let Some(extra) = k.iter().find(|k| **k != "checker" && **k != "scale") {
                            return Err(format!("unknown key `{extra}` in a checker (keys: checker, scale)"));
                        }
                        let V::Array(ab) = &t["checker"] else {
                            return Err("checker must be [colour_a, colour_b]".into());
                        };
                        if ab.len() != 2 {
                            return Err("checker must be [colour_a, colour_b]".into());
                        }
                        let a = ColorValue::from_value(ab[0].clone())?;
                        let b = ColorValue::from_value(ab[1].clone())?;
                        Ok(ColorValue::Checker(Box::new(a), Box::new(b), scale))
                    }
                    _ => Err(format!("unrecognised colour table; expected {COLOR_FORMS}")),
                }
            }
            _ => Err(format!("expected {COLOR_FORMS}")),
        }
    }
}

impl<'de> Deserialize<'de> for ColorValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        ColorValue::from_value(v).map_err(de::Error::custom)
    }
}

/// An index of refraction as written: a number, a catalogue name, or a model table.
#[derive(Debug, Clone, PartialEq)]
pub enum IorValue {
    /// A constant index.
    Number(f64),
    /// A catalogue glass (`spectra/glasses.toml`).
    Name(String),
    /// A model table (`{ model = "cauchy", ... }` etc.).
    Model(BTreeMap<String, toml::Value>),
}

impl<'de> Deserialize<'de> for IorValue {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = IorValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number, a glass name such as \"N-BK7\", or a model table { model = \"cauchy\" | \"sellmeier\" | \"abbe\" | \"table\", ... }")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<IorValue, E> {
                Ok(IorValue::Number(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<IorValue, E> {
                Ok(IorValue::Number(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<IorValue, E> {
                Ok(IorValue::Name(v.to_string()))
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<IorValue, A::Error> {
                let mut t = BTreeMap::new();
                while let Some((k, v)) = m.next_entry::<String, toml::Value>()? {
                    t.insert(k, v);
                }
                Ok(IorValue::Model(t))
            }
        }
        d.deserialize_any(V)
    }
}
