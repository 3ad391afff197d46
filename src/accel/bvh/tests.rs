//! Tests of the BVH: queries against brute force, degenerate inputs, determinism.

use super::*;
use crate::shapes::testing::Rng;

fn sphere_hit(c: Vec3, r: f64, ray: &Ray, t_max: f64) -> Option<Hit> {
    let s = crate::shapes::Sphere::new(c, r);
    s.intersect(ray, t_max)
}

#[test]
fn empty_and_single() {
    let bvh = Bvh::build(&[]);
    let r = Ray::new(Vec3::ZERO, Vec3::X);
    assert!(bvh.traverse_nearest(&r, f64::INFINITY, |_, _| unreachable!()).is_none());
    assert!(!bvh.traverse_any(&r, f64::INFINITY, |_, _| unreachable!()));
    let one = Bvh::build(&[Aabb::new(Vec3::splat(1.0), Vec3::splat(2.0))]);
    assert_eq!(one.node_count(), 1);
    let r = Ray::new(Vec3::ZERO, Vec3::ONE);
    let h = one.traverse_nearest(&r, f64::INFINITY, |p, _| Some(Hit { prim: p, ..Hit::at(1.5) }));
    assert_eq!(h.map(|(p, h)| (p, h.t)), Some((0, 1.5)));
}

#[test]
fn spheres_nearest_and_any_match_brute_force() {
    let mut rng = Rng(21);
    let spheres: Vec<(Vec3, f64)> = (0..500)
        .map(|_| {
            let c = Vec3::new(rng.next(), rng.next(), rng.next()) * 20.0 - Vec3::splat(10.0);
            (c, 0.05 + 0.5 * rng.next())
        })
        .collect();
    let boxes: Vec<Aabb> = spheres.iter().map(|&(c, r)| Aabb::new(c - Vec3::splat(r), c + Vec3::splat(r))).collect();
    let bvh = Bvh::build(&boxes);
    assert_eq!(bvh.prim_count(), 500);
    assert!(bvh.node_count() < 2 * 500);
    for _ in 0..5000 {
        let o = rng.dir() * 15.0 * rng.next();
        let ray = Ray::new(o, rng.dir() * (0.5 + rng.next()));
        let t_max = if rng.next() < 0.5 { f64::INFINITY } else { 10.0 * rng.next() };
        let brute = spheres
            .iter()
            .enumerate()
            .filter_map(|(i, &(c, r))| sphere_hit(c, r, &ray, t_max).map(|h| (i as u32, h.t)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let got = bvh
            .traverse_nearest(&ray, t_max, |p, tm| {
                let (c, r) = spheres[p as usize];
                sphere_hit(c, r, &ray, tm)
            })
            .map(|(p, h)| (p, h.t));
        assert_eq!(got, brute);
        let any = bvh.traverse_any(&ray, t_max, |p, tm| {
            let (c, r) = spheres[p as usize];
            sphere_hit(c, r, &ray, tm).is_some()
        });
        assert_eq!(any, brute.is_some());
    }
}

#[test]
fn unbounded_and_coincident_primitives() {
    // Three boxes at one spot (centroids coincide: one leaf), an infinite one, an empty.
    let b = Aabb::new(Vec3::ZERO, Vec3::ONE);
    let boxes = [b, b, b, Aabb::infinite(), Aabb::EMPTY, b, b, b, b, b];
    let bvh = Bvh::build(&boxes);
    assert_eq!(bvh.prim_count(), 8);
    let r = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
    let mut seen = Vec::new();
    bvh.traverse_nearest(&r, f64::INFINITY, |p, _| {
        seen.push(p);
        None
    });
    seen.sort();
    assert_eq!(seen, vec![0, 1, 2, 3, 5, 6, 7, 8, 9]);
    // Axis-parallel ray with its origin on a box face: no NaN, still visited.
    let flat = Bvh::build(&[Aabb::new(Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 1.0, 1.0))]);
    let r = Ray::new(Vec3::new(0.0, 0.5, 1.0), Vec3::X);
    assert!(flat.traverse_any(&r, f64::INFINITY, |_, _| true));
}

#[test]
fn deep_skewed_input_stays_within_the_stack() {
    // Exponentially spaced boxes drive the SAH towards a deep, list-like tree.
    let boxes: Vec<Aabb> = (0..2000)
        .map(|i| {
            let x = 1.02f64.powi(i);
            Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x * 1.01, 1.0, 1.0))
        })
        .collect();
    let bvh = Bvh::build(&boxes);
    let r = Ray::new(Vec3::new(-1.0, 0.5, 0.5), Vec3::X);
    let mut n = 0;
    bvh.traverse_nearest(&r, f64::INFINITY, |_, _| {
        n += 1;
        None
    });
    assert_eq!(n, 2000);
}

