//! Hyper-dual numbers `a + b e1 + c e2 + d e1 e2` (`e1^2 = e2^2 = 0`): evaluating a function
//! of `x + e1 u + e2 v` gives its value, the two directional derivatives and, in `d`, the
//! second derivative `u^T H v`, all exact to rounding (Fike and Alonso 2011). Used where a
//! kernel's energy is simple to write and its Hessian is not (the beam's rotations): the
//! tangent is then the exact Hessian, not a finite-difference one.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A scalar the generic kernels compute with: `f64`, or [`HyperDual`] for derivatives.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + From<f64>
{
    fn value(self) -> f64;
    fn sqrt(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn atan(self) -> Self;
}

impl Real for f64 {
    fn value(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn atan(self) -> Self {
        f64::atan(self)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct HyperDual {
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
}

impl HyperDual {
    /// `x + e1 u + e2 v` for one coordinate.
    pub fn seed(x: f64, u: f64, v: f64) -> Self {
        Self {
            a: x,
            b: u,
            c: v,
            d: 0.0,
        }
    }

    /// `f(self)` from `f(a)`, `f'(a)`, `f''(a)`.
    #[inline]
    fn chain(self, f: f64, f1: f64, f2: f64) -> Self {
        Self {
            a: f,
            b: f1 * self.b,
            c: f1 * self.c,
            d: f1 * self.d + f2 * self.b * self.c,
        }
    }
}

impl From<f64> for HyperDual {
    fn from(a: f64) -> Self {
        Self {
            a,
            ..Self::default()
        }
    }
}

impl Add for HyperDual {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Self {
            a: self.a + o.a,
            b: self.b + o.b,
            c: self.c + o.c,
            d: self.d + o.d,
        }
    }
}

impl Sub for HyperDual {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Self {
            a: self.a - o.a,
            b: self.b - o.b,
            c: self.c - o.c,
            d: self.d - o.d,
        }
    }
}

impl Neg for HyperDual {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self {
            a: -self.a,
            b: -self.b,
            c: -self.c,
            d: -self.d,
        }
    }
}

impl Mul for HyperDual {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Self {
            a: self.a * o.a,
            b: self.a * o.b + self.b * o.a,
            c: self.a * o.c + self.c * o.a,
            d: self.a * o.d + self.b * o.c + self.c * o.b + self.d * o.a,
        }
    }
}

impl Div for HyperDual {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.a;
        self * o.chain(inv, -inv * inv, 2.0 * inv * inv * inv)
    }
}

impl Real for HyperDual {
    fn value(self) -> f64 {
        self.a
    }
    fn sqrt(self) -> Self {
        let s = self.a.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.a))
    }
    fn sin(self) -> Self {
        let (s, c) = self.a.sin_cos();
        self.chain(s, c, -s)
    }
    fn cos(self) -> Self {
        let (s, c) = self.a.sin_cos();
        self.chain(c, -s, -c)
    }
    fn atan(self) -> Self {
        let q = 1.0 / (1.0 + self.a * self.a);
        self.chain(self.a.atan(), q, -2.0 * self.a * q * q)
    }
}

/// `a - b` of 3-vectors of any [`Real`] (for energies written for hyper-duals).
#[inline]
pub fn sub<S: Real>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a x b` of 3-vectors of any [`Real`].
#[inline]
pub fn cross<S: Real>(a: &[S; 3], b: &[S; 3]) -> [S; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `a . b` of 3-vectors of any [`Real`].
#[inline]
pub fn dot<S: Real>(a: &[S; 3], b: &[S; 3]) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Value, gradient and Hessian of `f` at `x` (`N` unknowns), by `N (N + 1) / 2`
/// hyper-dual evaluations.
pub fn gradient_and_hessian<const N: usize>(
    x: &[f64; N],
    f: impl Fn(&[HyperDual; N]) -> HyperDual,
) -> (f64, [f64; N], [[f64; N]; N]) {
    let mut value = 0.0;
    let mut grad = [0.0; N];
    let mut hess = [[0.0; N]; N];
    for i in 0..N {
        for j in i..N {
            let q: [HyperDual; N] = std::array::from_fn(|k| {
                HyperDual::seed(
                    x[k],
                    f64::from(u8::from(k == i)),
                    f64::from(u8::from(k == j)),
                )
            });
            let r = f(&q);
            value = r.a;
            if i == j {
                grad[i] = r.b;
            }
            hess[i][j] = r.d;
            hess[j][i] = r.d;
        }
    }
    (value, grad, hess)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f<S: Real>(x: &[S; 2]) -> S {
        // sin(x y) / sqrt(1 + x^2) + cos(y)^2 + atan(x y)
        (x[0] * x[1]).sin() / (S::from(1.0) + x[0] * x[0]).sqrt()
            + x[1].cos() * x[1].cos()
            + (x[0] * x[1]).atan()
    }

    #[test]
    fn derivatives_are_exact() {
        let p = [0.7, -1.3];
        let (v, g, h) = gradient_and_hessian(&p, f);
        assert!((v - f(&p)).abs() < 1e-15);
        let e = 1e-5;
        for i in 0..2 {
            let (mut a, mut b) = (p, p);
            a[i] += e;
            b[i] -= e;
            let fd = (f(&a) - f(&b)) / (2.0 * e);
            assert!((fd - g[i]).abs() < 1e-9, "g[{i}] {} vs {fd}", g[i]);
            for j in 0..2 {
                let (ga, gb) = (gradient_and_hessian(&a, f).1, gradient_and_hessian(&b, f).1);
                let fh = (ga[j] - gb[j]) / (2.0 * e);
                assert!(
                    (fh - h[i][j]).abs() < 1e-8,
                    "H[{i}][{j}] {} vs {fh}",
                    h[i][j]
                );
            }
        }
    }
}
