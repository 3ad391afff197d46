//! `[camera]` → `Camera`: the type's keys, defaults and range checks. The keys of each
//! camera are documented in its file under `src/camera/` and in `scenes/README.md`.

use super::convert::{err, finite3, unit3, Seg, R};
use super::schema::CameraSection;
use crate::camera::{Camera, Fisheye, FisheyeProjection, Omnimax, Orthographic, Panorama, Pinhole, View};
use crate::math::{fp, Vec3};

/// Camera types and the keys each accepts.
const CAMERAS: [(&str, &[&str]); 5] = [
    ("pinhole", &["type", "eye", "look_at", "up", "fov_deg"]),
    ("orthographic", &["type", "eye", "look_at", "up", "height"]),
    ("fisheye", &["type", "eye", "look_at", "up", "projection", "fov_deg"]),
    ("omnimax", &["type", "eye", "look_at", "up"]),
    ("panorama", &["type", "eye", "look_at", "up", "projection", "fov_deg"]),
];

fn p(k: &str) -> [Seg; 2] {
    [Seg::Key("camera".into()), Seg::Key(k.into())]
}

/// The optional keys given in the section.
fn set_keys(c: &CameraSection) -> Vec<&'static str> {
    let mut v = Vec::new();
    if c.up.is_some() {
        v.push("up");
    }
    if c.fov_deg.is_some() {
        v.push("fov_deg");
    }
    if c.height.is_some() {
        v.push("height");
    }
    if c.projection.is_some() {
        v.push("projection");
    }
    v
}

/// A field of view in degrees: default `default`, finite, in (0, `max`) or (0, `max`]
/// when `max_included`.
fn fov(c: &CameraSection, default: f64, max: f64, max_included: bool) -> R<f64> {
    let f = c.fov_deg.unwrap_or(default);
    let ok = f > 0.0 && if max_included { f <= max } else { f < max };
    if ok {
        Ok(f)
    } else {
        let close = if max_included { ']' } else { ')' };
        err(&p("fov_deg"), format!("must be in (0, {max}{close} degrees (got {})", crate::math::fp::show(f)))
    }
}

/// Convert the `[camera]` section.
pub(super) fn camera(c: &CameraSection) -> R<Camera> {
    let Some((kind, allowed)) = CAMERAS.iter().find(|(k, _)| *k == c.kind) else {
        let names: Vec<&str> = CAMERAS.iter().map(|(k, _)| *k).collect();
        return err(&p("type"), format!("unknown camera type \"{}\" (cameras: {})", c.kind, names.join(", ")));
    };
    for k in set_keys(c) {
        if !allowed.contains(&k) {
            return err(&p(k), format!("`{k}` does not apply to camera \"{kind}\" (its keys: {})", allowed.join(", ")));
        }
    }
    let eye = finite3(c.eye, &p("eye"))?;
    let look_at = finite3(c.look_at, &p("look_at"))?;
    if (look_at - eye).length() < fp::MIN_VECTOR_LENGTH {
        return err(&p("look_at"), "must differ from eye");
    }
    let up = match c.up {
        None => Vec3::Y,
        Some(u) => unit3(u, &p("up"))?,
    };
    if View::new(eye, look_at, up).is_none() {
        return err(&p("up"), "must not be parallel to the view direction");
    }
    let projection = |default: &str, names: &[&str]| -> R<String> {
        let s = c.projection.clone().unwrap_or_else(|| default.to_string());
        if names.contains(&s.as_str()) {
            Ok(s)
        } else {
            err(&p("projection"), format!("unknown {kind} projection \"{s}\" (projections: {})", names.join(", ")))
        }
    };
    // `View::new` succeeded above, so every constructor below does too.
    let built = match *kind {
        "pinhole" => Pinhole::new(eye, look_at, up, fov(c, 45.0, 180.0, false)?).map(Camera::Pinhole),
        "orthographic" => {
            let Some(h) = c.height else {
                return err(
                    &p("height"),
                    "an orthographic camera needs `height`, the height of the view in scene units",
                );
            };
            if !(h.is_finite() && h > 0.0) {
                return err(&p("height"), format!("must be a finite number > 0 (got {})", crate::math::fp::show(h)));
            }
            Orthographic::new(eye, look_at, up, h).map(Camera::Orthographic)
        }
        "fisheye" => {
            let proj = match projection("equidistant", &["equidistant", "equisolid"])?.as_str() {
                "equisolid" => FisheyeProjection::Equisolid,
                _ => FisheyeProjection::Equidistant,
            };
            Fisheye::new(eye, look_at, up, proj, fov(c, 180.0, 360.0, true)?).map(Camera::Fisheye)
        }
        "omnimax" => Omnimax::new(eye, look_at, up).map(Camera::Omnimax),
        _ => match projection("equirectangular", &["equirectangular", "cylindrical"])?.as_str() {
            "cylindrical" => Panorama::cylindrical(eye, look_at, up, fov(c, 90.0, 180.0, false)?).map(Camera::Panorama),
            _ => {
                if c.fov_deg.is_some() {
                    return err(
                        &p("fov_deg"),
                        "`fov_deg` does not apply to an equirectangular panorama (it spans 360° × 180°)",
                    );
                }
                Panorama::equirectangular(eye, look_at, up).map(Camera::Panorama)
            }
        },
    };
    built.ok_or(()).or_else(|_| err(&p("up"), "must not be parallel to the view direction"))
}

