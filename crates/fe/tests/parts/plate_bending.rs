//! Bending of a fabric strip (membrane triangles plus discrete-shell hinges) against beam
//! theory: a simply supported strip of length `L`, thickness `t` and `nu = 0` under a
//! uniform load `q` per unit area deflects at mid-span by
//!
//! ```text
//! delta = 5 q L^4 / (384 D),   D = E t^3 / 12          (per unit width, nu = 0)
//! ```
//!
//! The strip is meshed with near-equilateral triangles (rows offset by half a cell, the ends
//! straightened by half cells), the load is small (`delta / L` about 0.5 %), and the system
//! is solved by Newton with the kernels' tangents. Mid-span deflection within 3 %, with the
//! mesh rows along the strip and across it. (The hinge constant is calibrated on this strip
//! along its rows; across them and at other edge lengths it is a check.)

use mammasim_fe::element::discrete_shell::{hinge, plate_stiffness, Hinge, NDOF as HNDOF};
use mammasim_fe::element::membrane::{membrane, Fabric, MembraneGeometry, NDOF};
use mammasim_fe::element::ElementOutput;
use mammasim_fe::fabric::interior_hinges;
use nalgebra::{DMatrix, DVector, Vector3};

/// Rows `j = 0..=rows` at `y = j a sqrt(3)/2`; even rows at `x = i a`, odd rows shifted by
/// `a / 2` with the ends at `0` and `L`. Triangles between consecutive rows by advancing
/// along the row whose next node is nearer, oriented with +z normals.
fn strip(l: f64, a: f64, rows: usize) -> (Vec<Vector3<f64>>, Vec<[usize; 3]>) {
    let n = (l / a).round() as usize;
    let h = a * 3f64.sqrt() / 2.0;
    let mut nodes = Vec::new();
    let mut row_ids: Vec<Vec<usize>> = Vec::new();
    for j in 0..=rows {
        let xs: Vec<f64> = if j % 2 == 0 {
            (0..=n).map(|i| i as f64 * a).collect()
        } else {
            std::iter::once(0.0)
                .chain((0..n).map(|i| (i as f64 + 0.5) * a))
                .chain(std::iter::once(l))
                .collect()
        };
        row_ids.push(
            xs.iter()
                .map(|&x| {
                    nodes.push(Vector3::new(x, j as f64 * h, 0.0));
                    nodes.len() - 1
                })
                .collect(),
        );
    }
    let mut tris = Vec::new();
    for j in 0..rows {
        let (lo, up) = (&row_ids[j], &row_ids[j + 1]);
        let (mut i, mut k) = (0, 0);
        while i + 1 < lo.len() || k + 1 < up.len() {
            let advance_lower =
                k + 1 == up.len() || (i + 1 < lo.len() && nodes[lo[i + 1]].x <= nodes[up[k + 1]].x);
            if advance_lower {
                tris.push([lo[i], lo[i + 1], up[k]]);
                i += 1;
            } else {
                tris.push([lo[i], up[k + 1], up[k]]);
                k += 1;
            }
        }
    }
    (nodes, tris)
}

#[test]
fn simply_supported_strip_deflects_as_beam_theory() {
    for across in [false, true] {
        mid_span_deflection(across);
    }
}

