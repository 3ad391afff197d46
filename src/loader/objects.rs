//! Schema → objects: each `[[object]]` table's shape, material and transform, with the
//! range checks and key-path errors of `convert` (which builds the rest of the scene).

use super::convert::{err, finite3, unit3, Ctx, Seg, R};
use super::schema::*;
use crate::accel::Aabb;
use crate::math::roots::PolySolver;
use crate::math::{fp, Transform, Vec3};
use crate::scene::Object;
use crate::shapes::{
    AaBox, FillRule, Implicit, Mesh, MeshData, Plane, Polygon, Polyhedron, Quadric, Ratioquadric, Shape, Sphere,
    SphereAlgorithm, SuperKind, Superquadric, Term, Torus, Triangle, TriangleAlgorithm,
};
use glam::DAffine3;
use std::collections::HashMap;
use std::sync::Arc;

fn transform(i: usize, steps: &[TransformStep]) -> R<Option<Arc<Transform>>> {
    if steps.is_empty() {
        return Ok(None);
    }
    let mut m = DAffine3::IDENTITY;
    for (k, s) in steps.iter().enumerate() {
        let p = |key: &'static str| kp!["object", i, "transform", k, key];
        let set = [s.translate.is_some(), s.rotate.is_some(), s.scale.is_some(), s.matrix.is_some()]
            .iter()
            .filter(|b| **b)
            .count();
        if set != 1 {
            return err(
                &kp!["object", i, "transform", k],
                "each step has exactly one of translate, rotate, scale, matrix",
            );
        }
        let step = if let Some(t) = s.translate {
            Transform::translate(finite3(t, &p("translate"))?)
        } else if let Some([x, y, z, deg]) = s.rotate {
            let axis = Vec3::new(x, y, z);
            if !(axis.is_finite() && deg.is_finite()) || axis.length() < fp::MIN_VECTOR_LENGTH {
                return err(&p("rotate"), "must be [axis_x, axis_y, axis_z, degrees] with a non-zero axis");
            }
            Transform::rotate(axis, deg)
        } else if let Some(sc) = s.scale {
            let v = match sc {
                ScaleValue::Uniform(u) => Vec3::splat(u),
                ScaleValue::Axes(a) => Vec3::from_array(a),
            };
            if !v.is_finite() || v.x * v.y * v.z == 0.0 {
                return err(&p("scale"), "scale factors must be finite and non-zero");
            }
            Transform::scale(v)
        } else if let Some(rows) = s.matrix {
            let mat = glam::DMat3::from_cols_array_2d(&[
                [rows[0][0], rows[1][0], rows[2][0]],
                [rows[0][1], rows[1][1], rows[2][1]],
                [rows[0][2], rows[1][2], rows[2][2]],
            ]);
            DAffine3::from_mat3_translation(mat, Vec3::new(rows[0][3], rows[1][3], rows[2][3]))
        } else {
            unreachable!("exactly one field is set")
        };
        m = step * m;
    }
    match Transform::from_affine(m) {
        Some(t) => Ok(Some(Arc::new(t))),
        None => err(&kp!["object", i, "transform"], "the transform is singular (not invertible)"),
    }
}

/// Every shape name.
const SHAPES: &[&str] = &[
    "sphere",
    "spheres",
    "plane",
    "triangle",
    "box",
    "polygon",
    "polyhedron",
    "mesh",
    "torus",
    "implicit",
    "cylinder",
    "cone",
    "paraboloid",
    "hyperboloid",
    "quadric",
    "superellipsoid",
    "superhyperboloid",
    "supertoroid",
    "ratioellipsoid",
    "ratiohyperboloid",
    "ratiotoroid",
];

/// Clip keys every quadric takes.
const CLIP: [&str; 4] = ["y_min", "y_max", "clip_min", "clip_max"];

