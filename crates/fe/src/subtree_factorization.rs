//! The numeric LL^T or LDL^T of faer's supernodal symbolic analysis with **subtree
//! parallelism**: independent subtrees of the supernodal elimination tree factorize on
//! different threads, and only the supernodes above them (the top separators) use faer's
//! parallel dense kernels.
//!
//! faer 0.24 parallelizes its own supernodal factorization only inside the dense updates, so
//! on the fronts of a 15k-equation tangent a second thread does not pay; MUMPS gives whole
//! subtrees to its processes instead. This module does the same on faer's layout, so faer's
//! triangular solves read the factor unchanged.
//!
//! The factorization is left-looking, supernode by supernode as faer's (George & Liu 1981,
//! ch. 5; Ng & Peyton 1993): for supernode `s` with columns `J_s` and the rows `R_s` below,
//!
//! ```text
//! L[J_s ∪ R_s, J_s]  =  A[J_s ∪ R_s, J_s]  −  Σ_{d updates s} L[·, J_d] D_d L[J_s, J_d]^T   (1)
//! L[J_s, J_s] D_s L[J_s, J_s]^T  =  (1) restricted to J_s          (dense LL^T or LDL^T)   (2)
//! L[R_s, J_s]  =  (1)[R_s] L[J_s, J_s]^-T D_s^-1                   (triangular solve)      (3)
//! ```
//!
//! (`D = I` for LL^T). Supernode `s` reads only its descendants' columns and writes only its
//! own, so two subtrees factorize independently ([`Factor`] states the invariant). A
//! left-looking supernode gathers all its descendants' updates (1) itself, so the top
//! separators carry much of the work (the root a third on the 10 mm torso's tangent): there the
//! updates (1) are gathered in two halves on two threads and the dense (2)–(3) use faer's
//! parallel kernels. Used below `linear::PARALLEL_FACTOR_FROM_NNZ` entries, where it
//! beats faer's own factorization on two threads; above, faer's parallel dense kernels on
//! the large top separators win (`benches/factorization.rs`).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::{ldlt, llt};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_unit_lower_triangular_in_place,
};
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::sparse::linalg::cholesky::{SymbolicCholesky, SymbolicCholeskyRaw};
use faer::{Accum, MatMut, MatRef, Par};

use super::pattern::Pattern;

/// Which symmetric factorization: `L L^T`, or `L D L^T` with a unit lower `L`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Symmetric {
    Llt,
    Ldlt,
}

/// Why a subtree-parallel factorization failed.
#[derive(Debug, thiserror::Error)]
pub(crate) enum FactorError {
    /// A pivot of the dense factorization (2) that is not positive (LL^T) or is zero (LDL^T).
    #[error("{kind:?}: a non-positive or zero pivot in the columns from {column}")]
    Pivot { kind: Symmetric, column: usize },
    /// An LDL^T, which does not stop at a negative or tiny pivot, with a non-finite entry.
    #[error("non-finite LDLT factor")]
    NonFinite,
}

/// The real arithmetic a factor is computed in (`f64`, or `f32` for a preconditioner).
pub(crate) trait Scalar:
    faer::traits::RealField
    + Copy
    + Send
    + Sync
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::AddAssign
    + std::ops::SubAssign
    + std::ops::MulAssign
    + Into<f64>
{
    const ZERO: Self;
    const ONE: Self;
}

impl Scalar for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
}

impl Scalar for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
}

const NONE: usize = usize::MAX;

/// A subtree is split among threads only while its factorization costs at least this share
/// of the whole (smaller ones are not worth a task).
const TASK_SHARE: f64 = 1.0 / 32.0;

/// A supernode computed outside the parallel subtrees uses faer's parallel dense kernels
/// from this many floating-point operations on.
const PARALLEL_DENSE_FROM_FLOPS: f64 = 2.0e7;

