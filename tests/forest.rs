//! Instancing at scale: the forest's meshes are shared (two-level BVH, one copy of each
//! mesh), its triangle counts are what the OBJ files hold times the instances, and a small
//! forest renders the same instanced as flattened into world-space copies.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use prism::integrator::{NoTree, Whitted};
use prism::render::{self, RenderOptions};
use prism::scene::Scene;
use prism::shapes::Shape;
use prism::spectrum::SampledWavelengths;

fn forest_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/forest")
}

/// Triangles in an OBJ file of triangles, counted from its `f` lines.
fn obj_triangles(name: &str) -> u64 {
    let text = std::fs::read_to_string(forest_dir().join(name)).unwrap();
    text.lines()
        .filter(|l| l.starts_with("f "))
        .map(|l| {
            let n = l.split_whitespace().count() - 1;
            assert_eq!(n, 3, "the generator writes triangles only");
            1
        })
        .sum()
}

/// A small forest: a ground plane, a sun, and (file, material, scale, degrees about y, x, z)
/// instances, one of them a mirror so reflected rays cross instances too.
const PLANTS: &[(&str, &str, f64, f64, f64, f64)] = &[
    ("trunk", "bark", 1.2, 10.0, -3.0, 0.0),
    ("pine", "pine", 1.2, 10.0, -3.0, 0.0),
    ("trunk", "bark", 0.9, 200.0, 2.5, -2.0),
    ("oak", "mirror", 0.9, 200.0, 2.5, -2.0),
    ("trunk", "bark", 1.0, 77.0, 0.5, -7.0),
    ("oak", "oak", 1.0, 77.0, 0.5, -7.0),
    ("bush", "leaf", 1.3, 33.0, -0.5, 2.0),
    ("bush", "leaf", 0.8, 300.0, 4.0, 2.5),
    ("fern", "leaf", 1.5, 0.0, 1.5, 3.5),
    ("fern", "leaf", 1.1, 145.0, -4.0, 3.0),
    ("pine", "pine", 0.7, 260.0, -6.0, -5.0),
    ("trunk", "bark", 0.7, 260.0, -6.0, -5.0),
];

fn small_forest() -> Scene {
    let mut t = String::from(
        r#"
[render]
width = 72
height = 48
max_depth = 2
background = [0.45, 0.62, 0.9]
ambient = [0.5, 0.6, 0.8]
[camera]
eye = [0.0, 3.0, 8.0]
look_at = [0.0, 2.0, 0.0]
fov_deg = 65.0
[[light]]
type = "directional"
direction = [-0.5, -0.75, -0.45]
color = [1.0, 0.92, 0.8]
intensity = 2.6
[materials.ground]
diffuse = [0.22, 0.2, 0.1]
[materials.bark]
diffuse = [0.2, 0.12, 0.06]
[materials.pine]
diffuse = [0.04, 0.16, 0.06]
[materials.oak]
diffuse = [0.12, 0.33, 0.06]
specular = 0.2
[materials.leaf]
diffuse = [0.25, 0.45, 0.08]
[materials.mirror]
diffuse = 0.1
reflect = 0.8
[[object]]
shape = "plane"
material = "ground"
"#,
    );
    let dir = forest_dir();
    for (file, mat, s, deg, x, z) in PLANTS {
        t += &format!(
            "[[object]]\nshape = \"mesh\"\nfile = {:?}\nmaterial = \"{mat}\"\n\
             transform = [{{ scale = {s} }}, {{ rotate = [0, 1, 0, {deg}] }}, {{ translate = [{x}, 0, {z}] }}]\n",
            dir.join(format!("{file}.obj")).to_str().unwrap()
        );
    }
    prism::loader::load_str(&t, "small_forest.toml", Path::new(".")).unwrap()
}

