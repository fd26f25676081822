//! Sparse direct solves with `faer`: one symbolic analysis (AMD ordering, elimination tree,
//! supernodes) per sparsity pattern, reused by every numeric factorization of a solve.
//!
//! * `Cholesky` (LL^T) for symmetric positive definite tangents (displacement elements); an
//!   indefinite one (an iterate far from equilibrium) is retried as `Ldlt` on the same analysis.
//! * `Ldlt` (LDL^T without pivoting) for the symmetric quasi-definite saddle-point tangents of
//!   the mixed element (`[K_uu K_up; K_pu -M/K]` with `K_uu` SPD and a negative definite
//!   pressure block factor stably in any symmetric ordering, Vanderbei 1995).
//! * `Lu` (partial pivoting) for unsymmetric tangents (follower pressure on an open surface)
//!   and as the fallback when the other two break down or lose accuracy.
//!
//! The matrix is stored in full (both triangles) CSC form over the free equations; the
//! symmetric factorizations read only the upper triangle.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, LdltRef, LltRef, SymbolicCholesky, SymmetricOrdering,
};
use faer::sparse::SparseColMatRef;
use faer::{Conj, MatMut, Par, Side};

pub use super::pattern::Pattern;
use super::subtree_factorization::{SubtreePlan, Symmetric};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Factorization {
    Cholesky,
    Ldlt,
    Lu,
}

#[derive(Debug, thiserror::Error)]
pub enum LinearError {
    #[error("symbolic analysis failed: {0}")]
    Symbolic(String),
    #[error("the tangent matrix is singular or could not be factorized: {0}")]
    Singular(String),
}

/// The arithmetic of a symmetric numeric factorization and of its triangular solves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// `f64` throughout.
    Double,
    /// The factor in `f32`, the right-hand sides converted on the way in and out: half the
    /// memory the solves stream and about half the factorization's time. For a factor that
    /// preconditions GMRES, which works in `f64` and corrects its error; a factor too
    /// inaccurate for that ([`SparseSolver::solve_to`] cannot refine to its target) is
    /// replaced by a `Double` one for the rest of the solve.
    Single,
}

/// A factorization kept between Newton iterations, with its symbolic analysis.
pub struct SparseSolver {
    kind: Factorization,
    /// The arithmetic of the next symmetric factorization.
    precision: Precision,
    /// The arithmetic of the symmetric factor held (which the solves read).
    factored_in: Precision,
    /// The factor's values under [`Precision::Single`], and the matrix converted for it.
    l_values_single: Vec<f32>,
    values_single: Vec<f32>,
    /// The kind actually used by the last factorization (after any fallback).
    used: Factorization,
    cholesky: Option<SymbolicCholesky<usize>>,
    /// The symbolic analysis arranged for the subtree-parallel factorization (several
    /// threads), made on the first such factorization.
    subtree: Option<SubtreePlan>,
    subtree_planned: bool,
    l_values: Vec<f64>,
    lu_symbolic: Option<faer::sparse::linalg::solvers::SymbolicLu<usize>>,
    lu: Option<faer::sparse::linalg::solvers::Lu<usize, f64>>,
    /// A copy of the last factorized values, for the accuracy check and refinement.
    values: Vec<f64>,
    pub symbolic_analyses: usize,
    pub fallbacks: usize,
    /// Coordinates of each equation's node, for the nested-dissection ordering.
    positions: Option<Vec<[f64; 3]>>,
    /// Which ordering the symmetric factorization uses, and the factor sizes compared.
    pub ordering: Option<OrderingReport>,
}

/// The shape of a symmetric factorization's symbolic analysis (what makes it fast or slow).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SymbolicShape {
    /// faer chose its supernodal (dense blocks) rather than its simplicial (column by column)
    /// factorization.
    pub supernodal: bool,
    pub supernodes: usize,
    /// Entries of the factor `L`.
    pub factor_nnz: usize,
    /// The widest supernode (columns).
    pub widest_supernode: usize,
    /// Floating-point operations of one numeric factorization (multiplications and additions;
    /// a supernode of `w` columns over `r` rows below it costs `w^3 / 3 + r w^2 + r^2 w`:
    /// its dense diagonal block, its panel and its update of the ancestors).
    pub factor_flops: f64,
}

