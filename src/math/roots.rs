//! Polynomial roots. Every solver returns the real roots in ascending order in a
//! fixed-size [`Roots`] (no heap allocation on the hot path); a multiple root is repeated.
//!
//! - [`quadratic`]: the cancellation-free form (Press et al., Numerical Recipes 3rd ed.
//!   §5.6): q = −½(b + sgn(b)·√(b² − 4ac)), t₁ = q/a, t₂ = c/q.
//! - [`cubic`]: the depressed cubic y³ + py + q; Cardano with the cancellation-free cube
//!   root when one root is real, Viète's trigonometric form when three are (NR §5.6); each
//!   root Newton-polished on the cubic as given.
//! - [`quartic`]: Descartes' factorisation of the depressed quartic y⁴ + py² + qy + r into
//!   (y² + αy + β)(y² − αy + γ) through the largest root z = α² of the resolvent cubic
//!   z³ + 2pz² + (p² − 4r)z − q² = 0 (the largest is the well-conditioned choice:
//!   Herbison-Evans, "Solving quartics and cubics for graphics", Graphics Gems V, 1995).
//!   That root is Newton-polished, so a small z keeps its relative accuracy and q/α stays
//!   exact; the smaller of β, γ comes from βγ = r; every root is Newton-polished on the
//!   quartic as given. POV-Ray's `source/core/math/polynomialsolver.cpp` (Vieta's form
//!   with fixed absolute "fudge factors") was the comparison; here every tolerance is
//!   relative.
//! - [`laguerre()`]: every complex root by Laguerre's method with deflation, the real ones
//!   kept (NR §9.5 `laguer` / `zroots`).
//! - [`sturm()`]: Sturm sequence, bisection on its sign-change count to isolate each root
//!   in an interval, safeguarded Newton to refine (any degree up to [`MAX_DEGREE`]).
//!
//! Near-double roots (tangent and grazing rays) are where the closed forms and Sturm
//! fail: rounding turns the zero discriminant of a double root negative and the pair
//! vanishes, or a Sturm remainder at rounding level merges two close roots. Such a
//! suspected pair is decided on p itself (`resolve_pair`): the extremum of p next to it is
//! located by Newton on p′; |p| there within Horner's rounding of zero
//! (`fp::POLY_ZERO_REL`) means a double root, otherwise the local parabola tells two
//! close real roots (bracketed and refined) from a complex pair. This judges the
//! polynomial as given, so callers should compute coefficients without needless
//! cancellation (the torus builds its constant term from a product of factors).
//! [`PolySolver`] selects an algorithm per shape.

mod closed;
mod laguerre;
mod sturm;

pub use closed::{closed_form, cubic, quartic};
pub use laguerre::laguerre;
pub use sturm::sturm;

use super::fp::{POLY_TRIM_REL, POLY_ZERO_REL, ROOT_REL_TOL};

/// Highest polynomial degree the solvers accept (implicit surfaces up to this degree).
pub const MAX_DEGREE: usize = 10;

/// Most Newton steps used to polish a closed-form root; polishing stops earlier, at the
/// first step that does not lower |p| (one or two steps for the torus's centred quartic,
/// more when a large shift x = y − b/4 cost the depressed roots digits).
const POLISH_STEPS: usize = 6;

/// Real roots of `a t² + b t + c = 0` in ascending order, or `None` if there are none.
/// A double root is returned twice. `a` must be non-zero.
#[inline]
pub fn quadratic(a: f64, b: f64, c: f64) -> Option<(f64, f64)> {
    debug_assert!(a != 0.0);
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let q = -0.5 * (b + s.copysign(b));
    if q == 0.0 {
        // b = 0 and c = 0: double root at 0.
        return Some((0.0, 0.0));
    }
    let (t0, t1) = (q / a, c / q);
    Some(if t0 <= t1 { (t0, t1) } else { (t1, t0) })
}

/// Up to [`MAX_DEGREE`] real roots, ascending; derefs to a slice.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Roots {
    r: [f64; MAX_DEGREE],
    n: usize,
}

