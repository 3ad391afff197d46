//! Shapes and the two-phase intersection.
//!
//! Every shape answers, in its own object space:
//! - `intersect(&Ray, t_max) -> Option<Hit>`: the nearest `t` in `(T_HIT_MIN, t_max)`,
//!   cheap, with whatever the shape needs later packed into `Hit::uv` / `Hit::prim`;
//! - `occluded(&Ray, t_max) -> bool`: any hit in that range (shadow feelers), which may
//!   stop at the first root found;
//! - `surface(&Ray, &Hit) -> LocalSurface`: the point, unit outward normal and uv, built
//!   once, for the nearest hit only;
//! - `bounds() -> Aabb`.
//!
//! The ray's direction need not be unit length (instances transform rays without
//! renormalising), so kernels must not assume `|d| = 1`.

pub mod boxes;
pub mod implicit;
pub(crate) mod march;
pub mod mesh;
pub mod plane;
pub mod polygon;
pub mod polyhedron;
pub mod quadric;
pub mod ratioquadric;
pub mod sphere;
#[cfg(test)]
pub(crate) mod stress;
pub mod superquadric;
pub mod torus;
pub mod triangle;

pub use boxes::AaBox;
pub use implicit::{Implicit, ImplicitError, Term};
pub use mesh::{Mesh, MeshData, MeshTriangle};
pub use plane::Plane;
pub use polygon::{FillRule, Polygon};
pub use polyhedron::Polyhedron;
pub use quadric::Quadric;
pub use ratioquadric::{Ratio, Ratioquadric};
pub use sphere::{Sphere, SphereAlgorithm};
pub use superquadric::{Power, SuperKind, Superquadric};
pub use torus::Torus;
pub use triangle::{Triangle, TriangleAlgorithm};

use crate::accel::Aabb;
use crate::math::{Ray, Vec3};

/// The cheap record of a ray–shape intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f64,
    /// Shape-specific parameters (barycentrics for triangles, face coordinates for boxes).
    pub uv: [f64; 2],
    /// Shape-specific index (triangle of a mesh, face of a box).
    pub prim: u32,
}

impl Hit {
    /// A hit at `t` with no further data.
    #[inline]
    pub fn at(t: f64) -> Self {
        Hit { t, uv: [0.0; 2], prim: 0 }
    }
}

/// The full surface record at a hit, in the shape's object space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalSurface {
    /// Hit point.
    pub p: Vec3,
    /// Unit geometric normal pointing out of the solid (or along the given normal for
    /// open surfaces).
    pub n: Vec3,
    /// Unit shading normal (interpolated for smooth meshes), on the side of `n`.
    pub shading_n: Vec3,
    /// Surface parameters for textures.
    pub uv: [f64; 2],
    /// Bound (object-space units) on how far `p` may lie from the true surface beyond
    /// the ordinary rounding that `fp::offset_origin` covers; 0 for shapes whose hits
    /// are accurate to rounding, larger at ill-conditioned roots (implicit surfaces
    /// where ∇F nearly vanishes).
    pub p_err: f64,
}

impl LocalSurface {
    /// A record whose shading normal is the geometric one.
    #[inline]
    pub fn flat(p: Vec3, n: Vec3, uv: [f64; 2]) -> Self {
        LocalSurface { p, n, shading_n: n, uv, p_err: 0.0 }
    }
}

/// Every shape prism can intersect.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere.
    Sphere(Sphere),
    /// An infinite plane.
    Plane(Plane),
    /// A single triangle.
    Triangle(Triangle),
    /// An axis-aligned box.
    Box(AaBox),
    /// A planar polygon.
    Polygon(Polygon),
    /// A convex polyhedron, the intersection of half-spaces (boxed: its planes).
    Polyhedron(Box<Polyhedron>),
    /// A triangle mesh with its own BVH.
    Mesh(Mesh),
    /// One triangle of a shared mesh, (mesh, index), for scenes that flatten meshes.
    MeshTriangle(MeshTriangle),
    /// A torus around the y axis.
    Torus(Torus),
    /// A polynomial surface clipped to a box.
    Implicit(Implicit),
    /// A quadric, optionally clipped (boxed: ten coefficients and a clip box).
    Quadric(Box<Quadric>),
    /// A superquadric (Barr).
    Superquadric(Superquadric),
    /// A ratioquadric (Blanc and Schlick).
    Ratioquadric(Ratioquadric),
}