impl SymbolicShape {
    /// Floating-point operations of one solve with the factor (forward and backward
    /// substitution, a multiplication and an addition per entry each way).
    pub fn solve_flops(&self) -> f64 {
        4.0 * self.factor_nnz as f64
    }
}

/// The fill-reducing ordering chosen for the symmetric factorization.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct OrderingReport {
    pub chosen: &'static str,
    pub amd_factor_nnz: usize,
    pub nested_dissection_factor_nnz: Option<usize>,
}

/// Factors with fewer entries than this are computed by the subtree-parallel factorization
/// on a pool of several threads, larger ones by faer's, parallel inside its dense blocks:
/// faer's sets up a thread team for each dense update past a tiny size, which on small
/// fronts costs more than it gains, and the large factors' top separators (3,569 columns
/// on the NiftySim breast) are dense work faer's kernels share best. Measured on 2 threads
/// (`benches/factorization.rs`): the 20 mm torso's 5.8M entries 0.082–0.093 s subtree-parallel
/// against 0.114–0.134 s for faer's; the 10 mm torso's 28M entries 0.50 s against 0.43 s.
pub const PARALLEL_FACTOR_FROM_NNZ: usize = 10_000_000;

/// Whether a factor of `factor_nnz` entries is computed subtree-parallel: on several threads,
/// below [`PARALLEL_FACTOR_FROM_NNZ`].
fn subtree_parallel(factor_nnz: usize) -> bool {
    rayon::current_num_threads() > 1 && factor_nnz < PARALLEL_FACTOR_FROM_NNZ
}

/// The parallelism of faer's numeric factorization of a factor of `factor_nnz` entries: the
/// threads of the rayon pool it runs in, read when it runs (a solver may be made outside
/// the pool that factorizes), or its sequential kernels on one thread and on small factors
/// ([`PARALLEL_FACTOR_FROM_NNZ`], which the subtree-parallel factorization takes on several
/// threads); its parallel kernels on one thread still set up a team.
fn factorization_par(factor_nnz: usize) -> Par {
    match rayon::current_num_threads() {
        n if n > 1 && factor_nnz >= PARALLEL_FACTOR_FROM_NNZ => Par::rayon(n),
        _ => Par::Seq,
    }
}

impl SparseSolver {
    pub fn new(kind: Factorization) -> Self {
        Self {
            kind,
            precision: Precision::Double,
            factored_in: Precision::Double,
            l_values_single: Vec::new(),
            values_single: Vec::new(),
            used: kind,
            cholesky: None,
            subtree: None,
            subtree_planned: false,
            l_values: Vec::new(),
            lu_symbolic: None,
            lu: None,
            values: Vec::new(),
            symbolic_analyses: 0,
            fallbacks: 0,
            positions: None,
            ordering: None,
        }
    }

    /// Lets the symmetric factorization try a geometric nested dissection as well as AMD
    /// (keeping the smaller factor); `positions[i]` is the location of equation `i`.
    pub fn with_positions(mut self, positions: Vec<[f64; 3]>) -> Self {
        self.positions = Some(positions);
        self
    }

    /// Whether a symmetric factorization on several threads splits the elimination tree's
    /// subtrees among them (the default) or runs faer's own factorization, parallel only
    /// inside its dense blocks (kept for comparisons, `benches/factorization.rs`).
    pub fn with_subtree_parallelism(mut self, on: bool) -> Self {
        self.subtree_planned = !on;
        self
    }

    /// Sets the arithmetic of the symmetric factorizations from the next one on.
    pub fn set_precision(&mut self, precision: Precision) {
        self.precision = precision;
    }

    /// The arithmetic of the symmetric factorizations.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// The factorization used last (after any fallback).
    pub fn used(&self) -> Factorization {
        self.used
    }