/// The supernodal tree of one symbolic analysis, arranged for the subtree-parallel
/// factorization; built once per analysis.
pub(crate) struct SubtreePlan {
    n: usize,
    /// First column of each supernode, and one past the last (`n_super + 1`).
    begin: Vec<usize>,
    /// Each supernode's rows below its diagonal block: `rows[row_ptr[s]..row_ptr[s + 1]]`,
    /// sorted, in the permuted numbering.
    row_ptr: Vec<usize>,
    rows: Vec<usize>,
    /// Each supernode's dense column-major block in the value array.
    val_ptr: Vec<usize>,
    /// The supernodes in a postorder of the tree, each one's place in it, and the place of
    /// the first of its subtree (which is `post[first[s]..=place[s]]`).
    post: Vec<usize>,
    /// The roots of the tree (supernodes with no rows below), increasing.
    roots: Vec<usize>,
    place: Vec<usize>,
    first: Vec<usize>,
    /// Each supernode's children: `children[child_ptr[s]..child_ptr[s + 1]]`, increasing.
    child_ptr: Vec<usize>,
    children: Vec<usize>,
    /// The supernodes whose columns update each supernode in (1): `updates[update_ptr[s]..]`.
    update_ptr: Vec<usize>,
    updates: Vec<usize>,
    /// The matrix entries of each supernode: `(offset in its block, index in the matrix's
    /// values)`, `entries[entry_ptr[s]..entry_ptr[s + 1]]`.
    entry_ptr: Vec<usize>,
    entries: Vec<(usize, usize)>,
    /// Floating-point operations of each subtree, of each supernode (its dense work and the
    /// updates it gathers), and of the updates alone.
    subtree_flops: Vec<f64>,
    own_flops: Vec<f64>,
    update_flops: Vec<f64>,
    total_flops: f64,
    /// The widest supernode.
    max_cols: usize,
}

