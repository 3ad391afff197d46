//! Reflection and refraction directions.
//!
//! Mirror reflection r = d − 2(d·n)n. Snell's law n₁ sin θ₁ = n₂ sin θ₂ in vector form
//! (Heckbert's formulation, in Glassner (ed.), *An Introduction to Ray Tracing*, 1989):
//! with η = n₁/n₂ and cos θ₁ = −d·n, t = η d + (η cos θ₁ − cos θ₂) n where
//! cos θ₂ = √(1 − η²(1 − cos² θ₁)); no transmitted ray (total internal reflection) when
//! the root's argument is negative. pbrt-v4 `Refract` (src/pbrt/util/scattering.h) handles
//! TIR the same way, by returning nothing.

use crate::math::Vec3;

/// The mirror direction of unit `d` about unit `n` (either side).
#[inline]
pub fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * d.dot(n) * n
}

/// The refracted direction of unit `d` through an interface with unit normal `n` facing
/// the incident side (`d·n < 0`), for `eta = n₁/n₂`, or `None` under total internal
/// reflection.
#[inline]
pub fn refract(d: Vec3, n: Vec3, eta: f64) -> Option<Vec3> {
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(eta * d + (eta * cos_i - cos_t) * n)
}

/// The critical angle (radians) for light going from index `n1` to a lower `n2`, or
/// `None` when `n1 ≤ n2`.
pub fn critical_angle(n1: f64, n2: f64) -> Option<f64> {
    (n1 > n2).then(|| (n2 / n1).asin())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir_at(deg: f64) -> Vec3 {
        // Incident in the xy plane, travelling down onto the plane y = 0.
        let a = deg.to_radians();
        Vec3::new(a.sin(), -a.cos(), 0.0)
    }

    #[test]
    fn reflection_angle_equals_incidence() {
        let r = reflect(dir_at(30.0), Vec3::Y);
        assert!((r - Vec3::new(0.5, 3f64.sqrt() / 2.0, 0.0)).length() < 1e-15);
    }

    #[test]
    fn snell_law_holds() {
        for (n1, n2) in [(1.0, 1.5), (1.5, 1.0), (1.0, 2.42), (1.33, 1.5)] {
            // Every case is below its critical angle (1.5 → 1.0: 41.81°), so each refracts.
            for deg in [0.0, 10.0, 30.0, 40.0, 41.0] {
                let d = dir_at(deg);
                let t = refract(d, Vec3::Y, n1 / n2).expect("below the critical angle");
                assert!((t.length() - 1.0).abs() < 1e-14);
                let sin_t = t.x; // tangential component
                assert!((n1 * deg.to_radians().sin() - n2 * sin_t).abs() < 1e-14);
                assert!(t.y < 0.0, "continues into the second medium");
            }
        }
        // 1.0 → 1.5 at 30°: sin θₜ = 0.5/1.5 = 1/3, θₜ = 19.4712206°.
        let t = refract(dir_at(30.0), Vec3::Y, 1.0 / 1.5).unwrap();
        assert!((t.x.asin().to_degrees() - 19.471_220_6).abs() < 1e-7, "{}", t.x.asin().to_degrees());
    }

    #[test]
    fn total_internal_reflection_at_critical_angle() {
        // 1.5 → 1.0: θc = asin(1/1.5) = 41.8103149°.
        let c = critical_angle(1.5, 1.0).unwrap().to_degrees();
        assert!((c - 41.810_314_9).abs() < 1e-6, "{c}");
        assert!(refract(dir_at(41.81), Vec3::Y, 1.5).is_some(), "just below");
        assert!(refract(dir_at(41.8104), Vec3::Y, 1.5).is_none(), "just past");
        assert!(refract(dir_at(60.0), Vec3::Y, 1.5).is_none());
        assert!(critical_angle(1.0, 1.5).is_none());
    }
}
