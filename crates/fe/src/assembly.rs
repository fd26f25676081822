//! Global assembly. The sparsity pattern and the element-to-matrix scatter map are built once;
//! every assembly then only adds numbers into the same value array.
//!
//! Element kernels run in parallel with rayon over chunks of elements into a per-chunk buffer;
//! the buffer is scattered in element order on one thread, so every sum is formed in the same
//! order whatever the number of threads (results are bitwise identical for 1 and 2 threads).

use super::dofs::{DofMap, NONE};
use super::element::{ElementFailure, ElementOutput};
use super::pattern::Pattern;
use rayon::prelude::*;

const CHUNK: usize = 1024;

/// Unknowns of one coupling group of [`Assembler::with_couplings`] (four nodes; a shorter
/// group repeats one of its unknowns).
pub const COUPLING: usize = 12;

/// Sparsity pattern plus, for every element, the value index of each local `(i, j)` pair.
#[derive(Debug, Clone)]
pub struct Assembler {
    pub pattern: Pattern,
    /// `n_elements * ndof * ndof` value positions (or `NONE` when a row or column is
    /// constrained), column-major per element: `scatter[e][j * ndof + i]`.
    scatter: Vec<u32>,
    ndof: usize,
    /// The same for the embedded elements.
    embedded_scatter: Vec<u32>,
    embedded_ndof: usize,
}

/// Adds an element tangent into the global values through its scatter map.
#[inline]
fn scatter_tangent<const N: usize>(map: &[u32], out: &ElementOutput<N>, values: &mut [f64]) {
    for j in 0..N {
        for i in 0..N {
            let pos = map[j * N + i];
            if pos != NONE {
                values[pos as usize] += out.tangent[(i, j)];
            }
        }
    }
}

/// Value position of every local `(i, j)` pair of every element (`NONE` when constrained).
fn scatter_map<const N: usize>(dofs: &DofMap, pattern: &Pattern, lists: &[[usize; N]]) -> Vec<u32> {
    lists
        .par_iter()
        .flat_map_iter(|ed| {
            let mut local = vec![NONE; N * N];
            for j in 0..N {
                let cj = dofs.eq[ed[j]];
                if cj == NONE {
                    continue;
                }
                let (lo, hi) = (
                    pattern.col_ptr[cj as usize],
                    pattern.col_ptr[cj as usize + 1],
                );
                let col = &pattern.row_idx[lo..hi];
                for i in 0..N {
                    let ri = dofs.eq[ed[i]];
                    if ri == NONE {
                        continue;
                    }
                    if let Ok(pos) = col.binary_search(&(ri as usize)) {
                        local[j * N + i] = (lo + pos) as u32;
                    }
                }
            }
            local
        })
        .collect()
}

impl Assembler {
    /// Builds the pattern from the local unknown lists of all elements.
    pub fn new<const N: usize>(dofs: &DofMap, element_dofs: &[[usize; N]]) -> Self {
        Self::with_embedded::<N, 1>(dofs, element_dofs, &[])
    }

    /// [`Assembler::new`] with a second family of `M`-unknown elements (embedded elements
    /// acting on the host nodes they are tied to) in the same pattern; their contributions are
    /// added with [`Assembler::add_embedded`]. A list may repeat an unknown (padding).
    pub fn with_embedded<const N: usize, const M: usize>(
        dofs: &DofMap,
        element_dofs: &[[usize; N]],
        embedded_dofs: &[[usize; M]],
    ) -> Self {
        Self::with_couplings(dofs, element_dofs, embedded_dofs, &[])
    }