#[cfg(test)]
mod tests {
    use crate::camera::{Camera, FisheyeProjection, PanoramaProjection};
    use crate::loader::load_str;
    use std::path::Path;

    fn load(cam: &str) -> Result<Camera, String> {
        load_str(&format!("[camera]\n{cam}"), "t.toml", Path::new(".")).map(|s| s.camera).map_err(|e| e.to_string())
    }

    const AT: &str = "eye = [0, 1, 5]\nlook_at = [0, 1, 0]\n";

    #[test]
    fn every_camera_type_loads_with_its_defaults() {
        match load(&format!("type = \"pinhole\"\n{AT}")).unwrap() {
            Camera::Pinhole(c) => {
                assert!((c.half_h - 22.5f64.to_radians().tan()).abs() < crate::math::fp::CLOSED_FORM_REL)
            }
            c => panic!("{c:?}"),
        }
        match load(&format!("type = \"orthographic\"\n{AT}height = 4\n")).unwrap() {
            Camera::Orthographic(c) => assert_eq!(c.half_h, 2.0),
            c => panic!("{c:?}"),
        }
        match load(&format!("type = \"fisheye\"\n{AT}")).unwrap() {
            Camera::Fisheye(c) => {
                assert_eq!(c.lens.projection, FisheyeProjection::Equidistant);
                assert_eq!(c.lens.theta_max, std::f64::consts::FRAC_PI_2);
            }
            c => panic!("{c:?}"),
        }
        match load(&format!("type = \"fisheye\"\n{AT}projection = \"equisolid\"\nfov_deg = 360\n")).unwrap() {
            Camera::Fisheye(c) => {
                assert_eq!(c.lens.projection, FisheyeProjection::Equisolid);
                assert_eq!(c.lens.theta_max, std::f64::consts::PI);
            }
            c => panic!("{c:?}"),
        }
        assert!(matches!(load(&format!("type = \"omnimax\"\n{AT}")).unwrap(), Camera::Omnimax(_)));
        match load(&format!("type = \"panorama\"\n{AT}")).unwrap() {
            Camera::Panorama(c) => assert_eq!(c.projection, PanoramaProjection::Equirectangular),
            c => panic!("{c:?}"),
        }
        match load(&format!("type = \"panorama\"\n{AT}projection = \"cylindrical\"\n")).unwrap() {
            Camera::Panorama(c) => {
                let PanoramaProjection::Cylindrical { tan_half } = c.projection else { panic!() };
                assert!((tan_half - 1.0).abs() < crate::math::fp::CLOSED_FORM_REL);
            }
            c => panic!("{c:?}"),
        }
    }

    #[test]
    fn degenerate_cameras_name_file_line_column_and_key() {
        let e = |s: &str| load(s).unwrap_err();
        // Line 1 is `[camera]`, `AT` fills lines 2 and 3 where it comes first.
        assert_eq!(
            e(&format!("{AT}type = \"fisheye\"\nfov_deg = 400\n")),
            "t.toml:5:11: camera.fov_deg: must be in (0, 360] degrees (got 400)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"fisheye\"\nfov_deg = 0\n")),
            "t.toml:5:11: camera.fov_deg: must be in (0, 360] degrees (got 0)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"fisheye\"\nprojection = \"stereographic\"\n")),
            "t.toml:5:14: camera.projection: unknown fisheye projection \"stereographic\" \
             (projections: equidistant, equisolid)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"orthographic\"\nheight = -2\n")),
            "t.toml:5:10: camera.height: must be a finite number > 0 (got -2)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"orthographic\"\n")),
            "t.toml:1:1: camera.height: an orthographic camera needs `height`, the height of the view in scene units"
        );
        assert_eq!(
            e(&format!("{AT}type = \"panorama\"\nprojection = \"cylindrical\"\nfov_deg = 180\n")),
            "t.toml:6:11: camera.fov_deg: must be in (0, 180) degrees (got 180)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"panorama\"\nfov_deg = 90\n")),
            "t.toml:5:11: camera.fov_deg: `fov_deg` does not apply to an equirectangular panorama (it spans 360° × 180°)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"omnimax\"\nfov_deg = 90\n")),
            "t.toml:5:11: camera.fov_deg: `fov_deg` does not apply to camera \"omnimax\" \
             (its keys: type, eye, look_at, up)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"pinhole\"\nheight = 2\n")),
            "t.toml:5:10: camera.height: `height` does not apply to camera \"pinhole\" \
             (its keys: type, eye, look_at, up, fov_deg)"
        );
        assert_eq!(
            e(&format!("{AT}type = \"panorama\"\nup = [0, 0, -3]\n")),
            "t.toml:5:6: camera.up: must not be parallel to the view direction"
        );
        assert_eq!(
            e(&format!("{AT}type = \"dome\"\n")),
            "t.toml:4:8: camera.type: unknown camera type \"dome\" \
             (cameras: pinhole, orthographic, fisheye, omnimax, panorama)"
        );
        assert_eq!(
            e("type = \"omnimax\"\neye = [0, 1, 5]\nlook_at = [0, 1, 5]\n"),
            "t.toml:4:11: camera.look_at: must differ from eye"
        );
    }
}
