//! Dispersion, Fresnel, absorption and media through the Whitted tree, checked against
//! analytic optics (Snell's law, the prism's minimum deviation, Beer-Lambert) without
//! Python. validation/ checks the same facts against outside references.

use prism::cli::record_tree;
use prism::integrator::ray_tree::{Recorder, TreeNode};
use prism::integrator::RayKind;
use prism::loader::{glasses, load, load_str};
use prism::math::{Ray, Vec3};
use prism::optics::ior::Ior;
use prism::scene::Scene;
use std::path::Path;

fn bk7() -> Ior {
    glasses::builtin().get("N-BK7").unwrap().ior.clone()
}

fn child(rec: &Recorder, n: &TreeNode, kind: RayKind) -> Vec<usize> {
    n.children.iter().map(|&c| c as usize).filter(|&c| rec.nodes[c].kind == kind).collect()
}

fn rot(v: Vec3, deg: f64) -> Vec3 {
    // Rotate about +z (counter-clockwise).
    let (s, c) = deg.to_radians().sin_cos();
    Vec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// The angle between two vectors, accurate near 0 (atan2 of |a×b| and a·b; acos loses
/// half the digits there).
fn angle(a: Vec3, b: Vec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// Snell's law in vector form, for checking.
fn snell(d: Vec3, n: Vec3, eta: f64) -> Vec3 {
    let c = -d.dot(n);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    eta * d + (eta * c - k.sqrt()) * n
}

fn prism_scene() -> Scene {
    load(Path::new("validation/scenes/prism_bk7.toml")).unwrap()
}

/// The exit ray of a ray entering the validation prism's left face, per wavelength.
fn exit_direction(sc: &Scene, ray: &Ray, lambda: f64) -> Vec3 {
    let (rec, _) = record_tree(sc, ray, Some(lambda));
    let root = &rec.nodes[0];
    let inside = child(&rec, root, RayKind::Refracted);
    assert_eq!(inside.len(), 1);
    let out = child(&rec, &rec.nodes[inside[0]], RayKind::Refracted);
    assert_eq!(out.len(), 1, "the internal ray leaves through the right face");
    rec.nodes[out[0]].direction
}

// Left face of the validation prism: from the apex (0, 1) to (−1, 1 − √3); outward normal
// (−cos 30°, sin 30°).
fn left_normal() -> Vec3 {
    Vec3::new(-(3f64.sqrt()) / 2.0, 0.5, 0.0)
}
fn right_normal() -> Vec3 {
    Vec3::new(3f64.sqrt() / 2.0, 0.5, 0.0)
}

/// A ray hitting the left face's midpoint at incidence `deg` (measured from the normal,
/// turned towards the base).
fn ray_at_incidence(deg: f64) -> Ray {
    let n = left_normal();
    let mid = Vec3::new(-0.5, 1.0 - 3f64.sqrt() / 2.0, 0.0);
    let d = rot(-n, deg);
    Ray::new(mid - d * 3.0, d)
}

#[test]
fn prism_minimum_deviation_matches_the_formula() {
    let sc = prism_scene();
    let ior = bk7();
    for lambda in [400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0] {
        let n = ior.n(lambda);
        let a = 60f64.to_radians();
        let theta = (n * (a / 2.0).sin()).asin();
        let ray = ray_at_incidence(theta.to_degrees());
        let out = exit_direction(&sc, &ray, lambda);
        let dev = angle(ray.dir, out);
        let expect = 2.0 * (n * (a / 2.0).sin()).asin() - a;
        assert!((dev - expect).abs() < 1e-9, "{lambda} nm: {dev} vs {expect}");
    }
}

#[test]
fn prism_exit_direction_is_snell_applied_twice() {
    let sc = prism_scene();
    let ior = bk7();
    for lambda in [400.0, 550.0, 700.0] {
        let n = ior.n(lambda);
        let ray = ray_at_incidence(50.0);
        let inner = snell(ray.dir, left_normal(), 1.0 / n);
        let expect = snell(inner, -right_normal(), n);
        let got = exit_direction(&sc, &ray, lambda);
        assert!(angle(got, expect) < 1e-9, "{lambda} nm: {got} vs {expect}");
    }
    // Blue bends more than red: the deviation grows with n.
    let ray = ray_at_incidence(50.0);
    let d400 = angle(ray.dir, exit_direction(&sc, &ray, 400.0));
    let d700 = angle(ray.dir, exit_direction(&sc, &ray, 700.0));
    assert!(d400 > d700 + 1e-3);
}

#[test]
fn dispersive_glass_splits_a_packet_and_constant_glass_does_not() {
    let mut sc = prism_scene();
    sc.settings.wavelengths = 8;
    let ray = ray_at_incidence(45.0);
    let (rec, _) = record_tree(&sc, &ray, None);
    let refr = child(&rec, &rec.nodes[0], RayKind::Refracted);
    assert_eq!(refr.len(), 8, "one refracted ray per wavelength");
    for &r in &refr {
        assert_eq!(rec.nodes[r].wavelengths_nm.len(), 1);
    }
    // The same prism with a constant index: one refracted ray with all eight wavelengths.
    sc.materials[1].ior = Ior::Constant(1.5168);
    let (rec, _) = record_tree(&sc, &ray, None);
    let refr = child(&rec, &rec.nodes[0], RayKind::Refracted);
    assert_eq!(refr.len(), 1);
    assert_eq!(rec.nodes[refr[0]].wavelengths_nm.len(), 8);
    // RGB mode: the three channels split at their representative wavelengths.
    sc.materials[1].ior = bk7();
    sc.settings.mode = prism::scene::RenderMode::Rgb;
    let (rec, _) = record_tree(&sc, &ray, None);
    assert_eq!(child(&rec, &rec.nodes[0], RayKind::Refracted).len(), 3);
}

#[test]
fn rgb_lanes_split_by_a_prism_see_their_own_channel() {
    // In RGB mode the prism splits the packet into its three channels; each leaves the
    // prism and sees the background, which must give it its own channel. Before the
    // packets carried their channel, every split lane read the red one, so the green and
    // blue lanes of a blue background came back as its red.
    let mut sc = prism_scene();
    sc.settings.mode = prism::scene::RenderMode::Rgb;
    sc.settings.background =
        prism::spectrum::Spectrum::from_rgb([0.1, 0.5, 0.9], prism::spectrum::SpectrumKind::Illuminant);
    let bg = sc.settings.background.rgb();
    let (rec, _) = record_tree(&sc, &ray_at_incidence(45.0), None);
    let refr = child(&rec, &rec.nodes[0], RayKind::Refracted);
    assert_eq!(refr.len(), 3);
    let mut seen = [false; 3];
    for &r in &refr {
        let lambda = &rec.nodes[r].wavelengths_nm;
        let c = prism::spectrum::RGB_LANE_LAMBDA_NM.iter().position(|&l| *lambda == [l]).expect("one channel a lane");
        seen[c] = true;
        let out = child(&rec, &rec.nodes[r], RayKind::Refracted);
        assert_eq!(out.len(), 1, "channel {c} leaves through the right face");
        let exit = &rec.nodes[out[0]];
        assert!(exit.hit.is_none());
        assert_eq!(exit.radiance, vec![bg[c]], "channel {c}");
    }
    assert_eq!(seen, [true; 3]);
}

#[test]
fn split_tolerance_keeps_close_wavelengths_together() {
    let mut sc = prism_scene();
    sc.settings.wavelengths = 8;
    let ray = ray_at_incidence(45.0);
    // The spread of the refracted directions, from Snell's law and N-BK7's indices at the
    // packet's wavelengths (the tree's eight midpoints, 389.4 … 800.6 nm): lanes 0 and 7
    // bend furthest apart, 0.4262° (7.44e-3 rad) at 45°.
    let (rec, _) = record_tree(&sc, &ray, None);
    let lambdas = rec.nodes[0].wavelengths_nm.clone();
    assert_eq!(lambdas.len(), 8);
    let dir_of = |l: f64| snell(ray.dir.normalize(), left_normal(), 1.0 / bk7().n(l));
    let spread = angle(dir_of(lambdas[0]), dir_of(lambdas[7]));
    assert!((spread - 7.439e-3).abs() < 1e-5, "{spread}");
    let s6 = angle(dir_of(lambdas[0]), dir_of(lambdas[6]));
    assert!(s6 < 0.95 * spread, "{s6} {spread}"); // 0.94: lanes 0-6 stay within 0.99·spread
                                                  // Just above the spread every lane stays in one ray; just below it, lane 7 leaves
                                                  // the group of lanes 0-6 (a tolerance in the wrong unit fails one or the other).
    sc.settings.split_tolerance = 1.01 * spread;
    let (rec, _) = record_tree(&sc, &ray, None);
    assert_eq!(child(&rec, &rec.nodes[0], RayKind::Refracted).len(), 1);
    sc.settings.split_tolerance = 0.99 * spread;
    let (rec, _) = record_tree(&sc, &ray, None);
    let refr = child(&rec, &rec.nodes[0], RayKind::Refracted);
    let lanes: Vec<usize> = refr.iter().map(|&r| rec.nodes[r].wavelengths_nm.len()).collect();
    assert_eq!(lanes, [7, 1]);
}

#[test]
fn fresnel_weights_conserve_energy_at_an_interface() {
    let sc = prism_scene();
    for deg in [0.0, 30.0, 60.0, 85.0] {
        let (rec, _) = record_tree(&sc, &ray_at_incidence(deg), Some(550.0));
        let root = &rec.nodes[0];
        let r = &rec.nodes[child(&rec, root, RayKind::Reflected)[0]];
        let t = &rec.nodes[child(&rec, root, RayKind::Refracted)[0]];
        // A pure dielectric (r_s = 0, r_t = 1): the reflected weight is R and the refracted
        // T, both from Hecht's amplitudes here (not prism's Fresnel code), so R + T = 1
        // is checked against the transmission amplitudes, not by construction.
        let n = bk7().n(550.0);
        let (want_r, want_t) = hecht(deg, 1.0, n);
        assert!((r.weight[0] - want_r).abs() < 1e-12, "{deg}°: R {} vs {want_r}", r.weight[0]);
        assert!((t.weight[0] - want_t).abs() < 1e-12, "{deg}°: T {} vs {want_t}", t.weight[0]);
        assert!((want_r + want_t - 1.0).abs() < 1e-12);
        if deg == 0.0 {
            // Normal incidence: R = ((n − 1)/(n + 1))², 0.042388 for N-BK7 at 550 nm
            // (n = 1.518522 from SCHOTT's Sellmeier coefficients).
            assert!((n - 1.518_522).abs() < 1e-6, "{n}");
            assert!((r.weight[0] - 0.042_388).abs() < 1e-6, "{}", r.weight[0]);
        }
    }
}

/// Unpolarised R and T from n1 into n2 at `deg` incidence, from the Fresnel amplitudes
/// (Hecht, Optics, eqs. 4.42-4.45): r⊥, r∥, t⊥, t∥, and T = (n₂cosθₜ/n₁cosθᵢ)·(t⊥² + t∥²)/2.
fn hecht(deg: f64, n1: f64, n2: f64) -> (f64, f64) {
    let (si, ci) = deg.to_radians().sin_cos();
    let ct = (1.0 - (n1 / n2 * si).powi(2)).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    let ts = 2.0 * n1 * ci / (n1 * ci + n2 * ct);
    let tp = 2.0 * n1 * ci / (n2 * ci + n1 * ct);
    ((rs * rs + rp * rp) / 2.0, n2 * ct / (n1 * ci) * (ts * ts + tp * tp) / 2.0)
}

#[test]
fn total_internal_reflection_sends_everything_back() {
    // From inside the prism, a steep ray at the right face: past the critical angle of
    // BK7 (41.2° at 550 nm) nothing is refracted and the reflected weight is the parent's.
    let sc = prism_scene();
    let c = Vec3::new(0.0, 0.0, 0.0);
    let n = right_normal();
    let d = rot(n, 50.0); // 50° from the face normal
    let ray = Ray::new(c, d);
    let (rec, _) = record_tree(&sc, &ray, Some(550.0));
    let root = &rec.nodes[0];
    assert!(!root.hit.as_ref().unwrap().entering);
    assert!(child(&rec, root, RayKind::Refracted).is_empty());
    let r = &rec.nodes[child(&rec, root, RayKind::Reflected)[0]];
    assert_eq!(r.weight[0], 1.0);
}

const SLAB: &str = r#"
[render]
background = 1.0
ambient = 0.0
max_depth = 4
min_weight = 0.0
[camera]
eye = [0, 0, 5]
look_at = [0, 0, 0]
[materials.dye]
transmit = 1.0
ior = 1.0
absorption = { color = [0.5, 0.5, 0.5], distance = 1.0 }
[[object]]
shape = "box"
min = [-1, -1, -1]
max = [1, 1, 1]
material = "dye"
"#;

#[test]
fn beer_lambert_through_a_slab() {
    // Index 1: no refraction, no Fresnel; transmittance 0.5 per unit over 2 units: 0.25.
    let sc = load_str(SLAB, "slab.toml", Path::new(".")).unwrap();
    for mode in [prism::scene::RenderMode::Rgb, prism::scene::RenderMode::Spectral] {
        let mut sc = sc.clone();
        sc.settings.mode = mode;
        let (rec, _) = record_tree(&sc, &Ray::new(Vec3::new(0.0, 0.0, 5.0), -Vec3::Z), None);
        let inside = &rec.nodes[child(&rec, &rec.nodes[0], RayKind::Refracted)[0]];
        let out = &rec.nodes[child(&rec, inside, RayKind::Refracted)[0]];
        assert!(out.hit.is_none());
        // The exit ray sees the background; the inner segment (length 2) attenuates it.
        let bg = out.radiance[0];
        // The inner ray starts ORIGIN_OFFSET_REL·(1 + |p|) ≈ 2e-9 inside the face, so its
        // path is that much shorter than 2: e^(ln 2 · 2e-9) − 1 ≈ 1.4e-9 relative.
        assert!((inside.radiance[0] / bg - 0.25).abs() < 1e-8, "{mode:?}: {}", inside.radiance[0] / bg);
    }
}

const NESTED: &str = r#"
[render]
ambient = 0.0
max_depth = 6
min_weight = 0.0
[camera]
eye = [0, 0, 10]
look_at = [0, 0, 0]
[materials.water]
transmit = 1.0
ior = 1.333
[materials.glass]
transmit = 1.0
ior = 1.5
[[object]]
shape = "sphere"
radius = 3.0
material = "water"
[[object]]
shape = "sphere"
radius = 1.0
material = "glass"
"#;

#[test]
fn nested_media_use_the_right_pair_of_indices() {
    let sc = load_str(NESTED, "nested.toml", Path::new(".")).unwrap();
    // A ray parallel to the axis at height 0.5: it crosses water's surface, then glass's.
    let ray = Ray::new(Vec3::new(0.0, 0.5, 10.0), -Vec3::Z);
    let (rec, _) = record_tree(&sc, &ray, Some(550.0));
    let water = &rec.nodes[child(&rec, &rec.nodes[0], RayKind::Refracted)[0]];
    let h = water.hit.as_ref().unwrap();
    assert!(h.entering && (h.point.length() - 1.0).abs() < 1e-12, "hits the glass sphere");
    let glass = &rec.nodes[child(&rec, water, RayKind::Refracted)[0]];
    // Snell with the water → glass pair, 1.333 → 1.5, not air → glass.
    let expect = snell(water.direction, h.normal, 1.333 / 1.5);
    assert!(angle(glass.direction, expect) < 1e-12);
    // Leaving the glass returns to water: exit direction obeys 1.5 → 1.333.
    let h2 = glass.hit.as_ref().unwrap();
    assert!(!h2.entering);
    let back = &rec.nodes[child(&rec, glass, RayKind::Refracted)[0]];
    let expect = snell(glass.direction, -h2.normal, 1.5 / 1.333);
    assert!(angle(back.direction, expect) < 1e-12);
}

const SHADOW: &str = r#"
[render]
ambient = 0.0
[camera]
eye = [0, 5, 0.01]
look_at = [0, 0, 0]
[[light]]
type = "directional"
direction = [0, -1, 0]
[materials.floor]
diffuse = 1.0
ambient = 0.0
[materials.clear]
transmit = 1.0
ior = 1.0
absorption = { color = 0.5, distance = 1.0 }
[[object]]
shape = "plane"
material = "floor"
[[object]]
shape = "box"
min = [-1, 1, -1]
max = [1, 2, 1]
material = "clear"
"#;

#[test]
fn shadow_feelers_through_transparent_objects_are_attenuated() {
    let mut sc = load_str(SHADOW, "shadow.toml", Path::new(".")).unwrap();
    // Straight down onto the floor under the box: the feeler crosses 1 unit of dye.
    let ray = Ray::new(Vec3::new(0.3, 0.5, 0.0), -Vec3::Y);
    let (rec, _) = record_tree(&sc, &ray, Some(550.0));
    let shadow = &rec.nodes[child(&rec, &rec.nodes[0], RayKind::Shadow)[0]];
    let lit = rec.nodes[0].radiance[0];
    assert!(!shadow.shadow.unwrap().2);
    // Unshadowed the floor would return E·1·cos 0 = E; through the dye, E/2.
    let e = sc.lights[0].emission().eval(550.0);
    // Origin offsets shorten the dyed path by about 1e-9 (see beer_lambert_through_a_slab).
    assert!((lit / e - 0.5).abs() < 1e-8, "{}", lit / e);
    sc.settings.opaque_shadows = true;
    let (rec, _) = record_tree(&sc, &ray, Some(550.0));
    assert_eq!(rec.nodes[0].radiance[0], 0.0);
}

/// Radiance and ray counts of camera ray (x, y) of `sc` for wavelengths `wl`, traced for
/// rendering (`NoTree`: exactly split packets go on as split bundles) and with the ray
/// tree recorder (every split lane traced as its own one-lane ray). The bundles' code runs
/// in its x86-64-v3 version where the CPU has one; its baseline version must give the
/// same bits (asserted here).
#[allow(clippy::type_complexity)]
fn both_ways<const L: usize>(
    sc: &Scene,
    x: f64,
    y: f64,
    wl: &prism::spectrum::SampledWavelengths<L>,
) -> ([u64; L], [u64; L], [u64; 2], [u64; 4], [u64; 4]) {
    use prism::integrator::{NoTree, Whitted};
    let ray = sc.camera.ray(x, y, sc.settings.width, sc.settings.height).unwrap();
    let mut fast = Whitted::new(sc, NoTree);
    let a = fast.radiance(&ray, wl);
    let base = Whitted::new(sc, NoTree).baseline_if(true).radiance(&ray, wl);
    assert_eq!(a.0.map(f64::to_bits), base.0.map(f64::to_bits), "the bundles' baseline version at ({x}, {y})");
    let mut slow = Whitted::new(sc, Recorder::default());
    let b = slow.radiance(&ray, wl);
    let kinds = |s: &prism::scene::Stats| [s.primary, s.shadow, s.reflected, s.refracted];
    (
        a.0.map(f64::to_bits),
        b.0.map(f64::to_bits),
        [fast.stats.bundled, slow.stats.bundled],
        kinds(&fast.stats),
        kinds(&slow.stats),
    )
}

#[test]
fn split_bundles_give_the_one_lane_rays_bits() {
    // The peers' glass scene: a dispersive prism, sphere and tinted (absorbing) box, split
    // exactly (split_tolerance 0), over a checkered floor, with transparent shadows. Every
    // lane of every camera ray over the picture must come back with the same bits whether
    // its split lanes are traced as bundles or one by one, with the same rays of each kind:
    // eight wavelengths, and the three RGB channels.
    use prism::spectrum::SampledWavelengths;
    let sc = load(Path::new("scenes/peers/glass.toml")).unwrap();
    let (w, h) = (sc.settings.width as f64, sc.settings.height as f64);
    let mut bundled = [0, 0];
    for j in 0..24 {
        for i in 0..32 {
            let (x, y) = ((i as f64 + 0.5) / 32.0 * w, (j as f64 + 0.5) / 24.0 * h);
            let u = ((i * 7 + j * 13) % 10) as f64 / 10.0 + 0.05;
            let (a, b, n, ka, kb) = both_ways(&sc, x, y, &SampledWavelengths::<8>::stratified(8, u));
            assert_eq!(a, b, "pixel ({x}, {y}), offset {u}");
            assert_eq!(ka, kb, "rays of each kind at ({x}, {y})");
            assert_eq!(n[1], 0, "the recorder traces no bundle");
            bundled[0] += n[0];
            let (a, b, n, ka, kb) = both_ways(&sc, x, y, &SampledWavelengths::<3>::rgb());
            assert_eq!(a, b, "pixel ({x}, {y}), RGB");
            assert_eq!(ka, kb, "RGB rays of each kind at ({x}, {y})");
            bundled[1] += n[0];
        }
    }
    // Most of these rays meet glass and split there: the bundles were used.
    assert!(bundled[0] > 5000 && bundled[1] > 2000, "{bundled:?} rays in bundles");
}