fn poly_solver(a: Option<&str>, path: &[Seg]) -> R<PolySolver> {
    Ok(match a {
        None | Some("sturm") => PolySolver::Sturm,
        Some("closed_form") => PolySolver::ClosedForm,
        Some("laguerre") => PolySolver::Laguerre,
        Some(a) => return err(path, format!("unknown solver \"{a}\" (sturm, closed_form, laguerre)")),
    })
}

fn triangle_algorithm(a: Option<&str>, path: &[Seg]) -> R<TriangleAlgorithm> {
    Ok(match a {
        None | Some("watertight") => TriangleAlgorithm::Watertight,
        Some("moller_trumbore") => TriangleAlgorithm::MollerTrumbore,
        Some("badouel") => TriangleAlgorithm::Badouel,
        Some("segura_feito") => TriangleAlgorithm::SeguraFeito,
        Some(a) => {
            return err(
                path,
                format!("unknown triangle algorithm \"{a}\" (watertight, moller_trumbore, badouel, segura_feito)"),
            )
        }
    })
}

/// The keys each shape accepts besides `shape`, `name`, `material` and `transform`.
fn shape_keys(shape: &str) -> Option<&'static [&'static str]> {
    Some(match shape {
        "sphere" => &["center", "radius", "algorithm"],
        "spheres" => &["file", "algorithm"],
        "plane" => &["normal", "point", "offset"],
        "triangle" => &["vertices", "algorithm"],
        "box" => &["min", "max"],
        "polygon" => &["vertices", "rule"],
        "polyhedron" => &["planes"],
        "mesh" => &["file", "positions", "faces", "algorithm", "smooth"],
        "torus" => &["major_radius", "minor_radius", "solver"],
        "implicit" => &["terms", "min", "max", "solver"],
        "cylinder" => &["radius", CLIP[0], CLIP[1], CLIP[2], CLIP[3]],
        "cone" => &["half_angle", "slope", CLIP[0], CLIP[1], CLIP[2], CLIP[3]],
        "paraboloid" => &["focal_length", CLIP[0], CLIP[1], CLIP[2], CLIP[3]],
        "hyperboloid" => &["sheets", "a", "c", CLIP[0], CLIP[1], CLIP[2], CLIP[3]],
        "quadric" => &["coefficients", CLIP[0], CLIP[1], CLIP[2], CLIP[3]],
        "superellipsoid" | "ratioellipsoid" => &["radii", "e1", "e2"],
        "superhyperboloid" | "ratiohyperboloid" => &["radii", "e1", "e2", "half_height"],
        "supertoroid" | "ratiotoroid" => &["radii", "e1", "e2", "ring"],
        _ => return None,
    })
}

/// The shape keys that are set on an object.
fn set_keys(o: &ObjectSection) -> Vec<&'static str> {
    let mut k = Vec::new();
    macro_rules! chk {
        ($($f:ident),*) => { $( if o.$f.is_some() { k.push(stringify!($f)); } )* };
    }
    chk!(
        center,
        radius,
        algorithm,
        normal,
        point,
        offset,
        vertices,
        planes,
        min,
        max,
        rule,
        file,
        positions,
        faces,
        smooth,
        major_radius,
        minor_radius,
        solver,
        terms,
        half_angle,
        slope,
        focal_length,
        sheets,
        a,
        c,
        coefficients,
        y_min,
        y_max,
        clip_min,
        clip_max,
        radii,
        e1,
        e2,
        half_height,
        ring
    );
    k
}

/// Object `i`'s shape name is known and it sets only that shape's keys.
fn check_keys(i: usize, o: &ObjectSection) -> R<()> {
    let p = |k: &'static str| kp!["object", i, k];
    let Some(allowed) = shape_keys(&o.shape) else {
        return err(&p("shape"), format!("unknown shape \"{}\" (shapes: {})", o.shape, SHAPES.join(", ")));
    };
    for k in set_keys(o) {
        if !allowed.contains(&k) {
            return err(
                &p(k),
                format!("`{k}` does not apply to shape \"{}\" (its keys: {})", o.shape, allowed.join(", ")),
            );
        }
    }
    Ok(())
}

