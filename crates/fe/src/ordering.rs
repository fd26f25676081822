//! Fill-reducing orderings for the sparse factorization.
//!
//! Besides faer's approximate minimum degree, a geometric nested dissection: recursively
//! split the equations at the median coordinate along the longest axis of their bounding
//! box, take as separator the equations of one half that couple to the other, number both
//! halves first and the separator last. On 3D meshes this usually needs less fill and fewer
//! flops than minimum degree, and its elimination tree has independent subtrees for
//! parallel factorization. The solver computes both symbolic factorizations and keeps the
//! one with the smaller factor.

use super::pattern::Pattern;

/// Below this many equations a block is numbered as it is.
const LEAF: usize = 64;

/// A permutation `order[new] = old` of the equations of `pattern`, whose equation `i` sits at
/// `position[i]`.
pub fn nested_dissection(pattern: &Pattern, position: &[[f64; 3]]) -> Vec<usize> {
    let n = pattern.n;
    let mut order = Vec::with_capacity(n);
    // side[i]: 0 unassigned to the current split, 1 left, 2 right; reused across levels
    let mut side = vec![0u8; n];
    let mut stack: Vec<(Vec<usize>, bool)> = vec![((0..n).collect(), false)];
    // Iterative post-order: (set, expanded). An expanded entry is a separator to emit.
    let mut out_blocks: Vec<Vec<usize>> = Vec::new();
    while let Some((set, emit)) = stack.pop() {
        if emit || set.len() <= LEAF {
            out_blocks.push(set);
            continue;
        }
        let (left, right, sep) = split(pattern, position, &set, &mut side);
        if left.is_empty() || right.is_empty() {
            out_blocks.push(set);
            continue;
        }
        // emitted in reverse push order: left, right, separator
        stack.push((sep, true));
        stack.push((right, false));
        stack.push((left, false));
    }
    for b in out_blocks {
        order.extend(b);
    }
    order
}

fn split(
    pattern: &Pattern,
    position: &[[f64; 3]],
    set: &[usize],
    side: &mut [u8],
) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &i in set {
        for k in 0..3 {
            lo[k] = lo[k].min(position[i][k]);
            hi[k] = hi[k].max(position[i][k]);
        }
    }
    let axis = (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(0);
    let mut coords: Vec<f64> = set.iter().map(|&i| position[i][axis]).collect();
    let mid = coords.len() / 2;
    coords.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
    let median = coords[mid];
    let mut left = Vec::new();
    let mut right = Vec::new();
    for &i in set {
        if position[i][axis] < median {
            side[i] = 1;
            left.push(i);
        } else {
            side[i] = 2;
            right.push(i);
        }
    }
    let mut sep = Vec::new();
    right.retain(|&i| {
        let couples = pattern.row_idx[pattern.col_ptr[i]..pattern.col_ptr[i + 1]]
            .iter()
            .any(|&j| side[j] == 1);
        if couples {
            sep.push(i);
        }
        !couples
    });
    for &i in set {
        side[i] = 0;
    }
    (left, right, sep)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_dissection_is_a_permutation_that_separates() {
        // 2D grid Laplacian pattern on 20 x 20 points
        let m = 20;
        let n = m * m;
        let mut col_ptr = vec![0];
        let mut row_idx = Vec::new();
        let mut pos = Vec::new();
        for j in 0..n {
            let (x, y) = (j % m, j / m);
            pos.push([x as f64, y as f64, 0.0]);
            let mut rows = vec![j];
            if x > 0 {
                rows.push(j - 1)
            }
            if x + 1 < m {
                rows.push(j + 1)
            }
            if y > 0 {
                rows.push(j - m)
            }
            if y + 1 < m {
                rows.push(j + m)
            }
            rows.sort();
            row_idx.extend(rows);
            col_ptr.push(row_idx.len());
        }
        let p = Pattern {
            n,
            col_ptr,
            row_idx,
        };
        let order = nested_dissection(&p, &pos);
        let mut seen = vec![false; n];
        for &o in &order {
            assert!(!seen[o]);
            seen[o] = true;
        }
        assert!(seen.iter().all(|&s| s));
        // the last block is the top separator: one grid line of 20 points
        let last: Vec<usize> = order[n - m..].to_vec();
        let xs: std::collections::BTreeSet<usize> = last.iter().map(|&i| i % m).collect();
        let ys: std::collections::BTreeSet<usize> = last.iter().map(|&i| i / m).collect();
        assert!(
            xs.len() == 1 || ys.len() == 1,
            "top separator is one grid line: {last:?}"
        );
    }
}
