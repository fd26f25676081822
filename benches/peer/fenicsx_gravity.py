"""FEniCSx (dolfinx) side of the peer comparison: the gravity posture of a mammasim mesh.

Reads a mammasim native JSON mesh (nodes mm, tets, regions, tet_region, node_sets) and the
materials/gravity/fixed sets/landmarks/steps of a mammasim static spec, and solves the same
problem with the same energy:

    W = C10 (I1b - 3) + C01 (I2b - 3) + K/2 (J - 1)^2,   I1b = J^-2/3 I1,  I2b = J^-4/3 I2,
    K = 2 mu (1 + nu) / (3 (1 - 2 nu)),  mu = 2 (C10 + C01)          (kPa, mm, mN)

under the dead body force rho g * 1e-6 mN/mm^3 (rho kg/m^3, g m/s^2) ramped linearly over
`steps` equal load increments, the nodes of the `fixed` sets held in all components.

  --element p1 : P1 displacement (mammasim "tet4"), one-point quadrature (exact: F is
                 constant per tet).
  --element th : Taylor-Hood P2-P1 mixed u-p with the same two-field energy as mammasim's
                 MINI element, W_iso(Cb) + p (J - 1) - p^2 / (2K).

Newton by PETSc SNES (newtonls, full steps unless --linesearch bt), linear solves by MUMPS LU,
converged when ||R|| <= rtol ||R_0|| in each increment (mammasim: residual_tol 1e-8 relative
to the increment's first residual). Writes a JSON with the nodal displacement in the input
node order (vertex values for P2), the landmark displacements, timings and iterations.
Runs serially or under mpirun (the mesh is read on rank 0 and distributed).
"""

import argparse
import json
import sys
import time

import numpy as np
from mpi4py import MPI

import basix.ufl
import dolfinx
import dolfinx.fem.petsc
import ufl
from dolfinx import fem, mesh as dmesh
from petsc4py import PETSc


def bulk_from_nu(mu, nu):
    return 2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))


