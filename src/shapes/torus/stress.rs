//! Solver stress test: each solver's nearest torus hit against a slow, careful reference.
//!
//! Reference: f(t) = F(o + t·d) evaluated straight from the implicit equation (never the
//! quartic's coefficients), with f′ = ∇F·d and f″ = dᵀ(∇∇F)d. The box interval is cut
//! into a fine grid plus the point t_c = −(o·d)/|d|² where f‴ (linear in t) vanishes, so
//! f″ is monotone in each cell; bisection of f″'s sign change splits a cell into pieces
//! where f′ is monotone, bisection of f′ into pieces where f is monotone, and a sign
//! change of f there is bisected to adjacent floats. That finds every root, however
//! close two of them are, up to the rounding of F itself.
//!
//! Rays, seeded per index: 10% passing 10^[−9, −3] of the size beside a singular point
//! (the horn's centre, the spindle's lemon tips; for a ring a point of the axis); 45%
//! from a shell around the torus towards random points of the box, with non-unit
//! directions (|d| in [0.2, 5]); 10% from 100–1000 sizes away; 15% from inside the box
//! (often inside the tube) in random directions; 20% grazing: tangent to the tube at a
//! random surface point, offset along the normal by ±10^[−10, −2] of the size
//! (near-double roots, hits and misses).
//!
//! A wrong answer is a hit/miss disagreement, or nearest distances differing by more
//! than `fp::ROOT_CHECK_REL` of the size.

use super::Torus;
use crate::math::fp::{ROOT_CHECK_REL, T_HIT_MIN};
use crate::math::roots::PolySolver;
use crate::math::{Ray, Vec3};
use crate::shapes::testing::Rng;

const SOLVERS: [PolySolver; 3] = [PolySolver::ClosedForm, PolySolver::Laguerre, PolySolver::Sturm];

/// Grid cells across the box interval of each ray.
const CELLS: usize = 512;

/// f, f′, f″ along a ray.
struct Along<'a> {
    torus: &'a Torus,
    o: Vec3,
    d: Vec3,
}

impl Along<'_> {
    fn f(&self, t: f64) -> f64 {
        self.torus.implicit(self.o + self.d * t)
    }
    fn f1(&self, t: f64) -> f64 {
        self.torus.gradient(self.o + self.d * t).dot(self.d)
    }
    fn f2(&self, t: f64) -> f64 {
        let p = self.o + self.d * t;
        let (big, small) = (self.torus.major, self.torus.minor);
        let s = p.length_squared() + big * big - small * small;
        let d = self.d;
        4.0 * s * d.length_squared() + 8.0 * p.dot(d).powi(2) - 8.0 * big * big * (d.x * d.x + d.z * d.z)
    }
}

/// The root of `g` in [a, b] where g(a), g(b) are non-zero with opposite signs, to
/// adjacent floats.
fn bisect(g: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let neg_a = g(a) < 0.0;
    loop {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            return m;
        }
        let gm = g(m);
        if gm == 0.0 {
            return m;
        }
        if (gm < 0.0) == neg_a {
            a = m;
        } else {
            b = m;
        }
    }
}

/// [a, b] split at the sign change of `g` (monotone there), if any.
fn split(g: impl Fn(f64) -> f64, a: f64, b: f64) -> ([f64; 3], usize) {
    let (ga, gb) = (g(a), g(b));
    if ga != 0.0 && gb != 0.0 && (ga < 0.0) != (gb < 0.0) {
        ([a, bisect(&g, a, b), b], 3)
    } else {
        ([a, b, b], 2)
    }
}

