use mammasim::fe::material::{Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::cooks_membrane;
use mammasim::fe::system::System;
use mammasim::fe::{Constraint, Formulation, Model, Traction};

#[test]
fn dbg() {
    let mesh = cooks_membrane(2, 1.0);
    let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Tet10);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 6.25, 0.0],
        curve: Default::default(),
    });
    let mut sys = System::new(&model).unwrap();
    let mut st = sys.initial_state();
    let x = vec![0.0; sys.dofs.n_dofs];
    let mut r = vec![0.0; sys.dofs.n_dofs];
    sys.evaluate(&x, &mut st, 1.0, &mut r, None).unwrap();
    let total: f64 = (0..sys.dofs.n_disp_nodes).map(|n| r[3 * n + 1]).sum();
    println!("facets {:?}", mesh.facet_sets["loaded"]);
    println!(
        "total y residual {total}, n_disp {}, ndofs {}",
        sys.dofs.n_disp_nodes, sys.dofs.n_dofs
    );
    for n in 0..sys.dofs.n_disp_nodes {
        if r[3 * n + 1].abs() > 1e-12 {
            println!("node {n} r_y {}", r[3 * n + 1]);
        }
    }
}

#[test]
fn dbg_solve() {
    use mammasim::fe::linear::{Factorization, SparseSolver};
    let mesh = cooks_membrane(2, 1.0);
    let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Tet10);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 6.25, 0.0],
        curve: Default::default(),
    });
    let mut sys = System::new(&model).unwrap();
    let mut st = sys.initial_state();
    let x = vec![0.0; sys.dofs.n_dofs];
    let mut r = vec![0.0; sys.dofs.n_dofs];
    let mut v = vec![0.0; sys.assembler.pattern.nnz()];
    sys.evaluate(&x, &mut st, 1.0, &mut r, Some(&mut v))
        .unwrap();
    let mut rhs = vec![0.0; sys.dofs.n_eq];
    for (d, &q) in sys.dofs.eq.iter().enumerate() {
        if q != u32::MAX {
            rhs[q as usize] = -r[d];
        }
    }
    for kind in [Factorization::Lu, Factorization::Ldlt] {
        let mut s = SparseSolver::new(kind);
        s.factorize(&sys.assembler.pattern, &v).unwrap();
        let mut du = rhs.clone();
        let rel = s.solve(&sys.assembler.pattern, &mut du).unwrap();
        let mx = du.iter().map(|x| x.abs()).fold(0.0, f64::max);
        println!("{kind:?} used {:?}: rel {rel:e} max du {mx}", s.kind());
    }
    // symmetry of K
    let p = &sys.assembler.pattern;
    let mut asym = 0.0f64;
    let mut mxv = 0.0f64;
    for j in 0..p.n {
        for k in p.col_ptr[j]..p.col_ptr[j + 1] {
            let i = p.row_idx[k];
            let a = v[k];
            let pos = p.col_ptr[i]
                + p.row_idx[p.col_ptr[i]..p.col_ptr[i + 1]]
                    .binary_search(&j)
                    .unwrap();
            asym = asym.max((a - v[pos]).abs());
            mxv = mxv.max(a.abs());
        }
    }
    println!("asym {asym} max {mxv}");
}

#[test]
fn dbg_static() {
    use mammasim::fe::solver::{solve_static, Silent, StaticOptions};
    let mesh = cooks_membrane(2, 1.0);
    let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Tet10);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 6.25, 0.0],
        curve: Default::default(),
    });
    match solve_static(
        &model,
        &StaticOptions {
            steps: 5,
            min_increment: 0.1,
            ..Default::default()
        },
        &Silent,
    ) {
        Ok(s) => println!(
            "ok {:?}",
            s.log
                .iter()
                .map(|r| (r.step, r.iteration, r.residual))
                .collect::<Vec<_>>()
        ),
        Err(e) => println!("err {e}"),
    }
}

#[test]
fn dbg_step() {
    use mammasim::fe::linear::{Factorization, SparseSolver};
    let mesh = cooks_membrane(2, 1.0);
    let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Tet10);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 6.25, 0.0],
        curve: Default::default(),
    });
    if std::env::var("PLANE").is_ok() {
        let mut plane = Constraint::fixed("all", mesh.node_sets["all"].clone());
        plane.components = [false, false, true];
        model.constraints.push(plane);
    }
    let mut sys = System::new(&model).unwrap();
    let mut st = sys.initial_state();
    let mut x = vec![0.0; sys.dofs.n_dofs];
    let mut r = vec![0.0; sys.dofs.n_dofs];
    let mut v = vec![0.0; sys.assembler.pattern.nnz()];
    let mut s = SparseSolver::new(Factorization::Ldlt);
    for it in 0..6 {
        sys.evaluate(&x, &mut st, 0.1, &mut r, Some(&mut v))
            .unwrap();
        let mut rhs = vec![0.0; sys.dofs.n_eq];
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != u32::MAX {
                rhs[q as usize] = -r[d];
            }
        }
        let rn: f64 = rhs.iter().map(|x| x * x).sum::<f64>().sqrt();
        s.factorize(&sys.assembler.pattern, &v).unwrap();
        let rel = s.solve(&sys.assembler.pattern, &mut rhs).unwrap();
        let mx = rhs.iter().map(|x| x.abs()).fold(0.0, f64::max);
        println!("it {it}: |r| {rn:e} rel {rel:e} max du {mx}");
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != u32::MAX {
                x[d] += rhs[q as usize];
            }
        }
    }
}

