use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{box_mesh, nodes_where};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};

#[test]
fn explore_beam() {
    for nu in [0.3] {
        for k in [1usize, 2] {
            for f in [Formulation::Tet10] {
                let mesh = box_mesh(100.0, 10.0, 10.0, [10 * k, k, k]);
                let fixed = nodes_where(&mesh, |p| p[0] < 1e-9);
                let tip = nodes_where(&mesh, |p| (p[0] - 100.0).abs() < 1e-9);
                let mat = Material::new(
                    Law::NeoHookean(NeoHookean { c10: 50.0 }),
                    bulk_modulus_from_nu(100.0, nu),
                    1000.0,
                );
                let mut m = Model::new(mesh, vec![mat], f);
                m.gravity_m_s2 = [0.0, -9.81, 0.0];
                m.constraints.push(Constraint::fixed("x0", fixed));
                let s = solve_static(
                    &m,
                    &StaticOptions {
                        steps: 1,
                        ..Default::default()
                    },
                    &Silent,
                )
                .unwrap();
                let uy: f64 =
                    tip.iter().map(|&n| s.displacement[n][1]).sum::<f64>() / tip.len() as f64;
                println!("nu={nu} k={k} {f:?}: tip uy = {uy:.5}");
            }
        }
    }
}