/// The reference nearest hit in (T_HIT_MIN, ∞).
fn reference(torus: &Torus, ray: &Ray) -> Option<f64> {
    let (t0, t1) = torus.bounds().slab(ray, ray.dir.recip(), f64::INFINITY)?;
    let along = Along { torus, o: ray.origin, d: ray.dir };
    let tc = -ray.origin.dot(ray.dir) / ray.dir.length_squared();
    // The first root > T_HIT_MIN in [a, b], where f″ is monotone.
    let cell = |a: f64, b: f64| -> Option<f64> {
        let (p2, n2) = split(|t| along.f2(t), a, b);
        for j in 0..n2 - 1 {
            let (p1, n1) = split(|t| along.f1(t), p2[j], p2[j + 1]);
            for k in 0..n1 - 1 {
                let (x, y) = (p1[k], p1[k + 1]);
                let (fx, fy) = (along.f(x), along.f(y));
                let root = if fx == 0.0 {
                    Some(x)
                } else if fy == 0.0 {
                    Some(y)
                } else if (fx < 0.0) != (fy < 0.0) {
                    Some(bisect(|t| along.f(t), x, y))
                } else {
                    None
                };
                if let Some(r) = root.filter(|&r| r > T_HIT_MIN) {
                    return Some(r);
                }
            }
        }
        None
    };
    let mut prev = t0;
    for i in 1..=CELLS {
        let next = if i == CELLS { t1 } else { t0 + (t1 - t0) * (i as f64 / CELLS as f64) };
        if tc > prev && tc < next {
            if let Some(r) = cell(prev, tc) {
                return Some(r);
            }
            prev = tc;
        }
        if let Some(r) = cell(prev, next) {
            return Some(r);
        }
        prev = next;
    }
    None
}

/// The seeded test ray number `i`.
fn test_ray(torus: &Torus, seed: u64, i: u64) -> Ray {
    // SplitMix-finalised seed per ray, so streams of neighbouring rays do not overlap.
    let mut z = seed ^ i.wrapping_mul(0xD1B5_4A32_D192_ED03);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    let mut rng = Rng(z ^ (z >> 31));
    let (big, small) = (torus.major, torus.minor);
    let l = big + small;
    let b = torus.bounds();
    let in_box = |rng: &mut Rng| b.min + (b.max - b.min) * Vec3::new(rng.next(), rng.next(), rng.next());
    let kind = rng.next();
    if kind < 0.10 {
        // Near a singular point (horn: the centre; spindle: the lemon tips; ring: a point
        // of the axis inside the hole), passing 10^[−9, −3] of the size beside it.
        let y0 = if small >= big { (small * small - big * big).sqrt() } else { small * (2.0 * rng.next() - 1.0) };
        let sign = if rng.next() < 0.5 { -1.0 } else { 1.0 };
        let s0 = Vec3::new(0.0, sign * y0, 0.0);
        let w = rng.dir();
        let side = rng.dir().cross(w).normalize();
        let miss = l * 10f64.powf(-9.0 + 6.0 * rng.next());
        let o = s0 + side * miss - w * l * (0.5 + 2.0 * rng.next());
        return Ray::new(o, w * (0.5 + rng.next()));
    }
    if kind < 0.55 {
        let o = rng.dir() * l * (1.2 + 3.0 * rng.next());
        let d = (in_box(&mut rng) - o).normalize() * (0.2 + 4.8 * rng.next());
        Ray::new(o, d)
    } else if kind < 0.65 {
        let o = rng.dir() * l * 10f64.powf(2.0 + rng.next());
        Ray::new(o, (in_box(&mut rng) - o).normalize())
    } else if kind < 0.80 {
        Ray::new(in_box(&mut rng), rng.dir() * (0.5 + rng.next()))
    } else {
        let (u, v) = (std::f64::consts::TAU * rng.next(), std::f64::consts::TAU * rng.next());
        let n = Vec3::new(v.cos() * u.cos(), v.sin(), v.cos() * u.sin());
        let p = Vec3::new(big * u.cos(), 0.0, big * u.sin()) + n * small;
        let r = rng.dir();
        let w = (r - n * r.dot(n)).normalize();
        let sign = if rng.next() < 0.5 { -1.0 } else { 1.0 };
        let delta = sign * l * 10f64.powf(-10.0 + 8.0 * rng.next());
        let o = p + n * delta - w * l * (0.5 + 2.0 * rng.next());
        Ray::new(o, w)
    }
}