#[test]
fn dbg_global_fd() {
    for form in [Formulation::Tet10, Formulation::Mini, Formulation::Tet4] {
        let mesh = cooks_membrane(2, 1.0);
        let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
        let mut model = Model::new(mesh.clone(), vec![mat], form);
        model.constraints.push(Constraint::fixed(
            "clamped",
            mesh.node_sets["clamped"].clone(),
        ));
        let mut sys = System::new(&model).unwrap();
        let mut st = sys.initial_state();
        let n = sys.dofs.n_dofs;
        let mut x: Vec<f64> = (0..n)
            .map(|i| {
                if sys.dofs.eq[i] == u32::MAX {
                    0.0
                } else {
                    0.01 * ((i as f64) * 0.7).sin()
                }
            })
            .collect();
        let mut r = vec![0.0; n];
        let mut v = vec![0.0; sys.assembler.pattern.nnz()];
        sys.evaluate(&x, &mut st, 1.0, &mut r, Some(&mut v))
            .unwrap();
        let dir: Vec<f64> = (0..sys.dofs.n_eq)
            .map(|i| ((i as f64) * 1.3).cos())
            .collect();
        let mut kv = vec![0.0; sys.dofs.n_eq];
        sys.assembler.pattern.matvec(&v, &dir, &mut kv);
        let h = 1e-6;
        let mut rp = vec![0.0; n];
        let mut rm = vec![0.0; n];
        let x0 = x.clone();
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != u32::MAX {
                x[d] = x0[d] + h * dir[q as usize];
            }
        }
        sys.evaluate(&x, &mut st, 1.0, &mut rp, None).unwrap();
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != u32::MAX {
                x[d] = x0[d] - h * dir[q as usize];
            }
        }
        sys.evaluate(&x, &mut st, 1.0, &mut rm, None).unwrap();
        let mut err = 0.0f64;
        let mut sc = 0.0f64;
        for (d, &q) in sys.dofs.eq.iter().enumerate() {
            if q != u32::MAX {
                let fd = (rp[d] - rm[d]) / (2.0 * h);
                err = err.max((fd - kv[q as usize]).abs());
                sc = sc.max(kv[q as usize].abs());
            }
        }
        println!("{form:?}: global FD err {err:e} scale {sc:e}");
    }
}

#[test]
fn dbg_plane() {
    use mammasim::fe::linear::{Factorization, SparseSolver};
    let mesh = cooks_membrane(2, 1.0);
    let mat = Material::new(Law::NeoHookean(NeoHookean { c10: 40.0 }), 200.0, 0.0);
    let mut model = Model::new(mesh.clone(), vec![mat], Formulation::Tet10);
    model.constraints.push(Constraint::fixed(
        "clamped",
        mesh.node_sets["clamped"].clone(),
    ));
    let mut plane = Constraint::fixed("all", mesh.node_sets["all"].clone());
    plane.components = [false, false, true];
    model.constraints.push(plane);
    model.tractions.push(Traction {
        name: "loaded".into(),
        facets: mesh.facet_sets["loaded"].clone(),
        traction_kpa: [0.0, 6.25, 0.0],
        curve: Default::default(),
    });
    let mut sys = System::new(&model).unwrap();
    let mut st = sys.initial_state();
    let x = vec![0.0; sys.dofs.n_dofs];
    let mut r = vec![0.0; sys.dofs.n_dofs];
    let mut v = vec![0.0; sys.assembler.pattern.nnz()];
    sys.evaluate(&x, &mut st, 0.1, &mut r, Some(&mut v))
        .unwrap();
    let mut rhs = vec![0.0; sys.dofs.n_eq];
    for (d, &q) in sys.dofs.eq.iter().enumerate() {
        if q != u32::MAX {
            rhs[q as usize] = -r[d];
        }
    }
    let mut s = SparseSolver::new(Factorization::Lu);
    s.factorize(&sys.assembler.pattern, &v).unwrap();
    let rel = s.solve(&sys.assembler.pattern, &mut rhs).unwrap();
    let mut idx: Vec<usize> = (0..sys.dofs.n_dofs)
        .filter(|&d| sys.dofs.eq[d] != u32::MAX)
        .collect();
    idx.sort_by(|&a, &b| {
        rhs[sys.dofs.eq[b] as usize]
            .abs()
            .partial_cmp(&rhs[sys.dofs.eq[a] as usize].abs())
            .unwrap()
    });
    println!(
        "rel {rel:e} n_vert {} n_disp {}",
        sys.dofs.n_nodes, sys.dofs.n_disp_nodes
    );
    let q = sys.dofs.quadratic.as_ref().unwrap();
    for &d in idx.iter().take(8) {
        let n = d / 3;
        let what = if n < sys.dofs.n_disp_nodes {
            if n >= q.n_vertices {
                format!("edge {:?} comp {}", q.edges[n - q.n_vertices], d % 3)
            } else {
                format!("vertex {n} comp {}", d % 3)
            }
        } else {
            format!("pressure {}", d - 3 * sys.dofs.n_disp_nodes)
        };
        println!("{what}: {}", rhs[sys.dofs.eq[d] as usize]);
    }
    println!("mesh nodes {:?}", mesh.nodes);
}