    /// The symmetric factorization's symbolic shape, once it has been analysed.
    pub fn symbolic_shape(&self) -> Option<SymbolicShape> {
        use faer::sparse::linalg::cholesky::SymbolicCholeskyRaw;
        let sym = self.cholesky.as_ref()?;
        Some(match sym.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                // column j with c_j entries below its diagonal: c_j^2 for its update
                let cp = s.col_ptr();
                let factor_flops = cp
                    .windows(2)
                    .map(|w| {
                        let c = (w[1] - w[0]).saturating_sub(1) as f64;
                        c * c + c
                    })
                    .sum();
                SymbolicShape {
                    supernodal: false,
                    supernodes: 0,
                    factor_nnz: sym.len_val(),
                    widest_supernode: 1,
                    factor_flops,
                }
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                let (b, e) = (s.supernode_begin(), s.supernode_end());
                let rows = s.col_ptr_for_row_idx();
                let factor_flops = (0..s.n_supernodes())
                    .map(|k| {
                        let w = (e[k] - b[k]) as f64;
                        let r = (rows[k + 1] - rows[k]) as f64;
                        w * w * w / 3.0 + r * w * w + r * r * w
                    })
                    .sum();
                SymbolicShape {
                    supernodal: true,
                    supernodes: s.n_supernodes(),
                    factor_nnz: sym.len_val(),
                    widest_supernode: b.iter().zip(e).map(|(b, e)| e - b).max().unwrap_or(0),
                    factor_flops,
                }
            }
        })
    }

    /// Numeric factorization of the matrix `(pattern, values)`; the symbolic analysis is
    /// done on the first call only.
    pub fn factorize(&mut self, pattern: &Pattern, values: &[f64]) -> Result<(), LinearError> {
        self.values.clear();
        self.values.extend_from_slice(values);
        match self.kind {
            Factorization::Lu => self.factorize_lu(pattern, values),
            k => {
                let mut result = self.factorize_symmetric(pattern, values, k);
                if result.is_err() && k == Factorization::Cholesky {
                    // An indefinite tangent (an iterate far from equilibrium, geometric
                    // softening under compression): LDL^T on the same symbolic analysis costs
                    // as much as LL^T, LU several times more. `solve` checks its accuracy.
                    // Later factorizations go to LDL^T directly: a failed LL^T is wasted work,
                    // and the tangents of one solve stay alike.
                    self.fallbacks += 1;
                    self.kind = Factorization::Ldlt;
                    result = self.factorize_symmetric(pattern, values, Factorization::Ldlt);
                }
                if result.is_err() && self.precision == Precision::Single {
                    // the breakdown may be single precision's: double before LU
                    self.fallbacks += 1;
                    self.precision = Precision::Double;
                    result = self.factorize_symmetric(pattern, values, self.kind);
                }
                match result {
                    Ok(()) => Ok(()),
                    Err(e) => {
                        tracing::debug!(%e, "symmetric factorization failed; LU instead");
                        self.fallbacks += 1;
                        self.factorize_lu(pattern, values)
                    }
                }
            }
        }
    }

    fn factorize_symmetric(
        &mut self,
        pattern: &Pattern,
        values: &[f64],
        kind: Factorization,
    ) -> Result<(), LinearError> {
        if self.cholesky.is_none() {
            let amd = factorize_symbolic_cholesky(
                pattern.symbolic(),
                Side::Upper,
                SymmetricOrdering::Amd,
                Default::default(),
            )
            .map_err(|e| LinearError::Symbolic(format!("{e:?}")))?;
            let mut report = OrderingReport {
                chosen: "amd",
                amd_factor_nnz: amd.len_val(),
                nested_dissection_factor_nnz: None,
            };
            let mut sym = amd;
            if let Some(pos) = self.positions.as_ref().filter(|p| p.len() == pattern.n) {
                let fwd = super::ordering::nested_dissection(pattern, pos);
                let mut inv = vec![0usize; fwd.len()];
                for (new, &old) in fwd.iter().enumerate() {
                    inv[old] = new;
                }
                let perm = faer::perm::PermRef::new_checked(&fwd, &inv, pattern.n);
                if let Ok(nd) = factorize_symbolic_cholesky(
                    pattern.symbolic(),
                    Side::Upper,
                    SymmetricOrdering::Custom(perm),
                    Default::default(),
                ) {
                    report.nested_dissection_factor_nnz = Some(nd.len_val());
                    if nd.len_val() < sym.len_val() {
                        sym = nd;
                        report.chosen = "nested_dissection";
                    }
                }
            }
            self.ordering = Some(report);
            self.cholesky = Some(sym);
            self.symbolic_analyses += 1;
            tracing::debug!(report = ?self.ordering, shape = ?self.symbolic_shape(), "symbolic factorization");
        }
        let sym = self
            .cholesky
            .as_ref()
            .ok_or_else(|| LinearError::Symbolic("missing".into()))?;
        let par = factorization_par(sym.len_val());
        if subtree_parallel(sym.len_val()) && !self.subtree_planned {
            // several threads: the subtree-parallel factorization, where the analysis allows
            self.subtree = SubtreePlan::new(sym, pattern);
            self.subtree_planned = true;
        }
        let subtree = self
            .subtree
            .as_ref()
            .filter(|_| subtree_parallel(sym.len_val()));
        match self.precision {
            Precision::Double => {
                self.l_values_single = Vec::new();
                self.l_values.resize(sym.len_val(), 0.0);
                match subtree {
                    Some(plan) => plan.factorize(&mut self.l_values, values, symmetric(kind))?,
                    None => {
                        let a = SparseColMatRef::new(pattern.symbolic(), values);
                        factorize_numeric(sym, &mut self.l_values, a, kind, par)?;
                    }
                }
            }
            Precision::Single => {
                self.l_values = Vec::new();
                self.l_values_single.resize(sym.len_val(), 0.0);
                self.values_single.clear();
                self.values_single.extend(values.iter().map(|&v| v as f32));
                if self.values_single.iter().any(|v| !v.is_finite()) {
                    return Err(LinearError::Singular(
                        "the matrix overflows single precision".into(),
                    ));
                }
                match subtree {
                    Some(plan) => plan.factorize(
                        &mut self.l_values_single,
                        &self.values_single,
                        symmetric(kind),
                    )?,
                    None => {
                        let a = SparseColMatRef::new(pattern.symbolic(), &self.values_single[..]);
                        factorize_numeric(sym, &mut self.l_values_single, a, kind, par)?;
                    }
                }
            }
        }
        self.used = kind;
        self.factored_in = self.precision;
        Ok(())
    }

    fn factorize_lu(&mut self, pattern: &Pattern, values: &[f64]) -> Result<(), LinearError> {
        if self.lu_symbolic.is_none() {
            let sym = faer::sparse::linalg::solvers::SymbolicLu::try_new(pattern.symbolic())
                .map_err(|e| LinearError::Symbolic(format!("{e:?}")))?;
            self.lu_symbolic = Some(sym);
            self.symbolic_analyses += 1;
        }
        let sym = self
            .lu_symbolic
            .clone()
            .ok_or_else(|| LinearError::Symbolic("missing".into()))?;
        let a = SparseColMatRef::new(pattern.symbolic(), values);
        let lu = faer::sparse::linalg::solvers::Lu::try_new_with_symbolic(sym, a)
            .map_err(|e| LinearError::Singular(format!("{e:?}")))?;
        self.lu = Some(lu);
        self.used = Factorization::Lu;
        Ok(())
    }

    /// Applies the last factorization's inverse to `rhs` in place, without the accuracy check
    /// and refinement of [`SparseSolver::solve`]: the preconditioner of a lagged tangent.
    pub fn apply_inverse(&self, rhs: &mut [f64]) {
        self.solve_raw(rhs)
    }

    fn solve_raw(&self, rhs: &mut [f64]) {
        let n = rhs.len();
        let mat = MatMut::from_column_major_slice_mut(rhs, n, 1);
        match self.used {
            Factorization::Lu => {
                if let Some(lu) = &self.lu {
                    lu.solve_in_place(mat);
                }
            }
            kind => {
                let Some(sym) = self.cholesky.as_ref() else {
                    return;
                };
                match self.factored_in {
                    Precision::Double => solve_symmetric(sym, &self.l_values, kind, mat),
                    Precision::Single => {
                        let mut single: Vec<f32> = rhs.iter().map(|&v| v as f32).collect();
                        let m = MatMut::from_column_major_slice_mut(&mut single, n, 1);
                        solve_symmetric(sym, &self.l_values_single, kind, m);
                        rhs.iter_mut()
                            .zip(&single)
                            .for_each(|(x, &s)| *x = f64::from(s));
                    }
                }
            }
        }
    }

    /// Solves `A x = rhs` in place with the last factorization, refining (at most three
    /// times) until the relative residual `|A x - rhs| / |rhs|` is below 1e-12; returns the
    /// residual reached. A symmetric factorization whose accuracy stays above 1e-8 is
    /// replaced by LU once.
    pub fn solve(&mut self, pattern: &Pattern, rhs: &mut [f64]) -> Result<f64, LinearError> {
        self.solve_to(pattern, rhs, 1e-12)
    }

    /// [`Self::solve`] stopping the refinement once the relative residual is below `target`
    /// (a Newton correction needs no more than its forcing term).
    pub fn solve_to(
        &mut self,
        pattern: &Pattern,
        rhs: &mut [f64],
        target: f64,
    ) -> Result<f64, LinearError> {
        let target = target.clamp(1e-14, LU_FALLBACK_ABOVE);
        let b = rhs.to_vec();
        let bnorm = norm(&b).max(f64::MIN_POSITIVE);
        self.solve_raw(rhs);
        let mut ax = vec![0.0; b.len()];
        let mut rel = f64::INFINITY;
        for _ in 0..3 {
            pattern.matvec(&self.values, rhs, &mut ax);
            let mut r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
            rel = norm(&r) / bnorm;
            if !rel.is_finite() {
                break;
            }
            if rel < target {
                return Ok(rel);
            }
            self.solve_raw(&mut r);
            rhs.iter_mut().zip(&r).for_each(|(x, d)| *x += d);
        }
        pattern.matvec(&self.values, rhs, &mut ax);
        let r: Vec<f64> = b.iter().zip(&ax).map(|(bi, ai)| bi - ai).collect();
        rel = rel.min(norm(&r) / bnorm);
        if (rel > target || !rel.is_finite())
            && self.precision == Precision::Single
            && self.used != Factorization::Lu
        {
            // the single-precision factor is too inaccurate to refine to the target: the
            // rest of the solve factorizes in double precision
            self.fallbacks += 1;
            tracing::debug!(
                residual = rel,
                "single-precision factor too inaccurate: refactorizing in double"
            );
            self.precision = Precision::Double;
            let values = std::mem::take(&mut self.values);
            let refactorized = self.factorize(pattern, &values);
            self.values = values;
            refactorized?;
            rhs.copy_from_slice(&b);
            return self.solve_to(pattern, rhs, target);
        }
        if (rel > LU_FALLBACK_ABOVE || !rel.is_finite()) && self.used != Factorization::Lu {
            self.fallbacks += 1;
            tracing::debug!(
                residual = rel,
                fallbacks = self.fallbacks,
                "the symmetric solve is not accurate enough: refactorizing by LU"
            );
            let values = std::mem::take(&mut self.values);
            self.factorize_lu(pattern, &values)?;
            self.values = values;
            rhs.copy_from_slice(&b);
            return self.solve_to(pattern, rhs, target);
        }
        if !rel.is_finite() {
            return Err(LinearError::Singular("solution is not finite".into()));
        }
        Ok(rel)
    }
}