impl SubtreePlan {
    /// The plan for `sym` (a supernodal analysis of the matrix with the full pattern
    /// `pattern`); `None` for a simplicial analysis or supernodes not in postorder.
    pub(crate) fn new(sym: &SymbolicCholesky<usize>, pattern: &Pattern) -> Option<Self> {
        let SymbolicCholeskyRaw::Supernodal(s) = sym.raw() else {
            return None;
        };
        let n = pattern.n;
        let ns = s.n_supernodes();
        let mut begin = s.supernode_begin().to_vec();
        begin.push(*s.supernode_end().last()?);
        let row_ptr = s.col_ptr_for_row_idx().to_vec();
        let nnz_per = s.nnz_per_super();
        // faer's row_idx may hold spare room after a supernode's pattern: compact it
        let mut rows = Vec::with_capacity(row_ptr[ns]);
        let mut compact_ptr = vec![0usize; ns + 1];
        for k in 0..ns {
            rows.extend_from_slice(&s.row_idx()[row_ptr[k]..row_ptr[k] + nnz_per[k]]);
            compact_ptr[k + 1] = rows.len();
        }
        let row_ptr = compact_ptr;
        let val_ptr = s.col_ptr_for_val().to_vec();
        let mut col_super = vec![0usize; n];
        for k in 0..ns {
            col_super[begin[k]..begin[k + 1]].fill(k);
        }
        // the tree (a parent after its children, as in any elimination tree)
        let mut parent = vec![NONE; ns];
        for d in 0..ns {
            if let Some(&r) = rows[row_ptr[d]..row_ptr[d + 1]].first() {
                let p = col_super[r];
                if p <= d {
                    return None;
                }
                parent[d] = p;
            }
        }
        let mut child_ptr = vec![0usize; ns + 1];
        for &p in &parent {
            if p != NONE {
                child_ptr[p + 1] += 1;
            }
        }
        for k in 0..ns {
            child_ptr[k + 1] += child_ptr[k];
        }
        let mut children = vec![0usize; child_ptr[ns]];
        let mut fill = child_ptr.clone();
        for (d, &p) in parent.iter().enumerate() {
            if p != NONE {
                children[fill[p]] = d;
                fill[p] += 1;
            }
        }
        // a postorder: faer's numbering is a topological order, not always a postorder
        let mut post = Vec::with_capacity(ns);
        let mut place = vec![0usize; ns];
        let mut first = vec![0usize; ns];
        let roots: Vec<usize> = (0..ns).filter(|&k| parent[k] == NONE).collect();
        for &root in &roots {
            postorder(
                root, &child_ptr, &children, &mut post, &mut place, &mut first,
            );
        }
        // which supernodes each supernode's rows update, then inverted; each supernode's
        // cost is its dense work in (2)–(3) and the products of (1) it gathers
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut own_flops: Vec<f64> = (0..ns)
            .map(|k| {
                let w = (begin[k + 1] - begin[k]) as f64;
                let r = (row_ptr[k + 1] - row_ptr[k]) as f64;
                w * w * w / 3.0 + r * w * w
            })
            .collect();
        let mut update_flops = vec![0.0f64; ns];
        for d in 0..ns {
            let pat = &rows[row_ptr[d]..row_ptr[d + 1]];
            let dcols = begin[d + 1] - begin[d];
            let mut i = 0;
            while i < pat.len() {
                let target = col_super[pat[i]];
                let mid = pat[i..].partition_point(|&r| r < begin[target + 1]);
                update_flops[target] += 2.0 * ((pat.len() - i) * mid * dcols) as f64;
                pairs.push((target, d));
                i += mid;
            }
        }
        pairs.sort_unstable();
        let mut update_ptr = vec![0usize; ns + 1];
        for &(t, _) in &pairs {
            update_ptr[t + 1] += 1;
        }
        for k in 0..ns {
            update_ptr[k + 1] += update_ptr[k];
        }
        let updates = pairs.into_iter().map(|(_, d)| d).collect();
        // the matrix's upper-triangle entries in the permuted lower triangle
        let inverse: Vec<usize> = match sym.perm() {
            Some(p) => p.arrays().1.to_vec(),
            None => (0..n).collect(),
        };
        let mut entries_of: Vec<(usize, usize, usize)> = Vec::with_capacity(pattern.nnz() / 2 + n);
        for c in 0..n {
            for p in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
                let r = pattern.row_idx[p];
                if r > c {
                    continue;
                }
                let (i, j) = (inverse[r], inverse[c]);
                let (row, col) = (i.max(j), i.min(j));
                let k = col_super[col];
                let nrows = begin[k + 1] - begin[k] + row_ptr[k + 1] - row_ptr[k];
                let local_row = if row < begin[k + 1] {
                    row - begin[k]
                } else {
                    let pat = &rows[row_ptr[k]..row_ptr[k + 1]];
                    begin[k + 1] - begin[k] + pat.binary_search(&row).ok()?
                };
                entries_of.push((k, (col - begin[k]) * nrows + local_row, p));
            }
        }
        entries_of.sort_unstable();
        let mut entry_ptr = vec![0usize; ns + 1];
        for &(k, _, _) in &entries_of {
            entry_ptr[k + 1] += 1;
        }
        for k in 0..ns {
            entry_ptr[k + 1] += entry_ptr[k];
        }
        let entries = entries_of.into_iter().map(|(_, o, p)| (o, p)).collect();
        for (own, upd) in own_flops.iter_mut().zip(&update_flops) {
            *own += upd;
        }
        let mut subtree_flops = own_flops.clone();
        for d in 0..ns {
            if parent[d] != NONE {
                subtree_flops[parent[d]] += subtree_flops[d];
            }
        }
        let total_flops = own_flops.iter().sum();
        let max_cols = (0..ns).map(|k| begin[k + 1] - begin[k]).max().unwrap_or(0);
        Some(Self {
            n,
            begin,
            row_ptr,
            rows,
            val_ptr,
            post,
            roots,
            place,
            first,
            child_ptr,
            children,
            update_ptr,
            updates,
            entry_ptr,
            entries,
            subtree_flops,
            own_flops,
            update_flops,
            total_flops,
            max_cols,
        })
    }

    /// How many supernodes split into two or more subtrees worth a task each, and whether
    /// some supernode gathers its updates in two halves (what the tests must exercise).
    #[cfg(test)]
    pub(crate) fn parallel_shape(&self) -> (usize, bool) {
        let worth = |c: &usize| self.subtree_flops[*c] >= TASK_SHARE * self.total_flops;
        let branching = (0..self.n_super())
            .filter(|&s| self.children(s).iter().filter(|c| worth(c)).count() >= 2)
            .count();
        let halves = self
            .update_flops
            .iter()
            .any(|&f| f >= PARALLEL_DENSE_FROM_FLOPS);
        (branching, halves)
    }

    fn n_super(&self) -> usize {
        self.begin.len() - 1
    }

    fn children(&self, s: usize) -> &[usize] {
        &self.children[self.child_ptr[s]..self.child_ptr[s + 1]]
    }

    /// Numeric LL^T (`kind == Cholesky`) or LDL^T of the matrix `values` (on the pattern the
    /// plan was made with) into `l_values`, faer's supernodal layout, on the threads of the
    /// current rayon pool.
    pub(crate) fn factorize<T: Scalar>(
        &self,
        l_values: &mut [T],
        values: &[T],
        kind: Symmetric,
    ) -> Result<(), FactorError> {
        let threads = rayon::current_num_threads();
        let ldlt = kind == Symmetric::Ldlt;
        let job = Job {
            plan: self,
            values,
            factor: Factor {
                ptr: l_values.as_mut_ptr(),
                len: l_values.len(),
            },
            ldlt,
            threads,
        };
        assert_eq!(l_values.len(), self.val_ptr[self.n_super()]);
        job.forest(&self.roots)?;
        if ldlt && l_values.iter().any(|&v| !v.into().is_finite()) {
            return Err(FactorError::NonFinite);
        }
        Ok(())
    }
}

