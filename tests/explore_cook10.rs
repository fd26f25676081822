use mammasim::fe::material::{Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::cooks_membrane;
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions, Traction};

#[test]
fn explore_cook10() {
    for f in [Formulation::Tet10, Formulation::Mini] {
        for n in std::env::var("NS")
            .unwrap_or("2,4,8,16".into())
            .split(",")
            .map(|x| x.parse::<usize>().unwrap())
        {
            let mesh = cooks_membrane(n, 1.0);
            let (e, nu) = (
                240.565,
                std::env::var("NU")
                    .map(|s| s.parse::<f64>().unwrap())
                    .unwrap_or(0.499),
            );
            let mu = e / (2.0 * (1.0 + nu));
            let mat = Material::new(
                Law::NeoHookean(NeoHookean { c10: 0.5 * mu }),
                e / (3.0 * (1.0 - 2.0 * nu)),
                0.0,
            );
            let mut model = Model::new(mesh.clone(), vec![mat], f);
            model.constraints.push(Constraint::fixed(
                "clamped",
                mesh.node_sets["clamped"].clone(),
            ));
            let mut plane = Constraint::fixed("all", mesh.node_sets["all"].clone());
            plane.components = [false, false, true];
            if std::env::var("PLANE").is_ok() {
                model.constraints.push(plane);
            }
            if std::env::var("GRAV").is_ok() {
                model.gravity_m_s2 = [0.0, -9810.0, 0.0];
                model.materials[0].density_kg_m3 = 1000.0;
            } else {
                model.tractions.push(Traction {
                    name: "loaded".into(),
                    facets: mesh.facet_sets["loaded"].clone(),
                    traction_kpa: [0.0, 100.0 / 16.0, 0.0],
                    curve: Default::default(),
                });
            }
            let sol = solve_static(
                &model,
                &StaticOptions {
                    steps: 5,
                    ..Default::default()
                },
                &Silent,
            )
            .unwrap();
            let tip = &mesh.node_sets["tip"];
            let uy = tip.iter().map(|&n| sol.displacement[n][1]).sum::<f64>() / tip.len() as f64;
            println!("{f:?} n={n}: {uy:.4}");
        }
    }
}