/// The subtree-parallel factorization of a symmetric `kind`.
fn symmetric(kind: Factorization) -> Symmetric {
    if kind == Factorization::Cholesky {
        Symmetric::Llt
    } else {
        Symmetric::Ldlt
    }
}

impl From<super::subtree_factorization::FactorError> for LinearError {
    fn from(e: super::subtree_factorization::FactorError) -> Self {
        LinearError::Singular(e.to_string())
    }
}

/// The numeric LL^T or LDL^T of `a` into `l_values` on the symbolic analysis `sym`; an
/// LDL^T (which does not fail on a zero or negative pivot) with a non-finite entry is an
/// error.
fn factorize_numeric<T: faer::traits::ComplexField + Copy + Into<f64>>(
    sym: &SymbolicCholesky<usize>,
    l_values: &mut [T],
    a: SparseColMatRef<'_, usize, T>,
    kind: Factorization,
    par: Par,
) -> Result<(), LinearError> {
    let scratch = match kind {
        Factorization::Cholesky => sym.factorize_numeric_llt_scratch::<T>(par, Default::default()),
        _ => sym.factorize_numeric_ldlt_scratch::<T>(par, Default::default()),
    };
    let mut mem = MemBuffer::new(scratch);
    let stack = MemStack::new(&mut mem);
    match kind {
        Factorization::Cholesky => sym
            .factorize_numeric_llt(
                l_values,
                a,
                Side::Upper,
                Default::default(),
                par,
                stack,
                Default::default(),
            )
            .map(|_| ())
            .map_err(|e| LinearError::Singular(format!("{e:?}"))),
        _ => {
            sym.factorize_numeric_ldlt(
                l_values,
                a,
                Side::Upper,
                Default::default(),
                par,
                stack,
                Default::default(),
            )
            .map_err(|e| LinearError::Singular(format!("{e:?}")))?;
            if l_values.iter().any(|&v| !v.into().is_finite()) {
                return Err(LinearError::Singular("non-finite LDLT factor".into()));
            }
            Ok(())
        }
    }
}

