//! Transforms absorbed into the shapes they place: a shape whose family is closed under
//! its object's transform is rewritten in world space at load, and its object keeps no
//! transform, so its rays are not taken to object space, its hits not brought back, and
//! no enclosing sphere is tested first ("model only what a scene needs": instancing by
//! ray transformation stays for the shapes that need it).
//!
//! For p = A·q + b (object point q, world point p):
//! - a half-space n·q ≤ d becomes (A⁻ᵀn)·p ≤ d + (A⁻ᵀn)·b, for any invertible A: so a
//!   polyhedron's planes and an infinite plane map exactly (up to rounding);
//! - a polygon's vertices map to world space (A·v + b), for any invertible A: a planar
//!   polygon stays planar, and the map keeps which points are inside (a mirror reverses
//!   the vertices' order, so that the normal keeps its side);
//! - a box under a diagonal A stays an axis-aligned box, with corners A·min + b and
//!   A·max + b. Under any other map it keeps its transform: as the polyhedron of its six
//!   faces it would absorb it, but its slab test on the object-space ray, culled first by
//!   its enclosing sphere in a scene of a few objects, costs less (callgrind, the peers'
//!   Scene A in RGB at 160×120: 263.1 M instructions against 284.3 M as a polyhedron;
//!   the glass scene 578.2 M against 573.8 M);
//! - a sphere stays a sphere when A is a similarity (orthogonal columns of one length s,
//!   `fp::SIMILARITY_REL`): centre A·c + b, radius s·r.
//!
//! Texture coordinates are object-space quantities (a face's frame, a sphere's angles),
//! so an object whose material is textured is absorbed only when its uv cannot change:
//! a box under a diagonal map with positive entries, a sphere under a translation and a
//! positive uniform scale. Every other shape (meshes, which share one BVH among their
//! instances, the torus, quadrics, superquadrics, ratioquadrics, implicit surfaces and
//! triangles) keeps its transform.

use super::{Object, Scene};
use crate::math::fp::SIMILARITY_REL;
use crate::math::{Transform, Vec3};
use crate::shapes::{AaBox, Plane, Polygon, Polyhedron, Shape, Sphere};

/// The world row of the object-space half-space `[n, d]` under `m` (not normalised).
fn map_row(m: &Transform, r: [f64; 4]) -> [f64; 4] {
    let n = m.normal * Vec3::new(r[0], r[1], r[2]);
    let d = r[3] + n.dot(m.to_world.translation);
    [n.x, n.y, n.z, d]
}

/// The scale s when the linear part of `m` is a similarity (s times an orthogonal
/// matrix), to `SIMILARITY_REL`.
fn similarity_scale(m: &Transform) -> Option<f64> {
    let a = m.to_world.matrix3;
    let c = [a.x_axis, a.y_axis, a.z_axis];
    let s2 = (c[0].length_squared() + c[1].length_squared() + c[2].length_squared()) / 3.0;
    let tol = SIMILARITY_REL * s2;
    let lengths_agree = c.iter().all(|v| (v.length_squared() - s2).abs() <= tol);
    let orthogonal = (c[0].dot(c[1])).abs() <= tol && (c[1].dot(c[2])).abs() <= tol && (c[0].dot(c[2])).abs() <= tol;
    (lengths_agree && orthogonal && s2 > 0.0 && s2.is_finite()).then(|| s2.sqrt())
}

/// Whether the linear part of `m` is diagonal (every off-diagonal entry exactly zero).
fn is_diagonal(m: &Transform) -> bool {
    let a = m.to_world.matrix3;
    a.x_axis.y == 0.0
        && a.x_axis.z == 0.0
        && a.y_axis.x == 0.0
        && a.y_axis.z == 0.0
        && a.z_axis.x == 0.0
        && a.z_axis.y == 0.0
}

