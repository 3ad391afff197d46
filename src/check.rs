//! `prism check`: what a scene uses and what the renderer will do for it — the plan the
//! integrator actually follows (`integrator::whitted`, `render::resolve_mode`), so a user can
//! see which costs the scene pays and why.
//!
//! What the integrator skips, and where:
//! - RGB-equivalent work: `--mode auto` renders 3 lanes when `Scene::needs_spectral` finds
//!   nothing wavelength-dependent (`render::resolve_mode`).
//! - Splitting: a refracted packet splits only where the index differs between lanes
//!   (dispersive `Ior`); elsewhere all lanes share one refracted ray (`Whitted::shade`).
//! - Fresnel: evaluated only for transparent materials; opaque and mirror materials spawn no
//!   Fresnel work (a mirror reflects with its r_s), and a shadow feeler stops at the first
//!   opaque object.
//! - Shadow feelers: none from materials without diffuse or specular terms, none to a light
//!   with zero emission, and none where N·L ≤ 0 (the light is behind the surface, so no
//!   feeler could reach it). Transparent shadows only when the scene has something
//!   transparent and does not ask for opaque shadows; otherwise an any-hit query.
//! - Beer-Lambert: only for rays inside an absorbing medium.
//! - Transforms: taken into the shape's own parameters where its family allows
//!   (`scene::absorb`), so only the other objects' rays go to object space.

use crate::material::Material;
use crate::optics::fresnel::FresnelMode;
use crate::render::resolve_mode;
use crate::scene::{Light, RenderMode, Scene};
use crate::spectrum::Mode;

fn names<'a>(v: impl Iterator<Item = &'a Material>) -> String {
    let n: Vec<&str> = v.map(|m| m.name.as_str()).collect();
    if n.is_empty() {
        "none".into()
    } else {
        n.join(", ")
    }
}

/// Names of the material's data RGB cannot represent.
fn spectral_parts(m: &Material) -> Vec<&'static str> {
    let mut v = Vec::new();
    if m.ior.is_dispersive() {
        v.push("dispersive index");
    }
    if m.diffuse.is_spectral_data() {
        v.push("diffuse");
    }
    if m.ambient.is_spectral_data() {
        v.push("ambient");
    }
    if m.specular.is_spectral_data() {
        v.push("specular");
    }
    if m.reflect.is_spectral_data() {
        v.push("reflect");
    }
    if m.transmit.is_spectral_data() {
        v.push("transmit");
    }
    if m.absorption.as_ref().is_some_and(|a| a.is_spectral_data()) {
        v.push("absorption");
    }
    if m.emission.is_spectral_data() {
        v.push("emission");
    }
    v
}

fn fires_feelers(m: &Material) -> bool {
    !m.diffuse.is_zero() || !m.specular.is_zero()
}