/// Object `i`'s material index (0, the default matte one, when it names none).
fn material_id(i: usize, o: &ObjectSection, materials: &HashMap<String, u32>) -> R<u32> {
    Ok(match &o.material {
        None => 0,
        Some(m) => match materials.get(m) {
            Some(&id) => id,
            None => {
                let mut names: Vec<&String> = materials.keys().filter(|k| !k.starts_with('\0')).collect();
                names.sort();
                let list = names.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ");
                return err(&kp!["object", i, "material"], format!("no material named \"{m}\" (defined: {list})"));
            }
        },
    })
}

/// `shape = "spheres"`: one object per sphere of the list file, each with the table's
/// material and transform, in the file's order (`loader::spheres`).
pub(super) fn sphere_list(i: usize, o: &ObjectSection, materials: &HashMap<String, u32>, ctx: &Ctx) -> R<Vec<Object>> {
    check_keys(i, o)?;
    let p = |k: &'static str| kp!["object", i, k];
    let Some(f) = &o.file else {
        return err(&kp!["object", i], "shape \"spheres\" needs `file` (one sphere per line: `x y z r`)");
    };
    let algorithm = sphere_algorithm(o.algorithm.as_deref(), &p("algorithm"))?;
    let material = material_id(i, o, materials)?;
    let transform = transform(i, &o.transform)?;
    let list = match super::spheres::load_spheres(&ctx.base_dir.join(f)) {
        Ok(l) => l,
        Err(e) => return err(&p("file"), e),
    };
    Ok(list
        .into_iter()
        .map(|s| Object {
            shape: Shape::Sphere(Sphere { center: s.center, radius: s.radius, algorithm }),
            material,
            transform: transform.clone(),
        })
        .collect())
}

fn sphere_algorithm(a: Option<&str>, path: &[Seg]) -> R<SphereAlgorithm> {
    Ok(match a {
        None | Some("geometric") => SphereAlgorithm::Geometric,
        Some("algebraic") => SphereAlgorithm::Algebraic,
        Some(a) => return err(path, format!("unknown sphere algorithm \"{a}\" (geometric, algebraic)")),
    })
}