/// The box primitive of the brute-force tests: hit where the ray enters it, or where it
/// leaves it when the origin is inside, strictly within `(0, t_max)`.
fn box_hit(b: &Aabb, ray: &Ray, t_max: f64) -> Option<f64> {
    let (t0, t1) = b.slab(ray, Vec3::ONE / ray.dir, f64::INFINITY)?;
    let t = if t0 > 0.0 { t0 } else { t1 };
    (t > 0.0 && t < t_max).then_some(t)
}

/// Random boxes: mostly small, some flat (zero extent on one axis), some large, a few
/// with f32-exact corners (so node bounds coincide with them exactly).
fn random_boxes(rng: &mut Rng, n: usize) -> Vec<Aabb> {
    (0..n)
        .map(|i| {
            let c = Vec3::new(rng.next(), rng.next(), rng.next()) * 20.0 - Vec3::splat(10.0);
            let mut h = Vec3::new(rng.next(), rng.next(), rng.next()) * if i % 40 == 0 { 4.0 } else { 0.4 };
            if i % 7 == 0 {
                h[i % 3] = 0.0;
            }
            let b = Aabb::new(c - h, c + h);
            if i % 5 == 0 {
                let f = |v: Vec3| Vec3::new(v.x as f32 as f64, v.y as f32 as f64, v.z as f32 as f64);
                Aabb::new(f(b.min), f(b.max))
            } else {
                b
            }
        })
        .collect()
}

/// Rays of every kind: random, axis-parallel (±0 components), from inside a box, from a
/// box's corner or face along that face, with finite and infinite `t_max`.
fn random_ray(rng: &mut Rng, boxes: &[Aabb], k: usize) -> (Ray, f64) {
    let b = boxes[(rng.next() * boxes.len() as f64) as usize];
    let inside = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
    let mut d = rng.dir() * (0.5 + rng.next());
    let o = match k % 5 {
        0 => rng.dir() * 15.0 * rng.next(),
        1 => inside,
        2 => {
            // Along an axis (with a signed zero elsewhere), from anywhere.
            let a = (rng.next() * 3.0) as usize;
            let s = if rng.next() < 0.5 { -1.0 } else { 1.0 };
            d = Vec3::ZERO * -s;
            d[a] = s * (0.5 + rng.next());
            if rng.next() < 0.5 {
                inside
            } else {
                rng.dir() * 12.0
            }
        }
        3 => {
            // From the box's lower corner, along one of its faces' planes.
            let a = (rng.next() * 3.0) as usize;
            d[a] = 0.0;
            b.min
        }
        _ => Vec3::new(inside.x, inside.y, -20.0),
    };
    let t_max = if rng.next() < 0.6 { f64::INFINITY } else { 15.0 * rng.next() };
    (Ray::new(o, d), t_max)
}

#[test]
fn boxes_nearest_and_any_match_brute_force() {
    let boxes = random_boxes(&mut Rng(5), 3000);
    let (tri, scene) =
        (Bvh::build(&boxes), Bvh::build_with_traversal_cost(&boxes, crate::scene::SCENE_BVH_TRAVERSAL_COST));
    // The scene's cheaper node visit splits more (smaller leaves, more nodes).
    assert!(scene.node_count() > tri.node_count(), "{} vs {}", scene.node_count(), tri.node_count());
    for bvh in [tri, scene] {
        nearest_and_any_match_brute_force(&bvh, &boxes);
    }
}

