//! Closed forms: the cubic (Cardano / Viète) and the quartic (Descartes through the
//! resolvent cubic), each root Newton-polished and near-double roots decided on the
//! polynomial (see the parent module).

use super::{polish, resolve_pair, Poly, Roots, POLISH_STEPS};
use crate::math::fp::{CLOSE_ROOTS_REL, NEAR_DOUBLE_REL, POLY_ZERO_REL};

/// Real roots of b·x + c (none if b = 0) or of a quadratic, into `out`; a near-double root
/// with a slightly negative discriminant is checked against `orig` (in x − `shift`).
fn push_quadratic(out: &mut Roots, a: f64, b: f64, c: f64, shift: f64, orig: &Poly) {
    if a == 0.0 {
        if b != 0.0 {
            out.push(-c / b - shift);
        }
        return;
    }
    match super::quadratic(a, b, c) {
        Some((x0, x1)) => {
            out.push(x0 - shift);
            out.push(x1 - shift);
        }
        None => {
            let disc = b * b - 4.0 * a * c;
            if -disc <= NEAR_DOUBLE_REL * (b * b + 4.0 * (a * c).abs()) {
                resolve_pair(orig, -0.5 * b / a - shift, out);
            }
        }
    }
}

/// Polish every root on `p` and sort. A root that polishing does not take to a zero of
/// p within rounding (`fp::POLY_ZERO_REL`), even with more steps, is not a root: it is
/// half of a complex pair
/// that rounding made real (a near-zero discriminant, or a near-double root of the
/// resolvent cubic that paired the quartic's roots wrongly), and Newton has slid it
/// towards the extremum between the pair. Each such extremum (once, `fp::CLOSE_ROOTS_REL`)
/// is decided by `resolve_pair`.
fn finish(out: Roots, p: &Poly) -> Roots {
    let near = |x: f64, y: f64| (x - y).abs() <= CLOSE_ROOTS_REL * x.abs().max(y.abs()).max(1.0);
    let mut good = Roots::EMPTY;
    let mut extrema = Roots::EMPTY;
    let mut dp = None;
    let is_root = |x: f64| p.eval(x).abs() <= POLY_ZERO_REL * p.eval_bound(x);
    for &x0 in out.iter() {
        let mut x = polish(p, x0, POLISH_STEPS);
        if !is_root(x) {
            // A poor start (digits lost to a large shift) may just need more steps.
            x = polish(p, x, 4 * POLISH_STEPS);
        }
        if is_root(x) {
            good.push(x);
        } else {
            let e = polish(dp.get_or_insert_with(|| p.derivative()), x, POLISH_STEPS);
            if !extrema.iter().any(|&f| near(f, e)) {
                extrema.push(e);
            }
        }
    }
    let mut out = good;
    for &e in extrema.iter() {
        let mut pair = Roots::EMPTY;
        resolve_pair(p, e, &mut pair);
        for &x in pair.iter() {
            if !good.iter().any(|&g| near(g, x)) {
                out.push(x);
            }
        }
    }
    out.sort();
    out
}

/// The monic cubic x³ + b x² + c x + d shifted by x = y − s to y³ + p y + q, kept as what
/// the closed forms use: s, h = q/2, t = p/3 and the discriminant h² + t³.
struct Depressed {
    s: f64,
    h: f64,
    t: f64,
    disc: f64,
}

fn depressed(b: f64, c: f64, d: f64) -> Depressed {
    let s = b / 3.0;
    let p = c - 3.0 * s * s;
    let q = d - s * (c - 2.0 * s * s);
    let (h, t) = (0.5 * q, p / 3.0);
    Depressed { s, h, t, disc: h * h + t * t * t }
}

/// Cardano for a positive discriminant: the one real root is u + v (in y), uv = −t; u is
/// the cube root without cancellation.
fn cardano(h: f64, t: f64, disc: f64) -> (f64, f64) {
    let big = (h.abs() + disc.sqrt()).cbrt();
    let u = if h > 0.0 { -big } else { big };
    (u, -t / u)
}

/// Viète for three real roots (t < 0): y = 2ρ cos(φ − 2πk/3), with ρ = √−t and
/// cos 3φ = −h/ρ³; returns (ρ, φ).
fn viete(h: f64, t: f64) -> (f64, f64) {
    let rho = (-t).sqrt();
    (rho, (-h / (rho * rho * rho)).clamp(-1.0, 1.0).acos() / 3.0)
}

