//! Restarted GMRES with right preconditioning (Saad & Schultz 1986; Saad, *Iterative Methods
//! for Sparse Linear Systems*, 2nd ed., Alg. 9.5).
//!
//! Its job here is the Newton correction `K du = -R` when `K` has changed a little since the
//! last factorization: the old factor `M ≈ K` is the preconditioner, so `K M^-1` is close to
//! the identity and a handful of iterations (one triangular solve and one sparse product each)
//! replace a numeric factorization. Right preconditioning keeps the monitored residual the
//! true one, `|b - K x|`, so the stopping test means what it says for any `M`, symmetric or
//! not (the mixed element's tangent is indefinite, which rules out conjugate gradients).
//!
//! The workspace is allocated once per system size and reused by every solve.

/// How a solve ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KrylovOutcome {
    /// Matrix–vector products (one per inner iteration).
    pub iterations: usize,
    /// `|b - A x| / |b|` at the end.
    pub relative_residual: f64,
    pub converged: bool,
}

/// GMRES(m) workspace for systems of one size.
pub struct Gmres {
    n: usize,
    restart: usize,
    /// Orthonormal Krylov basis, `restart + 1` vectors of length `n`, stored one after another.
    basis: Vec<f64>,
    /// Hessenberg matrix, column-major `(restart + 1) x restart`.
    hessenberg: Vec<f64>,
    cos: Vec<f64>,
    sin: Vec<f64>,
    /// Right-hand side of the least-squares problem, rotated along.
    g: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: Vec<f64>,
    r: Vec<f64>,
}

impl Gmres {
    pub fn new(n: usize, restart: usize) -> Self {
        let m = restart.max(1);
        Self {
            n,
            restart: m,
            basis: vec![0.0; (m + 1) * n],
            hessenberg: vec![0.0; (m + 1) * m],
            cos: vec![0.0; m],
            sin: vec![0.0; m],
            g: vec![0.0; m + 1],
            y: vec![0.0; m],
            z: vec![0.0; n],
            w: vec![0.0; n],
            r: vec![0.0; n],
        }
    }