pub(super) fn object(i: usize, o: &ObjectSection, materials: &HashMap<String, u32>, ctx: &Ctx) -> R<(Object, String)> {
    let p = |k: &'static str| kp!["object", i, k];
    check_keys(i, o)?;
    let need = |v: Option<Vec3Value>, k: &'static str| -> R<Vec3> {
        match v {
            None => err(&kp!["object", i], format!("shape \"{}\" needs `{k}`", o.shape)),
            Some(v) => finite3(v, &p(k)),
        }
    };
    let shape = match o.shape.as_str() {
        "sphere" => {
            let center = match o.center {
                None => Vec3::ZERO,
                Some(c) => finite3(c, &p("center"))?,
            };
            let radius = o.radius.unwrap_or(1.0);
            if !(radius.is_finite() && radius > 0.0) {
                return err(&p("radius"), format!("radius must be > 0 (got {})", crate::math::fp::show(radius)));
            }
            let algorithm = sphere_algorithm(o.algorithm.as_deref(), &p("algorithm"))?;
            Shape::Sphere(Sphere { center, radius, algorithm })
        }
        "plane" => {
            let normal = match o.normal {
                None => Vec3::Y,
                Some(n) => unit3(n, &p("normal"))?,
            };
            match (o.point, o.offset) {
                (Some(_), Some(_)) => return err(&p("offset"), "give `point` or `offset`, not both"),
                (Some(pt), None) => Shape::Plane(Plane::new(normal, finite3(pt, &p("point"))?)),
                (None, off) => {
                    let off = off.unwrap_or(0.0);
                    if !off.is_finite() {
                        return err(&p("offset"), "must be finite");
                    }
                    Shape::Plane(Plane { normal, offset: off })
                }
            }
        }
        "triangle" => {
            let Some(v) = &o.vertices else { return err(&kp!["object", i], "shape \"triangle\" needs `vertices`") };
            if v.len() != 3 {
                return err(&p("vertices"), format!("a triangle has exactly 3 vertices (got {})", v.len()));
            }
            let t = Triangle::new(
                finite3(v[0], &p("vertices"))?,
                finite3(v[1], &p("vertices"))?,
                finite3(v[2], &p("vertices"))?,
            );
            if t.is_degenerate() {
                return err(&p("vertices"), "the triangle is degenerate (zero area)");
            }
            Shape::Triangle(t)
        }
        "box" => {
            let min = need(o.min, "min")?;
            let max = need(o.max, "max")?;
            if !(min.cmplt(max).all()) {
                return err(&p("max"), "max must exceed min on every axis");
            }
            Shape::Box(AaBox { min, max })
        }
        "polyhedron" => {
            let Some(rows) = &o.planes else {
                return err(&[Seg::from("object"), Seg::from(i)], "shape \"polyhedron\" needs `planes`");
            };
            match Polyhedron::new(rows) {
                Ok(s) => Shape::Polyhedron(Box::new(s)),
                Err(e) => return err(&p("planes"), e),
            }
        }
        "polygon" => {
            let Some(v) = &o.vertices else {
                return err(&[Seg::from("object"), Seg::from(i)], "shape \"polygon\" needs `vertices`");
            };
            let pts = v.iter().map(|x| finite3(*x, &p("vertices"))).collect::<R<Vec<_>>>()?;
            let rule = match o.rule.as_deref() {
                None | Some("even_odd") => FillRule::EvenOdd,
                Some("nonzero") => FillRule::NonZero,
                Some(r) => return err(&p("rule"), format!("unknown fill rule \"{r}\" (even_odd, nonzero)")),
            };
            match Polygon::new(&pts, rule) {
                Ok(poly) => Shape::Polygon(poly),
                Err(e) => return err(&p("vertices"), e),
            }
        }
        "mesh" => {
            let data = match (&o.file, &o.positions, &o.faces) {
                (Some(f), None, None) => ctx.mesh_file(f, &p("file"))?,
                (None, Some(pos), Some(faces)) => {
                    let pts = pos.iter().map(|x| finite3(*x, &p("positions"))).collect::<R<Vec<_>>>()?;
                    let mut tris = Vec::new();
                    for (k, f) in faces.iter().enumerate() {
                        if f.len() < 3 {
                            return err(&kp!["object", i, "faces", k], "a face needs at least 3 vertex indices");
                        }
                        // Fan triangulation of a convex face, counter-clockwise order kept.
                        for j in 1..f.len() - 1 {
                            tris.push([f[0], f[j], f[j + 1]]);
                        }
                    }
                    match MeshData::new(pts, None, None, tris) {
                        Ok(d) => std::sync::Arc::new(d),
                        Err(e) => return err(&p("faces"), e),
                    }
                }
                (None, None, None) => {
                    return err(
                        &[Seg::from("object"), Seg::from(i)],
                        "shape \"mesh\" needs `file`, or `positions` and `faces`",
                    )
                }
                _ => return err(&p("file"), "give `file`, or `positions` with `faces`, not both"),
            };
            let mut m = Mesh::new(data, triangle_algorithm(o.algorithm.as_deref(), &p("algorithm"))?);
            m.smooth = o.smooth.unwrap_or(true);
            Shape::Mesh(m)
        }
        "torus" => {
            let major = o.major_radius.unwrap_or(1.0);
            let minor = o.minor_radius.unwrap_or(0.25);
            if !(major.is_finite() && major > 0.0) {
                return err(&p("major_radius"), format!("must be > 0 (got {})", crate::math::fp::show(major)));
            }
            if !(minor.is_finite() && minor > 0.0) {
                return err(&p("minor_radius"), format!("must be > 0 (got {})", crate::math::fp::show(minor)));
            }
            Shape::Torus(Torus::new(major, minor).with_solver(poly_solver(o.solver.as_deref(), &p("solver"))?))
        }
        "implicit" => {
            let Some(t) = &o.terms else {
                return err(&[Seg::from("object"), Seg::from(i)], "shape \"implicit\" needs `terms`");
            };
            let mut terms = Vec::new();
            for (k, [c, a, b, d]) in t.iter().enumerate() {
                let ok = |e: f64| e >= 0.0 && e.fract() == 0.0 && e <= 255.0;
                if !(ok(*a) && ok(*b) && ok(*d)) {
                    return err(&kp!["object", i, "terms", k], "exponents must be whole numbers >= 0");
                }
                terms.push(Term::new(*c, *a as u8, *b as u8, *d as u8));
            }
            let min = need(o.min, "min")?;
            let max = need(o.max, "max")?;
            match Implicit::new(&terms, Aabb::new(min, max), poly_solver(o.solver.as_deref(), &p("solver"))?) {
                Ok(s) => Shape::Implicit(s),
                Err(e) => return err(&p("terms"), e.to_string()),
            }
        }
        "cylinder" | "cone" | "paraboloid" | "hyperboloid" | "quadric" => quadric(i, o)?,
        "superellipsoid" | "superhyperboloid" | "supertoroid" | "ratioellipsoid" | "ratiohyperboloid"
        | "ratiotoroid" => superquadric(i, o)?,
        // `check_keys` knows every shape, and `scene` sends "spheres" to `sphere_list`, so
        // this is never reached; an error line rather than a panic if a new shape is only
        // half added.
        other => return err(&p("shape"), format!("shape \"{other}\" is not built as one object")),
    };
    let material = material_id(i, o, materials)?;
    let transform = transform(i, &o.transform)?;
    Ok((Object { shape, material, transform }, o.name.clone().unwrap_or_default()))
}