/// `rhs <- A^-1 rhs` with the LL^T or LDL^T factor `l_values`, on one thread (one right-hand
/// side: the triangular solves gain nothing from a second; on the NiftySim breast's MINI
/// factor of 1.1e8 entries 0.078 s in single precision on one thread and on two,
/// `benches/factorization.rs`).
fn solve_symmetric<T: faer::traits::ComplexField + Copy>(
    sym: &SymbolicCholesky<usize>,
    l_values: &[T],
    kind: Factorization,
    rhs: MatMut<'_, T>,
) {
    let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<T>(1, Par::Seq));
    let stack = MemStack::new(&mut mem);
    if kind == Factorization::Cholesky {
        LltRef::new(sym, l_values).solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
    } else {
        LdltRef::new(sym, l_values).solve_in_place_with_conj(Conj::No, rhs, Par::Seq, stack);
    }
}

/// A symmetric solve whose refined relative residual stays above this is redone by LU.
const LU_FALLBACK_ABOVE: f64 = 1e-8;

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subtree_factorization::tests::{amd_analysis, grid_matrix};
    use crate::subtree_factorization::Scalar;

    /// 1D Laplacian (SPD) and a saddle-point system `[A B; B^T -C]`.
    fn laplacian(n: usize) -> (Pattern, Vec<f64>) {
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            for i in j.saturating_sub(1)..(j + 2).min(n) {
                row_idx.push(i);
                values.push(if i == j { 2.0 } else { -1.0 });
            }
            col_ptr.push(row_idx.len());
        }
        (
            Pattern {
                n,
                col_ptr,
                row_idx,
            },
            values,
        )
    }

    fn check(kind: Factorization, p: &Pattern, v: &[f64]) {
        let mut s = SparseSolver::new(kind);
        s.factorize(p, v).unwrap();
        let x_true: Vec<f64> = (0..p.n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut b = vec![0.0; p.n];
        p.matvec(v, &x_true, &mut b);
        let rel = s.solve(p, &mut b).unwrap();
        assert!(rel < 1e-10);
        let err: f64 = b
            .iter()
            .zip(&x_true)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-9, "{kind:?}: {err}");
        // reuse of the symbolic analysis
        s.factorize(p, v).unwrap();
        assert_eq!(s.symbolic_analyses, 1);
    }

    #[test]
    fn cholesky_ldlt_lu_solve_spd() {
        let (p, v) = laplacian(50);
        for k in [
            Factorization::Cholesky,
            Factorization::Ldlt,
            Factorization::Lu,
        ] {
            check(k, &p, &v);
        }
    }

    /// A single-precision factor solves to single precision alone, is refined to double
    /// precision on a well-conditioned matrix, and gives way to a double-precision factor
    /// where refinement cannot get there (a Laplacian of condition number 1e7).
    #[test]
    fn a_single_precision_factor_is_refined_or_gives_way_to_double() {
        for kind in [Factorization::Cholesky, Factorization::Ldlt] {
            let (p, v) = laplacian(40);
            let mut s = SparseSolver::new(kind);
            s.set_precision(Precision::Single);
            s.factorize(&p, &v).unwrap();
            let x_true: Vec<f64> = (0..p.n).map(|i| (i as f64 * 0.37).sin()).collect();
            let b_of = |p: &Pattern, v: &[f64], x: &[f64]| {
                let mut b = vec![0.0; p.n];
                p.matvec(v, x, &mut b);
                b
            };
            let mut b = b_of(&p, &v, &x_true);
            let err = |x: &[f64]| {
                x.iter()
                    .zip(&x_true)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max)
            };
            let mut raw = b.clone();
            s.apply_inverse(&mut raw);
            assert!(err(&raw) > 1e-12 && err(&raw) < 1e-3, "{}", err(&raw));
            let rel = s.solve(&p, &mut b).unwrap();
            assert!(rel < 1e-12 && err(&b) < 1e-9, "{rel} {}", err(&b));
            assert_eq!((s.precision(), s.fallbacks), (Precision::Single, 0));
            // a precision set for the next factorization leaves the solves with the factor held
            let mut d = SparseSolver::new(kind);
            d.factorize(&p, &v).unwrap();
            d.set_precision(Precision::Single);
            let mut y = b_of(&p, &v, &x_true);
            d.apply_inverse(&mut y);
            assert!(
                err(&y) < 1e-12,
                "the double factor still solves: {}",
                err(&y)
            );

            let (p, v) = laplacian(6000);
            let mut s = SparseSolver::new(kind);
            s.set_precision(Precision::Single);
            s.factorize(&p, &v).unwrap();
            let mut b: Vec<f64> = (0..p.n).map(|i| (i as f64 * 0.01).cos()).collect();
            let rel = s.solve(&p, &mut b).unwrap();
            // the double factor refined three times (condition 1e7: about 1e-12)
            assert!(rel < 1e-10, "{rel}");
            assert_eq!(s.precision(), Precision::Double, "single gave way");
            assert_eq!(s.used(), kind, "not LU");
        }
    }

    /// faer's own sequential factor of the same analysis.
    fn faer_factor<T: Scalar>(
        sym: &SymbolicCholesky<usize>,
        p: &Pattern,
        values: &[T],
        kind: Factorization,
    ) -> Vec<T> {
        let mut l = vec![T::ZERO; sym.len_val()];
        let a = SparseColMatRef::new(p.symbolic(), values);
        factorize_numeric(sym, &mut l, a, kind, Par::Seq).unwrap();
        l
    }

    /// The largest entry-by-entry difference of two factors.
    fn max_difference<T: Scalar>(a: &[T], b: &[T]) -> f64 {
        a.iter()
            .zip(b)
            .fold(0.0f64, |m, (&x, &y)| m.max((x.into() - y.into()).abs()))
    }

    /// The subtree-parallel factor equals faer's sequential one entry by entry, for LL^T of a
    /// displacement-like and LDL^T of a mixed-like matrix, in double and single precision,
    /// on one thread and on two (where subtrees run concurrently).
    #[test]
    fn subtree_factor_equals_faers_sequential_factor() {
        for (dofs, kind) in [(3, Factorization::Cholesky), (4, Factorization::Ldlt)] {
            let (p, v) = grid_matrix(13, dofs);
            let sym = amd_analysis(&p);
            let plan = SubtreePlan::new(&sym, &p).expect("a supernodal analysis");
            let (branching, gathers_in_halves) = plan.parallel_shape();
            assert!(branching >= 1, "the tree splits into parallel subtrees");
            assert!(
                gathers_in_halves,
                "a supernode gathers its updates on two threads"
            );
            let reference = faer_factor(&sym, &p, &v, kind);
            let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut l = vec![0.0; sym.len_val()];
                pool.install(|| plan.factorize(&mut l, &v, symmetric(kind)))
                    .unwrap();
                let diff = max_difference(&l, &reference);
                assert!(diff <= 1e-12 * scale, "{kind:?} {threads} threads: {diff}");
                // single precision
                let v32: Vec<f32> = v.iter().map(|&x| x as f32).collect();
                let r32 = faer_factor(&sym, &p, &v32, kind);
                let mut l32 = vec![0.0f32; sym.len_val()];
                pool.install(|| plan.factorize(&mut l32, &v32, symmetric(kind)))
                    .unwrap();
                let diff = max_difference(&l32, &r32);
                assert!(
                    diff <= 1e-4 * scale,
                    "{kind:?} f32 {threads} threads: {diff}"
                );
            }
        }
    }

    /// On two threads a small factor goes the subtree-parallel way, and its solves are as
    /// accurate as the one-thread factor's; a mixed-like (quasi-definite) tangent handed to
    /// Cholesky falls back to the subtree-parallel LDL^T.
    #[test]
    fn two_threads_factorize_subtree_parallel_and_solve_as_accurately() {
        for (dofs, kind) in [(3, Factorization::Cholesky), (4, Factorization::Cholesky)] {
            let (p, v) = grid_matrix(12, dofs);
            let x_true: Vec<f64> = (0..p.n).map(|i| (i as f64 * 0.37).sin()).collect();
            let mut b = vec![0.0; p.n];
            p.matvec(&v, &x_true, &mut b);
            let mut errors = Vec::new();
            for threads in [1, 2] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let mut s = SparseSolver::new(kind);
                let mut x = b.clone();
                let rel = pool
                    .install(|| {
                        s.factorize(&p, &v)?;
                        s.solve(&p, &mut x)
                    })
                    .unwrap();
                assert!(rel < 1e-12, "{rel}");
                assert_eq!(s.subtree.is_some(), threads == 2, "{threads} threads");
                assert_eq!(s.used(), if dofs == 3 { kind } else { Factorization::Ldlt });
                let err = x
                    .iter()
                    .zip(&x_true)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                errors.push(err);
            }
            assert!(errors[1] < 1e-9, "{errors:?}");
        }
    }

    #[test]
    fn ldlt_solves_quasi_definite_and_cholesky_falls_back() {
        // [L  I; I  -0.1 I] for L the 1D Laplacian of size m
        let m: usize = 20;
        let n = 2 * m;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for j in 0..n {
            if j < m {
                for i in j.saturating_sub(1)..(j + 2).min(m) {
                    row_idx.push(i);
                    values.push(if i == j { 2.0 } else { -1.0 });
                }
                row_idx.push(j + m);
                values.push(1.0);
            } else {
                row_idx.push(j - m);
                values.push(1.0);
                row_idx.push(j);
                values.push(-0.1);
            }
            col_ptr.push(row_idx.len());
        }
        let p = Pattern {
            n,
            col_ptr,
            row_idx,
        };
        check(Factorization::Ldlt, &p, &values);
        check(Factorization::Lu, &p, &values);
        // indefinite: Cholesky falls back to LDLT on the same analysis, and the solve is
        // accurate (the quasi-definite matrix factors stably without pivoting)
        let mut s = SparseSolver::new(Factorization::Cholesky);
        s.factorize(&p, &values).unwrap();
        assert_eq!(
            s.used(),
            Factorization::Ldlt,
            "indefinite: Cholesky -> LDLT"
        );
        let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
        let mut b = vec![0.0; n];
        p.matvec(&values, &x_true, &mut b);
        let rel = s.solve(&p, &mut b).unwrap();
        assert!(rel < 1e-12, "{rel}");
        for (xi, ti) in b.iter().zip(&x_true) {
            assert!((xi - ti).abs() < 1e-9);
        }
        // and the next factorization goes to LDLT directly
        s.factorize(&p, &values).unwrap();
        assert_eq!(s.used(), Factorization::Ldlt);
        assert_eq!(s.fallbacks, 1);
    }
}
