//! The embedded-element tie (lesion model 4 of seed 002): a tet mesh overlapping the host and
//! tied to it by the host's shape functions, its stiffness carried onto the host nodes.
//!
//! * Patch test: a lesion mesh filling a block (and meshed independently of it) under an
//!   affine boundary displacement moves exactly with the affine field, and the block's
//!   reaction is that of the lesion's law (the stiffness reached the host).
//! * Equivalence: when the lesion mesh refines host tets that the conformal model marks as
//!   lesion, the two models are the same discrete problem (tet4: equal to solver tolerance).

#![allow(clippy::needless_range_loop)]

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{box_mesh, structured_block};
use mammasim::fe::mesh::refine::refine_uniform;
use mammasim::fe::mesh::Mesh;
use mammasim::fe::model::EmbeddedBody;
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
use nalgebra::Matrix3;

const HOST_C10: f64 = 1.1;
const LESION_C10: f64 = 4.2;

fn host_material() -> Material {
    Material::new(
        Law::NeoHookean(NeoHookean { c10: HOST_C10 }),
        bulk_modulus_from_nu(2.0 * HOST_C10, 0.45),
        1000.0,
    )
}

fn lesion_material() -> Material {
    Material::new(
        Law::NeoHookean(NeoHookean { c10: LESION_C10 }),
        bulk_modulus_from_nu(2.0 * LESION_C10, 0.45),
        1000.0,
    )
}

const F: [[f64; 3]; 3] = [[1.10, 0.04, -0.02], [0.01, 0.94, 0.03], [-0.02, 0.05, 1.03]];

fn affine(x: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|i| (0..3).map(|j| F[i][j] * x[j]).sum::<f64>() - x[i])
}

fn patch(formulation: Formulation) {
    let (lx, ly, lz) = (12.0, 10.0, 8.0);
    let host = box_mesh(lx, ly, lz, [3, 3, 2]);
    // the lesion fills the block with a finer mesh whose nodes do not coincide with the host's
    let (nodes, tets) = structured_block(5, 4, 4, |u, v, w| [u * lx, v * ly, w * lz]);
    let boundary = host.boundary_node_ids();
    let mut model = Model::new(host.clone(), vec![host_material()], formulation);
    for &n in &boundary {
        model.constraints.push(Constraint {
            name: format!("b{n}"),
            nodes: vec![n],
            components: [true; 3],
            displacement_mm: affine(&host.nodes[n]),
            curve: Default::default(),
        });
    }
    model.embedded.push(EmbeddedBody {
        name: "lesion".into(),
        nodes: nodes.clone(),
        tets,
        material: lesion_material(),
    });
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 2,
            ..Default::default()
        },
        &Silent,
    )
    .expect("patch solve converges");
    let scale = 12.0 * 0.1;
    let mut worst: f64 = 0.0;
    for (n, u) in sol.displacement.iter().enumerate() {
        let e = affine(&host.nodes[n]);
        worst = worst.max((0..3).map(|k| (u[k] - e[k]).abs()).fold(0.0, f64::max));
    }
    for (p, u) in nodes.iter().zip(&sol.embedded_displacement[0]) {
        let e = affine(p);
        worst = worst.max((0..3).map(|k| (u[k] - e[k]).abs()).fold(0.0, f64::max));
    }
    println!("{formulation:?}: worst deviation from the affine field {worst:.2e} mm");
    assert!(
        worst < 1e-8 * scale,
        "{formulation:?}: host and lesion nodes follow the affine field ({worst:e} mm)"
    );
    // the reaction on the face x = lx is that of the composite law: the lesion's isochoric
    // part and the host's volumetric part, P = F S(C)
    let f = Matrix3::from_fn(|i, j| F[i][j]);
    let c = f.transpose() * f;
    let lesion_dev = Material::new(lesion_material().law, host_material().bulk_modulus, 0.0);
    let s = mammasim::fe::tensor::from_voigt(&lesion_dev.response(&c).stress);
    let p = f * s;
    // virtual work of a homogeneous field: interior nodes carry no force, so
    // sum over the constrained nodes of r_n (x) X_n = integral of P = V P
    let mut m = Matrix3::zeros();
    for (ci, con) in model.constraints.iter().enumerate() {
        let n = con.nodes[0];
        for i in 0..3 {
            for j in 0..3 {
                m[(i, j)] += sol.reactions_mn[ci][i] * host.nodes[n][j];
            }
        }
    }
    let v = lx * ly * lz;
    let err = (m - p * v).norm() / (p * v).norm();
    println!("{formulation:?}: sum r (x) X = V P to {err:.2e}");
    assert!(
        err < 1e-6,
        "{formulation:?}: the block answers with the lesion's law ({err:e})"
    );
    // and not with the host's: the test can tell the two apart
    let host_s = mammasim::fe::tensor::from_voigt(&host_material().response(&c).stress);
    let host_err = (m - f * host_s * v).norm() / (p * v).norm();
    assert!(host_err > 0.3, "host law would differ by {host_err}");
}

#[test]
fn a_tied_lesion_filling_a_block_moves_with_the_affine_field_tet4() {
    crate::one_solver_thread();
    patch(Formulation::Tet4);
}

#[test]
fn a_tied_lesion_filling_a_block_moves_with_the_affine_field_mini() {
    crate::one_solver_thread();
    patch(Formulation::Mini);
}

