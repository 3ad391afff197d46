//! Whitted/Phong materials: L = L_a + Σ_lights (L_d + L_s) + k_r·L_r + k_t·L_t.
//!
//! Phong (Phong 1975; the lecture): for each unshadowed light with incident radiance
//! factor E (emission · intensity, over d² for point lights),
//! L_d = C_d · max(0, N·L) · E and L_s = k_s · max(0, R·V)^shininess · E, with R the
//! light direction mirrored about N and V towards the viewer; the ambient term is
//! L_a = k_a · C_d · I_a with the scene's ambient light I_a; an emissive surface adds its
//! own radiance L_e.
//!
//! Reflected and refracted weights (Whitted 1980, "An improved illumination model for
//! shaded display", CACM 23(6)): with Fresnel reflectance F of the interface,
//! - `fresnel = "exact"` or `"schlick"`: k_r = r_s + r_t·F, k_t = r_t·(1 − F), so a pure
//!   dielectric (r_s = 0, r_t = 1) reflects F and transmits 1 − F (R + T = 1);
//! - `fresnel = "none"`: k_r = r_s, k_t = r_t.
//!
//! Under total internal reflection F = 1 (and for `"none"` k_r = r_s + r_t): all of the
//! transmitted share goes to the reflected ray.
//!
//! ```toml
//! [materials.glass]
//! diffuse = [0.0, 0.0, 0.0]   # colour/spectrum C_d, or { checker = [a, b], scale = 1.0 }
//! ambient = 0.0               # k_a, colour/spectrum (times C_d and [render].ambient)
//! specular = 0.0              # k_s, colour/spectrum
//! shininess = 50.0            # Phong exponent, >= 0
//! reflect = 0.0               # r_s, colour/spectrum
//! transmit = 1.0              # r_t, colour/spectrum
//! ior = 1.5                   # number, catalogue name ("N-BK7") or a model table
//! fresnel = "exact"           # "exact" | "schlick" | "none"
//! absorption = 0.0            # α (1/scene unit) spectrum, or { color = ..., distance = d }
//! emission = 0.0              # self-emitted radiance (a light spectrum), e.g. a lit slit
//! ```

use crate::math::fp::floor_i64;
use crate::math::Vec3;
use crate::optics::fresnel::FresnelMode;
use crate::optics::ior::Ior;
use crate::spectrum::{SampledSpectrum, SampledWavelengths, Spectrum};

/// A surface colour: solid or a procedural checkerboard.
#[derive(Clone, Debug, PartialEq)]
pub enum Texture {
    /// One colour everywhere.
    Solid(Spectrum),
    /// Checks of side `scale` in the surface's uv (planes: world units along the plane;
    /// spheres: fractions of the parametrisation); `a` where ⌊u/s⌋ + ⌊v/s⌋ is even.
    Checker {
        /// Colour of the even checks.
        a: Spectrum,
        /// Colour of the odd checks.
        b: Spectrum,
        /// Check size in uv units.
        scale: f64,
    },
}

impl Texture {
    /// Whether the texture depends on the surface coordinates.
    #[inline]
    pub fn is_textured(&self) -> bool {
        !matches!(self, Texture::Solid(_))
    }

    /// The spectrum at surface parameters `uv`.
    #[inline]
    pub fn at(&self, uv: [f64; 2]) -> &Spectrum {
        match self {
            Texture::Solid(s) => s,
            Texture::Checker { a, b, scale } => {
                let i = floor_i64(uv[0] / scale).wrapping_add(floor_i64(uv[1] / scale));
                if i & 1 == 0 {
                    a
                } else {
                    b
                }
            }
        }
    }

    /// Whether any colour of the texture carries data RGB cannot represent.
    pub fn is_spectral_data(&self) -> bool {
        match self {
            Texture::Solid(s) => s.is_spectral_data(),
            Texture::Checker { a, b, .. } => a.is_spectral_data() || b.is_spectral_data(),
        }
    }

    /// Whether the texture is black everywhere.
    pub fn is_zero(&self) -> bool {
        match self {
            Texture::Solid(s) => s.is_zero(),
            Texture::Checker { a, b, .. } => a.is_zero() && b.is_zero(),
        }
    }
}

/// Absorption inside a medium (Beer-Lambert).
#[derive(Clone, Debug, PartialEq)]
pub enum Absorption {
    /// α(λ) in 1/scene unit.
    Coefficient(Spectrum),
    /// The transmittance reached after `distance`: α = −ln T / distance.
    Transmittance {
        /// Transmittance colour/spectrum in (0, 1].
        color: Spectrum,
        /// Distance (scene units) at which it is reached, > 0.
        distance: f64,
    },
}

impl Absorption {
    /// α in each lane (1/scene unit).
    #[inline]
    pub fn alpha<const L: usize>(&self, wl: &SampledWavelengths<L>) -> SampledSpectrum<L> {
        match self {
            Absorption::Coefficient(s) => s.sample(wl),
            Absorption::Transmittance { color, distance } => {
                color.sample(wl).map(|t| if t > 0.0 { -t.ln() / distance } else { f64::INFINITY })
            }
        }
    }

    /// Whether it absorbs nothing.
    pub fn is_zero(&self) -> bool {
        match self {
            Absorption::Coefficient(s) => s.is_zero(),
            Absorption::Transmittance { color, .. } => color.constant_value() == Some(1.0),
        }
    }