impl Default for Roots {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl std::ops::Deref for Roots {
    type Target = [f64];
    #[inline]
    fn deref(&self) -> &[f64] {
        &self.r[..self.n]
    }
}

impl Roots {
    /// No roots.
    pub const EMPTY: Roots = Roots { r: [0.0; MAX_DEGREE], n: 0 };

    /// Append a root (ignored beyond the capacity, which a polynomial of degree at most
    /// [`MAX_DEGREE`] never reaches).
    #[inline]
    pub fn push(&mut self, x: f64) {
        debug_assert!(self.n < MAX_DEGREE);
        if self.n < MAX_DEGREE {
            self.r[self.n] = x;
            self.n += 1;
        }
    }

    /// Sort ascending (in place, no allocation).
    #[inline]
    pub fn sort(&mut self) {
        self.r[..self.n].sort_unstable_by(f64::total_cmp);
    }

    /// Keep only the roots in `[lo, hi]`, in order.
    #[inline]
    pub fn retain_in(&mut self, lo: f64, hi: f64) {
        let mut k = 0;
        for i in 0..self.n {
            let x = self.r[i];
            if x >= lo && x <= hi {
                self.r[k] = x;
                k += 1;
            }
        }
        self.n = k;
    }
}

/// A real polynomial c₀ + c₁x + … + cₙxⁿ of degree at most [`MAX_DEGREE`], stored inline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Poly {
    c: [f64; MAX_DEGREE + 1],
    len: usize,
}

impl Poly {
    /// The polynomial with coefficients `c` in ascending order (`c[i]` multiplies xⁱ).
    /// Exactly zero leading coefficients are dropped. Panics if the degree exceeds
    /// [`MAX_DEGREE`] (a programming error: shapes check degrees when built).
    pub fn new(c: &[f64]) -> Self {
        let mut len = c.len();
        while len > 0 && c[len - 1] == 0.0 {
            len -= 1;
        }
        assert!(len <= MAX_DEGREE + 1, "degree above MAX_DEGREE");
        let mut a = [0.0; MAX_DEGREE + 1];
        a[..len].copy_from_slice(&c[..len]);
        Poly { c: a, len }
    }

    /// Coefficients in ascending order, without leading zeros (empty for p = 0).
    #[inline]
    pub fn coeffs(&self) -> &[f64] {
        &self.c[..self.len]
    }

    /// Degree (0 for constants and for the zero polynomial).
    #[inline]
    pub fn degree(&self) -> usize {
        self.len.saturating_sub(1)
    }

    /// p(x) by Horner's rule.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        self.coeffs().iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// (p(x), p′(x)) in one Horner pass.
    #[inline]
    pub fn eval_deriv(&self, x: f64) -> (f64, f64) {
        let mut f = 0.0;
        let mut df = 0.0;
        for &c in self.coeffs().iter().rev() {
            df = df * x + f;
            f = f * x + c;
        }
        (f, df)
    }

    /// Σ|cᵢ||x|ⁱ: the magnitude against which Horner's rounding of p(x) is measured.
    #[inline]
    pub fn eval_bound(&self, x: f64) -> f64 {
        let ax = x.abs();
        self.coeffs().iter().rev().fold(0.0, |acc, &c| acc * ax + c.abs())
    }

    /// The derivative p′.
    pub fn derivative(&self) -> Poly {
        let mut d = [0.0; MAX_DEGREE + 1];
        for i in 1..self.len {
            d[i - 1] = self.c[i] * i as f64;
        }
        Poly::new(&d[..self.len.saturating_sub(1)])
    }

    /// p without leading terms that are negligible for |x| ≤ `m` (`fp::POLY_TRIM_REL`);
    /// with `m` infinite only exact zeros are dropped.
    pub fn trimmed(&self, m: f64) -> Poly {
        if !m.is_finite() || self.len <= 1 {
            return *self;
        }
        let m = m.max(f64::MIN_POSITIVE);
        let mut terms = [0.0; MAX_DEGREE + 1];
        let mut pw = 1.0;
        let mut biggest = 0.0f64;
        for (t, c) in terms.iter_mut().zip(self.coeffs()) {
            *t = c.abs() * pw;
            biggest = biggest.max(*t);
            pw *= m;
        }
        let mut len = self.len;
        while len > 1 && terms[len - 1] <= POLY_TRIM_REL * biggest {
            len -= 1;
        }
        Poly::new(&self.c[..len])
    }
}

