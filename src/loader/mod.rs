//! Reading scenes: TOML → schema (serde) → `Scene`. Only this module (and the CLI) knows
//! serde and toml. Every error is one line `file:line:column: key.path: message`.

/// A key path from keys and indices: `kp!["object", 2, "radius"]`.
macro_rules! kp {
    ($($x:expr),* $(,)?) => { [$(Seg::from($x)),*] };
}

mod camera;
pub mod convert;
pub mod glasses;
mod obj;
mod objects;
pub mod schema;
mod spheres;

use crate::error::{Error, Result};
use crate::optics::ior::Ior;
use crate::scene::Scene;
use convert::{path_string, Ctx, KeyError, Seg};
use schema::{IorValue, SceneFile};
use std::path::Path;

/// Line and column (1-based, columns in characters) of byte `offset` in `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

/// The byte span of the value at `path` in the document, or of its nearest ancestor
/// that exists.
fn span_of(text: &str, path: &[Seg]) -> Option<std::ops::Range<usize>> {
    let doc = toml_edit::Document::parse(text).ok()?;
    let mut item = doc.as_item();
    let mut best = None;
    for seg in path {
        let next = match seg {
            Seg::Key(k) => item.get(k.as_str()),
            Seg::Index(i) => item.get(*i),
        };
        match next {
            Some(n) => {
                item = n;
                if let Some(s) = n.span() {
                    best = Some(s);
                } else if let Some(t) = n.as_table() {
                    best = t.span().or(best);
                }
            }
            None => break,
        }
    }
    best
}

fn locate(file: &str, text: &str, span: Option<std::ops::Range<usize>>) -> String {
    match span {
        Some(s) => {
            let (l, c) = line_col(text, s.start);
            format!("{file}:{l}:{c}")
        }
        None => file.to_string(),
    }
}

/// Resolve an `ior` value: numbers and model tables here, names through the catalogue.
pub fn resolve_ior(v: &IorValue) -> std::result::Result<Ior, String> {
    match v {
        IorValue::Number(n) => {
            if n.is_finite() && *n >= 1.0 {
                Ok(Ior::Constant(*n))
            } else {
                Err(format!("an index of refraction must be >= 1 (got {})", crate::math::fp::show(*n)))
            }
        }
        IorValue::Name(name) => match glasses::builtin().get(name) {
            Some(g) => Ok(g.ior.clone()),
            None => {
                let names: Vec<&str> = glasses::builtin().entries().iter().map(|e| e.name.as_str()).collect();
                Err(format!("unknown glass \"{name}\" (catalogue: {})", names.join(", ")))
            }
        },
        IorValue::Model(m) => glasses::model_from_toml(toml::Value::Table(m.clone().into_iter().collect())),
    }
}

/// Parse a scene from text; `file` names it in errors, relative paths resolve against
/// `base_dir`.
pub fn load_str(text: &str, file: &str, base_dir: &Path) -> Result<Scene> {
    let de = toml::Deserializer::parse(text)
        .map_err(|e| Error::Scene(format!("{}: {}", locate(file, text, e.span()), first_line(e.message()))))?;
    let parsed: std::result::Result<SceneFile, _> = serde_path_to_error::deserialize(de);
    let f = match parsed {
        Ok(f) => f,
        Err(e) => {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let span = inner.span();
            let at = if path.is_empty() || path == "." { String::new() } else { format!(" {path}:") };
            return Err(Error::Scene(format!("{}:{at} {}", locate(file, text, span), first_line(inner.message()))));
        }
    };
    let ctx = Ctx { base_dir, meshes: Default::default() };
    convert::scene(&f, &ctx, &resolve_ior).map_err(|KeyError { path, msg }| {
        Error::Scene(format!("{}: {}: {}", locate(file, text, span_of(text, &path)), path_string(&path), msg))
    })
}

fn first_line(s: &str) -> String {
    s.lines().next().unwrap_or("").trim().to_string()
}