    /// Whether it carries data RGB cannot represent.
    pub fn is_spectral_data(&self) -> bool {
        match self {
            Absorption::Coefficient(s) | Absorption::Transmittance { color: s, .. } => s.is_spectral_data(),
        }
    }
}

/// A Whitted material.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name in the scene.
    pub name: String,
    /// Diffuse colour C_d.
    pub diffuse: Texture,
    /// Ambient coefficient k_a.
    pub ambient: Spectrum,
    /// Specular coefficient k_s.
    pub specular: Spectrum,
    /// Phong exponent.
    pub shininess: f64,
    /// Mirror weight r_s.
    pub reflect: Spectrum,
    /// Transmission weight r_t.
    pub transmit: Spectrum,
    /// Index of refraction of the material's interior.
    pub ior: Ior,
    /// How r_s and r_t are weighted at the interface.
    pub fresnel: FresnelMode,
    /// Absorption inside, if any.
    pub absorption: Option<Absorption>,
    /// Light the surface emits itself (radiance, added to what it reflects).
    pub emission: Spectrum,
}

impl Material {
    /// A matte white material (the default for objects without one).
    pub fn default_matte() -> Self {
        Material {
            name: "default".into(),
            diffuse: Texture::Solid(Spectrum::constant(0.8)),
            ambient: Spectrum::constant(0.1),
            specular: Spectrum::constant(0.0),
            shininess: 20.0,
            reflect: Spectrum::constant(0.0),
            transmit: Spectrum::constant(0.0),
            ior: Ior::Constant(1.0),
            fresnel: FresnelMode::None,
            absorption: None,
            emission: Spectrum::constant(0.0),
        }
    }

    /// Whether the material spawns refracted rays.
    pub fn is_transparent(&self) -> bool {
        !self.transmit.is_zero()
    }

    /// Whether the material spawns reflected rays (directly or through Fresnel).
    pub fn is_reflective(&self) -> bool {
        !self.reflect.is_zero() || (self.is_transparent() && self.fresnel != FresnelMode::None)
    }
}

/// Phong terms of one light: (diffuse factor, specular factor) for unit vectors `n`
/// (shading normal towards the viewer), `l` (towards the light) and `v` (towards the viewer).
#[inline]
pub fn phong_factors(n: Vec3, l: Vec3, v: Vec3, shininess: f64) -> (f64, f64) {
    let ndl = n.dot(l);
    if ndl <= 0.0 {
        return (0.0, 0.0);
    }
    let r = 2.0 * ndl * n - l;
    let rdv = r.dot(v);
    let spec = if rdv > 0.0 { specular_power(rdv, shininess) } else { 0.0 };
    (ndl, spec)
}

/// x^shininess: by repeated squaring when the exponent is a whole number up to 4096 (the
/// usual case, and several times cheaper than `powf`), else `powf`.
#[inline]
pub fn specular_power(x: f64, shininess: f64) -> f64 {
    match crate::math::fp::whole_up_to(shininess, 4096) {
        Some(n) => crate::math::fp::powi_whole(x, n),
        None => x.powf(shininess),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checker_alternates() {
        let t = Texture::Checker { a: Spectrum::constant(0.1), b: Spectrum::constant(0.8), scale: 1.0 };
        assert_eq!(t.at([0.5, 0.5]).constant_value(), Some(0.1));
        assert_eq!(t.at([1.5, 0.5]).constant_value(), Some(0.8));
        assert_eq!(t.at([-0.5, 0.5]).constant_value(), Some(0.8));
        assert_eq!(t.at([-0.5, -0.5]).constant_value(), Some(0.1));
    }

    #[test]
    fn phong_terms() {
        let n = Vec3::Y;
        let l = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = Vec3::new(-1.0, 1.0, 0.0).normalize();
        let (d, s) = phong_factors(n, l, v, 10.0);
        assert!((d - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((s - 1.0).abs() < 1e-12, "mirror direction gives the peak");
        assert_eq!(phong_factors(n, -l, v, 10.0), (0.0, 0.0));
        // 10° off the mirror direction: (R·V)ⁿ = cos¹⁰(10°) = 0.8580539 at n = 10, and
        // cos²⁰(10°) = 0.7362566 at n = 20 (the exponent matters away from the peak).
        let (sin, cos) = 10f64.to_radians().sin_cos();
        let off = Vec3::new(-0.5f64.sqrt() * (cos - sin), 0.5f64.sqrt() * (cos + sin), 0.0);
        assert!((off.length() - 1.0).abs() < 1e-15 && (off.dot(v) - cos).abs() < 1e-15);
        assert!((phong_factors(n, l, off, 10.0).1 - 0.858_053_9).abs() < 1e-7);
        assert!((phong_factors(n, l, off, 20.0).1 - 0.736_256_6).abs() < 1e-7);
    }

    #[test]
    fn beer_lambert_transmittance_form() {
        let a = Absorption::Transmittance { color: Spectrum::constant(0.5), distance: 2.0 };
        let wl = SampledWavelengths::<3>::rgb();
        let alpha = a.alpha(&wl);
        // e^(−α·2) = 0.5.
        assert!(((-alpha[0] * 2.0).exp() - 0.5).abs() < 1e-15);
    }
}