/// A positive finite number, or the default when absent.
fn positive(v: Option<f64>, default: f64, path: &[Seg]) -> R<f64> {
    let x = v.unwrap_or(default);
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        err(path, format!("must be a finite number > 0 (got {})", crate::math::fp::show(x)))
    }
}

/// Cylinder, cone, paraboloid, hyperboloid and general quadric, with their clip keys.
fn quadric(i: usize, o: &ObjectSection) -> R<Shape> {
    let p = |k: &'static str| kp!["object", i, k];
    let q = match o.shape.as_str() {
        "cylinder" => Quadric::cylinder(positive(o.radius, 1.0, &p("radius"))?),
        "cone" => match (o.half_angle, o.slope) {
            (Some(_), Some(_)) => return err(&p("slope"), "give `half_angle` or `slope`, not both"),
            (None, Some(k)) => Quadric::cone(positive(Some(k), 1.0, &p("slope"))?),
            (h, None) => {
                let h = h.unwrap_or(45.0);
                if !(h > 0.0 && h < 90.0) {
                    return err(
                        &p("half_angle"),
                        format!("must be in (0, 90) degrees (got {})", crate::math::fp::show(h)),
                    );
                }
                Quadric::cone_half_angle(h.to_radians())
            }
        },
        "paraboloid" => {
            let f = o.focal_length.unwrap_or(0.25);
            if !(f.is_finite() && f != 0.0) {
                return err(
                    &p("focal_length"),
                    format!("must be finite and non-zero (got {})", crate::math::fp::show(f)),
                );
            }
            Quadric::paraboloid(f)
        }
        "hyperboloid" => {
            let a = positive(o.a, 1.0, &p("a"))?;
            let c = positive(o.c, 1.0, &p("c"))?;
            match o.sheets.unwrap_or(1) {
                1 => Quadric::hyperboloid_one_sheet(a, c),
                2 => Quadric::hyperboloid_two_sheets(a, c),
                n => return err(&p("sheets"), format!("must be 1 or 2 (got {n})")),
            }
        }
        _ => {
            let Some(c) = o.coefficients else {
                return err(&kp!["object", i], "shape \"quadric\" needs `coefficients` (ten numbers A..J)");
            };
            if c.iter().any(|x| !x.is_finite()) {
                return err(&p("coefficients"), "coefficients must be finite");
            }
            if c[..6].iter().all(|&x| x == 0.0) {
                return err(&p("coefficients"), "A..F are all zero: that is a plane (use shape \"plane\")");
            }
            Quadric::general(c)
        }
    };
    let (y0, y1) = (o.y_min.unwrap_or(f64::NEG_INFINITY), o.y_max.unwrap_or(f64::INFINITY));
    if y0.is_nan() || y1.is_nan() || y0 >= y1 {
        return err(
            &p("y_max"),
            format!("y_max must exceed y_min (got {} and {})", crate::math::fp::show(y0), crate::math::fp::show(y1)),
        );
    }
    let mut q = q.clip_y(y0, y1);
    if o.clip_min.is_some() || o.clip_max.is_some() {
        let lo = o.clip_min.map_or(Vec3::NEG_INFINITY, |v| Vec3::from_array(v.0));
        let hi = o.clip_max.map_or(Vec3::INFINITY, |v| Vec3::from_array(v.0));
        if lo.is_nan() || hi.is_nan() || !lo.cmplt(hi).all() {
            return err(&p("clip_max"), "clip_max must exceed clip_min on every axis");
        }
        q = q.clip_box(Aabb::new(lo, hi));
    }
    Ok(Shape::Quadric(Box::new(q)))
}