/// `across`: the mesh rows run across the strip instead of along it (the other bending
/// direction relative to the triangles).
fn mid_span_deflection(across: bool) {
    let (l, a, rows) = (100.0, 2.5, 8);
    let fabric = Fabric {
        young_kpa: 3500.0,
        poisson: 0.0,
        thickness_mm: 1.05,
        polynomial_kpa: None,
    };
    let d = plate_stiffness(fabric.young_kpa, fabric.poisson, fabric.thickness_mm);
    let (nodes, tris) = if across {
        // rows along y over a 20 mm width, strip length along x
        let (n, t) = strip(
            20.0,
            a * 3f64.sqrt() / 2.0 * 2.0 / 3f64.sqrt(),
            (l / (a * 3f64.sqrt() / 2.0)).round() as usize,
        );
        let h = a * 3f64.sqrt() / 2.0;
        let scale = l / (((l / h).round()) * h);
        (
            n.iter()
                .map(|p| Vector3::new(p.y * scale, p.x, 0.0))
                .collect(),
            t.iter().map(|t| [t[0], t[2], t[1]]).collect(),
        )
    } else {
        strip(l, a, rows)
    };
    let n = nodes.len();
    let hinges: Vec<([usize; 4], Hinge)> = interior_hinges(&tris)
        .unwrap()
        .into_iter()
        .map(|h| (h, Hinge::new(h.map(|i| nodes[i].into()), d).unwrap()))
        .collect();
    let geoms: Vec<MembraneGeometry> = tris
        .iter()
        .map(|t| MembraneGeometry::new(t.map(|i| nodes[i].into())).unwrap())
        .collect();
    // tributary areas and the target
    let mut area = vec![0.0; n];
    for g in geoms.iter().zip(&tris) {
        for &i in g.1 {
            area[i] += g.0.area / 3.0;
        }
    }
    let width: f64 = area.iter().sum::<f64>() / l;
    let delta = 0.5; // mm, the expected mid-span deflection
    let q = delta * 384.0 * d / (5.0 * l.powi(4));
    let expected = 5.0 * q * l.powi(4) / (384.0 * d);
    // supports: z at both ends, x at x = 0, y at the first node
    let mut fixed = vec![false; 3 * n];
    for (i, p) in nodes.iter().enumerate() {
        if p.x < 1e-9 || p.x > l - 1e-9 {
            fixed[3 * i + 2] = true;
        }
        if p.x < 1e-9 {
            fixed[3 * i] = true;
        }
    }
    fixed[1] = true;
    let free: Vec<usize> = (0..3 * n).filter(|&k| !fixed[k]).collect();
    let mut u = vec![0.0; 3 * n];
    let mut converged = false;
    for _ in 0..20 {
        let x: Vec<Vector3<f64>> = (0..n)
            .map(|i| nodes[i] + Vector3::new(u[3 * i], u[3 * i + 1], u[3 * i + 2]))
            .collect();
        let mut r = DVector::<f64>::zeros(3 * n);
        let mut kk = DMatrix::<f64>::zeros(3 * n, 3 * n);
        let mut out = ElementOutput::<NDOF>::zeros();
        for (t, g) in tris.iter().zip(&geoms) {
            membrane(&g.grad, g.area, &t.map(|i| x[i]), &fabric, &mut out);
            for p in 0..NDOF {
                r[3 * t[p / 3] + p % 3] += out.residual[p];
                for s in 0..NDOF {
                    kk[(3 * t[p / 3] + p % 3, 3 * t[s / 3] + s % 3)] += out.tangent[(p, s)];
                }
            }
        }
        let mut bend = ElementOutput::<HNDOF>::zeros();
        for (h, hg) in &hinges {
            hinge(hg, &h.map(|i| x[i]), &mut bend);
            for p in 0..HNDOF {
                r[3 * h[p / 3] + p % 3] += bend.residual[p];
                for s in 0..HNDOF {
                    kk[(3 * h[p / 3] + p % 3, 3 * h[s / 3] + s % 3)] += bend.tangent[(p, s)];
                }
            }
        }
        for i in 0..n {
            r[3 * i + 2] += q * area[i];
        }
        let rf = DVector::from_iterator(free.len(), free.iter().map(|&k| r[k]));
        if rf.norm() < 1e-8 * q * l * width {
            converged = true;
            break;
        }
        let kf = DMatrix::from_fn(free.len(), free.len(), |p, s| kk[(free[p], free[s])]);
        let du = kf.lu().solve(&(-rf)).expect("regular tangent");
        for (p, &k) in free.iter().enumerate() {
            u[k] += du[p];
        }
    }
    assert!(converged, "Newton did not converge");
    let mid: Vec<f64> = (0..n)
        .filter(|&i| (nodes[i].x - l / 2.0).abs() < 1e-9)
        .map(|i| -u[3 * i + 2])
        .collect();
    let got = mid.iter().sum::<f64>() / mid.len() as f64;
    let err = (got - expected).abs() / expected;
    eprintln!("plate strip (rows across: {across}): mid-span {got:.5} mm vs beam theory {expected:.5} mm ({:.2} %)", 100.0 * err);
    assert!(err < 0.03, "mid-span deflection {got} vs {expected}");
}
