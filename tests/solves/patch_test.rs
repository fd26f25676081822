//! Patch test: an affine deformation prescribed on the boundary of an irregular mesh is
//! reproduced exactly inside, for both element formulations.

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, MooneyRivlin};
use mammasim::fe::mesh::generate::box_mesh;
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};

fn run(formulation: Formulation) {
    let mut mesh = box_mesh(30.0, 20.0, 25.0, [4, 3, 4]);
    let boundary = mesh.boundary_node_ids();
    let is_boundary: Vec<bool> = {
        let mut b = vec![false; mesh.n_nodes()];
        boundary.iter().for_each(|&n| b[n] = true);
        b
    };
    // Distort the interior so the patch is irregular.
    for (n, p) in mesh.nodes.iter_mut().enumerate() {
        if !is_boundary[n] {
            let s = (n as f64 * 1.7).sin();
            p[0] += 1.5 * s;
            p[1] -= 1.2 * (n as f64 * 0.9).cos();
            p[2] += 1.1 * s * s;
        }
    }
    assert!(mesh.validate().is_ok());
    let f = [[1.12, 0.05, -0.03], [0.02, 0.93, 0.04], [-0.01, 0.06, 1.05]];
    let affine = |x: &[f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|j| f[i][j] * x[j]).sum::<f64>() - x[i])
    };
    let law = Law::MooneyRivlin(MooneyRivlin {
        c10: 0.3,
        c01: 0.31,
        c11: 2.25,
        c20: 4.72,
        c02: 3.8,
    });
    let mat = Material::new(law, bulk_modulus_from_nu(1.22, 0.495), 1000.0);
    let mut model = Model::new(mesh.clone(), vec![mat], formulation);
    // one constraint per boundary node, each with its own affine displacement
    for &n in &boundary {
        model.constraints.push(Constraint {
            name: format!("b{n}"),
            nodes: vec![n],
            components: [true; 3],
            displacement_mm: affine(&mesh.nodes[n]),
            curve: Default::default(),
        });
    }
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 2,
            ..Default::default()
        },
        &Silent,
    )
    .expect("patch solve converges");
    let mut worst = 0.0f64;
    for n in 0..mesh.n_nodes() {
        let exact = affine(&mesh.nodes[n]);
        for k in 0..3 {
            worst = worst.max((sol.displacement[n][k] - exact[k]).abs());
        }
    }
    assert!(
        worst < 1e-10,
        "{formulation:?}: max interior error {worst:e} mm"
    );
    if let Some(p) = &sol.pressure {
        // uniform pressure p = K (J - 1)
        let j = {
            let m = nalgebra::Matrix3::from_fn(|i, k| f[i][k]);
            m.determinant()
        };
        let exact = mat.bulk_modulus * (j - 1.0);
        for &pn in p {
            assert!(
                (pn - exact).abs() < 1e-9 * exact.abs(),
                "pressure {pn} vs {exact}"
            );
        }
    }
}

#[test]
fn patch_test_tet4() {
    crate::one_solver_thread();
    run(Formulation::Tet4);
}

#[test]
fn patch_test_mixed() {
    crate::one_solver_thread();
    run(Formulation::Mini);
}

#[test]
fn patch_test_quadratic() {
    crate::one_solver_thread();
    run(Formulation::Tet10);
}

/// Element stresses of the affine patch equal the material's Cauchy stress at F.
#[test]
fn element_stress_of_the_patch_is_the_closed_form_stress() {
    crate::one_solver_thread();
    use mammasim::fe::post::element_fields;
    for formulation in [Formulation::Tet4, Formulation::Mini] {
        let mesh = box_mesh(10.0, 10.0, 10.0, [2, 2, 2]);
        let f = [[1.1, 0.05, 0.0], [0.0, 0.95, 0.02], [0.03, 0.0, 1.04]];
        let law = Law::MooneyRivlin(MooneyRivlin {
            c10: 0.3,
            c01: 0.31,
            c11: 2.25,
            c20: 4.72,
            c02: 3.8,
        });
        let mat = Material::new(law, bulk_modulus_from_nu(1.22, 0.45), 1000.0);
        let mut model = Model::new(mesh.clone(), vec![mat], formulation);
        for &n in &mesh.boundary_node_ids() {
            let x = mesh.nodes[n];
            model.constraints.push(Constraint {
                name: format!("b{n}"),
                nodes: vec![n],
                components: [true; 3],
                displacement_mm: std::array::from_fn(|i| {
                    (0..3).map(|j| f[i][j] * x[j]).sum::<f64>() - x[i]
                }),
                curve: Default::default(),
            });
        }
        let sol = solve_static(
            &model,
            &StaticOptions {
                steps: 1,
                // the closed form to 1e-8: converged by the residual, not to a micron
                displacement_tol: 0.0,
                ..Default::default()
            },
            &Silent,
        )
        .unwrap();
        let fields = element_fields(&model, &sol.displacement, sol.element_pressure.as_deref());
        let fm = nalgebra::Matrix3::from_fn(|i, k| f[i][k]);
        let exact = mat.cauchy_stress(&fm);
        let scale = exact.abs().max();
        for s in &fields.cauchy_kpa {
            let got = [s[0], s[1], s[2], s[3], s[4], s[5]];
            let want = [
                exact[(0, 0)],
                exact[(1, 1)],
                exact[(2, 2)],
                exact[(0, 1)],
                exact[(1, 2)],
                exact[(0, 2)],
            ];
            for k in 0..6 {
                assert!(
                    (got[k] - want[k]).abs() < 1e-8 * scale,
                    "{formulation:?} {k}: {} vs {}",
                    got[k],
                    want[k]
                );
            }
        }
        assert!(fields
            .jacobian
            .iter()
            .all(|&j| (j - fm.determinant()).abs() < 1e-12));
    }
}
