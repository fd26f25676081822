//! The unloaded (gravity-free) configuration of a body scanned under gravity (seed 000
//! §3.1.3, Fig. 3a–b): the reference shape that, loaded by gravity with the chest wall held,
//! deforms into the scanned shape.
//!
//! * **Inverse gravity** (the paper's approximation): load the scanned shape with the
//!   reversed gravity and take the deformed shape as the reference. It ignores that the
//!   scanned shape is already stressed, so re-loading it does not give the scan back.
//! * **Exact inverse** (fixed point on the reference coordinates, the "backward displacement"
//!   iteration): starting from the inverse-gravity shape, `X <- X + (x_scan - phi_g(X))`,
//!   where `phi_g(X)` is the gravity-loaded shape of reference `X`, until the largest nodal
//!   mismatch `max |x_scan - phi_g(X)|` is below the tolerance. Each iteration is one static
//!   solve, warm-started from the previous displacement.

use super::field_error::FieldError;
use mammasim_fe::mesh::{Mesh, MeshError};
use mammasim_fe::solver::{solve_static_from, Observer, SolveError, StaticOptions};
use mammasim_fe::Model;
use serde::{Deserialize, Serialize};
use std::time::Instant;

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum UnloadMethod {
    /// Use the scanned shape as the stress-free reference.
    None,
    /// The paper's reversed-gravity approximation.
    InverseGravity,
    /// Fixed-point inverse until the re-loaded shape matches the scan (the default).
    #[default]
    Exact,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct UnloadOptions {
    pub method: UnloadMethod,
    /// Largest nodal mismatch accepted by the exact inverse, mm.
    pub tolerance_mm: f64,
    pub max_iterations: usize,
}

impl Default for UnloadOptions {
    fn default() -> Self {
        Self {
            method: UnloadMethod::Exact,
            tolerance_mm: 0.01,
            max_iterations: 40,
        }
    }
}

impl UnloadOptions {
    /// Checks the tolerance and the iteration limit.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.tolerance_mm > 0.0 && self.tolerance_mm.is_finite()) {
            return Err(FieldError::new(
                "/tolerance_mm",
                "must be a positive number of mm",
            ));
        }
        if self.max_iterations == 0 || self.max_iterations > 1000 {
            return Err(FieldError::new("/max_iterations", "must be in 1..=1000"));
        }
        Ok(())
    }
}

/// What the unloading did (reported with every calibration evaluation).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct UnloadReport {
    pub method: UnloadMethod,
    /// Largest nodal distance between the re-loaded inverse-gravity shape and the scan, mm.
    pub inverse_gravity_mismatch_mm: Option<f64>,
    /// Largest nodal mismatch after the exact inverse, mm.
    pub exact_mismatch_mm: Option<f64>,
    /// Fixed-point iterations of the exact inverse.
    pub exact_iterations: usize,
    /// Mismatch after each exact iteration, mm.
    pub history_mm: Vec<f64>,
    /// Largest nodal distance between the two unloaded shapes, mm.
    pub difference_mm: Option<f64>,
    /// Largest displacement from the scan to the unloaded shape, mm.
    pub max_unloading_mm: f64,
    pub static_solves: usize,
    pub wall_s: f64,
}

/// The unloaded reference with the gravity-loaded equilibrium on it (displacements then
/// pressures), which reproduces the scan.
#[derive(Debug, Clone)]
pub struct Unloaded {
    pub mesh: Mesh,
    pub loaded_state: Vec<f64>,
    pub report: UnloadReport,
}