impl Shape {
    /// The nearest hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn intersect(&self, ray: &Ray, t_max: f64) -> Option<Hit> {
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max),
            Shape::Plane(s) => s.intersect(ray, t_max),
            Shape::Triangle(s) => s.intersect(ray, t_max),
            Shape::Box(s) => s.intersect(ray, t_max),
            Shape::Polygon(s) => s.intersect(ray, t_max),
            Shape::Polyhedron(s) => s.intersect(ray, t_max),
            Shape::Mesh(s) => s.intersect(ray, t_max),
            Shape::MeshTriangle(s) => s.intersect(ray, t_max),
            Shape::Torus(s) => s.intersect(ray, t_max),
            Shape::Implicit(s) => s.intersect(ray, t_max),
            Shape::Quadric(s) => s.intersect(ray, t_max),
            Shape::Superquadric(s) => s.intersect(ray, t_max),
            Shape::Ratioquadric(s) => s.intersect(ray, t_max),
        }
    }

    /// Whether anything is hit in `(T_HIT_MIN, t_max)`.
    #[inline]
    pub fn occluded(&self, ray: &Ray, t_max: f64) -> bool {
        // Every shape has its own arm: a fallback through `Shape::intersect` would dispatch
        // a second time, with the prologue of that whole match.
        match self {
            Shape::Sphere(s) => s.intersect(ray, t_max).is_some(),
            Shape::Plane(s) => s.intersect(ray, t_max).is_some(),
            Shape::Triangle(s) => s.occluded(ray, t_max),
            Shape::Box(s) => s.intersect(ray, t_max).is_some(),
            Shape::Polygon(s) => s.intersect(ray, t_max).is_some(),
            Shape::Polyhedron(s) => s.intersect(ray, t_max).is_some(),
            Shape::Mesh(s) => s.occluded(ray, t_max),
            Shape::MeshTriangle(s) => s.occluded(ray, t_max),
            Shape::Torus(s) => s.occluded(ray, t_max),
            Shape::Implicit(s) => s.occluded(ray, t_max),
            Shape::Quadric(s) => s.occluded(ray, t_max),
            Shape::Superquadric(s) => s.occluded(ray, t_max),
            Shape::Ratioquadric(s) => s.occluded(ray, t_max),
        }
    }

    /// The surface record of a hit found by `intersect`.
    #[inline]
    pub fn surface(&self, ray: &Ray, hit: &Hit) -> LocalSurface {
        self.surface_with(ray, hit, true)
    }

    /// `surface`, with texture coordinates only when `want_uv` (a sphere's, a torus's, a
    /// quadric's and a super- or ratioquadric's cost inverse trigonometric functions that an
    /// untextured material does not need; without them `uv` is `[0, 0]` for the shapes
    /// that skip them).
    #[inline]
    pub fn surface_with(&self, ray: &Ray, hit: &Hit, want_uv: bool) -> LocalSurface {
        match self {
            Shape::Sphere(s) if !want_uv => s.surface_without_uv(ray, hit),
            Shape::Sphere(s) => s.surface(ray, hit),
            Shape::Plane(s) => s.surface(ray, hit),
            Shape::Triangle(s) => s.surface(ray, hit),
            Shape::Box(s) => s.surface(ray, hit),
            Shape::Polygon(s) => s.surface(ray, hit),
            Shape::Polyhedron(s) => s.surface(ray, hit),
            Shape::Mesh(s) => s.surface(ray, hit),
            Shape::MeshTriangle(s) => s.surface(ray, hit),
            Shape::Torus(s) if !want_uv => s.surface_without_uv(ray, hit),
            Shape::Torus(s) => s.surface(ray, hit),
            Shape::Implicit(s) => s.surface(ray, hit),
            Shape::Quadric(s) if !want_uv => s.surface_without_uv(ray, hit),
            Shape::Quadric(s) => s.surface(ray, hit),
            Shape::Superquadric(s) if !want_uv => s.surface_without_uv(ray, hit),
            Shape::Superquadric(s) => s.surface(ray, hit),
            Shape::Ratioquadric(s) if !want_uv => s.surface_without_uv(ray, hit),
            Shape::Ratioquadric(s) => s.surface(ray, hit),
        }
    }

    /// Object-space bounds (infinite for unbounded shapes).
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Sphere(s) => s.bounds(),
            Shape::Plane(_) => Aabb::infinite(),
            Shape::Triangle(s) => s.bounds(),
            Shape::Box(s) => s.bounds(),
            Shape::Polygon(s) => s.bounds(),
            Shape::Polyhedron(s) => s.bounds(),
            Shape::Mesh(s) => s.bounds(),
            Shape::MeshTriangle(s) => s.bounds(),
            Shape::Torus(s) => s.bounds(),
            Shape::Implicit(s) => s.bounds(),
            Shape::Quadric(s) => s.bounds(),
            Shape::Superquadric(s) => s.bounds(),
            Shape::Ratioquadric(s) => s.bounds(),
        }
    }

    /// Whether the shape encloses a volume, so a ray can be inside it (refraction and
    /// media make sense); planes, polygons and single triangles are open, a mesh is
    /// closed when every edge is shared by exactly two of its triangles.
    pub fn is_closed(&self) -> bool {
        match self {
            Shape::Sphere(_) | Shape::Box(_) | Shape::Polyhedron(_) | Shape::Torus(_) => true,
            Shape::Mesh(m) => m.data().is_closed(),
            Shape::Quadric(s) => s.is_closed(),
            Shape::Superquadric(s) => s.is_closed(),
            Shape::Ratioquadric(s) => s.is_closed(),
            _ => false,
        }
    }
}