fn nearest_and_any_match_brute_force(bvh: &Bvh, boxes: &[Aabb]) {
    let mut rng = Rng(6);
    assert_eq!(bvh.prim_count(), 3000);
    let (mut hits, mut visited) = (0, 0usize);
    for k in 0..20_000 {
        let (ray, t_max) = random_ray(&mut rng, boxes, k);
        let brute = (0..boxes.len())
            .filter_map(|i| box_hit(&boxes[i], &ray, t_max).map(|t| (i as u32, t)))
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
        // Ties (several boxes with the same t) are broken by index, as the brute force does.
        let got = bvh.traverse_nearest(&ray, t_max, |p, tm| {
            visited += 1;
            box_hit(&boxes[p as usize], &ray, tm).map(|t| Hit { prim: p, ..Hit::at(t) })
        });
        let got = got.map(|(p, h)| {
            let tied = (0..boxes.len() as u32).find(|&i| box_hit(&boxes[i as usize], &ray, t_max) == Some(h.t));
            (tied.unwrap_or(p), h.t)
        });
        assert_eq!(got, brute, "ray {k}: {ray:?}, t_max {t_max}");
        let any = bvh.traverse_any(&ray, t_max, |p, tm| box_hit(&boxes[p as usize], &ray, tm).is_some());
        assert_eq!(any, brute.is_some(), "ray {k}");
        // The slot walks agree with the index walks.
        let order = bvh.prim_order();
        let slots = bvh.traverse_nearest_slots(&ray, t_max, |s, tm| {
            box_hit(&boxes[order[s] as usize], &ray, tm).map(|t| Hit { prim: order[s], ..Hit::at(t) })
        });
        assert_eq!(slots.map(|(_, h)| h.t), brute.map(|b| b.1), "ray {k}");
        let any_slots =
            bvh.traverse_any_slots(&ray, t_max, |s, tm| box_hit(&boxes[order[s] as usize], &ray, tm).is_some());
        assert_eq!(any_slots, brute.is_some());
        hits += brute.is_some() as usize;
    }
    // The rays are a real mix, and the tree culls: far fewer tests than brute force.
    assert!(hits > 5_000 && hits < 19_000, "{hits}");
    assert!(visited < 20_000 * 100, "{visited}");
}

/// Every node's child boxes hold their subtrees, every primitive sits in one leaf, and the
/// leaf boxes hold their primitives' boxes.
fn check_structure(bvh: &Bvh, boxes: &[Aabb]) {
    let lane_box = |n: &Node, l: usize| Aabb {
        min: Vec3::new(n.bounds[0][l] as f64, n.bounds[2][l] as f64, n.bounds[4][l] as f64),
        max: Vec3::new(n.bounds[1][l] as f64, n.bounds[3][l] as f64, n.bounds[5][l] as f64),
    };
    let holds = |outer: &Aabb, inner: &Aabb| inner.min.cmpge(outer.min).all() && inner.max.cmple(outer.max).all();
    let mut seen = vec![0u32; boxes.len()];
    let mut stack = vec![(0usize, bvh.bounds())];
    while let Some((i, parent)) = stack.pop() {
        let n = &bvh.nodes[i];
        for l in 0..LANES {
            let b = lane_box(n, l);
            if b.min.x > b.max.x {
                assert_eq!(n.count[l], 0);
                continue;
            }
            assert!(holds(&parent, &b));
            if n.count[l] > 0 {
                let start = n.child[l] as usize;
                for &p in &bvh.prims[start..start + n.count[l] as usize] {
                    seen[p as usize] += 1;
                    assert!(holds(&b, &boxes[p as usize]));
                }
            } else {
                assert!(n.child[l] as usize > i);
                stack.push((n.child[l] as usize, b));
            }
        }
    }
    assert!(seen.iter().all(|&s| s == 1));
}

#[test]
fn wide_structure_holds_every_primitive_once() {
    let mut rng = Rng(77);
    let boxes = random_boxes(&mut rng, 5000);
    let bvh = Bvh::build(&boxes);
    check_structure(&bvh, &boxes);
    // Collapsing eight ways leaves well under half as many nodes as primitives.
    assert!(bvh.node_count() < boxes.len() / 2, "{}", bvh.node_count());
    assert!(holds_all(&bvh.bounds(), &boxes));
}

fn holds_all(outer: &Aabb, boxes: &[Aabb]) -> bool {
    boxes.iter().all(|b| b.min.cmpge(outer.min).all() && b.max.cmple(outer.max).all())
}

