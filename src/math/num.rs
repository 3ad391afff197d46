//! The numbers an implicit field is evaluated in, so one generic definition of a shape's
//! field gives its value (`f64`), its gradient (`Jet`, forward-mode differentiation, for
//! Newton and normals) and enclosures of its value and derivative over a ray segment
//! (`DIv`, interval arithmetic: Moore, *Interval Analysis*, 1966; for ray tracing,
//! Mitchell, Graphics Interface 1990). Bounds are rounded to nearest, not outward: callers
//! add their own slack (`fp::MARCH_INTERVAL_SLACK`).

use super::Vec3;
use std::ops::{Add, Mul, Sub};

/// `a·b` with 0·∞ = 0, as bounds of products are taken in extended interval arithmetic.
#[inline]
pub(crate) fn mul0(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        a * b
    }
}

/// The numbers a field is evaluated in.
pub(crate) trait Num: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<f64, Output = Self> {
    /// A constant.
    fn cst(c: f64) -> Self;
    /// |x|.
    fn abs(self) -> Self;
    /// An increasing map of a non-negative argument, given as x ↦ (f(x), f′(x)), whose
    /// derivative is itself monotone (increasing when `df_increasing`).
    fn mono(self, f: impl Fn(f64) -> (f64, f64), df_increasing: bool) -> Self;
}

impl Num for f64 {
    #[inline]
    fn cst(c: f64) -> Self {
        c
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn mono(self, f: impl Fn(f64) -> (f64, f64), _: bool) -> Self {
        f(self.max(0.0)).0
    }
}

/// t^p for t ≥ 0, by repeated squaring for whole p up to 16 (relative error below p·ε)
/// and by square roots for p = 1/2, 1/4, 1/8 (below 2ε): the exponents 2/e and e/2 of the
/// usual superquadrics, several times cheaper than `powf`, which takes the rest.
#[inline]
pub fn pow(t: f64, p: f64) -> f64 {
    if let Some(n) = crate::math::fp::whole_up_to(p, 16) {
        crate::math::fp::powi_whole(t, n)
    } else if p == 0.5 {
        t.sqrt()
    } else if p == 0.25 {
        t.sqrt().sqrt()
    } else if p == 0.125 {
        t.sqrt().sqrt().sqrt()
    } else {
        t.powf(p)
    }
}

/// A value and its gradient with respect to the three field arguments.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Jet {
    /// Value.
    pub v: f64,
    /// Gradient.
    pub g: Vec3,
}

impl Add for Jet {
    type Output = Jet;
    #[inline]
    fn add(self, o: Jet) -> Jet {
        Jet { v: self.v + o.v, g: self.g + o.g }
    }
}
impl Sub for Jet {
    type Output = Jet;
    #[inline]
    fn sub(self, o: Jet) -> Jet {
        Jet { v: self.v - o.v, g: self.g - o.g }
    }
}
impl Mul<f64> for Jet {
    type Output = Jet;
    #[inline]
    fn mul(self, c: f64) -> Jet {
        Jet { v: self.v * c, g: self.g * c }
    }
}
impl Num for Jet {
    #[inline]
    fn cst(c: f64) -> Self {
        Jet { v: c, g: Vec3::ZERO }
    }
    #[inline]
    fn abs(self) -> Self {
        if self.v < 0.0 {
            self * -1.0
        } else {
            self
        }
    }
    #[inline]
    fn mono(self, f: impl Fn(f64) -> (f64, f64), _: bool) -> Self {
        let (v, df) = f(self.v.max(0.0));
        let g = Vec3::new(mul0(df, self.g.x), mul0(df, self.g.y), mul0(df, self.g.z));
        Jet { v, g }
    }
}

/// A closed interval `[lo, hi]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Iv {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Iv {
    #[inline]
    pub(crate) fn point(c: f64) -> Iv {
        Iv { lo: c, hi: c }
    }
    #[inline]
    fn add(self, o: Iv) -> Iv {
        Iv { lo: self.lo + o.lo, hi: self.hi + o.hi }
    }
    #[inline]
    fn neg(self) -> Iv {
        Iv { lo: -self.hi, hi: -self.lo }
    }
    #[inline]
    fn scale(self, c: f64) -> Iv {
        let (a, b) = (self.lo * c, self.hi * c);
        Iv { lo: a.min(b), hi: a.max(b) }
    }
    #[inline]
    fn mul(self, o: Iv) -> Iv {
        let p = [mul0(self.lo, o.lo), mul0(self.lo, o.hi), mul0(self.hi, o.lo), mul0(self.hi, o.hi)];
        Iv { lo: p[0].min(p[1]).min(p[2]).min(p[3]), hi: p[0].max(p[1]).max(p[2]).max(p[3]) }
    }
}