/// The world-space shape of `o`, when its shape absorbs its transform (`textured`: its
/// material reads uv); `None` keeps the object as it is.
pub fn absorbed(o: &Object, textured: bool) -> Option<Shape> {
    let m = o.transform.as_deref()?;
    match &o.shape {
        Shape::Polyhedron(p) if !textured => {
            let rows: Vec<[f64; 4]> =
                p.planes().iter().map(|h| map_row(m, [h.normal.x, h.normal.y, h.normal.z, h.offset])).collect();
            Polyhedron::new(&rows).ok().map(|p| Shape::Polyhedron(Box::new(p)))
        }
        Shape::Plane(p) if !textured => {
            let r = map_row(m, [p.normal.x, p.normal.y, p.normal.z, p.offset]);
            let n = Vec3::new(r[0], r[1], r[2]);
            let len = n.length();
            (len > 0.0 && len.is_finite()).then(|| Shape::Plane(Plane { normal: n / len, offset: r[3] / len }))
        }
        Shape::Box(b) if is_diagonal(m) => {
            let a = m.to_world.matrix3;
            let diag = Vec3::new(a.x_axis.x, a.y_axis.y, a.z_axis.z);
            if textured && diag.min_element() <= 0.0 {
                return None;
            }
            let (p, q) = (m.point_to_world(b.min), m.point_to_world(b.max));
            Some(Shape::Box(AaBox { min: p.min(q), max: p.max(q) }))
        }
        Shape::Polygon(p) if !textured => {
            let mut verts: Vec<Vec3> = p.vertices().iter().map(|&v| m.point_to_world(v)).collect();
            // The winding orients the normal (Newell's area vector, which A maps to
            // det(A)·A⁻ᵀ times itself): a mirror reverses it, so the vertices are reversed
            // to keep the side (A⁻ᵀ)n gives. Neither fill rule depends on the direction.
            if m.to_world.matrix3.determinant() < 0.0 {
                verts.reverse();
            }
            Polygon::new(&verts, p.rule).ok().map(Shape::Polygon)
        }
        Shape::Sphere(s) => {
            let k = similarity_scale(m)?;
            if textured {
                let a = m.to_world.matrix3;
                let uniform =
                    is_diagonal(m) && a.x_axis.x > 0.0 && a.x_axis.x == a.y_axis.y && a.y_axis.y == a.z_axis.z;
                if !uniform {
                    return None;
                }
            }
            Some(Shape::Sphere(Sphere { center: m.point_to_world(s.center), radius: k * s.radius, ..*s }))
        }
        _ => None,
    }
}