/// The factor's values, shared by the tasks of one factorization. Each supernode's block is
/// written by the one task that factorizes it, and read afterwards only by the tasks of its
/// ancestors, which `rayon::join` orders after that task; two tasks that run at once hold
/// disjoint subtrees. That is the invariant that makes [`Factor::block_mut`] sound.
struct Factor<T> {
    ptr: *mut T,
    len: usize,
}

// SAFETY: the values are plain numbers; the tasks' access is disjoint as documented above.
unsafe impl<T: Send> Send for Factor<T> {}
unsafe impl<T: Sync> Sync for Factor<T> {}

impl<T> Factor<T> {
    /// The values `range` (one supernode's block), to write.
    ///
    /// # Safety
    /// No other reference into `range` lives while the returned one does.
    #[allow(clippy::mut_from_ref)]
    unsafe fn block_mut(&self, range: std::ops::Range<usize>) -> &mut [T] {
        assert!(range.start <= range.end && range.end <= self.len);
        // SAFETY: in bounds (checked), and exclusive by the caller's promise
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }

    /// The values `range` (a finished supernode's block), to read.
    ///
    /// # Safety
    /// No mutable reference into `range` lives while the returned one does.
    unsafe fn block(&self, range: std::ops::Range<usize>) -> &[T] {
        assert!(range.start <= range.end && range.end <= self.len);
        // SAFETY: in bounds (checked), and not written meanwhile by the caller's promise
        unsafe { std::slice::from_raw_parts(self.ptr.add(range.start), range.len()) }
    }
}