    /// The most iterations one solve can take without a restart (the basis's length less one).
    pub fn restart(&self) -> usize {
        self.restart
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Solves `A x = b` from `x = 0` until `|b - A x| <= rel_tol |b|` or `max_iterations`
    /// products. `apply(v, out)` sets `out = A v`; `precondition(v)` overwrites `v` with
    /// `M^-1 v`.
    pub fn solve(
        &mut self,
        mut apply: impl FnMut(&[f64], &mut [f64]),
        mut precondition: impl FnMut(&mut [f64]),
        b: &[f64],
        x: &mut [f64],
        rel_tol: f64,
        max_iterations: usize,
    ) -> KrylovOutcome {
        let n = self.n;
        assert!(b.len() == n && x.len() == n, "GMRES workspace size");
        x.iter_mut().for_each(|v| *v = 0.0);
        let b_norm = norm(b);
        if b_norm == 0.0 {
            return KrylovOutcome {
                iterations: 0,
                relative_residual: 0.0,
                converged: true,
            };
        }
        let target = rel_tol * b_norm;
        self.r.copy_from_slice(b);
        let mut beta = b_norm;
        let mut iterations = 0;
        let m = self.restart;
        loop {
            // v_0 = r / beta
            for (v, &r) in self.basis[..n].iter_mut().zip(&self.r) {
                *v = r / beta;
            }
            self.g.iter_mut().for_each(|v| *v = 0.0);
            self.g[0] = beta;
            let mut k = 0;
            while k < m && iterations < max_iterations {
                // w = A M^-1 v_k
                self.z.copy_from_slice(&self.basis[k * n..(k + 1) * n]);
                precondition(&mut self.z);
                apply(&self.z, &mut self.w);
                iterations += 1;
                // modified Gram–Schmidt
                let col = k * (m + 1);
                for i in 0..=k {
                    let vi = &self.basis[i * n..(i + 1) * n];
                    let h = dot(&self.w, vi);
                    self.hessenberg[col + i] = h;
                    for (w, &v) in self.w.iter_mut().zip(vi) {
                        *w -= h * v;
                    }
                }
                let h_next = norm(&self.w);
                self.hessenberg[col + k + 1] = h_next;
                if h_next > 0.0 {
                    for (v, &w) in self.basis[(k + 1) * n..(k + 2) * n].iter_mut().zip(&self.w) {
                        *v = w / h_next;
                    }
                }
                // previous rotations, then a new one that zeroes h[k+1, k]
                for i in 0..k {
                    let (a, b) = (self.hessenberg[col + i], self.hessenberg[col + i + 1]);
                    self.hessenberg[col + i] = self.cos[i] * a + self.sin[i] * b;
                    self.hessenberg[col + i + 1] = -self.sin[i] * a + self.cos[i] * b;
                }
                let (a, b) = (self.hessenberg[col + k], self.hessenberg[col + k + 1]);
                let rho = a.hypot(b);
                let (c, s) = if rho == 0.0 {
                    (1.0, 0.0)
                } else {
                    (a / rho, b / rho)
                };
                self.cos[k] = c;
                self.sin[k] = s;
                self.hessenberg[col + k] = rho;
                self.hessenberg[col + k + 1] = 0.0;
                self.g[k + 1] = -s * self.g[k];
                self.g[k] *= c;
                let estimate = self.g[k + 1].abs();
                k += 1;
                if estimate <= target || h_next == 0.0 {
                    break;
                }
            }
            // y = H^-1 g (upper triangular k x k), x += M^-1 V y
            for i in (0..k).rev() {
                let mut s = self.g[i];
                for j in i + 1..k {
                    s -= self.hessenberg[j * (m + 1) + i] * self.y[j];
                }
                let d = self.hessenberg[i * (m + 1) + i];
                self.y[i] = if d != 0.0 { s / d } else { 0.0 };
            }
            self.z.iter_mut().for_each(|v| *v = 0.0);
            for j in 0..k {
                let yj = self.y[j];
                for (z, &v) in self.z.iter_mut().zip(&self.basis[j * n..(j + 1) * n]) {
                    *z += yj * v;
                }
            }
            precondition(&mut self.z);
            for (x, &z) in x.iter_mut().zip(&self.z) {
                *x += z;
            }
            // the true residual decides (the estimate drifts in finite precision)
            apply(x, &mut self.w);
            for ((r, &b), &ax) in self.r.iter_mut().zip(b).zip(&self.w) {
                *r = b - ax;
            }
            beta = norm(&self.r);
            let converged = beta <= target;
            if converged || iterations >= max_iterations || k == 0 || !beta.is_finite() {
                return KrylovOutcome {
                    iterations,
                    relative_residual: beta / b_norm,
                    converged,
                };
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A nonsymmetric tridiagonal matrix (convection–diffusion), `n` unknowns.
    fn apply_tridiagonal(n: usize, lower: f64, diag: f64, upper: f64, v: &[f64], out: &mut [f64]) {
        for i in 0..n {
            let mut s = diag * v[i];
            if i > 0 {
                s += lower * v[i - 1];
            }
            if i + 1 < n {
                s += upper * v[i + 1];
            }
            out[i] = s;
        }
    }

    #[test]
    fn unpreconditioned_gmres_solves_a_nonsymmetric_system_to_tolerance() {
        let n = 200;
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 11) as f64 - 5.0).collect();
        let mut x = vec![0.0; n];
        let mut gm = Gmres::new(n, 30);
        let out = gm.solve(
            |v, o| apply_tridiagonal(n, -1.3, 2.5, -0.7, v, o),
            |_| {},
            &b,
            &mut x,
            1e-10,
            2000,
        );
        assert!(out.converged, "{out:?}");
        let mut ax = vec![0.0; n];
        apply_tridiagonal(n, -1.3, 2.5, -0.7, &x, &mut ax);
        let err = ax
            .iter()
            .zip(&b)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
            / norm(&b);
        assert!(err <= 1e-10, "true residual {err:e}");
        assert!((err - out.relative_residual).abs() < 1e-14);
        assert!(out.iterations > 30, "restarts were exercised: {out:?}");
    }

    #[test]
    fn an_exact_preconditioner_converges_in_one_iteration_and_a_close_one_in_a_few() {
        // A = diag(d) + small off-diagonal coupling; M = diag(d) (exact when eps = 0)
        let n = 300;
        let d: Vec<f64> = (0..n).map(|i| 1.0 + (i % 17) as f64).collect();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        for (eps, most) in [(0.0, 1), (0.05, 8)] {
            let mut x = vec![0.0; n];
            let mut gm = Gmres::new(n, 20);
            let out = gm.solve(
                |v, o| {
                    for i in 0..n {
                        o[i] = d[i] * v[i];
                        if i > 0 {
                            o[i] += eps * d[i] * v[i - 1];
                        }
                        if i + 1 < n {
                            o[i] -= eps * d[i] * v[i + 1];
                        }
                    }
                },
                |v| v.iter_mut().zip(&d).for_each(|(v, d)| *v /= d),
                &b,
                &mut x,
                1e-10,
                100,
            );
            assert!(
                out.converged && out.iterations <= most,
                "eps {eps}: {out:?}"
            );
        }
    }

    #[test]
    fn the_iteration_cap_is_reported_as_not_converged() {
        let n = 100;
        let b = vec![1.0; n];
        let mut x = vec![0.0; n];
        let mut gm = Gmres::new(n, 5);
        let out = gm.solve(
            |v, o| apply_tridiagonal(n, -1.0, 2.0, -1.0, v, o),
            |_| {},
            &b,
            &mut x,
            1e-12,
            7,
        );
        assert!(!out.converged);
        assert_eq!(out.iterations, 7);
        assert!(out.relative_residual > 1e-12 && out.relative_residual < 1.0);
    }
}