/// Super- and ratio-ellipsoid, -hyperboloid and -toroid.
fn superquadric(i: usize, o: &ObjectSection) -> R<Shape> {
    let p = |k: &'static str| kp!["object", i, k];
    let radii = match o.radii {
        None => Vec3::ONE,
        Some(r) => {
            let r = finite3(r, &p("radii"))?;
            if r.min_element() <= 0.0 {
                return err(&p("radii"), "radii must all be > 0");
            }
            r
        }
    };
    use fp::{SUPERQUADRIC_EXPONENT_MAX, SUPERQUADRIC_EXPONENT_MIN};
    let exponent = |v: Option<f64>, k: &'static str| -> R<f64> {
        let e = v.unwrap_or(1.0);
        if (SUPERQUADRIC_EXPONENT_MIN..=SUPERQUADRIC_EXPONENT_MAX).contains(&e) {
            Ok(e)
        } else {
            err(
                &p(k),
                format!(
                    "must be in [{SUPERQUADRIC_EXPONENT_MIN}, {SUPERQUADRIC_EXPONENT_MAX}] (got {})",
                    crate::math::fp::show(e)
                ),
            )
        }
    };
    let (e1, e2) = (exponent(o.e1, "e1")?, exponent(o.e2, "e2")?);
    let name = o.shape.as_str();
    let kind = if name.ends_with("ellipsoid") {
        SuperKind::Ellipsoid
    } else if name.ends_with("hyperboloid") {
        SuperKind::Hyperboloid { half_height: positive(o.half_height, 1.0, &p("half_height"))? }
    } else {
        SuperKind::Toroid { ring: positive(o.ring, 2.0, &p("ring"))? }
    };
    Ok(if name.starts_with("ratio") {
        Shape::Ratioquadric(Ratioquadric::new(kind, radii, e1, e2))
    } else {
        Shape::Superquadric(Superquadric::new(kind, radii, e1, e2))
    })
}