def material_constants(spec_mat):
    """(C10, C01, K, rho) of one mammasim material spec (neo_hookean / mooney_rivlin)."""
    model = spec_mat["model"]
    c10 = float(spec_mat["c10_kpa"])
    if model == "neo_hookean":
        c01 = 0.0
    elif model == "mooney_rivlin":
        c01 = float(spec_mat.get("c01_kpa", 0.0))
        for extra in ("c11_kpa", "c20_kpa", "c02_kpa"):
            if float(spec_mat.get(extra, 0.0)) != 0.0:
                raise SystemExit(f"{extra} != 0 is not implemented on the FEniCSx side")
    else:
        raise SystemExit(f"material model {model!r} is not implemented on the FEniCSx side")
    mu = 2.0 * (c10 + c01)
    if "nu" in spec_mat:
        k = bulk_from_nu(mu, float(spec_mat["nu"]))
    else:
        k = 2.0 / float(spec_mat["d1_per_kpa"])
    return c10, c01, k, float(spec_mat.get("density_kg_m3", 1000.0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mesh", required=True, help="mammasim native JSON mesh")
    ap.add_argument("--spec", required=True, help="mammasim static spec (materials, gravity, ...)")
    ap.add_argument("--element", choices=["p1", "th"], default="p1")
    ap.add_argument("--reps", type=int, default=1, help="timed solves (after a JIT warm-up that builds the problem once)")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--linesearch", default="basic", help="SNES line search (basic = full steps)")
    ap.add_argument("--quadrature", type=int, default=None,
                    help="quadrature degree (default 1 for P1, 4 for Taylor-Hood)")
    ap.add_argument("--pressure", choices=["per-region", "continuous"], default="per-region",
                    help="Taylor-Hood pressure: one P1 field per region, discontinuous across "
                         "region interfaces like mammasim's (node, region) pressures, or one "
                         "continuous P1 field")
    ap.add_argument("--pc", choices=["lu", "cholesky"], default="lu",
                    help="MUMPS factorization: LU (the usual FEniCSx set-up) or Cholesky (LDL^T)")
    ap.add_argument("--petsc-opt", action="append", default=[], metavar="KEY=VALUE",
                    help="extra PETSc option for the solver (e.g. mat_mumps_icntl_7=5)")
    ap.add_argument("--out", required=True, help="result JSON (written by rank 0)")
    args = ap.parse_args()

    comm = MPI.COMM_WORLD
    rank = comm.rank
    t_start = time.perf_counter()

    with open(args.spec) as f:
        spec = json.load(f)
    with open(args.mesh) as f:
        m = json.load(f)
    nodes = np.asarray(m["nodes"], dtype=np.float64)
    tets = np.asarray(m["tets"], dtype=np.int64)
    regions = m.get("regions") or ["tissue"]
    tet_region = np.asarray(m.get("tet_region") or [0] * len(tets), dtype=np.int64)
    node_sets = m.get("node_sets", {})
    n_nodes = len(nodes)

    fixed = []
    for fx in spec.get("fixed", []):
        if not isinstance(fx, str):
            raise SystemExit(f"fixed spec {fx!r}: only whole node sets are implemented")
        fixed.extend(node_sets[fx])
    fixed = np.unique(np.asarray(fixed, dtype=np.int64))
    landmarks = {}
    for name in spec.get("landmarks", []):
        s = node_sets.get(name)
        if s is None or len(s) != 1:
            raise SystemExit(f"landmark {name!r} is not a one-node set of the mesh")
        landmarks[name] = int(s[0])

    consts = np.zeros((len(regions), 4))
    for i, r in enumerate(regions):
        if r not in spec["materials"]:
            raise SystemExit(f"no material for region {r!r}")
        consts[i] = material_constants(spec["materials"][r])
    g = np.asarray(spec.get("gravity_m_s2", [0.0, 0.0, 0.0]), dtype=np.float64)
    steps = int(spec.get("steps", 10))

    # --- mesh (rank 0 holds the input, the partitioner distributes it)
    t0 = time.perf_counter()
    coord_el = basix.ufl.element("Lagrange", "tetrahedron", 1, shape=(3,))
    if rank == 0:
        domain = dmesh.create_mesh(comm, tets, ufl.Mesh(coord_el), nodes)
    else:
        domain = dmesh.create_mesh(comm, np.empty((0, 4), dtype=np.int64), ufl.Mesh(coord_el),
                                   np.empty((0, 3)))
    tdim = domain.topology.dim
    # local geometry node -> input node, per cell (geometry dofmap and topology share the
    # local vertex order of the P1 coordinate element)
    geom_dofs = domain.geometry.dofmaps[0]
    orig_of_geom = np.asarray(domain.geometry.input_global_indices, dtype=np.int64)
    cell_orig_nodes = orig_of_geom[geom_dofs]  # (n_local_cells, 4)
    orig_cell = np.asarray(domain.topology.original_cell_index, dtype=np.int64)
    n_local_cells = domain.topology.index_map(tdim).size_local
    t_mesh = time.perf_counter() - t0

    # --- cellwise material constants (DG0)
    Q = fem.functionspace(domain, ("DG", 0))
    c10 = fem.Function(Q, name="c10")
    c01 = fem.Function(Q, name="c01")
    kap = fem.Function(Q, name="K")
    rho = fem.Function(Q, name="rho")
    reg = tet_region[orig_cell[:n_local_cells]]
    for fn, col in ((c10, 0), (c01, 1), (kap, 2), (rho, 3)):
        # DG0 dof of cell c is dofmap.list[c, 0]
        dof = Q.dofmap.list[:n_local_cells, 0]
        fn.x.array[dof] = consts[reg, col]
        fn.x.scatter_forward()

    # --- spaces and energy
    el_u = basix.ufl.element("Lagrange", "tetrahedron", 1 if args.element == "p1" else 2,
                             shape=(3,))
    qdeg = args.quadrature if args.quadrature is not None else (1 if args.element == "p1" else 4)
    dx = ufl.Measure("dx", domain=domain, metadata={"quadrature_degree": qdeg})
    load = fem.Constant(domain, PETSc.ScalarType(0.0))
    gvec = fem.Constant(domain, g.astype(PETSc.ScalarType))
    body = rho * 1e-6 * gvec  # mN/mm^3 at full load

    if args.element == "p1":
        W = fem.functionspace(domain, el_u)
        w = fem.Function(W, name="u")
        u = w
    else:
        el_p = basix.ufl.element("Lagrange", "tetrahedron", 1)
        n_p = len(regions) if args.pressure == "per-region" else 1
        W = fem.functionspace(domain, basix.ufl.mixed_element([el_u] + [el_p] * n_p))
        w = fem.Function(W, name="up")
        u, *ps = ufl.split(w)
        cell_tags = dmesh.meshtags(domain, tdim, np.arange(n_local_cells, dtype=np.int32),
                                   reg.astype(np.int32))
        dxr = ufl.Measure("dx", domain=domain, subdomain_data=cell_tags,
                          metadata={"quadrature_degree": qdeg})

    I = ufl.Identity(3)
    F = I + ufl.grad(u)
    C = F.T * F
    J = ufl.det(F)
    I1 = ufl.tr(C)
    I2 = 0.5 * (I1 ** 2 - ufl.tr(C * C))
    I1b = J ** (-2.0 / 3.0) * I1
    I2b = J ** (-4.0 / 3.0) * I2
    w_iso = c10 * (I1b - 3.0) + c01 * (I2b - 3.0)
    if args.element == "p1":
        psi = w_iso + 0.5 * kap * (J - 1.0) ** 2
        Pi = psi * dx
    elif args.pressure == "continuous":
        p = ps[0]
        Pi = (w_iso + p * (J - 1.0) - p ** 2 / (2.0 * kap)) * dx
    else:
        # region r's energy with its own pressure field p_r (held at 0 off the region)
        Pi = sum((w_iso + pr * (J - 1.0) - pr ** 2 / (2.0 * kap)) * dxr(r)
                 for r, pr in enumerate(ps))
    Pi = Pi - load * ufl.dot(body, u) * dx
    dw = ufl.TestFunction(W)
    R = ufl.derivative(Pi, w, dw)
    Jac = ufl.derivative(R, w, ufl.TrialFunction(W))

    # --- Dirichlet set: the vertex dofs of the fixed nodes (and, for P2, the edge dofs of
    # the facets whose three vertices are all fixed)
    V0 = W if args.element == "p1" else W.sub(0)
    Vu = V0 if args.element == "p1" else V0.collapse()[0]
    # vertex dofs of V (first 4 cell dofs of a Lagrange tet are its vertices, in order)
    vdofs_cell = (Vu.dofmap.list[:, :4] if args.element == "th" else Vu.dofmap.list)
    n_dofs_local = Vu.dofmap.index_map.size_local + Vu.dofmap.index_map.num_ghosts
    orig_of_vdof = np.full(n_dofs_local, -1, dtype=np.int64)
    orig_of_vdof[vdofs_cell.ravel()] = cell_orig_nodes.ravel()
    # the dof <-> input node map must put every vertex dof at its input node's coordinates
    xyz = Vu.tabulate_dof_coordinates()
    mapped = orig_of_vdof >= 0
    map_err = float(np.abs(xyz[mapped] - nodes[orig_of_vdof[mapped]]).max(initial=0.0))
    if map_err > 1e-9 * max(1.0, float(np.abs(nodes).max())):
        raise SystemExit(f"dof to input node map is off by {map_err} mm")
    is_fixed_node = np.zeros(n_nodes, dtype=bool)
    is_fixed_node[fixed] = True

    # fixed vertices: topology vertex ids of the local cells
    domain.topology.create_connectivity(tdim, 0)
    domain.topology.create_connectivity(0, tdim)
    domain.topology.create_connectivity(tdim - 1, tdim)
    c2v = domain.topology.connectivity(tdim, 0).array.reshape(-1, 4)
    n_vert = domain.topology.index_map(0).size_local + domain.topology.index_map(0).num_ghosts
    orig_of_vertex = np.full(n_vert, -1, dtype=np.int64)
    orig_of_vertex[c2v.ravel()] = cell_orig_nodes[: len(c2v)].ravel()
    vfixed = is_fixed_node[orig_of_vertex]
    fixed_vertices = np.flatnonzero(vfixed).astype(np.int32)
    if args.element == "p1":
        bc_dofs = fem.locate_dofs_topological(W, 0, fixed_vertices)
        bcs = [fem.dirichletbc(np.zeros(3, dtype=PETSc.ScalarType), bc_dofs, W)]
    else:
        domain.topology.create_connectivity(tdim - 1, 0)
        f2v = domain.topology.connectivity(tdim - 1, 0).array.reshape(-1, 3)
        fixed_facets = np.flatnonzero(vfixed[f2v].all(axis=1)).astype(np.int32)
        d_f = fem.locate_dofs_topological((W.sub(0), Vu), tdim - 1, fixed_facets)
        d_v = fem.locate_dofs_topological((W.sub(0), Vu), 0, fixed_vertices)
        bc_dofs = [np.unique(np.concatenate([d_f[0], d_v[0]])),
                   np.unique(np.concatenate([d_f[1], d_v[1]]))]
        zero_u = fem.Function(Vu)
        bcs = [fem.dirichletbc(zero_u, bc_dofs, W.sub(0))]
        if args.pressure == "per-region":
            for r in range(len(regions)):
                in_r = np.zeros(n_vert, dtype=bool)
                in_r[c2v[reg == r].ravel()] = True
                off = np.flatnonzero(~in_r).astype(np.int32)
                Pr = W.sub(1 + r).collapse()[0]
                d_off = fem.locate_dofs_topological((W.sub(1 + r), Pr), 0, off)
                bcs.append(fem.dirichletbc(fem.Function(Pr), d_off, W.sub(1 + r)))
    owned_vertices = domain.topology.index_map(0).size_local
    n_fixed_owned = int(np.count_nonzero(vfixed[:owned_vertices]))
    n_fixed_total = comm.allreduce(n_fixed_owned, op=MPI.SUM)
    n_vertices_total = domain.topology.index_map(0).size_global
    n_eq_total = W.dofmap.index_map.size_global * W.dofmap.index_map_bs

    opts = {
        "snes_type": "newtonls",
        "snes_linesearch_type": args.linesearch,
        "snes_rtol": args.rtol,
        "snes_atol": 1e-50,
        "snes_stol": 0.0,
        "snes_max_it": 30,
        "snes_error_if_not_converged": True,
        "ksp_type": "preonly",
        "pc_type": args.pc,
        "pc_factor_mat_solver_type": "mumps",
        "ksp_error_if_not_converged": True,
    }
    for kv in args.petsc_opt:
        k, _, v = kv.partition("=")
        opts[k.lstrip("-")] = v

    def make_problem(i):
        return dolfinx.fem.petsc.NonlinearProblem(
            R, w, bcs=bcs, J=Jac, petsc_options_prefix=f"peer{i}_", petsc_options=opts)

    def solve_once(i):
        """Problem construction + the load steps from u = 0; (setup s, solve s, its, res)."""
        w.x.array[:] = 0.0
        t0 = time.perf_counter()
        problem = make_problem(i)
        t1 = time.perf_counter()
        its = []
        history = []
        snes = problem.solver
        for k in range(1, steps + 1):
            load.value = k / steps
            snes.setConvergenceHistory()
            problem.solve()
            reason = snes.getConvergedReason()
            if reason <= 0:
                raise RuntimeError(f"SNES did not converge in step {k}: reason {reason}")
            its.append(snes.getIterationNumber())
            res, _ = snes.getConvergenceHistory()
            history.append([float(r) for r in res])
        t2 = time.perf_counter()
        del problem
        return t1 - t0, t2 - t1, its, history

    # warm-up: the JIT compilation of the forms (cached in ~/.cache/fenics after the first
    # run) by building the problem once, not counted in the timed solves
    t0 = time.perf_counter()
    warm = make_problem(0)
    del warm
    t_warm = time.perf_counter() - t0
    PETSc.Log.begin()
    events = {name: PETSc.Log.Event(name) for name in (
        "SNESJacobianEval", "SNESFunctionEval", "MatLUFactorSym", "MatLUFactorNum",
        "MatCholFctrSym", "MatCholFctrNum", "MatSolve")}
    before = {k: e.getPerfInfo()["time"] for k, e in events.items()}
    runs = [solve_once(i + 1) for i in range(max(args.reps, 1))]
    # per timed solve, on this rank (rank 0 when written)
    breakdown = {k: (e.getPerfInfo()["time"] - before[k]) / len(runs)
                 for k, e in events.items()}
    breakdown = {
        "jacobian_assembly_s": breakdown["SNESJacobianEval"],
        "residual_assembly_s": breakdown["SNESFunctionEval"],
        "factorization_s": breakdown["MatLUFactorSym"] + breakdown["MatLUFactorNum"]
        + breakdown["MatCholFctrSym"] + breakdown["MatCholFctrNum"],
        "triangular_solve_s": breakdown["MatSolve"],
    }

    # --- displacement at the input nodes, gathered on rank 0
    if args.element == "p1":
        uvals = w.x.array.reshape(-1, 3)
        owned = Vu.dofmap.index_map.size_local
        orig = orig_of_vdof[:owned]
        vals = uvals[:owned]
    else:
        u_col = w.sub(0).collapse()
        uvals = u_col.x.array.reshape(-1, 3)
        owned = Vu.dofmap.index_map.size_local
        orig = orig_of_vdof[:owned]
        keep = orig >= 0  # vertex dofs only
        orig, vals = orig[keep], uvals[:owned][keep]
    all_orig = comm.gather(orig, root=0)
    all_vals = comm.gather(vals, root=0)

    if rank == 0:
        disp = np.full((n_nodes, 3), np.nan)
        for o, v in zip(all_orig, all_vals):
            disp[o] = v
        if np.isnan(disp).any():
            raise SystemExit("some input nodes got no displacement")
        setups = [r[0] for r in runs]
        solves = [r[1] for r in runs]
        out = {
            "element": "P1" if args.element == "p1" else
                       f"Taylor-Hood P2-P1 ({args.pressure} pressure)",
            "processes": comm.size,
            "dolfinx": dolfinx.__version__,
            "nodes": int(n_vertices_total),
            "input_nodes": int(n_nodes),
            "tets": int(len(tets)),
            "fixed_nodes": int(n_fixed_total),
            "fixed_nodes_input": int(len(fixed)),
            "unknowns": int(n_eq_total),
            "steps": steps,
            "quadrature_degree": qdeg,
            "linear_solver": f"MUMPS {args.pc}",
            "petsc_options": {k: str(v) for k, v in opts.items()},
            "rtol": args.rtol,
            "mesh_s": t_mesh,
            "warmup_s": t_warm,
            "setup_s": setups,
            "solve_s": solves,
            "wall_s": [a + b for a, b in zip(setups, solves)],
            "breakdown_per_solve_rank0": breakdown,
            "newton_iterations_per_step": runs[-1][2],
            "newton_iterations": int(sum(runs[-1][2])),
            "residual_history": runs[-1][3],
            "landmarks": {k: disp[v].tolist() for k, v in landmarks.items()},
            "max_displacement_mm": float(np.linalg.norm(disp, axis=1).max()),
            "displacement_mm": disp.tolist(),
            "process_s": time.perf_counter() - t_start,
        }
        with open(args.out, "w") as f:
            json.dump(out, f)
        print(f"fenicsx {out['element']} np={comm.size}: {out['unknowns']} unknowns, "
              f"fixed {out['fixed_nodes']}/{out['fixed_nodes_input']} nodes, "
              f"its {out['newton_iterations_per_step']}, solve {np.median(solves):.3f} s, "
              f"setup {np.median(setups):.3f} s, warm-up {t_warm:.2f} s", file=sys.stderr)


if __name__ == "__main__":
    main()