/// Real roots of a x³ + b x² + c x + d (a quadratic or linear equation if a = 0).
pub fn cubic(a: f64, b: f64, c: f64, d: f64) -> Roots {
    let orig = Poly::new(&[d, c, b, a]);
    let mut out = Roots::EMPTY;
    if a == 0.0 {
        push_quadratic(&mut out, b, c, d, 0.0, &orig);
        return finish(out, &orig);
    }
    let (b, c, d) = (b / a, c / a, d / a);
    if d == 0.0 {
        out.push(0.0);
        push_quadratic(&mut out, 1.0, b, c, 0.0, &orig);
        return finish(out, &orig);
    }
    let Depressed { s, h, t, disc } = depressed(b, c, d);
    if disc > 0.0 {
        let (u, v) = cardano(h, t, disc);
        out.push(u + v - s);
        // The complex pair −(u+v)/2 ± i(√3/2)(u − v) may be a double root split by
        // rounding of the discriminant.
        if (u - v).abs() <= NEAR_DOUBLE_REL * (u.abs() + v.abs()) {
            resolve_pair(&orig, -0.5 * (u + v) - s, &mut out);
        }
    } else if t == 0.0 {
        // p = 0 and q = 0: triple root.
        for _ in 0..3 {
            out.push(-s);
        }
    } else {
        let (rho, phi) = viete(h, t);
        for k in 0..3 {
            let ang = phi - std::f64::consts::TAU * k as f64 / 3.0;
            out.push(2.0 * rho * ang.cos() - s);
        }
    }
    finish(out, &orig)
}

/// The largest real root of the resolvent z³ + b z² + c z + d (d < 0, so it has a positive
/// one), as `cubic(1, b, c, d).last()` gives it, without polishing the roots the quartic
/// does not use: the closed form's largest candidate alone is polished and, if it is a
/// root, returned. When the candidates cannot be trusted that way (a near-double complex
/// pair in the one-real-root case, whose resolved roots may lie above it, or a candidate
/// that polishing does not take to a root), the full `cubic` decides.
fn largest_resolvent_root(b: f64, c: f64, d: f64) -> f64 {
    let full = || cubic(1.0, b, c, d).last().copied().unwrap_or(0.0);
    if d == 0.0 {
        return full(); // −q² underflowed: the cubic's own case of a root at 0
    }
    let Depressed { s, h, t, disc } = depressed(b, c, d);
    let x0 = if disc > 0.0 {
        let (u, v) = cardano(h, t, disc);
        if (u - v).abs() <= NEAR_DOUBLE_REL * (u.abs() + v.abs()) {
            return full();
        }
        u + v - s
    } else if t == 0.0 {
        -s
    } else {
        // Viète's k = 0 root: cos(φ/3) with φ/3 ∈ [0, π/3] is the largest of the three.
        let (rho, phi) = viete(h, t);
        2.0 * rho * phi.cos() - s
    };
    let orig = Poly::new(&[d, c, b, 1.0]);
    let is_root = |x: f64| orig.eval(x).abs() <= POLY_ZERO_REL * orig.eval_bound(x);
    let mut x = polish(&orig, x0, POLISH_STEPS);
    if !is_root(x) {
        x = polish(&orig, x, 4 * POLISH_STEPS);
    }
    if is_root(x) {
        x
    } else {
        full()
    }
}

/// Real roots of a x⁴ + b x³ + c x² + d x + e (a cubic if a = 0).
pub fn quartic(a: f64, b: f64, c: f64, d: f64, e: f64) -> Roots {
    if a == 0.0 {
        return cubic(b, c, d, e);
    }
    let orig = Poly::new(&[e, d, c, b, a]);
    let (b, c, d, e) = (b / a, c / a, d / a, e / a);
    let mut out = Roots::EMPTY;
    if e == 0.0 {
        out = cubic(1.0, b, c, d);
        out.push(0.0);
        return finish(out, &orig);
    }
    // x = y − s gives y⁴ + p y² + q y + r.
    let s = 0.25 * b;
    let s2 = s * s;
    let p = c - 6.0 * s2;
    let q = d - s * (2.0 * c - 8.0 * s2);
    let r = e - s * (d - s * (c - 3.0 * s2));
    // Largest resolvent root, polished on the resolvent.
    let z = if q == 0.0 { 0.0 } else { largest_resolvent_root(2.0 * p, p * p - 4.0 * r, -q * q).max(0.0) };
    if z == 0.0 {
        // Biquadratic: y² = w with w² + p w + r = 0.
        let mut w = Roots::EMPTY;
        push_quadratic(&mut w, 1.0, p, r, 0.0, &Poly::new(&[r, p, 1.0]));
        for &wi in w.iter() {
            if wi >= 0.0 {
                let y = wi.sqrt();
                out.push(-y - s);
                out.push(y - s);
            } else if -wi <= NEAR_DOUBLE_REL * p.abs().max(r.abs().sqrt()) {
                // y² = w ≈ 0⁻: a double root at y = 0 that rounding made complex.
                resolve_pair(&orig, -s, &mut out);
            }
        }
        return finish(out, &orig);
    }
    let alpha = z.sqrt();
    let half = 0.5 * (p + z);
    let dq = 0.5 * q / alpha;
    let (mut beta, mut gamma) = (half - dq, half + dq);
    // βγ = r: the smaller constant from the larger one, free of cancellation.
    if beta.abs() > gamma.abs() {
        gamma = r / beta;
    } else if gamma != 0.0 {
        beta = r / gamma;
    }
    push_quadratic(&mut out, 1.0, alpha, beta, s, &orig);
    push_quadratic(&mut out, 1.0, -alpha, gamma, s, &orig);
    finish(out, &orig)
}