#[test]
fn build_is_the_same_whatever_the_thread_count() {
    // Large enough for the parallel levels of the build.
    let mut rng = Rng(3);
    let boxes = random_boxes(&mut rng, 60_000);
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let one = pool(1).install(|| Bvh::build(&boxes));
    for threads in [2, 3, 8] {
        let other = pool(threads).install(|| Bvh::build(&boxes));
        assert!(one == other, "{threads} threads build another tree");
    }
    assert_eq!(Bvh::build(&boxes), one);
    check_structure(&one, &boxes);
}

#[test]
fn slab_test_is_conservative_for_grazing_rays() {
    // Boxes with f32 corners (no padding, so no slack but the test's own), far from the
    // origin of coordinates so the f32 origin carries a large rounding error, and rays that
    // start near them and touch them exactly at a face point, an edge or a corner.
    let mut rng = Rng(12);
    let mut misses = 0;
    for k in 0..200_000 {
        let scale = [1.0, 1000.0, 1e6][k % 3];
        let c = (Vec3::new(rng.next(), rng.next(), rng.next()) - 0.5) * scale;
        let h = Vec3::new(rng.next(), rng.next(), rng.next()) * 2.0 + Vec3::splat(0.01);
        let f = |v: Vec3| Vec3::new(v.x as f32 as f64, v.y as f32 as f64, v.z as f32 as f64);
        let b = Aabb::new(f(c - h), f(c + h));
        let mut n = Node::EMPTY;
        n.set_lane(k % 4, &b, 0, 1);
        // A point on the surface: one (face), two (edge) or three (corner) coordinates on
        // a bound, the others inside.
        let mut p = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
        let on = 1 + k % 3;
        let first = (rng.next() * 3.0) as usize;
        for j in 0..on {
            let a = (first + j) % 3;
            p[a] = if rng.next() < 0.5 { b.min[a] } else { b.max[a] };
        }
        // From outside (in front of a face the point lies on) or from inside.
        let a = first;
        let out = if p[a] == b.min[a] { -1.0 } else { 1.0 };
        let mut o = p + rng.dir() * 3.0 * rng.next();
        if k % 2 == 0 {
            o[a] = p[a] + out * (0.1 + rng.next());
        } else {
            o = b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next()) * 0.98 + (b.max - b.min) * 0.01;
        }
        let d = p - o;
        if d == Vec3::ZERO {
            continue;
        }
        // The ray reaches p at t = 1; t_max = 1 must still let it in.
        let r = SlabRay::new(&Ray::new(o, d));
        let (mask, t) = r.enter(&n, f32_up(1.0));
        if mask != 1 << (k % 4) || t[k % 4] as f64 > 1.0 {
            misses += 1;
        }
    }
    assert_eq!(misses, 0);
}

#[test]
fn f32_rounding_to_the_safe_side_matches_next_up_and_down() {
    let reference_down = |x: f64| {
        let f = x as f32;
        if f as f64 > x {
            f.next_down()
        } else {
            f
        }
    };
    let reference_up = |x: f64| {
        let f = x as f32;
        if (f as f64) < x {
            f.next_up()
        } else {
            f
        }
    };
    let mut xs = vec![0.0, -0.0, 1e-300, -1e-300, 1e-45, -1e-45, 1.0, -1.0, 0.1, -0.1, 3e38, -3e38, 4e38, -4e38];
    xs.extend([f64::INFINITY, f64::NEG_INFINITY, f32::MAX as f64, f32::MIN_POSITIVE as f64 * 0.5]);
    let mut rng = Rng(7);
    for _ in 0..100_000 {
        let e = (rng.next() * 80.0 - 40.0) as i32;
        xs.push((rng.next() * 2.0 - 1.0) * 10f64.powi(e));
    }
    for x in xs {
        let (d, u) = (f32_down(x), f32_up(x));
        let (bd, bu) = f32_bracket(x);
        assert_eq!((bd.to_bits(), bu.to_bits()), (d.to_bits(), u.to_bits()), "bracket {x:e}");
        assert_eq!(d.to_bits(), reference_down(x).to_bits(), "down {x:e}");
        assert_eq!(u.to_bits(), reference_up(x).to_bits(), "up {x:e}");
        assert!(d as f64 <= x && u as f64 >= x, "{x:e}");
    }
}

