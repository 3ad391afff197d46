//! The binary's public behaviour: every scene renders small without NaN, one and two
//! threads give the same bytes, bad input gives one line and a non-zero exit, no partial
//! output.

use std::path::{Path, PathBuf};
use std::process::Command;

fn prism() -> Command {
    Command::new(env!("CARGO_BIN_EXE_prism"))
}

fn scenes() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["scenes", "scenes/cameras"]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).unwrap())
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    assert!(v.len() >= 2);
    v
}

fn run_ok(args: &[&str]) -> std::process::Output {
    let out = prism().args(args).output().unwrap();
    assert!(out.status.success(), "prism {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn read_exr(p: &Path) -> Vec<f32> {
    use exr::prelude::*;
    let img = read_first_rgba_layer_from_file(
        p,
        |res, _| vec![0f32; res.width() * res.height() * 3],
        |buf, pos, (r, g, b, _a): (f32, f32, f32, f32)| {
            let i = (pos.y() * 64 + pos.x()) * 3;
            if i + 2 < buf.len() {
                buf[i] = r;
                buf[i + 1] = g;
                buf[i + 2] = b;
            }
        },
    )
    .unwrap();
    img.layer_data.channel_data.pixels
}

#[test]
fn every_scene_renders_small_without_nan_or_infinity() {
    let dir = tempfile::tempdir().unwrap();
    for scene in scenes() {
        for mode in ["spectral", "rgb"] {
            let out = dir.path().join("s.exr");
            let s = scene.to_str().unwrap();
            run_ok(&[
                "render",
                s,
                "-o",
                out.to_str().unwrap(),
                "--width",
                "64",
                "--height",
                "48",
                "--spp",
                "1",
                "--mode",
                mode,
                "-q",
            ]);
            let px = read_exr(&out);
            assert_eq!(px.len(), 64 * 48 * 3);
            assert!(px.iter().all(|v| v.is_finite()), "{s} ({mode}) has a non-finite pixel");
            assert!(px.iter().any(|v| *v > 0.0), "{s} ({mode}) is black");
        }
    }
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let dir = tempfile::tempdir().unwrap();
    for scene in scenes() {
        let mut bytes = Vec::new();
        for t in ["1", "2"] {
            let out = dir.path().join(format!("t{t}.png"));
            run_ok(&[
                "render",
                scene.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--width",
                "48",
                "--height",
                "40",
                "--spp",
                "2",
                "--threads",
                t,
                "--seed",
                "7",
                "-q",
            ]);
            bytes.push(std::fs::read(&out).unwrap());
        }
        assert_eq!(bytes[0], bytes[1], "{}", scene.display());
    }
}

#[test]
fn showcase_renders_without_a_scene_and_stats_count_rays() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("show.png");
    let o = run_ok(&[
        "render",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "40",
        "--height",
        "30",
        "--spp",
        "1",
        "--stats",
        "-q",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    // One camera ray per pixel at 1 spp.
    assert!(err.contains("1200 primary"), "{err}");
    for k in ["shadow", "reflected", "refracted", "intersection tests", "Mrays/s"] {
        assert!(err.contains(k), "{err}");
    }
    assert!(out.exists());
    // How the samples went: the showcase (three cheap objects) and Scene A in pixel
    // packets with kernels, the sphereflake (a BVH) in packets asking the scene, and the
    // dispersion scene one ray at a time.
    assert!(err.contains("at 1 spp, pixel packets of 8, ") && err.contains("kernels"), "{err}");
    for (scene, how) in [
        ("scenes/dispersion.toml", "one ray at a time"),
        ("scenes/peers/scene_a.toml", "pixel packets of 8, "),
        ("scenes/sphereflake.toml", "pixel packets of 8, the scene's queries"),
    ] {
        let o =
            run_ok(&["render", scene, "-o", out.to_str().unwrap(), "--width", "16", "--height", "12", "--stats", "-q"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.lines().next().is_some_and(|l| l.contains(how)), "{scene}: {err}");
        if scene.contains("scene_a") {
            assert!(err.contains("kernels"), "{err}");
        }
    }
    // --no-packets: one ray at a time, the same bytes.
    let (a, b) = (dir.path().join("a.exr"), dir.path().join("b.exr"));
    let scene = "scenes/peers/scene_a.toml";
    let small = ["--width", "24", "--height", "18", "--spp", "3", "--stats", "-q"];
    run_ok(&[&["render", scene, "-o", a.to_str().unwrap()][..], &small[..]].concat());
    let o = run_ok(&[&["render", scene, "-o", b.to_str().unwrap(), "--no-packets"][..], &small[..]].concat());
    assert!(String::from_utf8_lossy(&o.stderr).contains("spp, one ray at a time"));
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

fn fails_with(args: &[&str], expect: &str) {
    let out = prism().args(args).output().unwrap();
    assert!(!out.status.success(), "{args:?} should fail");
    let err = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected, got {err:?}");
    assert!(lines[0].contains(expect), "{args:?}: {err:?} lacks {expect:?}");
    assert!(!err.contains("panicked"));
}

#[test]
fn bad_input_gives_one_line_and_no_output_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.png");
    let o = out.to_str().unwrap();
    fails_with(&["render", "missing.toml", "-o", o], "cannot read missing.toml");
    fails_with(&["render", "scenes/whitted1980.toml", "-o", dir.path().join("x.jpg").to_str().unwrap()], "--output");
    fails_with(&["render", "scenes/whitted1980.toml", "-o", "/nonexistent/dir/x.png"], "--output");
    fails_with(&["render", "-o", o, "--spp", "0"], "--spp");
    fails_with(&["render", "-o", o, "--mode", "grey"], "--mode");
    fails_with(&["render", "-o", o, "--bogus"], "--bogus");
    // A negative number is a bad value of its flag, not an unknown argument.
    fails_with(&["render", "-o", o, "--depth", "-1"], "invalid value '-1' for '--depth");
    fails_with(&["render", "-o", o, "--split-tolerance", "-0.1"], "invalid value '-0.1' for '--split-tolerance");
    fails_with(&["fresnel", "--n1", "-1", "--n2", "1.5"], "invalid value '-1' for '--n1");
    // A number echoed back is shown short, not as its 301 digits.
    fails_with(&["ior", "N-BK7", "--from", "1e300"], "--from/--to: need 0 < from <= to (got 1e300, 830)");
    fails_with(&["tree", "scenes/whitted1980.toml", "-o", o, "--pixel", "-1,5"], "--pixel");
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[[object]]\nshape = \"sphere\"\nradius = -2\n",
    )
    .unwrap();
    fails_with(&["render", bad.to_str().unwrap(), "-o", o], "bad.toml:6:10: object[0].radius: radius must be > 0");
    std::fs::write(&bad, "[camera]\neye = [0, 0, 5\n").unwrap();
    fails_with(&["render", bad.to_str().unwrap(), "-o", o], "bad.toml:2:");
    // Deeper than the stack is sized for: refused, from the scene and from the flag.
    std::fs::write(&bad, "[render]\nmax_depth = 10001\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n").unwrap();
    fails_with(
        &["render", bad.to_str().unwrap(), "-o", o],
        "bad.toml:2:13: render.max_depth: at most 10000 (got 10001)",
    );
    fails_with(&["render", "-o", o, "--depth", "10001"], "invalid value '10001' for '--depth");
    // Larger than a scene may ask for (each side alone is allowed): refused before a
    // buffer is made (65536x65536 aborted, 51.5 GB of tiles).
    fails_with(
        &["render", "-o", o, "--width", "65536", "--height", "65536"],
        "--width/--height: image too large (65536x65536: width·height above 2^28 pixels)",
    );
    fails_with(
        &["tree", "scenes/whitted1980.toml", "-o", o, "--pixel", "1,1", "--width", "65536", "--height", "4097"],
        "--width/--height: image too large",
    );
    std::fs::write(&bad, "[render]\nwidth = 65536\nheight = 1\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n")
        .unwrap();
    fails_with(&["check", bad.to_str().unwrap(), "--height", "4097"], "--height: image too large (65536x4097:");
    std::fs::write(&bad, "[render]\nwidth = 65536\nheight = 4097\n[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n")
        .unwrap();
    fails_with(&["render", bad.to_str().unwrap(), "-o", o], "bad.toml:2:9: render.width: image too large");
    assert!(!out.exists(), "no partial output");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "only bad.toml remains");
}

#[test]
fn unwritable_output_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    // A directory where the image should go: the rename fails, the temporary is removed.
    let target = dir.path().join("img.png");
    std::fs::create_dir(&target).unwrap();
    std::fs::write(target.join("keep"), b"x").unwrap();
    fails_with(&["render", "-o", target.to_str().unwrap(), "--width", "8", "--height", "8", "-q"], "cannot write");
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn tree_json_has_the_documented_fields() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.json");
    // The centre pixel of whitted1980 at 64x48 looks between the spheres; a ray straight
    // at the glass sphere's centre is deterministic.
    run_ok(&[
        "tree",
        "scenes/whitted1980.toml",
        "--ray",
        "-0.45,1.0,5,0,0,-1",
        "-o",
        out.to_str().unwrap(),
        "--mode",
        "rgb",
    ]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let root = &v["root"];
    assert_eq!(root["kind"], "primary");
    for k in ["origin", "direction", "wavelengths_nm", "weight", "hit", "radiance", "children"] {
        assert!(root.get(k).is_some(), "missing {k}");
    }
    // The glass sphere (centre z = 1.2, r = 0.75) is hit head-on at t = 5 − 1.2 − 0.75.
    let t = root["hit"]["t"].as_f64().unwrap();
    assert!((t - 3.05).abs() < 1e-12, "{t}");
    assert_eq!(root["hit"]["entering"], true);
    let n = &root["hit"]["normal"];
    assert!((n[2].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let kinds: Vec<&str> = root["children"].as_array().unwrap().iter().map(|c| c["kind"].as_str().unwrap()).collect();
    assert!(kinds.contains(&"reflected") && kinds.contains(&"refracted"), "{kinds:?}");
    // Head-on, the light sits far outside the sphere's highlight, so no feeler leaves the
    // root (fp::FEELER_CUTOFF); the floor the rays reach below sends them.
    assert!(!kinds.contains(&"shadow"), "{kinds:?}");
    fn shadows(n: &serde_json::Value, out: &mut Vec<serde_json::Value>) {
        if n["kind"] == "shadow" {
            out.push(n.clone());
        }
        for c in n["children"].as_array().unwrap() {
            shadows(c, out);
        }
    }
    // A ray straight down at the floor (y = 0) far from the spheres: the checkerboard is
    // diffuse, so every light gets a feeler.
    run_ok(&["tree", "scenes/whitted1980.toml", "--ray", "3,1,3,0,-1,0", "-o", out.to_str().unwrap(), "--mode", "rgb"]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!((v["root"]["hit"]["t"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let mut found = Vec::new();
    shadows(&v["root"], &mut found);
    assert!(!found.is_empty());
    assert!(found.iter().all(|s| s["occluded"].is_boolean() && s["light"].is_u64()));
    fails_with(&["tree", "scenes/whitted1980.toml", "--pixel", "9999,0", "-o", out.to_str().unwrap()], "--pixel");
}

#[test]
fn a_fisheye_corner_pixel_is_the_background() {
    // scenes/cameras/fisheye.toml: background = [0.02, 0.02, 0.03]. At 64x48 the image
    // circle has radius 24 around (32, 24); the corners lie outside it, the centre sees the
    // room. RGB mode passes the background triple through unchanged.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("f.exr");
    run_ok(&[
        "render",
        "scenes/cameras/fisheye.toml",
        "-o",
        out.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "48",
        "--spp",
        "2",
        "--mode",
        "rgb",
        "-q",
    ]);
    let px = read_exr(&out);
    let at = |x: usize, y: usize| [px[(y * 64 + x) * 3], px[(y * 64 + x) * 3 + 1], px[(y * 64 + x) * 3 + 2]];
    let bg = [0.02f32, 0.02, 0.03];
    for (x, y) in [(0, 0), (63, 0), (0, 47), (63, 47), (8, 4)] {
        assert_eq!(at(x, y), bg, "pixel {x},{y}");
    }
    // Just inside the rim and at the centre: the room, not the background.
    for (x, y) in [(32, 24), (32, 1), (9, 24)] {
        assert_ne!(at(x, y), bg, "pixel {x},{y}");
    }
}

#[test]
fn compare_converge_and_check_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let small = ["--width", "24", "--height", "16", "-q"];
    let mut args = vec!["render", "scenes/dispersion.toml", "-o"];
    let a = p("a.exr");
    args.push(&a);
    args.extend_from_slice(&small);
    run_ok(&args);
    // Same scene, another wavelength strategy: a real difference, as numbers and a heat map.
    let b = p("b.png");
    let mut args_b = vec!["render", "scenes/dispersion.toml", "-o", &b, "--wavelengths", "2"];
    args_b.extend_from_slice(&["--wavelength-placement", "hero", "--wavelength-pdf", "visible"]);
    args_b.extend_from_slice(&small);
    run_ok(&args_b);
    let heat = p("heat.png");
    let out = run_ok(&["compare", &a, &b, "--diff", &heat]);
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("mean dE00") && table.contains("PSNR sRGB (dB)"), "{table}");
    assert!(std::path::Path::new(&heat).exists());
    let out = run_ok(&["compare", &a, &a, "--json"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "{\"mean_de00\": 0, \"p95_de00\": 0, \"max_de00\": 0, \"rmse_xyz\": 0, \"psnr_db\": null, \"pixels\": 384}\n"
    );
    let c = p("c.exr");
    run_ok(&["render", "scenes/dispersion.toml", "-o", &c, "--width", "20", "--height", "16", "-q"]);
    fails_with(&["compare", &a, &c], "compare: images differ in size: 24x16 against 20x16");
    fails_with(&["compare", &a, &p("missing.exr")], "missing.exr");
    fails_with(&["render", "-o", &a, "--wavelength-pdf", "gauss"], "--wavelength-pdf");
    fails_with(&["render", "-o", &a, "--split-tolerance=-1"], "--split-tolerance");

    let out = run_ok(&["check", "scenes/whitted1980.toml", "--mode", "auto"]);
    let plan = String::from_utf8_lossy(&out.stdout);
    assert!(plan.contains("mode: auto -> rgb, 3 lanes"), "{plan}");

    let rep = p("conv");
    run_ok(&["converge", "scenes/newton_prism.toml", "-o", &rep, "--quick", "--width", "16", "-q"]);
    for f in ["table.csv", "table.md", "report.md", "error_vs_time.png", "reference.png"] {
        assert!(dir.path().join("conv").join(f).exists(), "{f}");
    }
    let csv = std::fs::read_to_string(dir.path().join("conv/table.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 14, "{csv}");
    let cache: Vec<_> = std::fs::read_dir(dir.path().join("conv/cache")).unwrap().collect();
    assert_eq!(cache.len(), 1, "one cached reference");
}

/// scenes/whitted1980.toml's pinhole camera (eye, look_at, up Y, fov 38°), written out
/// independently of the library: the picture of continuous pixel (x, y) of world point p.
fn whitted1980_pixel_of(p: [f64; 3], w: f64, h: f64) -> (f64, f64) {
    let (eye, look) = ([0.0, 1.4, 5.5], [0.0, 0.9, 0.0]);
    let sub = |a: [f64; 3], b: [f64; 3]| [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let cross =
        |a: [f64; 3], b: [f64; 3]| [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
    let unit = |a: [f64; 3]| {
        let l = dot(a, a).sqrt();
        [a[0] / l, a[1] / l, a[2] / l]
    };
    let f = unit(sub(look, eye));
    let r = unit(cross(f, [0.0, 1.0, 0.0]));
    let u = cross(r, f);
    let half = (19f64).to_radians().tan();
    let d = sub(p, eye);
    let z = dot(d, f);
    let x = dot(d, r) / z / (half * w / h);
    let y = dot(d, u) / z / half;
    ((x + 1.0) * 0.5 * w, (1.0 - y) * 0.5 * h)
}

fn attr(tag: &str, name: &str) -> Option<f64> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    tag[i..].split('"').next()?.parse().ok()
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk.iter().filter(|&&c| c != b'=').fold(0u32, |a, &c| a << 6 | val(c) as u32) << (6 * pad);
        out.extend([(n >> 16) as u8, (n >> 8) as u8, n as u8].into_iter().take(3 - pad));
    }
    out
}

/// The JSON tree's nodes in creation order (the recorder's: depth first, children in order).
fn preorder(v: &serde_json::Value, out: &mut Vec<serde_json::Value>) {
    out.push(v.clone());
    for c in v["children"].as_array().unwrap() {
        preorder(c, out);
    }
}

#[test]
fn tree_svg_draws_the_glass_sphere_tree_where_the_camera_sees_it() {
    let dir = tempfile::tempdir().unwrap();
    let (json, svg) = (dir.path().join("t.json"), dir.path().join("t.svg"));
    // Pixel 75,75 of 160x120 looks into the glass sphere. At depth 1 the tree is: the
    // primary ray, one reflected ray (to the floor) and one refracted ray (to the sphere's
    // far side), each of those with its own feeler and no children. The primary hit sends
    // none: the light is far outside the glass's highlight (fp::FEELER_CUTOFF).
    let args = ["--pixel", "75,75", "--width", "160", "--height", "120", "--depth", "1", "--mode", "rgb", "--spp", "1"];
    let run = |o: &Path| {
        let mut a = vec!["tree", "scenes/whitted1980.toml", "-o", o.to_str().unwrap()];
        a.extend(args);
        run_ok(&a);
    };
    run(&json);
    run(&svg);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(s.starts_with("<?xml") && s.contains("<svg ") && s.trim_end().ends_with("</svg>"));
    // Every element is one line: self-closing, or a text element closed on that line.
    for line in s.lines().skip(2).filter(|l| *l != "</svg>") {
        assert!(line.starts_with('<') && (line.ends_with("/>") || line.ends_with("</text>")), "{line}");
    }
    let count = |kind: &str| {
        let key = format!("class=\"ray {kind}\" data-node=\"");
        let mut nodes: Vec<&str> =
            s.match_indices(&key).map(|(i, _)| s[i + key.len()..].split('"').next().unwrap()).collect();
        nodes.dedup();
        nodes.len()
    };
    assert_eq!([count("primary"), count("reflected"), count("refracted"), count("shadow")], [1, 1, 1, 2]);

    // The embedded render is a PNG of the requested size.
    let b64 = s.split("data:image/png;base64,").nth(1).unwrap().split('"').next().unwrap();
    let img = image::load_from_memory(&base64_decode(b64)).unwrap();
    assert_eq!((img.width(), img.height()), (160, 120));

    // Each hit dot sits where the camera sees the JSON's hit point.
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let mut nodes = Vec::new();
    preorder(&v["root"], &mut nodes);
    assert_eq!(nodes.len(), 5);
    let mut checked = 0;
    for (i, n) in nodes.iter().enumerate() {
        let Some(p) = n["hit"]["point"].as_array() else { continue };
        let p = [p[0].as_f64().unwrap(), p[1].as_f64().unwrap(), p[2].as_f64().unwrap()];
        let (ex, ey) = whitted1980_pixel_of(p, 160.0, 120.0);
        let key = format!("<circle class=\"hit\" data-node=\"{i}\"");
        let tag = s[s.find(&key).unwrap_or_else(|| panic!("no hit dot for node {i}"))..].split("/>").next().unwrap();
        let (x, y) = (attr(tag, "cx").unwrap(), attr(tag, "cy").unwrap());
        // The SVG rounds coordinates to 0.01 px.
        assert!(
            (x - ex).abs() <= 0.005 + 1e-9 && (y - ey).abs() <= 0.005 + 1e-9,
            "node {i}: ({x}, {y}) vs ({ex}, {ey})"
        );
        checked += 1;
    }
    // Primary, reflected and refracted rays all hit something.
    assert_eq!(checked, 3);
}

#[test]
fn tree_png_is_the_render_with_the_tree_drawn_on_it() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, tree) = (dir.path().join("plain.png"), dir.path().join("tree.png"));
    let size = ["--width", "160", "--height", "120", "--mode", "rgb", "--spp", "1", "--depth", "2"];
    let mut a = vec!["render", "scenes/whitted1980.toml", "-q", "-o", plain.to_str().unwrap()];
    a.extend(size);
    run_ok(&a);
    // A ray across the view along +x, at the height of the glass sphere's centre
    // (-0.45, 1, 1.2; r = 0.75): it hits the sphere at x = -1.2, and projects to a line from
    // its origin to that hit.
    let mut a = vec!["tree", "scenes/whitted1980.toml", "--ray", "-1.95,1.0,1.2,1,0,0", "-o", tree.to_str().unwrap()];
    a.extend(size);
    run_ok(&a);
    let p = image::open(&plain).unwrap().to_rgb8();
    let t = image::open(&tree).unwrap().to_rgb8();
    assert_eq!(t.dimensions(), (160, 120));
    let a = whitted1980_pixel_of([-1.95, 1.0, 1.2], 160.0, 120.0);
    let b = whitted1980_pixel_of([-1.2, 1.0, 1.2], 160.0, 120.0);
    assert!(a.0 > 0.0 && b.0 < 160.0, "{a:?} {b:?}");
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    assert!(len > 20.0, "{len}");
    let samples = 40;
    let differ = (1..samples)
        .filter(|&k| {
            let f = k as f64 / samples as f64;
            let (x, y) = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
            p.get_pixel(x as u32, y as u32) != t.get_pixel(x as u32, y as u32)
        })
        .count();
    assert_eq!(differ, samples - 1, "{differ} of {} samples along the primary ray changed", samples - 1);
    // Away from the tree, labels and legend the render shows through unchanged.
    let same = p.pixels().zip(t.pixels()).filter(|(a, b)| a == b).count();
    assert!(same as f64 > 0.4 * (160.0 * 120.0), "{same}");
}

#[test]
fn tree_output_kinds_and_views_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    let o = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    fails_with(&["tree", "scenes/whitted1980.toml", "--pixel", "1,1", "-o", &o("t.txt")], "--output");
    fails_with(&["tree", "scenes/whitted1980.toml", "--pixel", "1,1", "-o", &o("t.json"), "--view", "top"], "--view");
    // An orthographic view needs no render and outlines the scene's objects.
    let svg = o("top.svg");
    run_ok(&[
        "tree",
        "scenes/whitted1980.toml",
        "--pixel",
        "1,1",
        "-o",
        &svg,
        "--view",
        "top",
        "--width",
        "200",
        "--height",
        "150",
    ]);
    let s = std::fs::read_to_string(&svg).unwrap();
    assert!(!s.contains("<image") && s.contains("class=\"background\""));
    // Two spheres seen from above are two circles; the floor is face-on, so not drawn.
    assert_eq!(s.matches("<circle class=\"object\"").count(), 2);
    assert!(s.contains("class=\"scale\""));
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

#[test]
fn tree_svg_of_the_prism_colours_the_split_packet_by_wavelength() {
    let dir = tempfile::tempdir().unwrap();
    let (json, svg) = (dir.path().join("t.json"), dir.path().join("t.svg"));
    for o in [&json, &svg] {
        let mut a = vec!["tree", "scenes/newton_prism.toml", "--pixel", "318,180", "-o", o.to_str().unwrap()];
        if o == &svg {
            a.extend(["--view", "top"]);
        }
        run_ok(&a);
    }
    // The F2 prism is dispersive: the 16-wavelength packet splits into 16 refracted rays of
    // one wavelength each as it enters.
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let split: Vec<&serde_json::Value> =
        v["root"]["children"].as_array().unwrap().iter().filter(|c| c["kind"] == "refracted").collect();
    assert_eq!(split.len(), 16);
    assert!(split.iter().all(|c| c["wavelengths_nm"].as_array().unwrap().len() == 1));
    // Each is drawn in the hue of its wavelength (the black casing under every line aside):
    // blue below 490 nm, green from 500 to 565 nm, red above 600 nm.
    let s = std::fs::read_to_string(&svg).unwrap();
    let mut nodes = Vec::new();
    preorder(&v["root"], &mut nodes);
    let mut bands = [0; 3];
    for (i, n) in nodes.iter().enumerate().filter(|(_, n)| n["depth"] == 1 && n["kind"] == "refracted") {
        let key = format!("<polyline class=\"ray refracted\" data-node=\"{i}\"");
        let colour = s
            .lines()
            .filter(|l| l.starts_with(&key))
            .map(|l| l.split("stroke=\"#").nth(1).unwrap()[..6].to_string())
            .find(|c| c != "000000")
            .unwrap_or_else(|| panic!("node {i} not drawn"));
        let rgb: Vec<u8> = (0..3).map(|k| u8::from_str_radix(&colour[2 * k..2 * k + 2], 16).unwrap()).collect();
        let dominant = (0..3).max_by_key(|&k| rgb[k]).unwrap();
        let l = n["wavelengths_nm"][0].as_f64().unwrap();
        let band = if l < 490.0 {
            Some(2)
        } else if (500.0..565.0).contains(&l) {
            Some(1)
        } else if l > 600.0 {
            Some(0)
        } else {
            None
        };
        if let Some(b) = band {
            assert_eq!(dominant, b, "{l} nm drawn #{colour}");
            bands[b] += 1;
        }
    }
    assert!(bands.iter().all(|&b| b >= 2), "{bands:?}");
    assert!(s.contains("<text class=\"label\"") && s.contains(" nm</text>"));
}

/// Two facing mirrors with a tilted dispersive slab between them: a ray that meets the slab
/// splits into one ray per lane, and each bounces between the mirrors, through the slab,
/// until the depth runs out (the mirrors keep its whole weight).
const MIRROR_CORRIDOR: &str = "[render]\nwidth = 4\nheight = 4\nspp = 1\nmax_depth = 10000\n\
min_weight = 1e-300\nsplit_tolerance = 0.0\n[camera]\ntype = \"pinhole\"\neye = [0.0, 0.0, 0.0]\n\
look_at = [1.0, 0.0, 0.0]\nup = [0.0, 0.0, 1.0]\nfov_deg = 1.0\n[[light]]\ntype = \"point\"\n\
position = [0.0, 0.0, 0.5]\nintensity = 1.0\n[materials.mirror]\ndiffuse = 0.0\nreflect = 1.0\n\
[materials.glass]\ntransmit = 1.0\nior = \"N-BK7\"\nfresnel = \"none\"\n[[object]]\nshape = \"plane\"\n\
normal = [1.0, 0.0, 0.0]\noffset = 1.0\nmaterial = \"mirror\"\n[[object]]\nshape = \"plane\"\n\
normal = [1.0, 0.0, 0.0]\noffset = -1.0\nmaterial = \"mirror\"\n[[object]]\nshape = \"box\"\n\
min = [0.3, -5.0, -5.0]\nmax = [0.5, 5.0, 5.0]\nmaterial = \"glass\"\ntransform = [{ rotate = [0, 0, 1, 20] }]\n";

#[test]
fn the_deepest_tree_fits_the_stack() {
    // At the deepest depth allowed, every ray of the corridor goes down 10 000 levels: in
    // split bundles of 8, 64 and 3 lanes (RGB mode), and in the recorder's tree of one
    // camera ray, lane by lane. Each finishes, with the rays it should have.
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("corridor.toml");
    std::fs::write(&scene, MIRROR_CORRIDOR).unwrap();
    let (s, out) = (scene.to_str().unwrap(), dir.path().join("c.exr"));
    for (mode, lanes) in [("spectral", "8"), ("spectral", "64"), ("rgb", "3")] {
        let o = run_ok(&[
            "render",
            s,
            "-o",
            out.to_str().unwrap(),
            "--mode",
            mode,
            "--wavelengths",
            lanes,
            "--stats",
            "-q",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        // 16 camera rays, each split into its lanes, each lane 10 000 levels deep.
        let lanes: u64 = if mode == "rgb" { 3 } else { lanes.parse().unwrap() };
        let total = 16 + 16 * lanes * 10_000;
        assert!(err.contains(&format!("{total} total")), "{mode} {lanes}: {err}");
    }
    // The recorder's tree of one camera ray (on the calling thread it would overflow a
    // main thread's 8 MiB: `record_tree` traces on a thread of its own).
    let sc = prism::loader::load(&scene).unwrap();
    let ray = sc.camera.ray(2.0, 2.0, 4, 4).unwrap();
    for (mode, nodes) in
        [(prism::scene::RenderMode::Rgb, 1 + 3 * 10_000), (prism::scene::RenderMode::Spectral, 1 + 8 * 10_000)]
    {
        let mut sc = sc.clone();
        sc.settings.mode = mode;
        let (rec, _) = prism::cli::record_tree(&sc, &ray, None);
        assert_eq!(rec.nodes.len(), nodes, "{mode:?}");
        assert_eq!(rec.nodes.iter().map(|n| n.depth).max(), Some(10_000));
    }
    // And `prism tree` writes it: a document nesting 20 000 deep, made, printed and freed
    // on a stack that holds it, its size linear in the nodes (indented to every level, a
    // chain 2000 deep took 1 GB, and each parent copied its subtree). 12.8 MB here.
    let json = dir.path().join("c.json");
    run_ok(&["tree", s, "--pixel", "2,2", "--mode", "rgb", "-o", json.to_str().unwrap()]);
    let text = std::fs::read_to_string(&json).unwrap();
    assert_eq!(text.matches("\"kind\":").count(), 1 + 3 * 10_000);
    assert!(text.contains("\"depth\":10000,") && text.starts_with("{\n  \"mode\": \"rgb\",\n"));
    assert!(text.len() < 500 * (1 + 3 * 10_000), "{} bytes", text.len());
}

#[test]
fn a_zero_cut_traces_no_branch_of_zero_weight() {
    // `min_weight = 0` keeps every branch that carries weight. In the corridor the glass
    // has no Fresnel term, so its reflections weigh 0: traced, they doubled the rays at
    // each of the slab's faces (at 12 levels, 16 288 rays in RGB mode and 43 088 in spectral
    // mode); cut, every lane goes down its one path, as with the smallest positive cut.
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("corridor.toml");
    let text = MIRROR_CORRIDOR.replace("max_depth = 10000\nmin_weight = 1e-300", "max_depth = 12\nmin_weight = 0.0");
    assert_ne!(text, MIRROR_CORRIDOR);
    std::fs::write(&scene, text).unwrap();
    let out = dir.path().join("c.exr");
    for (mode, lanes) in [("spectral", 8u64), ("rgb", 3)] {
        let o =
            run_ok(&["render", scene.to_str().unwrap(), "-o", out.to_str().unwrap(), "--mode", mode, "--stats", "-q"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!(" {} total", 16 + 16 * lanes * 12)), "{mode}: {err}");
    }
}

#[test]
fn threads_a_deep_tree_cannot_have_are_one_error_line() {
    // Under a 600 MB address-space limit the render's threads cannot get the 672 MiB
    // stacks the corridor at depth 10 000 needs in 64-lane packets. Run on the calling
    // thread instead, as before, it overflowed that thread's stack and aborted; now the
    // command says so in one line and writes nothing.
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("corridor.toml");
    std::fs::write(&scene, MIRROR_CORRIDOR).unwrap();
    let s = scene.to_str().unwrap();
    let limited = |args: &[&str]| {
        let mut c = Command::new("sh");
        c.arg("-c").arg("ulimit -v 600000 && exec \"$0\" \"$@\"").arg(env!("CARGO_BIN_EXE_prism")).args(args);
        c.output().unwrap()
    };
    let out = dir.path().join("c.exr");
    let json = dir.path().join("c.json");
    for (args, expect) in [
        (
            vec!["render", s, "--mode", "spectral", "--wavelengths", "64", "-q", "-o", out.to_str().unwrap()],
            "render: cannot start its threads with stacks of 672 MiB each, which max_depth 10000 needs with 64-lane packets",
        ),
        (
            vec!["tree", s, "--pixel", "2,2", "--mode", "spectral", "--wavelengths", "64", "-o", json.to_str().unwrap()],
            "tree: cannot start a thread with a stack of 672 MiB, which max_depth 10000 needs with 64-lane packets",
        ),
    ] {
        let o = limited(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(expect), "{err}");
    }
    assert!(!out.exists() && !json.exists());
    // The same limit leaves room for a shallow render (on two threads, whatever the
    // machine: each thread's stack is 8 MiB and more).
    let png = dir.path().join("w.png");
    let o = limited(&[
        "render",
        "scenes/whitted1980.toml",
        "--width",
        "32",
        "--height",
        "24",
        "--threads",
        "2",
        "-q",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success() && png.exists(), "{}", String::from_utf8_lossy(&o.stderr));
}