/// Enclosures of a value and of its derivative along the ray over a cell.
#[derive(Clone, Copy, Debug)]
pub(crate) struct DIv {
    /// Values.
    pub v: Iv,
    /// Derivatives.
    pub d: Iv,
}

impl Add for DIv {
    type Output = DIv;
    #[inline]
    fn add(self, o: DIv) -> DIv {
        DIv { v: self.v.add(o.v), d: self.d.add(o.d) }
    }
}
impl Sub for DIv {
    type Output = DIv;
    #[inline]
    fn sub(self, o: DIv) -> DIv {
        DIv { v: self.v.add(o.v.neg()), d: self.d.add(o.d.neg()) }
    }
}
impl Mul<f64> for DIv {
    type Output = DIv;
    #[inline]
    fn mul(self, c: f64) -> DIv {
        DIv { v: self.v.scale(c), d: self.d.scale(c) }
    }
}
impl Num for DIv {
    #[inline]
    fn cst(c: f64) -> Self {
        DIv { v: Iv::point(c), d: Iv::point(0.0) }
    }
    #[inline]
    fn abs(self) -> Self {
        if self.v.lo >= 0.0 {
            self
        } else if self.v.hi <= 0.0 {
            self * -1.0
        } else {
            let m = (-self.v.lo).max(self.v.hi);
            let dm = (-self.d.lo).max(self.d.hi);
            DIv { v: Iv { lo: 0.0, hi: m }, d: Iv { lo: -dm, hi: dm } }
        }
    }
    #[inline]
    fn mono(self, f: impl Fn(f64) -> (f64, f64), df_increasing: bool) -> Self {
        let lo = self.v.lo.max(0.0);
        let hi = self.v.hi.max(lo);
        let (fl, dl) = f(lo);
        let (fh, dh) = f(hi);
        let slope = if df_increasing { Iv { lo: dl, hi: dh } } else { Iv { lo: dh, hi: dl } };
        DIv { v: Iv { lo: fl, hi: fh }, d: slope.mul(self.d) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_powers_agree_with_powf() {
        for &p in &[0.125f64, 0.25, 0.5, 1.0, 2.0, 3.0, 4.0, 8.0, 16.0, 20.0, 64.0, 0.3, 2.5] {
            let tol = p.max(2.0) * f64::EPSILON;
            for k in 0..=2000 {
                let t = k as f64 / 1000.0;
                let (a, b) = (pow(t, p), t.powf(p));
                assert!((a - b).abs() <= tol * b, "{t}^{p}: {a} {b}");
            }
        }
        assert_eq!(pow(0.0, 0.0), 1.0);
    }

    #[test]
    fn inline_whole_powers_are_powi_bit_for_bit() {
        // powi with a run-time exponent, as `pow` called it before.
        let n_at = std::hint::black_box([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16]);
        let mut t = 1e-3f64;
        while t < 1e3 {
            for &n in &n_at {
                let want = t.powi(n);
                assert_eq!(crate::math::fp::powi_whole(t, n as u32).to_bits(), want.to_bits(), "{t}^{n}");
                assert_eq!(pow(t, n as f64).to_bits(), want.to_bits(), "{t}^{n}");
            }
            t *= 1.0137;
        }
        for t in [0.0, f64::INFINITY, f64::MIN_POSITIVE, 1.0] {
            assert_eq!(crate::math::fp::powi_whole(t, 5).to_bits(), t.powi(std::hint::black_box(5)).to_bits());
        }
    }

    #[test]
    fn products_with_infinity_stay_defined() {
        let i = Iv { lo: 0.0, hi: f64::INFINITY }.mul(Iv { lo: 0.0, hi: 0.0 });
        assert_eq!(i, Iv { lo: 0.0, hi: 0.0 });
        let j = Iv { lo: 1.0, hi: f64::INFINITY }.mul(Iv { lo: -1.0, hi: 2.0 });
        assert_eq!(j, Iv { lo: f64::NEG_INFINITY, hi: f64::INFINITY });
    }
}