#[test]
fn simd_slab_test_equals_the_lane_by_lane_one_bit_for_bit() {
    // Random child boxes (some empty, some flat, some unbounded) against random rays,
    // among them axis-parallel ones (1/d = ±∞, and 0·∞ = NaN on face planes), rays from
    // face planes and every t_max from 0 to ∞: the same mask and entry distances.
    let mut rng = Rng(31);
    let mut checked = 0;
    let mut avx = 0;
    for k in 0..20_000 {
        let mut n = Node::EMPTY;
        for l in 0..LANES {
            if rng.next() < 0.1 {
                continue; // an unused lane
            }
            let c = Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - Vec3::splat(2.0);
            let mut h = Vec3::new(rng.next(), rng.next(), rng.next()) * 0.7;
            if rng.next() < 0.1 {
                h[k % 3] = 0.0; // flat
            }
            let mut b = Aabb::new(c - h, c + h);
            if rng.next() < 0.03 {
                b.max[(k + 1) % 3] = f64::INFINITY;
            }
            n.set_lane(l, &b, l as u32, 1);
        }
        let mut o = Vec3::new(rng.next(), rng.next(), rng.next()) * 6.0 - Vec3::splat(3.0);
        // Aimed at a random point of the boxes' region, so many lanes are hit.
        let aim = Vec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - Vec3::splat(2.0);
        let mut d = if k % 3 == 0 { rng.dir() } else { aim - o };
        if k % 5 == 0 {
            d[k % 3] = 0.0;
        }
        if k % 7 == 0 {
            d[(k + 2) % 3] = -0.0;
        }
        if k % 11 == 0 {
            o[k % 3] = n.bounds[2 * (k % 3)][k % LANES] as f64; // on a lower face plane
        }
        let t_max = match k % 4 {
            0 => f32::INFINITY,
            1 => 0.0,
            _ => rng.next() as f32 * 8.0,
        };
        let r = SlabRay::new(&Ray::new(o, d));
        let (m, t) = r.enter(&n, t_max);
        let (ms, ts) = r.enter_scalar(&n, t_max);
        assert_eq!(m, ms, "ray {k}");
        assert_eq!(t.map(f32::to_bits), ts.map(f32::to_bits), "ray {k}");
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX, just checked.
            let (m8, t8) = unsafe { r.enter8(&n, t_max) };
            assert_eq!(m8, ms, "ray {k}, AVX");
            assert_eq!(t8.map(f32::to_bits), ts.map(f32::to_bits), "ray {k}, AVX");
            avx += 1;
        }
        checked += m.count_ones();
    }
    assert!(checked > 2_000, "{checked}");
    // Said, so that a CI machine without AVX shows that the AVX test was not compared.
    eprintln!("the AVX node test compared on {avx} rays");
}

#[test]
fn simd_slab_ray_equals_the_scalar_one_bit_for_bit() {
    // Origins and directions of every kind: ordinary, tiny (subnormal in f32), huge (beyond
    // f32), exact f32 values, ±0 (1/d = ±∞), ±∞.
    let special = [0.0, -0.0, 1.0, -1.0, 0.1, -0.1, 1e-40, -1e-40, 1e-300, -1e-300, 3.5e38, -3.5e38, 1e300, -1e300];
    let special = special.into_iter().chain([f64::INFINITY, f64::NEG_INFINITY, f32::MAX as f64, 0.5f32 as f64]);
    let special: Vec<f64> = special.collect();
    let mut rng = Rng(77);
    let pick = |rng: &mut Rng| {
        if rng.next() < 0.3 {
            special[(rng.next() * special.len() as f64) as usize % special.len()]
        } else {
            let e = (rng.next() * 60.0 - 30.0) as i32;
            (rng.next() * 2.0 - 1.0) * 10f64.powi(e)
        }
    };
    for _ in 0..200_000 {
        let o = Vec3::new(pick(&mut rng), pick(&mut rng), pick(&mut rng));
        let d = Vec3::new(pick(&mut rng), pick(&mut rng), pick(&mut rng));
        let ray = Ray { origin: o, dir: d };
        let (a, b) = (SlabRay::new(&ray), SlabRay::new_scalar(&ray));
        let bits = |v: &[f32; 4]| [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
        assert_eq!(bits(&a.o_near), bits(&b.o_near), "{o} {d}");
        assert_eq!(bits(&a.o_far), bits(&b.o_far), "{o} {d}");
        assert_eq!(bits(&a.inv_dir), bits(&b.inv_dir), "{o} {d}");
        assert_eq!(a.near, b.near, "{o} {d}");
    }
}
