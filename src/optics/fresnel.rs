//! Fresnel reflectance of a smooth dielectric interface, unpolarised light.
//!
//! Exact (Hecht, *Optics*, 5th ed., §4.6.2; the lecture's ρ⊥, ρ∥): with θᵢ the incidence
//! and θₜ the refraction angle,
//! r⊥ = (n₁ cos θᵢ − n₂ cos θₜ)/(n₁ cos θᵢ + n₂ cos θₜ),
//! r∥ = (n₂ cos θᵢ − n₁ cos θₜ)/(n₂ cos θᵢ + n₁ cos θₜ),
//! R = (r⊥² + r∥²)/2, T = 1 − R, and R = 1 under total internal reflection.
//!
//! Schlick 1994 ("An inexpensive BRDF model for physically-based rendering", CGF 13(3)):
//! R = R₀ + (1 − R₀)(1 − cos θ)⁵ with R₀ = ((n₁ − n₂)/(n₁ + n₂))², θ taken on the side of
//! the lower index (θₜ when n₁ > n₂), and R = 1 under total internal reflection.

/// How a material weighs its reflected and refracted rays.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum FresnelMode {
    /// The exact unpolarised dielectric terms.
    #[default]
    Exact,
    /// Schlick's approximation.
    Schlick,
    /// The material's fixed r_s and r_t.
    None,
}

/// Fresnel amplitudes squared for one incidence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FresnelTerms {
    /// R⊥ = r⊥² (s-polarised).
    pub rs: f64,
    /// R∥ = r∥² (p-polarised).
    pub rp: f64,
    /// Unpolarised R = (R⊥ + R∥)/2.
    pub r: f64,
    /// cos θₜ of the refracted ray (0 under total internal reflection).
    pub cos_t: f64,
    /// Whether the light is totally internally reflected.
    pub tir: bool,
}

/// Exact dielectric Fresnel terms for `cos_i = cos θᵢ ∈ [0, 1]` from index `n1` to `n2`.
#[inline]
pub fn dielectric(cos_i: f64, n1: f64, n2: f64) -> FresnelTerms {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let sin2_t = (n1 / n2).powi(2) * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return FresnelTerms { rs: 1.0, rp: 1.0, r: 1.0, cos_t: 0.0, tir: true };
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let a = n1 * cos_i;
    let b = n2 * cos_t;
    let rs = ((a - b) / (a + b)).powi(2);
    let c = n2 * cos_i;
    let d = n1 * cos_t;
    let rp = ((c - d) / (c + d)).powi(2);
    FresnelTerms { rs, rp, r: 0.5 * (rs + rp), cos_t, tir: false }
}

/// Schlick's approximation for `cos_i` from `n1` to `n2`.
#[inline]
pub fn schlick(cos_i: f64, n1: f64, n2: f64) -> f64 {
    let cos_i = cos_i.clamp(0.0, 1.0);
    let r0 = ((n1 - n2) / (n1 + n2)).powi(2);
    let cos = if n1 > n2 {
        let sin2_t = (n1 / n2).powi(2) * (1.0 - cos_i * cos_i);
        if sin2_t >= 1.0 {
            return 1.0;
        }
        (1.0 - sin2_t).sqrt()
    } else {
        cos_i
    };
    r0 + (1.0 - r0) * (1.0 - cos).powi(5)
}