/// Appends the subtree of `root` to `post` in postorder (children in increasing order before
/// their parent), recording each node's `place` and its subtree's `first` place; iterative,
/// as a tree may be deep.
fn postorder(
    root: usize,
    child_ptr: &[usize],
    children: &[usize],
    post: &mut Vec<usize>,
    place: &mut [usize],
    first: &mut [usize],
) {
    // (node, how many of its children have been entered)
    let mut stack = vec![(root, 0usize)];
    first[root] = post.len();
    while let Some((k, entered)) = stack.pop() {
        let kids = &children[child_ptr[k]..child_ptr[k + 1]];
        if let Some(&c) = kids.get(entered) {
            stack.push((k, entered + 1));
            first[c] = post.len();
            stack.push((c, 0));
        } else {
            place[k] = post.len();
            post.push(k);
        }
    }
}

/// One numeric factorization in progress.
struct Job<'a, T> {
    plan: &'a SubtreePlan,
    values: &'a [T],
    factor: Factor<T>,
    ldlt: bool,
    threads: usize,
}

/// A thread's scratch for the updates of (1): the update product, the `D`-scaled columns,
/// and the block rows of the target supernode's rows.
struct Buffers<T> {
    product: Vec<T>,
    scaled: Vec<T>,
    row_map: Vec<usize>,
}

/// A task's scratch: the map from a global row to its row in the current supernode's block,
/// the update buffers, and faer's dense scratch.
struct Workspace<T> {
    local_row: Vec<usize>,
    buffers: Buffers<T>,
    dense: MemBuffer,
}

