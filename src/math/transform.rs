//! Affine transforms with their inverse and normal matrix, for instancing by ray
//! transformation: a world ray goes to object space by M⁻¹ without renormalising its
//! direction, so the hit parameter t is the same in both spaces; normals come back by the
//! inverse transpose (M⁻¹)ᵀ.

use super::{Ray, Vec3};
use glam::{DAffine3, DMat3, DQuat};

/// An invertible affine map with its cached inverse and normal matrix.
#[derive(Clone, Copy, Debug)]
pub struct Transform {
    /// Object → world.
    pub to_world: DAffine3,
    /// World → object.
    pub to_object: DAffine3,
    /// (M⁻¹)ᵀ for normals, object → world.
    pub normal: DMat3,
    /// `max_stretch`, found once: every hit on a transformed object scales its error
    /// bound by it (three square roots a hit otherwise).
    stretch: f64,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Self::from_affine(DAffine3::IDENTITY).expect("identity is invertible")
    }

    /// Wrap `m`, or `None` when it is singular (determinant zero or not finite).
    pub fn from_affine(m: DAffine3) -> Option<Self> {
        let det = m.matrix3.determinant();
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = m.inverse();
        let c = m.matrix3;
        // The largest column norm times √3 bounds the largest singular value from above.
        let stretch = c.x_axis.length().max(c.y_axis.length()).max(c.z_axis.length()) * 3f64.sqrt();
        Some(Transform { to_world: m, to_object: inv, normal: inv.matrix3.transpose(), stretch })
    }

    /// A translation.
    pub fn translate(v: Vec3) -> DAffine3 {
        DAffine3::from_translation(v)
    }

    /// A (possibly non-uniform) scale.
    pub fn scale(v: Vec3) -> DAffine3 {
        DAffine3::from_scale(v)
    }

    /// A rotation by `deg` degrees about `axis` (right-handed).
    pub fn rotate(axis: Vec3, deg: f64) -> DAffine3 {
        DAffine3::from_quat(DQuat::from_axis_angle(axis.normalize(), deg.to_radians()))
    }

    /// An upper bound on how much object → world lengthens any vector (dimensionless).
    #[inline]
    pub fn max_stretch(&self) -> f64 {
        self.stretch
    }

    /// The world ray in object space; the direction is not renormalised.
    #[inline]
    pub fn ray_to_object(&self, r: &Ray) -> Ray {
        Ray { origin: self.to_object.transform_point3(r.origin), dir: self.to_object.transform_vector3(r.dir) }
    }

    /// An object-space point in world space.
    #[inline]
    pub fn point_to_world(&self, p: Vec3) -> Vec3 {
        self.to_world.transform_point3(p)
    }

    /// An object-space normal in world space, unit length.
    #[inline]
    pub fn normal_to_world(&self, n: Vec3) -> Vec3 {
        (self.normal * n).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_stay_perpendicular_under_shear_scale() {
        let m = Transform::from_affine(
            Transform::translate(Vec3::new(1.0, 2.0, 3.0))
                * Transform::scale(Vec3::new(2.0, 0.5, 1.0))
                * Transform::rotate(Vec3::Z, 30.0),
        )
        .unwrap();
        let tangent = Vec3::new(1.0, 1.0, 0.0);
        let n = Vec3::new(1.0, -1.0, 0.0).normalize();
        let tw = m.to_world.transform_vector3(tangent);
        assert!(m.normal_to_world(n).dot(tw).abs() < 1e-12);
    }

    #[test]
    fn t_is_shared_between_spaces() {
        let m = Transform::from_affine(Transform::scale(Vec3::splat(3.0))).unwrap();
        let r = Ray::new(Vec3::new(0.0, 0.0, -10.0), Vec3::Z);
        let o = m.ray_to_object(&r);
        // The object-space point at t maps back to the world point at t.
        let t = 7.0;
        assert!((m.point_to_world(o.at(t)) - r.at(t)).length() < 1e-12);
        assert!(Transform::from_affine(Transform::scale(Vec3::new(1.0, 0.0, 1.0))).is_none());
    }
}