impl Scene {
    /// Absorb every transform a shape can take into its own parameters (`absorbed`);
    /// records the objects in `Scene::absorbed`. Call before `build_accel`.
    pub fn absorb_transforms(&mut self) {
        for (i, o) in self.objects.iter_mut().enumerate() {
            let textured = self.materials[o.material as usize].diffuse.is_textured();
            if let Some(shape) = absorbed(o, textured) {
                o.shape = shape;
                o.transform = None;
                self.absorbed.push(i as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Ray;
    use crate::sampling::Rng;
    use std::sync::Arc;

    fn object(shape: Shape, m: glam::DAffine3) -> Object {
        Object { shape, material: 0, transform: Some(Arc::new(Transform::from_affine(m).unwrap())) }
    }

    /// The transformed object's nearest hit by ray transformation (the path it leaves).
    fn by_ray_transform(o: &Object, ray: &Ray) -> Option<(f64, Vec3)> {
        let m = o.transform.as_deref().unwrap();
        let local = m.ray_to_object(ray);
        let h = o.shape.intersect(&local, f64::INFINITY)?;
        let s = o.shape.surface_with(&local, &h, false);
        Some((h.t, m.normal_to_world(s.n)))
    }

    fn in_world(shape: &Shape, ray: &Ray) -> Option<(f64, Vec3)> {
        let h = shape.intersect(ray, f64::INFINITY)?;
        Some((h.t, shape.surface_with(ray, &h, false).n))
    }

    /// Rays from around the object, and from its inside, agree in hit distance and normal
    /// with the transformed object's (to a few ulps: 1e-12 of the distance, or of one
    /// scene unit below it), and miss where it misses.
    fn agrees(o: &Object, shape: &Shape, inside: Vec3) {
        let mut rng = Rng::for_pixel(7, 0);
        let mut hits = 0;
        for k in 0..4000 {
            let dir = loop {
                let v = Vec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, rng.next_f64() - 0.5);
                if v.length() > 0.1 {
                    break v.normalize();
                }
            };
            let origin =
                if k % 2 == 0 { inside } else { inside - 6.0 * dir + Vec3::new(0.3, -0.2, 0.1) * rng.next_f64() };
            let ray = Ray::new(origin, dir);
            let (a, b) = (by_ray_transform(o, &ray), in_world(shape, &ray));
            match (a, b) {
                (None, None) => {}
                (Some((ta, na)), Some((tb, nb))) => {
                    hits += 1;
                    assert!((ta - tb).abs() < 1e-12 * ta.max(1.0), "t {ta} against {tb} for {ray:?}");
                    assert!((na - nb).length() < 1e-12, "n {na} against {nb}");
                }
                _ => {
                    // Only a ray grazing an edge may differ: both answers within rounding.
                    let t = a.or(b).unwrap().0;
                    let p = ray.at(t);
                    panic!("hit against miss at {p:?} (t {t}) for {ray:?}: {a:?} / {b:?}");
                }
            }
        }
        assert!(hits > 2000, "{hits} hits");
    }

    #[test]
    fn turned_polyhedra_and_planes_become_world_shapes_with_the_same_hits() {
        let prism = Polyhedron::new(&[
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.5, -0.866025404, 0.519615242],
            [0.0, 0.5, 0.866025404, 0.519615242],
            [1.0, 0.0, 0.0, 0.9],
            [-1.0, 0.0, 0.0, 0.9],
        ])
        .unwrap();
        let m = Transform::translate(Vec3::new(0.0, 1.0, 2.0))
            * Transform::rotate(Vec3::Y, -8.0)
            * Transform::scale(Vec3::new(1.0, 2.0, 0.5));
        // Also mirrored: the half-spaces, and so the outward normals, map either way.
        for m in [m, m * Transform::scale(Vec3::new(1.0, 1.0, -1.0))] {
            let o = object(Shape::Polyhedron(Box::new(prism.clone())), m);
            let s = absorbed(&o, false).expect("a polyhedron absorbs any affine map");
            assert!(matches!(s, Shape::Polyhedron(_)));
            agrees(&o, &s, Vec3::new(0.0, 1.3, 2.0));
            assert!(absorbed(&o, true).is_none(), "a textured face's uv frame is object space");
        }

        // The glass scene's box as six planes, turned 35° about y: the world box of its
        // vertices is the turned footprint's (widened by the load tolerance, a few 1e-9).
        let cube = Polyhedron::new(&[
            [1.0, 0.0, 0.0, 0.6],
            [-1.0, 0.0, 0.0, 0.6],
            [0.0, 1.0, 0.0, 1.3],
            [0.0, -1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.6],
            [0.0, 0.0, -1.0, 0.6],
        ])
        .unwrap();
        let m = Transform::translate(Vec3::new(2.3, 0.0, -0.3)) * Transform::rotate(Vec3::Y, -35.0);
        let o = object(Shape::Polyhedron(Box::new(cube)), m);
        let s = absorbed(&o, false).unwrap();
        let Shape::Polyhedron(p) = &s else { panic!("{s:?}") };
        let (c, sn) = (35f64.to_radians().cos(), 35f64.to_radians().sin());
        let half = 0.6 * (c + sn);
        let bb = p.bounds();
        assert!((bb.max.x - (2.3 + half)).abs() < 1e-8 && (bb.min.z - (-0.3 - half)).abs() < 1e-8, "{bb:?}");
        assert!((bb.min.y).abs() < 1e-8 && (bb.max.y - 1.3).abs() < 1e-8, "{bb:?}");
        agrees(&o, &s, Vec3::new(2.3, 0.6, -0.3));
        // The same box as a `box` keeps its transform (its slab test costs less).
        let b = AaBox { min: Vec3::new(-0.6, 0.0, -0.6), max: Vec3::new(0.6, 1.3, 0.6) };
        assert!(absorbed(&object(Shape::Box(b), m), false).is_none());
        // A plane, turned and moved: the same hits.
        let o = object(Shape::Plane(Plane::new(Vec3::new(0.2, 1.0, 0.1), Vec3::ZERO)), m);
        let s = absorbed(&o, false).unwrap();
        agrees(&o, &s, Vec3::new(2.3, 0.5, -0.3));
    }

    #[test]
    fn a_turned_star_polygon_keeps_its_hits_under_both_rules() {
        // The primitives scene's five-pointed star, whose centre the two rules disagree on.
        let star: Vec<Vec3> = (0..5)
            .map(|k| {
                let a = (90.0 + 144.0 * k as f64).to_radians();
                Vec3::new(0.55 * a.cos(), 0.55 * a.sin(), 0.0)
            })
            .collect();
        // Turned, and turned and mirrored: a mirror reverses the winding, which orients a
        // polygon's normal, so the absorbed polygon must keep the transformed one's side.
        let turned = Transform::translate(Vec3::new(0.1, 0.6, 1.6)) * Transform::rotate(Vec3::Y, 15.0);
        let mirrored = turned * Transform::scale(Vec3::new(-1.0, 1.0, 1.0));
        for (rule, m) in [
            (crate::shapes::FillRule::EvenOdd, turned),
            (crate::shapes::FillRule::NonZero, turned),
            (crate::shapes::FillRule::EvenOdd, mirrored),
            (crate::shapes::FillRule::NonZero, mirrored),
        ] {
            let o = object(Shape::Polygon(Polygon::new(&star, rule).unwrap()), m);
            let s = absorbed(&o, false).unwrap();
            let mut rng = Rng::for_pixel(3, 0);
            let (mut hits, mut centre) = (0, 0);
            for _ in 0..4000 {
                let target = m.transform_point3(Vec3::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5, 0.0) * 1.2);
                let origin = Vec3::new(0.1, 0.6, 1.6) + Vec3::new(1.0, 0.3, 4.0);
                let ray = Ray::new(origin, (target - origin).normalize());
                let (a, b) = (by_ray_transform(&o, &ray), in_world(&s, &ray));
                assert_eq!(a.is_some(), b.is_some(), "{ray:?}");
                if let (Some((ta, na)), Some((tb, nb))) = (a, b) {
                    assert!((ta - tb).abs() < 1e-12);
                    assert!((na - nb).length() < 1e-12, "normal {na} against {nb}");
                    hits += 1;
                    centre += ((ray.at(tb) - Vec3::new(0.1, 0.6, 1.6)).length() < 0.1) as u32;
                }
            }
            // Even-odd leaves the pentagon in the middle out, non-zero fills it.
            let want_centre = rule == crate::shapes::FillRule::NonZero;
            assert!(hits > 500 && (centre > 0) == want_centre, "{rule:?}: {hits} hits, {centre} central");
        }
    }

    #[test]
    fn a_scaled_box_stays_axis_aligned_and_a_similar_sphere_a_sphere() {
        let b = AaBox { min: Vec3::new(-1.0, -1.0, -1.0), max: Vec3::new(1.0, 2.0, 1.0) };
        let m = Transform::translate(Vec3::new(1.0, 0.0, 0.0)) * Transform::scale(Vec3::new(-2.0, 0.5, 3.0));
        let o = object(Shape::Box(b), m);
        let s = absorbed(&o, false).unwrap();
        assert_eq!(s, Shape::Box(AaBox { min: Vec3::new(-1.0, -0.5, -3.0), max: Vec3::new(3.0, 1.0, 3.0) }));
        agrees(&o, &s, Vec3::new(1.0, 0.2, 0.0));
        assert!(absorbed(&o, true).is_none(), "a mirrored face's uv runs backwards");

        let sph = Sphere::new(Vec3::new(0.5, 0.0, 0.0), 0.75);
        let m = Transform::translate(Vec3::new(0.0, 1.0, -2.0))
            * Transform::rotate(Vec3::new(1.0, 1.0, 0.0), 40.0)
            * Transform::scale(Vec3::splat(2.0));
        let o = object(Shape::Sphere(sph), m);
        let Some(Shape::Sphere(w)) = absorbed(&o, false) else { panic!("a similarity keeps a sphere") };
        assert!((w.radius - 1.5).abs() < 1e-15, "{}", w.radius);
        let c = m.transform_point3(Vec3::new(0.5, 0.0, 0.0));
        assert!((w.center - c).length() < 1e-15);
        agrees(&o, &Shape::Sphere(w), c);
        assert!(absorbed(&o, true).is_none(), "rotation moves a sphere's uv");
        let t = object(Shape::Sphere(sph), Transform::translate(Vec3::X) * Transform::scale(Vec3::splat(3.0)));
        assert!(absorbed(&t, true).is_some(), "a translation and a positive scale keep uv");
        // An ellipsoid stays transformed.
        let e = object(Shape::Sphere(sph), Transform::scale(Vec3::new(1.0, 1.0 + 1e-9, 1.0)));
        assert!(absorbed(&e, false).is_none());
    }

    #[test]
    fn a_loaded_scene_absorbs_what_it_can_and_keeps_the_other_transforms() {
        let scene = crate::loader::load_str(
            r#"
[camera]
eye = [0, 1, 5]
look_at = [0, 0, 0]
[materials.check]
diffuse = { checker = [[0.1, 0.1, 0.1], [0.9, 0.9, 0.9]], scale = 1.0 }
[[object]]
shape = "box"
min = [-1, -1, -1]
max = [1, 1, 1]
material = "check"
transform = [{ scale = [2, 1, 1] }, { translate = [0, 1, 0] }]
[[object]]
shape = "polyhedron"
planes = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]]
material = "check"
transform = [{ rotate = [0, 1, 0, 30] }]
[[object]]
shape = "box"
min = [-1, -1, -1]
max = [1, 1, 1]
transform = [{ rotate = [0, 1, 0, 30] }]
[[object]]
shape = "polyhedron"
planes = [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]]
transform = [{ rotate = [0, 1, 0, 30] }]
[[object]]
shape = "torus"
major_radius = 1.0
minor_radius = 0.25
transform = [{ translate = [0, 1, 0] }]
"#,
            "t.toml",
            std::path::Path::new("."),
        )
        .unwrap();
        // A textured box scaled by positive factors, and an untextured polyhedron; not a
        // textured polyhedron, a turned box or a torus.
        assert_eq!(scene.absorbed, vec![0, 3]);
        let want = AaBox { min: Vec3::new(-2.0, 0.0, -1.0), max: Vec3::new(2.0, 2.0, 1.0) };
        assert_eq!(scene.objects[0].shape, Shape::Box(want));
        assert!(matches!(scene.objects[3].shape, Shape::Polyhedron(_)));
        let kept: Vec<bool> = scene.objects.iter().map(|o| o.transform.is_some()).collect();
        assert_eq!(kept, [false, true, true, false, true]);
    }
}
