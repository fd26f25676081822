//! Gravity on a breast-shaped body (hemi-ellipsoid on a slab, C10 = 0.54 kPa, nu = 0.495).

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
use mammasim::fe::solver::Silent;
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions, StaticSolution};

fn model(p: &BreastOnSlab, formulation: Formulation) -> Model {
    let nu: f64 = std::env::var("NU")
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.495);
    let g: f64 = std::env::var("G")
        .map(|s| s.parse().unwrap())
        .unwrap_or(9.81);
    let mesh = breast_on_slab(p);
    let breast = Material::new(
        Law::NeoHookean(NeoHookean { c10: 0.54 }),
        bulk_modulus_from_nu(1.08, nu),
        1000.0,
    );
    let chest = Material::new(
        Law::NeoHookean(NeoHookean { c10: 5.0 }),
        bulk_modulus_from_nu(10.0, nu),
        1000.0,
    );
    let mut posterior = mesh.node_sets["posterior"].clone();
    if std::env::var("FIXALL").is_ok() {
        posterior = (0..mesh.n_nodes())
            .filter(|&n| mesh.nodes[n][2] < 1e-9)
            .collect();
    }
    if std::env::var("SIDES").is_ok() {
        posterior = (0..mesh.n_nodes())
            .filter(|&n| {
                let q = mesh.nodes[n];
                q[2] < -p.thickness + 1e-9
                    || (q[0].abs() - p.half_width).abs() < 1e-9
                    || (q[1].abs() - p.half_height).abs() < 1e-9
            })
            .collect();
    }
    let mut m = Model::new(mesh, vec![breast, chest], formulation);
    m.gravity_m_s2 = [0.0, -g, 0.0];
    m.constraints
        .push(Constraint::fixed("posterior", posterior));
    m
}

fn nipple(m: &Model, s: &StaticSolution) -> [f64; 3] {
    s.displacement[m.mesh.node_sets["nipple"][0]]
}

fn norm(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn explore() {
    let cases: Vec<(usize, usize, usize)> = std::env::var("CASES")
        .map(|c| {
            c.split(';')
                .map(|t| {
                    let v: Vec<usize> = t.split(',').map(|x| x.parse().unwrap()).collect();
                    (v[0], v[1], v[2])
                })
                .collect()
        })
        .unwrap_or(vec![(10, 2, 5), (14, 3, 7), (20, 4, 10)]);
    let skin: f64 = std::env::var("SKIN")
        .map(|s| s.parse().unwrap())
        .unwrap_or(4.0);
    for (n, ns, nb) in cases {
        for f in std::env::var("FORMS")
            .unwrap_or("mini,tet4".into())
            .split(',')
            .map(|f| match f {
                "mini" => Formulation::Mini,
                "tet10" => Formulation::Tet10,
                _ => Formulation::Tet4,
            })
        {
            let p = BreastOnSlab {
                n,
                n_slab: ns,
                n_breast: nb,
                skin,
                h: std::env::var("H")
                    .map(|s| s.parse().unwrap())
                    .unwrap_or(60.0),
                alpha: std::env::var("AL")
                    .map(|s| s.parse().unwrap())
                    .unwrap_or(1.5),
                ..Default::default()
            };
            let m = model(&p, f);
            let s = solve_static(
                &m,
                &StaticOptions {
                    steps: 2,
                    ..Default::default()
                },
                &Silent,
            )
            .unwrap();
            let work: f64 = s.displacement.iter().map(|u| u[1]).sum::<f64>();
            let maxu = s.displacement.iter().map(|u| norm(*u)).fold(0.0, f64::max);
            println!("   sum uy = {work:.3}  max|u| = {maxu:.4}");
            println!(
                "n={n} {f:?} tets={} eq={} vol={:.0} |u|={:.4} iters={} t={:.2}",
                m.mesh.n_tets(),
                s.equations,
                m.mesh.region_volume("breast"),
                norm(nipple(&m, &s)),
                s.newton_iterations,
                s.timings.total_s
            );
        }
    }
}