    /// [`Assembler::with_embedded`] with further groups of coupled unknowns (membrane
    /// triangles, candidate contact pairs) that enter the pattern only: their blocks are
    /// added with [`Assembler::add_block`].
    pub fn with_couplings<const N: usize, const M: usize>(
        dofs: &DofMap,
        element_dofs: &[[usize; N]],
        embedded_dofs: &[[usize; M]],
        couplings: &[[usize; COUPLING]],
    ) -> Self {
        let n = dofs.n_eq;
        let n_main = element_dofs.len();
        let n_emb = embedded_dofs.len();
        let list = |e: usize| -> &[usize] {
            if e < n_main {
                &element_dofs[e]
            } else if e < n_main + n_emb {
                &embedded_dofs[e - n_main]
            } else {
                &couplings[e - n_main - n_emb]
            }
        };
        let n_all = n_main + n_emb + couplings.len();
        // equation -> elements touching it (CSR)
        let mut count = vec![0usize; n + 1];
        for e in 0..n_all {
            for &d in list(e) {
                let q = dofs.eq[d];
                if q != NONE {
                    count[q as usize + 1] += 1;
                }
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut elems = vec![0usize; count[n]];
        for e in 0..n_all {
            for &d in list(e) {
                let q = dofs.eq[d];
                if q != NONE {
                    elems[fill[q as usize]] = e;
                    fill[q as usize] += 1;
                }
            }
        }
        let columns: Vec<Vec<usize>> = (0..n)
            .into_par_iter()
            .map(|j| {
                let mut rows = Vec::with_capacity(64);
                for &e in &elems[count[j]..count[j + 1]] {
                    for &d in list(e) {
                        let q = dofs.eq[d];
                        if q != NONE {
                            rows.push(q as usize);
                        }
                    }
                }
                rows.sort_unstable();
                rows.dedup();
                rows
            })
            .collect();
        let mut col_ptr = Vec::with_capacity(n + 1);
        col_ptr.push(0);
        let mut row_idx = Vec::with_capacity(columns.iter().map(Vec::len).sum());
        for c in &columns {
            row_idx.extend_from_slice(c);
            col_ptr.push(row_idx.len());
        }
        drop(columns);
        let pattern = Pattern {
            n,
            col_ptr,
            row_idx,
        };
        let scatter = scatter_map(dofs, &pattern, element_dofs);
        let embedded_scatter = scatter_map(dofs, &pattern, embedded_dofs);
        Self {
            pattern,
            scatter,
            ndof: N,
            embedded_scatter,
            embedded_ndof: M,
        }
    }

    /// Adds embedded element `e`'s residual (over all unknowns `ed`) and tangent.
    pub fn add_embedded<const M: usize>(
        &self,
        e: usize,
        ed: &[usize; M],
        out: &ElementOutput<M>,
        residual: &mut [f64],
        values: Option<&mut [f64]>,
    ) {
        debug_assert_eq!(M, self.embedded_ndof);
        for a in 0..M {
            residual[ed[a]] += out.residual[a];
        }
        if let Some(v) = values {
            scatter_tangent(&self.embedded_scatter[e * M * M..(e + 1) * M * M], out, v);
        }
    }

    /// Assembles the residual over all unknowns (`residual`, length `n_dofs`, so reactions
    /// appear at constrained unknowns) and, if `values` is given, the tangent on the free
    /// equations. Returns the total energy, or the lowest-numbered failing element.
    pub fn assemble<const N: usize, S, K>(
        &self,
        element_dofs: &[[usize; N]],
        state: &mut [S],
        kernel: K,
        residual: &mut [f64],
        mut values: Option<&mut [f64]>,
    ) -> Result<f64, (usize, ElementFailure)>
    where
        S: Send,
        K: Fn(usize, &mut S, &mut ElementOutput<N>) -> Result<(), ElementFailure> + Sync,
    {
        debug_assert_eq!(N, self.ndof);
        let n_el = element_dofs.len();
        let mut buf = vec![ElementOutput::<N>::zeros(); CHUNK.min(n_el.max(1))];
        let mut energy = 0.0;
        let mut start = 0;
        while start < n_el {
            let end = (start + CHUNK).min(n_el);
            let failure = buf[..end - start]
                .par_iter_mut()
                .zip(state[start..end].par_iter_mut())
                .enumerate()
                .filter_map(|(i, (out, st))| {
                    kernel(start + i, st, out).err().map(|f| (start + i, f))
                })
                .min_by_key(|(e, _)| *e);
            if let Some(f) = failure {
                return Err(f);
            }
            for (i, out) in buf[..end - start].iter().enumerate() {
                let e = start + i;
                let ed = &element_dofs[e];
                energy += out.energy;
                for a in 0..N {
                    residual[ed[a]] += out.residual[a];
                }
                if let Some(v) = values.as_deref_mut() {
                    scatter_tangent(&self.scatter[e * N * N..(e + 1) * N * N], out, v);
                }
            }
            start = end;
        }
        Ok(energy)
    }

    /// Adds a small dense block (e.g. a pressure facet's load stiffness) over global
    /// unknowns `dofs`, by search in the pattern (the block's unknowns must share an element).
    pub fn add_block<const M: usize>(
        &self,
        dofs: &DofMap,
        gdofs: &[usize; M],
        block: &nalgebra::SMatrix<f64, M, M>,
        values: &mut [f64],
    ) {
        for j in 0..M {
            let cj = dofs.eq[gdofs[j]];
            if cj == NONE {
                continue;
            }
            let (lo, hi) = (
                self.pattern.col_ptr[cj as usize],
                self.pattern.col_ptr[cj as usize + 1],
            );
            let col = &self.pattern.row_idx[lo..hi];
            for i in 0..M {
                let ri = dofs.eq[gdofs[i]];
                if ri == NONE {
                    continue;
                }
                if let Ok(pos) = col.binary_search(&(ri as usize)) {
                    values[lo + pos] += block[(i, j)];
                }
            }
        }
    }
}

/// Where small dense contributions go: the residual over all unknowns and, when a tangent is
/// wanted, its values (by search in the pattern, see [`Assembler::add_block`]).
pub struct BlockSink<'a> {
    pub assembler: &'a Assembler,
    pub dofs: &'a DofMap,
    pub residual: &'a mut [f64],
    pub values: Option<&'a mut [f64]>,
}

/// Current position of displacement node `n`: its reference position plus its displacement
/// in the state `x`.
#[inline]
pub fn current_position(positions: &[[f64; 3]], x: &[f64], n: usize) -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(
        positions[n][0] + x[3 * n],
        positions[n][1] + x[3 * n + 1],
        positions[n][2] + x[3 * n + 2],
    )
}

impl BlockSink<'_> {
    /// Adds residual `r` and tangent `k` over global unknowns `g`.
    pub fn add<const M: usize>(
        &mut self,
        g: &[usize; M],
        r: &nalgebra::SVector<f64, M>,
        k: &nalgebra::SMatrix<f64, M, M>,
    ) {
        for i in 0..M {
            self.residual[g[i]] += r[i];
        }
        if let Some(v) = self.values.as_deref_mut() {
            self.assembler.add_block(self.dofs, g, k, v);
        }
    }
}