/// Host block with cells `[i0, i1) x [j0, j1) x [k0, k1)` (in a 6x6x6 grid) marked as lesion.
fn host_with_lesion_region() -> (Mesh, Vec<bool>) {
    let mut mesh = box_mesh(30.0, 30.0, 30.0, [6, 6, 6]);
    let in_lesion: Vec<bool> = (0..mesh.n_tets())
        .map(|e| {
            let c: Vec<f64> = (0..3)
                .map(|k| mesh.tets[e].iter().map(|&n| mesh.nodes[n][k]).sum::<f64>() / 4.0)
                .collect();
            c.iter().all(|&x| x > 10.0 && x < 20.0)
        })
        .collect();
    mesh.regions = vec!["breast".into(), "lesion".into()];
    mesh.tet_region = in_lesion.iter().map(|&l| usize::from(l)).collect();
    (mesh, in_lesion)
}

fn compress(model: &mut Model, mesh: &Mesh) {
    // bottom fixed, top pushed down by 20% with its in-plane motion free
    let bottom: Vec<usize> = (0..mesh.n_nodes())
        .filter(|&n| mesh.nodes[n][2] < 1e-9)
        .collect();
    let top: Vec<usize> = (0..mesh.n_nodes())
        .filter(|&n| (mesh.nodes[n][2] - 30.0).abs() < 1e-9)
        .collect();
    model.constraints.push(Constraint::fixed("bottom", bottom));
    model.constraints.push(Constraint {
        name: "top".into(),
        nodes: top,
        components: [false, false, true],
        displacement_mm: [0.0, 0.0, -6.0],
        curve: Default::default(),
    });
}

#[test]
fn embedded_and_conformal_lesions_are_the_same_problem_when_the_meshes_nest() {
    crate::one_solver_thread();
    let (mesh, in_lesion) = host_with_lesion_region();
    let lesion_dev = |m: Material| Material::new(m.law, host_material().bulk_modulus, 1000.0);
    for formulation in [Formulation::Tet4, Formulation::Mini] {
        // conformal: the lesion's tets carry the lesion's law (with the host's bulk modulus,
        // which is what the embedded model puts there)
        let mut conformal = Model::new(
            mesh.clone(),
            vec![host_material(), lesion_dev(lesion_material())],
            formulation,
        );
        compress(&mut conformal, &mesh);
        let a = solve_static(&conformal, &StaticOptions::default(), &Silent).expect("conformal");

        // embedded: one host law everywhere and an independent, twice finer lesion mesh
        let mut host = mesh.clone();
        host.regions = vec!["breast".into()];
        host.tet_region = vec![0; host.n_tets()];
        let lesion_cells = Mesh {
            nodes: mesh.nodes.clone(),
            tets: (0..mesh.n_tets())
                .filter(|&e| in_lesion[e])
                .map(|e| mesh.tets[e])
                .collect(),
            regions: vec!["lesion".into()],
            tet_region: vec![0; in_lesion.iter().filter(|&&l| l).count()],
            ..Default::default()
        };
        let fine = refine_uniform(&lesion_cells);
        let mut embedded = Model::new(host.clone(), vec![host_material()], formulation);
        compress(&mut embedded, &host);
        embedded.embedded.push(EmbeddedBody {
            name: "lesion".into(),
            nodes: fine.nodes.clone(),
            tets: fine.tets.clone(),
            material: lesion_material(),
        });
        let b = solve_static(&embedded, &StaticOptions::default(), &Silent).expect("embedded");
        let mut worst: f64 = 0.0;
        let mut largest: f64 = 0.0;
        for (ua, ub) in a.displacement.iter().zip(&b.displacement) {
            worst = worst.max((0..3).map(|k| (ua[k] - ub[k]).abs()).fold(0.0, f64::max));
            largest = largest.max(ua.iter().map(|v| v.abs()).fold(0.0, f64::max));
        }
        // and the stiff lesion matters: without it the field differs visibly
        let mut plain = Model::new(host.clone(), vec![host_material()], formulation);
        compress(&mut plain, &host);
        let c = solve_static(&plain, &StaticOptions::default(), &Silent).expect("plain");
        let mut effect: f64 = 0.0;
        for (ua, uc) in a.displacement.iter().zip(&c.displacement) {
            effect = effect.max((0..3).map(|k| (ua[k] - uc[k]).abs()).fold(0.0, f64::max));
        }
        println!(
            "{formulation:?}: conformal vs embedded {worst:.2e} mm, lesion effect {effect:.3} mm, \
             largest displacement {largest:.2} mm ({} lesion tets embedded)",
            fine.n_tets()
        );
        assert!(effect > 0.05, "the lesion changes the field ({effect} mm)");
        let tol = match formulation {
            // the same discrete problem: the embedded tets of one host tet share its F
            Formulation::Tet4 => 1e-7 * largest,
            // the bubble of a host tet enriches the conformal lesion's field but is not seen
            // by the tie (which follows the corner nodes only): measured 12% of the lesion's
            // effect here (0.063 of 0.52 mm); a tie that carried no stiffness would miss by 100%
            _ => 0.2 * effect,
        };
        assert!(
            worst < tol,
            "{formulation:?}: conformal and embedded agree ({worst:e} mm, tolerance {tol:e})"
        );
    }
}