impl<T: Scalar> Job<'_, T> {
    fn buffers(&self) -> Buffers<T> {
        Buffers {
            product: Vec::new(),
            scaled: Vec::new(),
            row_map: Vec::new(),
        }
    }

    fn workspace(&self) -> Workspace<T> {
        let w = self.plan.max_cols;
        let par = Par::rayon(self.threads);
        let req = StackReq::any_of(&[
            llt::factor::cholesky_in_place_scratch::<T>(w, par, Default::default()),
            ldlt::factor::cholesky_in_place_scratch::<T>(w, par, Default::default()),
        ]);
        Workspace {
            local_row: vec![NONE; self.plan.n],
            buffers: self.buffers(),
            dense: MemBuffer::new(req),
        }
    }

    /// Factorizes the subtrees of `roots` (consecutive, in increasing order) into `vals`,
    /// which begins at the value offset `base` and spans exactly those subtrees.
    fn forest(&self, roots: &[usize]) -> Result<(), FactorError> {
        let p = self.plan;
        let work: f64 = roots.iter().map(|&r| p.subtree_flops[r]).sum();
        match roots {
            [] => Ok(()),
            [s] => self.subtree(*s),
            _ if self.threads == 1 || work < TASK_SHARE * p.total_flops => self.sequential(roots),
            _ => {
                // split the roots where the work halves
                let total: f64 = roots.iter().map(|&r| p.subtree_flops[r]).sum();
                let mut acc = 0.0;
                let mut k = 1;
                for (i, &r) in roots.iter().enumerate().take(roots.len() - 1) {
                    acc += p.subtree_flops[r];
                    k = i + 1;
                    if acc >= 0.5 * total {
                        break;
                    }
                }
                let (left, right) = roots.split_at(k);
                let (a, b) = rayon::join(|| self.forest(left), || self.forest(right));
                a.and(b)
            }
        }
    }

    /// Factorizes the subtree of `s` into `vals` (its value range, from offset `base`):
    /// sequentially when small or on one thread, else its children's subtrees in parallel
    /// and then the chain of supernodes above them, each with its updates gathered and its
    /// dense blocks computed on all threads.
    fn subtree(&self, s: usize) -> Result<(), FactorError> {
        let p = self.plan;
        let parallel = self.threads > 1 && p.subtree_flops[s] >= TASK_SHARE * p.total_flops;
        if !parallel {
            return self.sequential(&[s]);
        }
        // the chain of single children down from s, to where the tree branches (or ends)
        let mut bottom = s;
        while let [only] = p.children(bottom) {
            bottom = *only;
        }
        self.forest(p.children(bottom))?;
        let mut ws = self.workspace();
        // the chain follows its bottom in the postorder
        for &t in &p.post[p.place[bottom]..=p.place[s]] {
            self.supernode(t, &mut ws, true)?;
        }
        Ok(())
    }

    /// Factorizes the subtrees of `roots` one supernode after another, in one task.
    fn sequential(&self, roots: &[usize]) -> Result<(), FactorError> {
        let p = self.plan;
        let mut ws = self.workspace();
        for &r in roots {
            for &t in &p.post[p.first[r]..=p.place[r]] {
                self.supernode(t, &mut ws, false)?;
            }
        }
        Ok(())
    }

    /// Equations (1)–(3) for supernode `s`, whose descendants are finished; `shared` when no
    /// other task runs, so that its work may use all threads.
    fn supernode(&self, s: usize, ws: &mut Workspace<T>, shared: bool) -> Result<(), FactorError> {
        let p = self.plan;
        let (s_start, s_end) = (p.begin[s], p.begin[s + 1]);
        let s_cols = s_end - s_start;
        let s_pat = &p.rows[p.row_ptr[s]..p.row_ptr[s + 1]];
        let s_rows = s_cols + s_pat.len();
        // SAFETY: this task alone factorizes s (the `Factor` invariant)
        let own = unsafe { self.factor.block_mut(p.val_ptr[s]..p.val_ptr[s + 1]) };
        own.fill(T::ZERO);
        for &(o, src) in &p.entries[p.entry_ptr[s]..p.entry_ptr[s + 1]] {
            own[o] += self.values[src];
        }
        for (i, &r) in s_pat.iter().enumerate() {
            ws.local_row[r] = s_cols + i;
        }
        // (1): the updates from the descendants, in two halves on two threads when heavy
        let updates = &p.updates[p.update_ptr[s]..p.update_ptr[s + 1]];
        let target = Target {
            s,
            local_row: &ws.local_row,
        };
        if shared && p.update_flops[s] >= PARALLEL_DENSE_FROM_FLOPS && updates.len() > 1 {
            let (first, second) = updates.split_at(self.halfway(s, updates));
            let mut other = vec![T::ZERO; own.len()];
            rayon::join(
                || self.gather(&target, first, own, &mut ws.buffers),
                || self.gather(&target, second, &mut other, &mut self.buffers()),
            );
            own.iter_mut().zip(&other).for_each(|(a, &b)| *a += b);
        } else {
            self.gather(&target, updates, own, &mut ws.buffers);
        }
        for &r in s_pat {
            ws.local_row[r] = NONE;
        }
        // (2) and (3)
        let par = if shared && p.own_flops[s] >= PARALLEL_DENSE_FROM_FLOPS {
            Par::rayon(self.threads)
        } else {
            Par::Seq
        };
        let ls = MatMut::from_column_major_slice_mut(own, s_rows, s_cols);
        let (mut top, mut bottom) = ls.split_at_row_mut(s_cols);
        let stack = MemStack::new(&mut ws.dense);
        let (kind, factored) = if self.ldlt {
            let r = ldlt::factor::cholesky_in_place(
                top.rb_mut(),
                Default::default(),
                par,
                stack,
                Default::default(),
            );
            (Symmetric::Ldlt, r.is_ok())
        } else {
            let r = llt::factor::cholesky_in_place(
                top.rb_mut(),
                Default::default(),
                par,
                stack,
                Default::default(),
            );
            (Symmetric::Llt, r.is_ok())
        };
        if !factored {
            return Err(FactorError::Pivot {
                kind,
                column: s_start,
            });
        }
        if self.ldlt {
            for j in 1..s_cols {
                for i in 0..j {
                    top[(i, j)] = T::ZERO;
                }
            }
            solve_unit_lower_triangular_in_place(top.rb(), bottom.rb_mut().transpose_mut(), par);
            for j in 0..s_cols {
                let inv = T::ONE / top[(j, j)];
                for i in 0..s_pat.len() {
                    bottom[(i, j)] *= inv;
                }
            }
        } else {
            solve_lower_triangular_in_place(top.rb(), bottom.rb_mut().transpose_mut(), par);
        }
        Ok(())
    }

    /// Where the updates of `s` from `updates` split into two halves of equal work.
    fn halfway(&self, s: usize, updates: &[usize]) -> usize {
        let p = self.plan;
        let cost = |d: usize| {
            let d_pat = &p.rows[p.row_ptr[d]..p.row_ptr[d + 1]];
            let start = d_pat.partition_point(|&r| r < p.begin[s]);
            let mid = d_pat[start..].partition_point(|&r| r < p.begin[s + 1]);
            ((d_pat.len() - start) * mid * (p.begin[d + 1] - p.begin[d])) as f64
        };
        let total: f64 = updates.iter().map(|&d| cost(d)).sum();
        let mut acc = 0.0;
        for (i, &d) in updates.iter().enumerate() {
            acc += cost(d);
            if acc >= 0.5 * total {
                return (i + 1).min(updates.len() - 1);
            }
        }
        updates.len() / 2
    }

    /// Subtracts the updates of (1) from the supernodes `updates` into `block`, laid out as
    /// the target supernode's block.
    fn gather(
        &self,
        target: &Target<'_>,
        updates: &[usize],
        block: &mut [T],
        buf: &mut Buffers<T>,
    ) {
        let p = self.plan;
        let s = target.s;
        let (s_start, s_end) = (p.begin[s], p.begin[s + 1]);
        let s_rows = s_end - s_start + p.row_ptr[s + 1] - p.row_ptr[s];
        for &d in updates {
            let d_cols = p.begin[d + 1] - p.begin[d];
            let d_pat = &p.rows[p.row_ptr[d]..p.row_ptr[d + 1]];
            let d_rows = d_cols + d_pat.len();
            // SAFETY: d, a descendant of s, is finished and no longer written (the `Factor`
            // invariant)
            let ld_values = unsafe { self.factor.block(p.val_ptr[d]..p.val_ptr[d + 1]) };
            let ld = MatRef::from_column_major_slice(ld_values, d_rows, d_cols);
            let start = d_pat.partition_point(|&r| r < s_start);
            let mid = d_pat[start..].partition_point(|&r| r < s_end);
            let m = d_pat.len() - start;
            let below = ld.subrows(d_cols + start, m);
            let top = below.subrows(0, mid);
            if buf.product.len() < m * mid {
                buf.product.resize(m * mid, T::ZERO);
            }
            if self.ldlt && buf.scaled.len() < mid * d_cols {
                buf.scaled.resize(mid * d_cols, T::ZERO);
            }
            let product = MatMut::from_column_major_slice_mut(&mut buf.product[..m * mid], m, mid);
            if self.ldlt {
                let mut scaled = MatMut::from_column_major_slice_mut(
                    &mut buf.scaled[..mid * d_cols],
                    mid,
                    d_cols,
                );
                for j in 0..d_cols {
                    let dj = ld[(j, j)];
                    for i in 0..mid {
                        scaled[(i, j)] = top[(i, j)] * dj;
                    }
                }
                matmul(
                    product,
                    Accum::Replace,
                    below,
                    scaled.rb().transpose(),
                    T::ONE,
                    Par::Seq,
                );
            } else {
                matmul(
                    product,
                    Accum::Replace,
                    below,
                    top.transpose(),
                    T::ONE,
                    Par::Seq,
                );
            }
            buf.row_map.clear();
            buf.row_map
                .extend(d_pat[start..].iter().enumerate().map(|(i, &r)| {
                    if i < mid {
                        r - s_start
                    } else {
                        target.local_row[r]
                    }
                }));
            let product = &buf.product[..m * mid];
            for jj in 0..mid {
                let col = &mut block[buf.row_map[jj] * s_rows..][..s_rows];
                let pcol = &product[jj * m..][..m];
                for ii in jj..m {
                    let r = buf.row_map[ii];
                    col[r] -= pcol[ii];
                }
            }
        }
    }
}