/// Every real root of `p` (degree at most 4) by the closed forms above.
pub fn closed_form(p: &Poly) -> Roots {
    let c = p.coeffs();
    match p.degree() {
        0 => Roots::EMPTY,
        1 => {
            let mut out = Roots::EMPTY;
            out.push(-c[0] / c[1]);
            out
        }
        2 => {
            let mut out = Roots::EMPTY;
            push_quadratic(&mut out, c[2], c[1], c[0], 0.0, p);
            finish(out, p)
        }
        3 => cubic(c[3], c[2], c[1], c[0]),
        4 => quartic(c[4], c[3], c[2], c[1], c[0]),
        _ => panic!("closed forms stop at degree 4"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_cases() {
        let r = cubic(1.0, -6.0, 11.0, -6.0);
        assert_eq!(r.len(), 3);
        for (g, e) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((g - e).abs() < 1e-14);
        }
        assert_eq!(&*cubic(2.0, 0.0, 0.0, -16.0), &[2.0]);
        let triple = cubic(1.0, -3.0, 3.0, -1.0);
        assert_eq!(triple.len(), 3);
        assert!(triple.iter().all(|x| (x - 1.0).abs() < 1e-5));
        // (x − 1)²(x + 2) = x³ − 3x + 2.
        let dbl = cubic(1.0, 0.0, -3.0, 2.0);
        assert_eq!(dbl.len(), 3, "{:?}", &*dbl);
        assert!((dbl[0] + 2.0).abs() < 1e-14 && (dbl[2] - 1.0).abs() < 1e-7);
    }

    /// The shortcut against `cubic(..).last()` on the resolvents of random quartics: well
    /// separated roots, close pairs and near-double roots (the quartic's roots drawn in
    /// clusters), over scales from 1e-3 to 1e3.
    #[test]
    fn the_largest_resolvent_root_is_the_cubics_largest() {
        use crate::shapes::testing::Rng;
        let mut rng = Rng(0x7E5017);
        let (mut same, mut n) = (0usize, 0usize);
        for k in 0..200_000 {
            let scale = 10f64.powf(6.0 * rng.next() - 3.0);
            // Four real roots, or two and a complex pair; clusters for near-double roots.
            let c0 = scale * (2.0 * rng.next() - 1.0);
            let spread = scale * 10f64.powf(-8.0 * rng.next());
            let roots: Vec<f64> = (0..4).map(|_| c0 + spread * (2.0 * rng.next() - 1.0)).collect();
            let mut poly = [1.0, 0.0, 0.0, 0.0, 0.0]; // descending: x⁴ + b x³ + c x² + d x + e
            if k % 3 == 0 {
                // (x² + αx + β)(x − r₀)(x − r₁) with a complex pair when α² < 4β.
                let (al, be) = (scale * (2.0 * rng.next() - 1.0), scale * scale * rng.next());
                let quad = [1.0, al, be];
                let lin = [1.0, -(roots[0] + roots[1]), roots[0] * roots[1]];
                poly = [0.0; 5];
                for i in 0..3 {
                    for j in 0..3 {
                        poly[i + j] += quad[i] * lin[j];
                    }
                }
            } else {
                for r in &roots {
                    for i in (1..5).rev() {
                        poly[i] -= r * poly[i - 1];
                    }
                }
            }
            let [_, b, c, d, e] = poly;
            let s = 0.25 * b;
            let s2 = s * s;
            let p = c - 6.0 * s2;
            let q = d - s * (2.0 * c - 8.0 * s2);
            let r = e - s * (d - s * (c - 3.0 * s2));
            if q == 0.0 {
                continue;
            }
            let (rb, rc, rd) = (2.0 * p, p * p - 4.0 * r, -q * q);
            let want = cubic(1.0, rb, rc, rd).last().copied().unwrap_or(0.0);
            let got = largest_resolvent_root(rb, rc, rd);
            n += 1;
            if got.to_bits() == want.to_bits() {
                same += 1;
                continue;
            }
            // Otherwise both are the top of a near-double pair: the same root to the
            // precision a double root has (√ε), and each a root of the resolvent.
            let res = Poly::new(&[rd, rc, rb, 1.0]);
            let at_zero = |x: f64| res.eval(x).abs() <= POLY_ZERO_REL * res.eval_bound(x);
            assert!(
                (got - want).abs() <= 1e-7 * want.abs().max(got.abs()) && at_zero(got),
                "{k}: {got} against {want}, resolvent [{rb}, {rc}, {rd}]"
            );
        }
        // Nearly always the very same bits.
        assert!(n > 180_000 && same as f64 >= 0.999 * n as f64, "{same} of {n}");
    }
}