#[derive(Debug, thiserror::Error)]
pub enum UnloadError {
    #[error("static solve during unloading: {0}")]
    Solve(#[from] SolveError),
    #[error("the unloaded shape is not a valid mesh: {0}")]
    Mesh(#[from] MeshError),
    #[error("the exact inverse did not reach {tolerance_mm} mm in {iterations} iterations (mismatch history {history:?} mm)")]
    NotConverged {
        tolerance_mm: f64,
        iterations: usize,
        history: Vec<f64>,
    },
}

fn max_distance(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max)
}

fn deformed(mesh: &Mesh, u: &[[f64; 3]]) -> Vec<[f64; 3]> {
    mesh.nodes
        .iter()
        .zip(u)
        .map(|(p, u)| [p[0] + u[0], p[1] + u[1], p[2] + u[2]])
        .collect()
}

/// The unloaded configuration of `scanned` (a model whose mesh is the scanned shape and
/// whose gravity is the gravity of the scan posture, in the mesh frame).
pub fn unload(
    scanned: &Model,
    opts: &UnloadOptions,
    solver: &StaticOptions,
    observer: &dyn Observer,
) -> Result<Unloaded, UnloadError> {
    let start = Instant::now();
    let scan = scanned.mesh.nodes.clone();
    let mut solves = 0;
    if opts.method == UnloadMethod::None {
        let sol = solve_static_from(scanned, solver, None, observer)?;
        let mismatch = max_distance(&deformed(&scanned.mesh, &sol.displacement), &scan);
        return Ok(Unloaded {
            mesh: scanned.mesh.clone(),
            loaded_state: sol.state,
            report: UnloadReport {
                method: opts.method,
                inverse_gravity_mismatch_mm: None,
                exact_mismatch_mm: None,
                exact_iterations: 0,
                history_mm: vec![mismatch],
                difference_mm: None,
                max_unloading_mm: 0.0,
                static_solves: 1,
                wall_s: start.elapsed().as_secs_f64(),
            },
        });
    }
    // Inverse gravity: the scan loaded by -g.
    let mut up = scanned.clone();
    up.gravity_m_s2 = scanned.gravity_m_s2.map(|g| -g);
    let sol_up = solve_static_from(&up, solver, None, observer)?;
    solves += 1;
    let x_ig = deformed(&scanned.mesh, &sol_up.displacement);
    let mut model = scanned.clone();
    model.set_reference_nodes(x_ig.clone());
    model.mesh.validate()?;
    // Re-load it: the approximation's mismatch (and the first exact iterate).
    let mut sol = solve_static_from(&model, solver, None, observer)?;
    solves += 1;
    let mismatch_ig = max_distance(&deformed(&model.mesh, &sol.displacement), &scan);
    if opts.method == UnloadMethod::InverseGravity {
        return Ok(Unloaded {
            report: UnloadReport {
                method: opts.method,
                inverse_gravity_mismatch_mm: Some(mismatch_ig),
                exact_mismatch_mm: None,
                exact_iterations: 0,
                history_mm: vec![mismatch_ig],
                difference_mm: None,
                max_unloading_mm: max_distance(&x_ig, &scan),
                static_solves: solves,
                wall_s: start.elapsed().as_secs_f64(),
            },
            mesh: model.mesh,
            loaded_state: sol.state,
        });
    }
    let warm = StaticOptions {
        steps: 1,
        ..solver.clone()
    };
    let mut history = vec![mismatch_ig];
    let mut mismatch = mismatch_ig;
    let mut iterations = 0;
    while mismatch > opts.tolerance_mm {
        if iterations == opts.max_iterations || observer.cancelled() {
            if observer.cancelled() {
                return Err(UnloadError::Solve(SolveError::Cancelled));
            }
            return Err(UnloadError::NotConverged {
                tolerance_mm: opts.tolerance_mm,
                iterations,
                history,
            });
        }
        let x = deformed(&model.mesh, &sol.displacement);
        let next: Vec<[f64; 3]> = model
            .mesh
            .nodes
            .iter()
            .zip(&scan)
            .zip(&x)
            .map(|((p, xs), xc)| std::array::from_fn(|k| p[k] + xs[k] - xc[k]))
            .collect();
        model.set_reference_nodes(next);
        model.mesh.validate()?;
        sol = solve_static_from(&model, &warm, Some(&sol.state), observer)?;
        solves += 1;
        iterations += 1;
        mismatch = max_distance(&deformed(&model.mesh, &sol.displacement), &scan);
        history.push(mismatch);
        tracing::debug!(iterations, mismatch, "exact unloading iteration");
    }
    Ok(Unloaded {
        report: UnloadReport {
            method: opts.method,
            inverse_gravity_mismatch_mm: Some(mismatch_ig),
            exact_mismatch_mm: Some(mismatch),
            exact_iterations: iterations,
            history_mm: history,
            difference_mm: Some(max_distance(&model.mesh.nodes, &x_ig)),
            max_unloading_mm: max_distance(&model.mesh.nodes, &scan),
            static_solves: solves,
            wall_s: start.elapsed().as_secs_f64(),
        },
        mesh: model.mesh,
        loaded_state: sol.state,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use mammasim_fe::material::{bulk_modulus_from_nu, Law, Material, NeoHookean};
    use mammasim_fe::mesh::boundary_faces;
    use mammasim_fe::mesh::generate::{breast_on_slab, BreastOnSlab};
    use mammasim_fe::model::{Fabric, MembranePart};
    use mammasim_fe::solver::Silent;
    use mammasim_fe::{Constraint, Formulation};

    /// A breast on a slab with a stiff skin membrane on its whole surface, hanging under
    /// gravity as scanned.
    fn scanned_with_skin() -> Model {
        let mesh = breast_on_slab(&BreastOnSlab {
            n: 6,
            n_breast: 3,
            ..Default::default()
        });
        let skin: Vec<[usize; 3]> = boundary_faces(&mesh).iter().map(|f| f.nodes).collect();
        let tissue = Material::new(
            Law::NeoHookean(NeoHookean { c10: 0.5 }),
            bulk_modulus_from_nu(1.0, 0.45),
            1000.0,
        );
        let fabric = Fabric {
            young_kpa: 100.0,
            poisson: 0.3,
            thickness_mm: 1.0,
            polynomial_kpa: None,
        };
        let skin = MembranePart::on_surface("skin", &mesh, &skin, fabric);
        let posterior = mesh.node_sets["posterior"].clone();
        let materials = vec![tissue; mesh.regions.len()];
        let mut m = Model::new(mesh, materials, Formulation::Tet4);
        m.membranes.push(skin);
        m.constraints
            .push(Constraint::fixed("posterior", posterior));
        m.gravity_m_s2 = [0.0, -9.81, 0.0];
        m
    }

    fn largest(u: &[[f64; 3]]) -> f64 {
        u.iter()
            .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            .fold(0.0, f64::max)
    }

    /// The unloaded reference is stress-free for the skin too: with gravity off nothing
    /// moves, and with it on the body hangs back into the scan. Moving the mesh's nodes
    /// alone (the skin left at the scanned shape) would leave the skin pulling.
    #[test]
    fn a_skin_follows_the_unloaded_reference() {
        let scanned = scanned_with_skin();
        let opts = StaticOptions {
            steps: 2,
            ..Default::default()
        };
        let u = unload(&scanned, &UnloadOptions::default(), &opts, &Silent).unwrap();
        assert!(u.report.max_unloading_mm > 1.0, "{:?}", u.report);
        assert!(u.report.exact_mismatch_mm.unwrap() <= 0.01);
        // the out-of-balance force at zero displacement without gravity, mN
        let unbalanced = |m: &Model| {
            let mut sys = mammasim_fe::system::System::new(m).unwrap();
            let x = vec![0.0; sys.dofs.n_dofs];
            let mut state = sys.initial_state();
            let mut r = vec![0.0; sys.dofs.n_dofs];
            sys.evaluate(&x, &mut state, 1.0, &mut r, None).unwrap();
            sys.dofs.free_norms(&r).0
        };
        let mut free = scanned.clone();
        free.set_reference_nodes(u.mesh.nodes.clone());
        free.gravity_m_s2 = [0.0; 3];
        let mut stale = free.clone();
        stale.membranes[0].nodes = scanned.membranes[0].nodes.clone();
        let weight = {
            let mut w = free.clone();
            w.gravity_m_s2 = scanned.gravity_m_s2;
            unbalanced(&w)
        };
        let (synced, pulled) = (unbalanced(&free), unbalanced(&stale));
        println!("unbalanced force: synced {synced:.3e}, stale skin {pulled:.3e}, gravity {weight:.3e} mN");
        assert!(synced < 1e-9 * weight, "{synced} vs {weight}");
        assert!(pulled > 0.1 * weight, "{pulled} vs {weight}");
        // and the body hangs back into the scan
        let hung = mammasim_fe::solve_static(
            &{
                let mut w = free.clone();
                w.gravity_m_s2 = scanned.gravity_m_s2;
                w
            },
            &opts,
            &Silent,
        )
        .unwrap();
        let miss = free
            .mesh
            .nodes
            .iter()
            .zip(&hung.displacement)
            .zip(&scanned.mesh.nodes)
            .map(|((x, u), s)| [x[0] + u[0] - s[0], x[1] + u[1] - s[1], x[2] + u[2] - s[2]])
            .collect::<Vec<_>>();
        assert!(largest(&miss) < 0.02, "{}", largest(&miss));
    }
}
