//! Typed failures of the static solver, progress reporting and cooperative cancellation.

use mammasim::fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
use mammasim::fe::mesh::generate::{box_mesh, nodes_where};
use mammasim::fe::solver::{Observer, Progress, Silent, SolveError};
use mammasim::fe::{solve_static, Constraint, Formulation, Model, StaticOptions};
use std::sync::atomic::{AtomicUsize, Ordering};

fn block(formulation: Formulation) -> Model {
    let mesh = box_mesh(10.0, 10.0, 10.0, [3, 3, 3]);
    let mat = Material::new(
        Law::NeoHookean(NeoHookean { c10: 1.0 }),
        bulk_modulus_from_nu(2.0, 0.45),
        1000.0,
    );
    let bottom = nodes_where(&mesh, |p| p[2] < 1e-9);
    let top = nodes_where(&mesh, |p| (p[2] - 10.0).abs() < 1e-9);
    let mut m = Model::new(mesh, vec![mat], formulation);
    m.constraints.push(Constraint::fixed("bottom", bottom));
    m.constraints.push(Constraint {
        name: "top".into(),
        nodes: top,
        components: [true; 3],
        displacement_mm: [0.0, 0.0, -4.0],
        curve: Default::default(),
    });
    m
}

#[test]
fn crushing_a_block_reports_the_inverted_element() {
    crate::one_solver_thread();
    let mut m = block(Formulation::Tet4);
    m.constraints[1].displacement_mm = [0.0, 0.0, -12.0]; // through the bottom
    let opts = StaticOptions {
        steps: 1,
        min_increment: 0.5,
        ..Default::default()
    };
    match solve_static(&m, &opts, &Silent) {
        Err(SolveError::ElementInversion { element, .. }) => assert!(element < m.mesh.n_tets()),
        other => panic!("expected an inversion, got {other:?}"),
    }
}

#[test]
fn non_convergence_carries_the_residual_history() {
    crate::one_solver_thread();
    let m = block(Formulation::Mini);
    let opts = StaticOptions {
        steps: 1,
        max_iterations: 2,
        min_increment: 0.5,
        residual_tol: 1e-14,
        ..Default::default()
    };
    match solve_static(&m, &opts, &Silent) {
        Err(SolveError::NonConvergence { history, .. }) => {
            assert!(history.len() >= 2, "{history:?}");
            assert_eq!(history[0], 1.0);
        }
        other => panic!("expected non-convergence, got {other:?}"),
    }
}

struct CancelAfter {
    calls: AtomicUsize,
    after: usize,
}

impl Observer for CancelAfter {
    fn progress(&self, p: &Progress) {
        assert!(p.fraction >= 0.0 && p.fraction <= 1.0);
        self.calls.fetch_add(1, Ordering::SeqCst);
    }
    fn cancelled(&self) -> bool {
        self.calls.load(Ordering::SeqCst) >= self.after
    }
}

#[test]
fn a_cancelled_solve_stops_with_cancelled() {
    crate::one_solver_thread();
    let m = block(Formulation::Mini);
    let obs = CancelAfter {
        calls: AtomicUsize::new(0),
        after: 3,
    };
    let opts = StaticOptions {
        steps: 4,
        ..Default::default()
    };
    assert!(matches!(
        solve_static(&m, &opts, &obs),
        Err(SolveError::Cancelled)
    ));
    assert_eq!(
        obs.calls.load(Ordering::SeqCst),
        3,
        "stopped at the first check after the request"
    );
}

#[test]
fn progress_is_reported_every_iteration_and_the_log_matches() {
    crate::one_solver_thread();
    let m = block(Formulation::Mini);
    let obs = CancelAfter {
        calls: AtomicUsize::new(0),
        after: usize::MAX,
    };
    let s = solve_static(
        &m,
        &StaticOptions {
            steps: 3,
            ..Default::default()
        },
        &obs,
    )
    .unwrap();
    assert_eq!(obs.calls.load(Ordering::SeqCst), s.log.len());
    assert!(s.increments >= 3);
    // the top set carries the compressive reaction, the bottom an equal and opposite one
    let (rb, rt) = (s.reactions_mn[0][2], s.reactions_mn[1][2]);
    assert!(rt < 0.0 && (rb + rt).abs() < 1e-6 * rt.abs(), "{rb} {rt}");
}
