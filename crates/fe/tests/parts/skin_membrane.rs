//! A skin membrane tied on a body's surface adds its in-plane stiffness: a block stretched
//! uniaxially by a small strain `eps` carries `E A eps`, and with a membrane of modulus `E_m`
//! and thickness `t` on its top face (width `w`) `E A eps + E_m t w eps`, both with Poisson's
//! ratio 0 so that the two stay in uniaxial stress (the small-strain closed form).

use mammasim_fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim_fe::mesh::generate::{box_mesh, facets_where};
use mammasim_fe::model::{Fabric, MembranePart};
use mammasim_fe::solver::Silent;
use mammasim_fe::{solve_static, Constraint, Formulation, Model, StaticOptions};

const L: f64 = 20.0;
const W: f64 = 10.0;
const STRETCH_MM: f64 = 0.002; // eps = 1e-4
const MU: f64 = 2.0; // kPa: E = 2 mu (1 + nu) = 4 kPa at nu = 0

/// The reaction (mN) on the stretched face, with or without the membrane.
fn pull(fabric: Option<Fabric>, formulation: Formulation) -> f64 {
    let mesh = box_mesh(L, W, W, [4, 2, 2]);
    let at = |p: [f64; 3]| {
        mesh.nodes
            .iter()
            .position(|q| (0..3).all(|k| (q[k] - p[k]).abs() < 1e-9))
            .expect("a corner node")
    };
    let face = |x: f64| -> Vec<usize> {
        (0..mesh.n_nodes())
            .filter(|&n| (mesh.nodes[n][0] - x).abs() < 1e-9)
            .collect()
    };
    let mat = Material::new(
        Law::NeoHookean(NeoHookean { c10: MU / 2.0 }),
        bulk_modulus_from_nu(MU, 0.0),
        1000.0,
    );
    let mut model = Model::new(mesh.clone(), vec![mat], formulation);
    let mut pulled = Constraint::fixed("x = L", face(L));
    pulled.components = [true, false, false];
    pulled.displacement_mm = [STRETCH_MM, 0.0, 0.0];
    model.constraints.push(pulled);
    let mut held = Constraint::fixed("x = 0", face(0.0));
    held.components = [true, false, false];
    model.constraints.push(held);
    // rigid modes only: the corner at the origin, and one more per rotation
    model
        .constraints
        .push(Constraint::fixed("origin", vec![at([0.0, 0.0, 0.0])]));
    for (p, comps) in [
        ([0.0, W, 0.0], [false, false, true]),
        ([0.0, 0.0, W], [false, true, false]),
    ] {
        let mut c = Constraint::fixed("spin", vec![at(p)]);
        c.components = comps;
        model.constraints.push(c);
    }
    if let Some(f) = fabric {
        let top = facets_where(&mesh, |p| (p[2] - W).abs() < 1e-9);
        assert_eq!(top.len(), 16);
        model
            .membranes
            .push(MembranePart::on_surface("skin", &mesh, &top, f));
    }
    let sol = solve_static(
        &model,
        &StaticOptions {
            steps: 1,
            ..Default::default()
        },
        &Silent,
    )
    .expect("the stretch converges");
    sol.reactions_mn[0][0]
}

#[test]
fn a_tied_skin_adds_its_membrane_stiffness() {
    let eps = STRETCH_MM / L;
    let skin = Fabric {
        young_kpa: 650.0,
        poisson: 0.0,
        thickness_mm: 1.0,
        polynomial_kpa: None,
    };
    for formulation in [Formulation::Tet4, Formulation::Mini, Formulation::Tet10] {
        let bare = pull(None, formulation);
        let block = 2.0 * MU * W * W * eps;
        assert!(
            (bare - block).abs() < 1e-3 * block,
            "{formulation:?}: the bare block carries {bare} mN vs E A eps = {block}"
        );
        let covered = pull(Some(skin), formulation);
        let membrane = skin.young_kpa * skin.thickness_mm * W * eps;
        let added = covered - bare;
        println!("{formulation:?}: block {bare:.6} mN, membrane adds {added:.6} mN (closed form {membrane:.6})");
        assert!(
            (added - membrane).abs() < 1e-3 * membrane,
            "{formulation:?}: the skin adds {added} mN vs E_m t w eps = {membrane}"
        );
    }
}