/// Shared checks for shape unit tests: the DESIGN.md list (hit, miss, tangent, inside,
/// unit outward normal, re-intersection from the hit point misses, random rays inside the
/// bounds).
#[cfg(test)]
pub(crate) mod testing {
    use super::*;
    use crate::math::fp;

    /// A small deterministic generator (SplitMix64) for seeded test rays.
    pub struct Rng(pub u64);
    impl Rng {
        /// Next value in [0, 1).
        pub fn next(&mut self) -> f64 {
            crate::sampling::splitmix_f64(&mut self.0)
        }
        /// A uniformly distributed unit vector.
        pub fn dir(&mut self) -> Vec3 {
            let z = 2.0 * self.next() - 1.0;
            let phi = std::f64::consts::TAU * self.next();
            let r = (1.0 - z * z).sqrt();
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        }
    }

    /// Seeded rays from a shell around the bounds towards points inside them; every hit
    /// must lie in the bounds with a unit normal, its record without texture coordinates
    /// (`surface_with(…, false)`, an untextured material's) must be the full record's
    /// point, normals and error bound, bit for bit, with uv either the same or [0, 0],
    /// and a ray leaving the hit point along the reflected direction must not hit the
    /// same point again.
    pub fn random_rays_stay_in_bounds(shape: &Shape, seed: u64, n: usize) -> usize {
        let b = shape.bounds();
        let c = b.center();
        let r = (b.max - b.min).length().max(1.0);
        let mut rng = Rng(seed);
        let mut hits = 0;
        for _ in 0..n {
            let o = c + rng.dir() * 2.0 * r;
            let target = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
            let ray = Ray::new(o, (target - o).normalize());
            if let Some(h) = shape.intersect(&ray, f64::INFINITY) {
                hits += 1;
                let s = shape.surface(&ray, &h);
                assert!(b.contains(s.p, 1e-9 * r), "hit {:?} outside {:?}", s.p, b);
                let bare = shape.surface_with(&ray, &h, false);
                let bits = |s: &LocalSurface| {
                    ([s.p, s.n, s.shading_n].map(|v| v.to_array().map(f64::to_bits)), s.p_err.to_bits())
                };
                assert_eq!(bits(&bare), bits(&s), "{shape:?}: the record without uv differs");
                assert!(bare.uv == s.uv || bare.uv == [0.0; 2], "{shape:?}: uv {:?} against {:?}", bare.uv, s.uv);
                assert!((s.n.length() - 1.0).abs() < 1e-9);
                let refl = ray.dir - 2.0 * ray.dir.dot(s.n) * s.n;
                let o2 = fp::offset_origin(s.p, s.n, refl);
                if let Some(h2) = shape.intersect(&Ray::new(o2, refl), f64::INFINITY) {
                    assert!(h2.t > 1e-6 * r, "self-intersection at t = {}", h2.t);
                }
            }
        }
        hits
    }
}