/// Wrong answers per solver, reference hits, and the largest |Δt|·|d|/size among the
/// agreeing hits, over rays `seed`-numbered 0..n.
pub(super) fn run(major: f64, minor: f64, seed: u64, n: u64) -> ([u64; 3], u64, [f64; 3]) {
    let threads = std::thread::available_parallelism().map_or(1, |t| t.get()) as u64;
    let chunk = n.div_ceil(threads);
    let parts: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|k| {
                s.spawn(move || {
                    let tori = SOLVERS.map(|s| Torus::new(major, minor).with_solver(s));
                    let l = major + minor;
                    let mut wrong = [0u64; 3];
                    let mut worst = [0f64; 3];
                    let mut hits = 0;
                    for i in k * chunk..((k + 1) * chunk).min(n) {
                        let ray = test_ray(&tori[0], seed, i);
                        let want = reference(&tori[0], &ray);
                        hits += want.is_some() as u64;
                        for (j, t) in tori.iter().enumerate() {
                            let got = t.intersect(&ray, f64::INFINITY).map(|h| h.t);
                            match (want, got) {
                                (Some(a), Some(b)) => {
                                    let dt = (a - b).abs() * ray.dir.length() / l;
                                    if dt > ROOT_CHECK_REL {
                                        wrong[j] += 1;
                                    } else {
                                        worst[j] = worst[j].max(dt);
                                    }
                                }
                                (None, None) => {}
                                _ => wrong[j] += 1,
                            }
                        }
                    }
                    (wrong, hits, worst)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut total = ([0u64; 3], 0u64, [0f64; 3]);
    for (w, h, m) in parts {
        for j in 0..3 {
            total.0[j] += w[j];
            total.2[j] = total.2[j].max(m[j]);
        }
        total.1 += h;
    }
    total
}

/// Ring, horn and spindle tori.
const KINDS: [(&str, f64, f64); 4] =
    [("ring", 2.0, 0.5), ("horn", 1.0, 1.0), ("spindle", 1.0, 1.6), ("thin", 10.0, 0.05)];

/// Nanoseconds per `intersect` for each solver, single-threaded, over `n` test rays.
fn timing(major: f64, minor: f64, n: u64) -> [f64; 3] {
    let tori = SOLVERS.map(|s| Torus::new(major, minor).with_solver(s));
    let rays: Vec<Ray> = (0..n).map(|i| test_ray(&tori[0], 0x7133, i)).collect();
    tori.map(|t| {
        let start = std::time::Instant::now();
        let hits = rays.iter().filter(|r| t.intersect(r, f64::INFINITY).is_some()).count();
        std::hint::black_box(hits);
        start.elapsed().as_secs_f64() * 1e9 / n as f64
    })
}

/// Runs the reference comparison and prints its counts. `laguerre_bound`, per kind, is the
/// most wrong answers Laguerre may give (known near-misses of the horn's singular point
/// and the spindle's tips); the default solver and the closed form (which scenes choose,
/// as the peers' primitives scene does) must give none.
fn report(n: u64, seed: u64, laguerre_bound: Option<[u64; 4]>) {
    let default = SOLVERS.iter().position(|&s| s == PolySolver::default()).unwrap();
    let closed = SOLVERS.iter().position(|&s| s == PolySolver::ClosedForm).unwrap();
    let laguerre = SOLVERS.iter().position(|&s| s == PolySolver::Laguerre).unwrap();
    for (k, (name, big, small)) in KINDS.into_iter().enumerate() {
        let (wrong, hits, worst) = run(big, small, seed, n);
        println!(
            "{name:8} R={big} r={small}: {n} rays, {hits} reference hits; wrong answers \
             closed_form {} laguerre {} sturm {}; worst agreeing |dt|/size {:.1e} {:.1e} {:.1e}",
            wrong[0], wrong[1], wrong[2], worst[0], worst[1], worst[2]
        );
        if n >= 1_000_000 {
            let ns = timing(big, small, 200_000);
            println!("{name:8} ns per intersect: closed_form {:.0} laguerre {:.0} sturm {:.0}", ns[0], ns[1], ns[2]);
        }
        assert_eq!(wrong[default], 0, "{name}: the default solver must make no mistakes");
        assert_eq!(wrong[closed], 0, "{name}: the closed form must make no mistakes");
        if let Some(b) = laguerre_bound {
            assert!(wrong[laguerre] <= b[k], "{name}: Laguerre {} wrong, at most {} known", wrong[laguerre], b[k]);
        }
    }
}

#[test]
fn solvers_agree_with_the_reference() {
    // On this seed Laguerre takes 116 horn and 19 spindle near-misses as hits (README,
    // "Intersection routines on hard rays": 5702 and 982 in 10⁶ rays).
    report(20_000, 0x5EED, Some([0, 116, 19, 0]));
}

/// `cargo test --release --lib -- --ignored --nocapture million` prints the counts
/// (another seed: `PRISM_STRESS_SEED=<u64>` in the environment).
#[test]
#[ignore]
fn solvers_agree_with_the_reference_million() {
    let seed = std::env::var("PRISM_STRESS_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0x5EED);
    report(1_000_000, seed, None);
}