/// The plan for `scene`, as printed by `prism check`.
pub fn plan(scene: &Scene) -> String {
    let s = &scene.settings;
    // Materials some object uses (the others cost nothing).
    let used: Vec<&Material> = scene
        .materials
        .iter()
        .enumerate()
        .filter(|(i, _)| scene.objects.iter().any(|o| o.material as usize == *i))
        .map(|(_, m)| m)
        .collect();
    let mut out = String::new();
    let mut line = |l: String| {
        out.push_str(&l);
        out.push('\n');
    };
    line(format!(
        "scene: {} objects, {} materials in use, {} lights",
        scene.objects.len(),
        used.len(),
        scene.lights.len()
    ));

    line("uses:".into());
    let mut spectral: Vec<String> = used
        .iter()
        .filter_map(|m| {
            let p = spectral_parts(m);
            (!p.is_empty()).then(|| format!("{} ({})", m.name, p.join(", ")))
        })
        .collect();
    for (i, l) in scene.lights.iter().enumerate() {
        if l.emission().is_spectral_data() {
            spectral.push(format!("light {i}"));
        }
    }
    if s.background.is_spectral_data() {
        spectral.push("background".into());
    }
    if s.ambient.is_spectral_data() {
        spectral.push("ambient light".into());
    }
    line(format!("  spectral data: {}", if spectral.is_empty() { "none".to_string() } else { spectral.join("; ") }));
    let dispersive = || used.iter().copied().filter(|m| m.is_transparent() && m.ior.is_dispersive());
    line(format!("  dispersive interfaces: {}", names(dispersive())));
    line(format!("  transparency: {}", names(used.iter().copied().filter(|m| m.is_transparent()))));
    line(format!(
        "  mirrors (reflect, opaque): {}",
        names(used.iter().copied().filter(|m| !m.is_transparent() && !m.reflect.is_zero()))
    ));
    line(format!("  absorption: {}", names(used.iter().copied().filter(|m| m.absorption.is_some()))));
    line(format!("  emissive: {}", names(used.iter().copied().filter(|m| !m.emission.is_zero()))));
    let kinds: Vec<&str> = scene
        .lights
        .iter()
        .map(|l| match l {
            Light::Point { .. } => "point",
            Light::Directional { .. } => "directional",
        })
        .collect();
    line(format!("  lights: {}", if kinds.is_empty() { "none".into() } else { kinds.join(", ") }));

    line("plan:".into());
    let mode = resolve_mode(scene);
    let asked = match s.mode {
        RenderMode::Spectral => "spectral",
        RenderMode::Rgb => "rgb",
        RenderMode::Auto => "auto",
    };
    let need = scene.needs_spectral();
    let sampling = crate::converge::strategy_name(s.wavelength_sampling);
    line(match mode {
        Mode::Rgb if s.mode == RenderMode::Auto => {
            "  mode: auto -> rgb, 3 lanes (nothing depends on wavelength: RGB-equivalent work)".into()
        }
        Mode::Rgb if need => "  mode: rgb, 3 lanes (the scene has spectral data: colours are approximated)".into(),
        Mode::Rgb => "  mode: rgb, 3 lanes".into(),
        Mode::Spectral => format!(
            "  mode: {asked} -> spectral, {} wavelengths per sample, {sampling}{}",
            s.wavelengths,
            if need { "" } else { " (nothing depends on wavelength: --mode auto would do RGB-equivalent work)" }
        ),
    });
    let nd: Vec<&Material> = used.iter().copied().filter(|m| m.is_transparent() && !m.ior.is_dispersive()).collect();
    if mode == Mode::Spectral {
        line(format!(
            "  wavelength splitting: only at {} (split tolerance {} rad){}",
            names(dispersive()),
            s.split_tolerance,
            if nd.is_empty() { String::new() } else { format!("; one refracted ray at {}", names(nd.iter().copied())) }
        ));
    } else {
        line("  wavelength splitting: none (rgb lanes bend at their representative wavelengths)".into());
    }
    line(format!(
        "  Fresnel: {}; no Fresnel work for {}",
        {
            let t: Vec<String> = used
                .iter()
                .filter(|m| m.is_transparent())
                .map(|m| {
                    let f = match m.fresnel {
                        FresnelMode::Exact => "exact",
                        FresnelMode::Schlick => "Schlick",
                        FresnelMode::None => "none (fixed r_s, r_t)",
                    };
                    format!("{} {f}", m.name)
                })
                .collect();
            if t.is_empty() {
                "none".to_string()
            } else {
                t.join(", ")
            }
        },
        names(used.iter().copied().filter(|m| !m.is_transparent()))
    ));
    let feelers = names(used.iter().copied().filter(|m| fires_feelers(m)));
    let silent = names(used.iter().copied().filter(|m| !fires_feelers(m)));
    line(if scene.lights.is_empty() {
        "  shadow feelers: none (no lights)".into()
    } else if silent == "none" {
        format!("  shadow feelers: from every material ({feelers})")
    } else {
        format!("  shadow feelers: from {feelers}; none from {silent} (no diffuse or specular term)")
    });
    let dark = scene.lights.iter().filter(|l| l.emission().is_zero()).count();
    line(format!(
        "  feelers skipped where N·L <= 0 (light behind the surface){}",
        if dark > 0 { format!(", and to {dark} light(s) with zero emission") } else { String::new() }
    ));
    let transparent_shadows = !s.opaque_shadows && scene.materials.iter().any(|m| m.is_transparent());
    line(if transparent_shadows {
        "  shadows: feelers pass through transparent objects, attenuated by r_t·(1 - F) and Beer-Lambert; stop at the first opaque object".into()
    } else {
        "  shadows: any-hit query, stops at the first occluder".into()
    });
    // Objects by name (or index), at most six named, else counted.
    let objects = |ids: &[u32]| -> String {
        match ids.len() {
            0 => "none".into(),
            1..=6 => ids
                .iter()
                .map(|&i| match scene.object_names[i as usize].as_str() {
                    "" => format!("object {i}"),
                    n => n.to_string(),
                })
                .collect::<Vec<_>>()
                .join(", "),
            n => format!("{n} objects"),
        }
    };
    let kept: Vec<u32> =
        (0..scene.objects.len() as u32).filter(|&i| scene.objects[i as usize].transform.is_some()).collect();
    line(if scene.absorbed.is_empty() && kept.is_empty() {
        "  transforms: none".into()
    } else {
        format!(
            "  transforms: absorbed into the shape (tested in world space) for {}; by ray transformation for {}",
            objects(&scene.absorbed),
            objects(&kept)
        )
    });
    let absorbing = names(used.iter().copied().filter(|m| m.absorption.is_some()));
    line(if absorbing == "none" {
        "  Beer-Lambert: no absorbing media".into()
    } else {
        format!("  Beer-Lambert: only inside {absorbing}")
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn load(name: &str) -> Scene {
        crate::loader::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes").join(name)).unwrap()
    }

    #[test]
    fn plan_of_the_dispersion_scene() {
        let p = plan(&load("dispersion.toml"));
        let want = "\
scene: 7 objects, 5 materials in use, 2 lights
uses:
  spectral data: diamond (dispersive index); flint (dispersive index); heavy (dispersive index)
  dispersive interfaces: diamond, flint, heavy
  transparency: diamond, flint, heavy
  mirrors (reflect, opaque): none
  absorption: none
  emissive: stripe
  lights: point, point
plan:
  mode: spectral -> spectral, 16 wavelengths per sample, stratified/visible
  wavelength splitting: only at diamond, flint, heavy (split tolerance 0 rad)
  Fresnel: diamond exact, flint exact, heavy exact; no Fresnel work for checks, stripe
  shadow feelers: from checks, diamond, flint, heavy; none from stripe (no diffuse or specular term)
  feelers skipped where N·L <= 0 (light behind the surface)
  shadows: feelers pass through transparent objects, attenuated by r_t·(1 - F) and Beer-Lambert; stop at the first opaque object
  transforms: absorbed into the shape (tested in world space) for none; by ray transformation for prism, gem
  Beer-Lambert: no absorbing media
";
        assert_eq!(p, want, "{p}");
    }

    #[test]
    fn plan_of_whitted_1980_in_auto_mode_is_rgb() {
        let mut sc = load("whitted1980.toml");
        sc.settings.mode = RenderMode::Auto;
        let p = plan(&sc);
        assert!(p.contains("  spectral data: none\n"), "{p}");
        assert!(
            p.contains("  mode: auto -> rgb, 3 lanes (nothing depends on wavelength: RGB-equivalent work)\n"),
            "{p}"
        );
        assert!(p.contains("  Fresnel: glass exact; no Fresnel work for checks, mirror\n"), "{p}");
        assert!(p.contains("  shadow feelers: from every material (checks, glass, mirror)\n"), "{p}");
        sc.settings.opaque_shadows = true;
        assert!(plan(&sc).contains("  shadows: any-hit query, stops at the first occluder\n"));
        sc.settings.mode = RenderMode::Spectral;
        assert!(plan(&sc).contains("--mode auto would do RGB-equivalent work"));
        assert!(plan(&sc).contains("  transforms: none\n"));
        let p = plan(&load("peers/glass.toml"));
        assert!(
            p.contains("  transforms: absorbed into the shape (tested in world space) for prism; by ray transformation for box\n"),
            "{p}"
        );
    }
}