/// The reflectance R for the chosen mode, or `None` for `FresnelMode::None`.
#[inline]
pub fn reflectance(mode: FresnelMode, cos_i: f64, n1: f64, n2: f64) -> Option<f64> {
    match mode {
        FresnelMode::Exact => Some(dielectric(cos_i, n1, n2).r),
        FresnelMode::Schlick => Some(schlick(cos_i, n1, n2)),
        FresnelMode::None => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_incidence_air_to_glass_is_four_percent() {
        let f = dielectric(1.0, 1.0, 1.5);
        assert!((f.r - 0.04).abs() < 1e-15);
        assert!((f.rs - 0.04).abs() < 1e-15 && (f.rp - 0.04).abs() < 1e-15);
        assert!((schlick(1.0, 1.0, 1.5) - 0.04).abs() < 1e-15);
    }

    #[test]
    fn brewster_angle_kills_p() {
        // tan θB = n₂/n₁.
        let tb = 1.5f64.atan();
        let f = dielectric(tb.cos(), 1.0, 1.5);
        assert!(f.rp < 1e-30, "{}", f.rp);
        // Hecht: at Brewster's angle for 1.5, R⊥ = cos²(2θB)... = ((n²−1)/(n²+1))².
        assert!((f.rs - ((1.5f64.powi(2) - 1.0) / (1.5f64.powi(2) + 1.0)).powi(2)).abs() < 1e-14);
    }

    #[test]
    fn energy_is_conserved_and_reciprocal() {
        for (n1, n2) in [(1.0, 1.33), (1.0, 1.5), (1.0, 2.42), (1.5, 1.0)] {
            // 0°..89°: at grazing incidence the reverse path sits exactly at the critical
            // angle, where the reciprocity check is ill-conditioned.
            for k in 0..90 {
                let ci = (k as f64).to_radians().cos();
                let f = dielectric(ci, n1, n2);
                assert!((0.0..=1.0).contains(&f.r));
                if !f.tir {
                    // T from the transmission amplitudes (Hecht, Optics, eq. 4.44-4.45 and
                    // 4.60): t⊥ = 2n₁cosθᵢ/(n₁cosθᵢ + n₂cosθₜ), t∥ = 2n₁cosθᵢ/(n₂cosθᵢ +
                    // n₁cosθₜ), T = (n₂cosθₜ / n₁cosθᵢ)·(t⊥² + t∥²)/2, with cosθₜ from
                    // Snell here, not from `dielectric`: then R + T = 1.
                    let si = (1.0 - ci * ci).sqrt();
                    let ct = (1.0 - (n1 / n2 * si).powi(2)).sqrt();
                    let ts = 2.0 * n1 * ci / (n1 * ci + n2 * ct);
                    let tp = 2.0 * n1 * ci / (n2 * ci + n1 * ct);
                    if ci > 0.0 {
                        let t = n2 * ct / (n1 * ci) * (ts * ts + tp * tp) / 2.0;
                        assert!((f.r + t - 1.0).abs() < 1e-12, "{n1}->{n2} at {k}°: R {} T {t}", f.r);
                    }
                    // Stokes reciprocity: the same R from the other side at θₜ.
                    let back = dielectric(f.cos_t, n2, n1);
                    assert!((back.r - f.r).abs() < 1e-12, "{n1}->{n2} at {k}°");
                }
            }
        }
    }

    #[test]
    fn transmittance_from_amplitudes_at_sixty_degrees() {
        // 1.0 → 1.5 at 60°: cosθₜ = √(1 − (sin 60°/1.5)²) = √(2/3); Hecht's amplitudes
        // r⊥ = −0.4202041, r∥ = −0.0424492, so R = (r⊥² + r∥²)/2 = 0.0891867 and
        // T = 0.9108133.
        let f = dielectric(0.5, 1.0, 1.5);
        let ct = (2.0f64 / 3.0).sqrt();
        assert!((f.cos_t - ct).abs() < 1e-15);
        let rs = (0.5 - 1.5 * ct) / (0.5 + 1.5 * ct);
        let rp = (1.5 * 0.5 - ct) / (1.5 * 0.5 + ct);
        assert!((f.r - (rs * rs + rp * rp) / 2.0).abs() < 1e-15);
        assert!((f.r - 0.089_186_7).abs() < 1e-7, "{}", f.r);
    }

    #[test]
    fn tir_gives_one() {
        let past = 42.0f64.to_radians().cos();
        assert_eq!(dielectric(past, 1.5, 1.0).r, 1.0);
        assert!(dielectric(past, 1.5, 1.0).tir);
        assert_eq!(schlick(past, 1.5, 1.0), 1.0);
        assert!(dielectric(41.8f64.to_radians().cos(), 1.5, 1.0).r < 1.0);
        assert_eq!(dielectric(0.0, 1.0, 1.5).r, 1.0, "grazing");
    }

    #[test]
    fn schlick_uses_lower_index_side() {
        // From glass at θᵢ = 30°: θₜ = asin(1.5 sin 30°) = 48.59°.
        let ci = 30f64.to_radians().cos();
        let ct = (1.0 - (1.5f64 * 0.5).powi(2)).sqrt();
        assert!((schlick(ci, 1.5, 1.0) - schlick(ct, 1.0, 1.5)).abs() < 1e-15);
    }
}