#[test]
fn small_forest_shares_its_meshes_and_counts_triangles() {
    let sc = small_forest();
    let r = sc.geometry_report();
    assert_eq!(r.objects, 1 + PLANTS.len());
    assert_eq!(r.mesh_instances, PLANTS.len());
    assert_eq!(r.unique_meshes, 5);
    let names = ["trunk", "pine", "oak", "bush", "fern"];
    let unique: u64 = names.iter().map(|n| obj_triangles(&format!("{n}.obj"))).sum();
    let instanced: u64 = PLANTS.iter().map(|p| obj_triangles(&format!("{}.obj", p.0))).sum();
    assert_eq!(r.unique_triangles, unique);
    assert_eq!(r.instanced_triangles, instanced);
    // Two levels: every object naming trunk.obj holds the very same mesh (and BVH).
    let trunks: Vec<_> = sc
        .objects
        .iter()
        .filter_map(|o| match &o.shape {
            Shape::Mesh(m) if m.data().triangle_count() as u64 == obj_triangles("trunk.obj") => Some(m.data().clone()),
            _ => None,
        })
        .collect();
    assert_eq!(trunks.len(), 4);
    assert!(trunks.iter().all(|d| Arc::ptr_eq(d, &trunks[0])));
    assert!(sc.objects.iter().skip(1).all(|o| o.transform.is_some()));

    let mut flat = sc.clone();
    flat.flatten();
    let f = flat.geometry_report();
    // Ground, then one world-space mesh per material: bark, pine, oak, mirror, leaf.
    assert_eq!((f.objects, f.mesh_instances, f.unique_meshes), (6, 5, 5));
    assert_eq!((f.unique_triangles, f.instanced_triangles), (instanced, instanced));
    assert!(flat.objects.iter().all(|o| o.transform.is_none()));
    // Copies cost memory in proportion to the instances; sharing does not.
    assert!(f.total_bytes() > r.total_bytes());
}

/// Radiance through every pixel centre, instanced and flattened, in f64: the same up to
/// rounding (hits found in object space against world space).
#[test]
fn instanced_and_flattened_forests_render_the_same() {
    let inst = small_forest();
    let mut flat = inst.clone();
    flat.flatten();
    let (w, h) = (inst.settings.width, inst.settings.height);
    let wl = SampledWavelengths::<8>::stratified(8, 0.5);
    let mut ti = Whitted::new(&inst, NoTree);
    let mut tf = Whitted::new(&flat, NoTree);
    let mut plant_pixels = 0;
    let mut worst = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let ray = inst.camera.ray(x as f64 + 0.5, y as f64 + 0.5, w, h).unwrap();
            let a = ti.radiance(&ray, &wl);
            let b = tf.radiance(&ray, &wl);
            for i in 0..8 {
                let d = (a[i] - b[i]).abs() / a[i].abs().max(1.0);
                worst = worst.max(d);
            }
            let mut st = prism::scene::Stats::default();
            if inst.intersect(&ray, f64::INFINITY, &mut st).is_some_and(|hit| hit.object != 0) {
                plant_pixels += 1;
            }
        }
    }
    assert!(worst <= 1e-12, "largest relative difference {worst:e}");
    assert!(plant_pixels > (w * h) as usize / 4, "{plant_pixels} of {} pixels see plants", w * h);
    // Rays of every kind were traced, and as many in both scenes.
    assert!(ti.stats.reflected > 100 && ti.stats.shadow > 1000, "{:?}", ti.stats);
    assert_eq!(
        (ti.stats.primary, ti.stats.shadow, ti.stats.reflected),
        (tf.stats.primary, tf.stats.shadow, tf.stats.reflected)
    );

    // The renderer's images (stratified samples, f32 pixels): equal pixel for pixel
    // (measured: the f64 radiances above differ by at most 1.2e-16).
    let opts = RenderOptions { threads: Some(2), progress: false, single_rays: false, ..Default::default() };
    let mut a = inst.clone();
    a.settings.spp = 4;
    let mut b = flat.clone();
    b.settings.spp = 4;
    let (ia, ib) = (render::render(&a, &opts).image, render::render(&b, &opts).image);
    let differing = ia.pixels.iter().zip(&ib.pixels).filter(|(p, q)| p != q).count();
    let max_diff = ia
        .pixels
        .iter()
        .zip(&ib.pixels)
        .flat_map(|(p, q)| (0..3).map(move |c| (p[c] - q[c]).abs()))
        .fold(0.0, f32::max);
    assert_eq!(differing, 0, "{differing} pixels differ, by up to {max_diff:e}");
}

/// The committed forest: at least 4000 instances and more than 15 million triangles once
/// instanced, from five shared meshes, in a few MiB.
#[test]
fn the_forest_scene_is_instanced_at_scale() {
    let sc = prism::loader::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/forest.toml")).unwrap();
    let r = sc.geometry_report();
    assert!(r.mesh_instances >= 4000, "{}", r.mesh_instances);
    assert_eq!(r.unique_meshes, 5);
    let unique: u64 = ["trunk", "pine", "oak", "bush", "fern"].iter().map(|n| obj_triangles(&format!("{n}.obj"))).sum();
    assert_eq!(r.unique_triangles, unique);
    assert!(r.instanced_triangles > 15_000_000, "{}", r.instanced_triangles);
    assert!(r.total_bytes() < 16 << 20, "{} bytes", r.total_bytes());
}