/// Newton steps on `p` from `x`, each kept only if it lowers |p| (so a step that would
/// jump off a near-double root is refused).
#[inline]
pub fn polish(p: &Poly, mut x: f64, steps: usize) -> f64 {
    let (mut f, mut df) = p.eval_deriv(x);
    for _ in 0..steps {
        if f == 0.0 || df == 0.0 {
            break;
        }
        let x1 = x - f / df;
        let (f1, df1) = p.eval_deriv(x1);
        if f1.is_nan() || f1.abs() >= f.abs() {
            break;
        }
        (x, f, df) = (x1, f1, df1);
    }
    x
}

/// Decide a suspected pair of roots near `m` (a double root that rounding may have split
/// into a complex pair or into two reals, or merged) on p itself, pushing what it is onto
/// `out`: find the extremum x of p next to `m` by Newton on p′; if |p(x)| is within
/// Horner's rounding (`fp::POLY_ZERO_REL`) it is a double root, x twice. Otherwise the
/// local parabola p(x) + ½p″(x)(y − x)² says whether real roots are near: if so each side
/// is searched outwards (2h, 4h, 8h, 16h, h the parabola's half-width) for a sign change,
/// and each one found is refined by bracketed Newton, so only genuine roots come out.
fn resolve_pair(p: &Poly, m: f64, out: &mut Roots) {
    let dp = p.derivative();
    let x = polish(&dp, m, POLISH_STEPS);
    let v = p.eval(x);
    if v.abs() <= POLY_ZERO_REL * p.eval_bound(x) {
        out.push(x);
        out.push(x);
        return;
    }
    let h2 = -2.0 * v / dp.derivative().eval(x);
    if !(h2 > 0.0 && h2.is_finite()) {
        return; // the extremum stays clear of zero: a complex pair
    }
    let h = h2.sqrt();
    for dir in [-1.0, 1.0] {
        let mut k = 2.0;
        while k <= 16.0 {
            let far = x + dir * k * h;
            let pf = p.eval(far);
            if pf == 0.0 {
                out.push(far);
                break;
            }
            if (pf < 0.0) != (v < 0.0) {
                let (a, b) = if far < x { (far, x) } else { (x, far) };
                out.push(bracketed_newton(p, a, b, p.eval(a), h));
                break;
            }
            k *= 2.0;
        }
    }
}

/// Iteration limit of bisection and Newton refinement (the bracket halves at least every
/// other step, so this is more than f64 has bits).
const MAX_ITERS: usize = 200;

/// Safeguarded Newton (NR §9.4 `rtsafe`) for the root of p in [a, b], where p changes
/// sign (`fa` = p(a)); stops when the step is below `fp::ROOT_REL_TOL` of max(|x|, floor).
fn bracketed_newton(p: &Poly, a: f64, b: f64, fa: f64, floor: f64) -> f64 {
    let (mut xl, mut xh) = if fa < 0.0 { (a, b) } else { (b, a) };
    let mut x = 0.5 * (a + b);
    let mut dxold = (b - a).abs();
    let mut dx = dxold;
    let (mut f, mut df) = p.eval_deriv(x);
    for _ in 0..MAX_ITERS {
        if f == 0.0 {
            return x;
        }
        let out_of_bracket = ((x - xh) * df - f) * ((x - xl) * df - f) > 0.0;
        if out_of_bracket || (2.0 * f).abs() > (dxold * df).abs() {
            dxold = dx;
            dx = 0.5 * (xh - xl);
            x = xl + dx;
        } else {
            dxold = dx;
            dx = f / df;
            x -= dx;
        }
        if dx.abs() <= ROOT_REL_TOL * x.abs().max(floor) {
            return x;
        }
        (f, df) = p.eval_deriv(x);
        if f < 0.0 {
            xl = x;
        } else {
            xh = x;
        }
    }
    x
}