/// The supernode whose updates are gathered, and the block row of each of its rows.
struct Target<'a> {
    s: usize,
    local_row: &'a [usize],
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
    use faer::Side;

    /// A node-blocked matrix on a `g^3` grid of nodes, 7-point neighbours: `dofs = 3` gives
    /// `L ⊗ B` (SPD, like a displacement tangent); `dofs = 4` adds a pressure per node coupled
    /// to its neighbours' displacements with `−1/2` on the diagonal (quasi-definite, like a
    /// mixed tangent).
    pub(crate) fn grid_matrix(g: usize, dofs: usize) -> (Pattern, Vec<f64>) {
        let b = [[2.0, 0.5, 0.2], [0.5, 2.0, 0.3], [0.2, 0.3, 2.0]];
        let node = |x: usize, y: usize, z: usize| (x * g + y) * g + z;
        let nn = g * g * g;
        let n = nn * dofs;
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for x in 0..g {
            for y in 0..g {
                for z in 0..g {
                    let i = node(x, y, z);
                    let mut nbrs = vec![(i, 6.1)];
                    for (dx, dy, dz) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (a, bb, c) = (x + dx, y + dy, z + dz);
                        if a < g && bb < g && c < g {
                            nbrs.push((node(a, bb, c), -1.0));
                        }
                    }
                    for &(j, l) in &nbrs {
                        for (p, bp) in b.iter().enumerate() {
                            for (q, bpq) in bp.iter().enumerate() {
                                let (r, c) = (i * dofs + p, j * dofs + q);
                                cols[c].push((r, l * bpq));
                                if i != j {
                                    cols[r].push((c, l * bpq));
                                }
                            }
                        }
                        if dofs == 4 {
                            for p in 0..3 {
                                let w = 0.1 * (p as f64 + 1.0) * if i == j { 1.0 } else { -0.7 };
                                let (u, pr) = (j * dofs + p, i * dofs + 3);
                                cols[pr].push((u, w));
                                cols[u].push((pr, w));
                            }
                        }
                    }
                    if dofs == 4 {
                        cols[i * dofs + 3].push((i * dofs + 3, -0.5));
                    }
                }
            }
        }
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut values = Vec::new();
        for mut c in cols {
            c.sort_by_key(|e| e.0);
            let mut k = 0;
            while k < c.len() {
                let r = c[k].0;
                let mut v = 0.0;
                while k < c.len() && c[k].0 == r {
                    v += c[k].1;
                    k += 1;
                }
                row_idx.push(r);
                values.push(v);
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

    /// faer's symbolic analysis of `p` under its AMD ordering.
    pub(crate) fn amd_analysis(p: &Pattern) -> SymbolicCholesky<usize> {
        factorize_symbolic_cholesky(
            p.symbolic(),
            Side::Upper,
            SymmetricOrdering::Amd,
            Default::default(),
        )
        .expect("a symbolic analysis")
    }

    /// A matrix that is not positive definite fails the LL^T, as faer's does.
    #[test]
    fn an_indefinite_matrix_fails_the_subtree_llt() {
        let (p, v) = grid_matrix(8, 4);
        let sym = amd_analysis(&p);
        let plan = SubtreePlan::new(&sym, &p).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let mut l = vec![0.0; sym.len_val()];
        assert!(pool
            .install(|| plan.factorize(&mut l, &v, Symmetric::Llt))
            .is_err());
    }
}