/// Load a scene file.
pub fn load(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::Read { path: path.to_path_buf(), source: e })?;
    let base = path.parent().unwrap_or(Path::new("."));
    load_str(&text, &path.display().to_string(), base)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n";

    fn load_err(extra: &str) -> String {
        match load_str(&format!("{MINIMAL}{extra}"), "t.toml", Path::new(".")) {
            Ok(_) => panic!("expected an error for {extra}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn minimal_scene_loads_with_defaults() {
        let s = load_str(MINIMAL, "t.toml", Path::new(".")).unwrap();
        assert_eq!((s.settings.width, s.settings.height, s.settings.wavelengths), (640, 480, 8));
        assert!(s.objects.is_empty());
    }

    #[test]
    fn errors_name_file_line_column_and_key() {
        let e = load_err("[[object]]\nshape = \"sphere\"\nradius = -1\n");
        assert_eq!(e, "t.toml:6:10: object[0].radius: radius must be > 0 (got -1)");
        let e = load_err("[render]\nwidth = 0\n");
        assert_eq!(e, "t.toml:5:9: render.width: must be at least 1");
        let e = load_err("[render]\nwidht = 3\n");
        assert!(e.starts_with("t.toml:5:1:") && e.contains("unknown field `widht`"), "{e}");
        let e = load_err("[render]\nwidth = \"big\"\n");
        assert!(e.starts_with("t.toml:5:9: render.width:"), "{e}");
        let e = load_str("[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\nup = [0, 0, 0]\n", "t.toml", Path::new("."))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "t.toml:4:6: camera.up: must be a non-zero vector");
        let e = load_err("[[object]]\nshape = \"plane\"\nradius = 2\n");
        assert!(e.starts_with("t.toml:6:10: object[0].radius: `radius` does not apply"), "{e}");
        let e = load_str("[camera\n", "t.toml", Path::new(".")).unwrap_err().to_string();
        assert!(e.starts_with("t.toml:1:"), "{e}");
        let e = load_err("[materials.m]\ndiffuse = [1, 2]\n");
        assert!(e.starts_with("t.toml:5:11: materials.m.diffuse:"), "{e}");
        // Four planes around the z axis: open along it.
        let e = load_err(
            "[[object]]\nshape = \"polyhedron\"\nplanes = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 2, 0, 1], [0, -1, 0, 1]]\n",
        );
        assert_eq!(
            e,
            "t.toml:6:10: object[0].planes: the planes do not enclose a bounded solid (open towards [0, 0, 1])"
        );
        let e = load_err("[[object]]\nshape = \"polyhedron\"\n");
        assert_eq!(e, "t.toml:4:1: object[0]: shape \"polyhedron\" needs `planes`");
    }

    #[test]
    fn a_sphere_list_is_the_objects_of_its_lines() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("s.txt"), "# two\n0.5 1 -2 0.25\n\n3 0 0.1 2 # big\n").unwrap();
        let head = "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[materials.m]\ndiffuse = 0.5\n\
                    [[object]]\nshape = \"plane\"\n";
        // Not a similarity (an ellipsoid), so the spheres keep their transform (`absorb`).
        let tf = "transform = [{ scale = [1, 2, 1] }, { rotate = [0, 1, 0, 30] }, { translate = [1, 0, 0] }]\n";
        let list = format!(
            "{head}[[object]]\nname = \"flake\"\nshape = \"spheres\"\nfile = \"s.txt\"\nmaterial = \"m\"\n{tf}"
        );
        let tables = format!(
            "{head}[[object]]\nname = \"flake\"\nshape = \"sphere\"\ncenter = [0.5, 1, -2]\nradius = 0.25\nmaterial = \"m\"\n{tf}\
             [[object]]\nname = \"flake\"\nshape = \"sphere\"\ncenter = [3, 0, 0.1]\nradius = 2\nmaterial = \"m\"\n{tf}"
        );
        let a = load_str(&list, "t.toml", dir.path()).unwrap();
        let b = load_str(&tables, "t.toml", dir.path()).unwrap();
        assert_eq!(a.objects.len(), 3);
        assert_eq!(format!("{:?}", a.objects), format!("{:?}", b.objects));
        assert_eq!(a.object_names, ["", "flake", "flake"]);
        assert_eq!(a.object_names, b.object_names);
        // The list's spheres share one transform (the tables' each own one), and the
        // geometry report counts it once.
        let tf_of = |s: &Scene, i: usize| s.objects[i].transform.clone().unwrap();
        assert!(std::sync::Arc::ptr_eq(&tf_of(&a, 1), &tf_of(&a, 2)));
        assert!(!std::sync::Arc::ptr_eq(&tf_of(&b, 1), &tf_of(&b, 2)));
        let one = std::mem::size_of::<crate::math::Transform>();
        assert_eq!(a.geometry_report().geometry_bytes + one, b.geometry_report().geometry_bytes);
        // Errors: the key in the scene, then the list's own file, line and column.
        std::fs::write(dir.path().join("bad.txt"), "0 0 0 1\n0 0 0 -1\n").unwrap();
        let e = load_str(&list.replace("s.txt", "bad.txt"), "t.toml", dir.path()).unwrap_err().to_string();
        let bad = dir.path().join("bad.txt").display().to_string();
        assert_eq!(e, format!("t.toml:11:8: object[1].file: {bad}:2:7: radius must be > 0 (got -1)"));
        let e = load_str(&list.replace("s.txt", "none.txt"), "t.toml", dir.path()).unwrap_err().to_string();
        assert!(e.starts_with("t.toml:11:8: object[1].file: ") && e.contains("none.txt"), "{e}");
        let e = load_err("[[object]]\nshape = \"spheres\"\n");
        assert_eq!(e, "t.toml:4:1: object[0]: shape \"spheres\" needs `file` (one sphere per line: `x y z r`)");
        let e = load_err("[[object]]\nshape = \"spheres\"\nfile = \"s.txt\"\nradius = 2\n");
        assert!(e.starts_with("t.toml:7:10: object[0].radius: `radius` does not apply"), "{e}");
    }

    #[test]
    fn line_col_counts_characters() {
        assert_eq!(line_col("ab\ncdé f", 8), (2, 5));
    }
}