/// Which root finder a shape uses (scene key `solver`: `"closed_form"`, `"laguerre"`,
/// `"sturm"`).
///
/// Wrong nearest torus hits in 10⁶ seeded hard rays each (shapes/torus/stress.rs; ring,
/// horn, spindle, thin ring): closed form 0, 0, 0, 0; Laguerre 0, 5702, 982, 0
/// (near-misses of the singular points taken as hits, see `fp::LAGUERRE_IMAG_REL`);
/// Sturm 0, 0, 0, 0 (a second seed: the same zeros, Laguerre 5675 and 1008). On random
/// quartics with a close pair (`random_clustered_quartics`) Sturm misjudges 7 in 10⁵,
/// the closed form 11, so Sturm is the default; the closed form is 1.6–2.8× faster per torus
/// intersection (the `million` test's timing line; 2026-12-17).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PolySolver {
    /// Closed forms up to degree 4 ([`closed_form`]); higher degrees use Sturm.
    ClosedForm,
    /// Laguerre's method with deflation and polishing ([`laguerre()`]).
    Laguerre,
    /// Sturm sequences with bisection and Newton refinement ([`sturm()`]).
    #[default]
    Sturm,
}

impl PolySolver {
    /// The real roots of `p` in `[lo, hi]`, ascending. `lo` and `hi` should be finite and
    /// the parametrisation chosen so that they are of order one: negligible leading
    /// coefficients are judged on that interval.
    #[inline]
    pub fn solve(self, p: &Poly, lo: f64, hi: f64) -> Roots {
        let m = lo.abs().max(hi.abs());
        let p = p.trimmed(m);
        let mut out = match self {
            PolySolver::ClosedForm if p.degree() <= 4 => closed_form(&p),
            PolySolver::ClosedForm | PolySolver::Sturm => return sturm(&p, lo, hi),
            PolySolver::Laguerre => laguerre(&p, if m.is_finite() { m } else { 0.0 }),
        };
        out.retain_in(lo, hi);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::testing::Rng;

    /// ∏(x − rᵢ), ascending coefficients.
    pub(super) fn from_roots(r: &[f64]) -> Poly {
        let mut c = [0.0; MAX_DEGREE + 1];
        c[0] = 1.0;
        for (k, &ri) in r.iter().enumerate() {
            for i in (0..=k + 1).rev() {
                let lower = if i > 0 { c[i - 1] } else { 0.0 };
                c[i] = lower - ri * c[i];
            }
        }
        Poly::new(&c[..=r.len()])
    }

    const ALL: [PolySolver; 3] = [PolySolver::ClosedForm, PolySolver::Laguerre, PolySolver::Sturm];

    fn check(p: &Poly, expect: &[f64], tol: f64, lo: f64, hi: f64) {
        for s in ALL {
            let got = s.solve(p, lo, hi);
            assert_eq!(got.len(), expect.len(), "{s:?} on {p:?}: {:?}", &*got);
            for (g, e) in got.iter().zip(expect) {
                assert!((g - e).abs() <= tol * e.abs().max(1.0), "{s:?}: {g} vs {e}");
            }
        }
    }

    #[test]
    fn quadratic_roots() {
        assert_eq!(quadratic(1.0, -3.0, 2.0), Some((1.0, 2.0)));
        assert_eq!(quadratic(1.0, 0.0, 1.0), None);
        assert_eq!(quadratic(1.0, -2.0, 1.0), Some((1.0, 1.0)));
        // Cancellation: roots 1e-8 and 1e8.
        let (a, b) = quadratic(1.0, -(1e8 + 1e-8), 1.0).unwrap();
        assert!((a - 1e-8).abs() / 1e-8 < 1e-12);
        assert!((b - 1e8).abs() / 1e8 < 1e-12);
    }

    #[test]
    fn poly_eval_and_derivative() {
        let p = Poly::new(&[1.0, -2.0, 0.0, 3.0, 0.0]);
        assert_eq!(p.degree(), 3);
        assert_eq!(p.eval(2.0), 1.0 - 4.0 + 24.0);
        assert_eq!(p.eval_deriv(2.0), (21.0, -2.0 + 36.0));
        assert_eq!(p.derivative().coeffs(), &[-2.0, 0.0, 9.0]);
        assert_eq!(Poly::new(&[0.0, 0.0]).degree(), 0);
        // 1e-20 x² is noise next to 1 + x on [−1, 1], not on [−1e12, 1e12].
        let q = Poly::new(&[1.0, 1.0, 1e-20]);
        assert_eq!(q.trimmed(1.0).degree(), 1);
        assert_eq!(q.trimmed(1e12).degree(), 2);
    }

    #[test]
    fn quartic_simple_and_biquadratic() {
        check(&from_roots(&[-3.0, -1.0, 0.5, 4.0]), &[-3.0, -1.0, 0.5, 4.0], 1e-13, -10.0, 10.0);
        // x⁴ − 5x² + 4 = (x² − 1)(x² − 4).
        check(&Poly::new(&[4.0, 0.0, -5.0, 0.0, 1.0]), &[-2.0, -1.0, 1.0, 2.0], 1e-14, -3.0, 3.0);
        // x⁴ + 1: no real roots.
        check(&Poly::new(&[1.0, 0.0, 0.0, 0.0, 1.0]), &[], 0.0, -3.0, 3.0);
        // Interval restriction.
        check(&from_roots(&[-3.0, -1.0, 0.5, 4.0]), &[-1.0, 0.5], 1e-13, -2.0, 1.0);
    }

    #[test]
    fn quartic_double_and_clustered_roots() {
        // (t − 1)²(t − 2)(t − 3): the double root is good to about √ε.
        check(&from_roots(&[1.0, 1.0, 2.0, 3.0]), &[1.0, 1.0, 2.0, 3.0], 1e-7, -10.0, 10.0);
        // (t − 1)(t − 1.000001)(t − 2)(t + 5): a cluster of width 1e-6.
        check(&from_roots(&[-5.0, 1.0, 1.000001, 2.0]), &[-5.0, 1.0, 1.000001, 2.0], 1e-9, -10.0, 10.0);
        // Two double roots: (t² − 4)², the ray tangent to a torus top.
        check(&from_roots(&[-2.0, -2.0, 2.0, 2.0]), &[-2.0, -2.0, 2.0, 2.0], 1e-7, -3.0, 3.0);
        // Quadruple root: (t − 0.5)⁴, good to about ε^(1/4).
        for s in ALL {
            let r = s.solve(&from_roots(&[0.5; 4]), -1.0, 1.0);
            assert!(!r.is_empty(), "{s:?}");
            assert!(r.iter().all(|x| (x - 0.5).abs() < 1e-3), "{s:?} {:?}", &*r);
        }
    }

    #[test]
    fn wide_dynamic_range() {
        // Roots 1e-6, 1, 1e3, 1e6: relative accuracy on every one.
        let p = from_roots(&[1e-6, 1.0, 1e3, 1e6]);
        check(&p, &[1e-6, 1.0, 1e3, 1e6], 1e-9, -1.0, 2e6);
        // A tiny root near zero keeps its relative accuracy.
        for s in ALL {
            let r = s.solve(&p, -1.0, 2e6);
            assert!((r[0] - 1e-6).abs() < 1e-18, "{s:?} {}", r[0]);
        }
    }

    #[test]
    fn higher_degree_iterative() {
        let roots = [-2.5, -1.0, -0.25, 0.1, 0.7, 1.3, 2.0, 3.5];
        let p = from_roots(&roots);
        for s in [PolySolver::Laguerre, PolySolver::Sturm, PolySolver::ClosedForm] {
            let r = s.solve(&p, -4.0, 4.0);
            assert_eq!(r.len(), 8, "{s:?}");
            for (g, e) in r.iter().zip(roots) {
                assert!((g - e).abs() < 1e-10, "{s:?} {g} {e}");
            }
        }
        // Degree 10 with a complex pair (x² + 1).
        let mut c = [0.0; 11];
        let base = from_roots(&[-3.0, -2.0, -1.0, 0.5, 1.0, 1.5, 2.0, 3.0]);
        for (i, &b) in base.coeffs().iter().enumerate() {
            c[i] += b;
            c[i + 2] += b;
        }
        let p = Poly::new(&c);
        assert_eq!(p.degree(), 10);
        for s in [PolySolver::Laguerre, PolySolver::Sturm] {
            let r = s.solve(&p, -5.0, 5.0);
            assert_eq!(r.len(), 8, "{s:?} {:?}", &*r);
        }
    }

    #[test]
    fn degenerate_polynomials() {
        for s in ALL {
            assert!(s.solve(&Poly::new(&[]), -1.0, 1.0).is_empty());
            assert!(s.solve(&Poly::new(&[2.0]), -1.0, 1.0).is_empty());
            assert_eq!(&*s.solve(&Poly::new(&[1.0, -4.0]), -1.0, 1.0), &[0.25]);
            // A double root at 0 exactly (x²), and x³.
            let r = s.solve(&Poly::new(&[0.0, 0.0, 1.0]), -1.0, 1.0);
            assert!(!r.is_empty() && r.iter().all(|x| x.abs() < 1e-12), "{s:?}");
        }
    }

    /// Random quartics with a close pair (real, split 10^[−6, −1], or complex with that
    /// imaginary part) and two more roots (real or a complex pair): wrong answers per
    /// solver (number of real roots in [−1.5, 1.5], or one off by more than rounding the
    /// coefficients can explain).
    fn clustered(n: usize, seed: u64) -> [usize; 3] {
        let mut rng = Rng(seed);
        let mut wrong = [0; 3];
        // (x − re)² ∓ im², with its real roots if any.
        let quad = |re: f64, im: f64, real: bool| -> ([f64; 3], Vec<f64>) {
            if real {
                ([re * re - im * im, -2.0 * re, 1.0], vec![re - im, re + im])
            } else {
                ([re * re + im * im, -2.0 * re, 1.0], vec![])
            }
        };
        for _ in 0..n {
            let c = 2.0 * rng.next() - 1.0;
            let s = 0.5 * 10f64.powf(-6.0 + 5.0 * rng.next());
            let (q1, r1) = quad(c, s, rng.next() < 0.5);
            let c2 = 2.0 * rng.next() - 1.0;
            let s2 = 0.1 + rng.next();
            let (q2, r2) = quad(c2, s2, rng.next() < 0.5);
            let mut coef = [0.0; 5];
            for i in 0..3 {
                for j in 0..3 {
                    coef[i + j] += q1[i] * q2[j];
                }
            }
            let mut want: Vec<f64> = r1.into_iter().chain(r2).filter(|x| x.abs() <= 1.5).collect();
            want.sort_by(f64::total_cmp);
            let p = Poly::new(&coef);
            // Rounding the coefficients alone moves a root by about ε·Σ|cᵢ||w|ⁱ/|p′(w)|.
            let tol = |w: f64| 1e-9 + 1e3 * f64::EPSILON * p.eval_bound(w) / p.eval_deriv(w).1.abs();
            for (k, solver) in ALL.into_iter().enumerate() {
                let got = solver.solve(&p, -1.5, 1.5);
                let ok = got.len() == want.len() && got.iter().zip(&want).all(|(g, w)| (g - w).abs() <= tol(*w));
                wrong[k] += !ok as usize;
            }
        }
        wrong
    }

    /// The misses left are complex pairs 3e-7 to 1e-6 off the axis inside a cluster of
    /// all four roots, where |p| at the extremum is within a few ε of Horner's magnitude
    /// (at the limit of f64); 100 000 seeded quartics gave closed form 11, Laguerre 2,
    /// Sturm 7 (`--nocapture` prints the counts). This guards against regressions.
    #[test]
    fn random_clustered_quartics() {
        let w = clustered(100_000, 17);
        println!("clustered quartics, wrong: closed_form {} laguerre {} sturm {}", w[0], w[1], w[2]);
        assert!(w.iter().all(|&k| k <= 20), "{w:?}");
    }
}
