"""Peer comparison driver: mammasim against FEniCSx on the same gravity problem and mesh.

For each phantom size: writes the torso phantom with `mammasim phantom --edge-mm E -o
mesh.json` (the mesh of the built-in "phantom" at 20 mm), the spec of
examples/breast_gravity.json on that file, runs `mammasim run --threads T` REPS times per
element and fenicsx_gravity.py (REPS timed solves after a JIT warm-up, serial or under
mpirun -n T), checks that both saw the same nodes and the same fixed set, and prints a
markdown table of wall times, their ratio, Newton iterations and the difference of the answers.

  tet4    vs P1 (MUMPS): the same discrete problem, the answers agree to the Newton tolerance.
  default vs Taylor-Hood P2-P1 (MUMPS): mammasim's default (MINI) element against the
          higher-order mixed element on the same mesh: its "error against Taylor-Hood".
"""

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent


def run(cmd, env=None, log=None):
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    if log is not None:
        with open(log, "a") as f:
            f.write(f"$ {' '.join(map(str, cmd))}\n{p.stdout}{p.stderr}\n")
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise SystemExit(f"failed ({p.returncode}): {' '.join(map(str, cmd))}")
    return dt, p


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def thread_env(n):
    env = dict(os.environ)
    for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "RAYON_NUM_THREADS"):
        env[k] = str(n) if k == "RAYON_NUM_THREADS" else "1"
    return env


def mammasim_runs(binary, spec, work, tag, threads, reps, log):
    walls, jobs, iters = [], [], []
    out = work / f"out_{tag}_t{threads}"
    res = None
    for _ in range(reps):
        dt, _ = run([binary, "run", spec, "--out", out, "--threads", str(threads)],
                    env=thread_env(threads), log=log)
        res = json.loads((out / "result.json").read_text())
        if res.get("status") != "converged":
            raise SystemExit(f"mammasim {tag}: status {res.get('status')}")
        walls.append(dt)
        jobs.append(res["wall_s"])
        iters.append(res["newton_iterations"])
    deformed = json.loads((out / "deformed.json").read_text())
    return {
        "process_s": walls,
        "job_wall_s": jobs,
        "newton_iterations": iters[-1],
        "increments": res["increments"],
        "equations": res["equations"],
        "factorization": res.get("factorization"),
        "timings": res.get("timings"),
        "element": res["element"],
        "landmarks": {k: v["displacement_mm"] for k, v in res["landmarks"].items()},
        "nodes": deformed["nodes"],
        "displacement_mm": deformed["displacement_mm"],
    }


def fenicsx_run(python, mesh, spec, element, procs, reps, work, tag, extra, log):
    out = work / f"fx_{tag}_np{procs}.json"
    cmd = [python, HERE / "fenicsx_gravity.py", "--mesh", mesh, "--spec", spec,
           "--element", element, "--reps", str(reps), "--out", out] + extra
    if procs > 1:
        mpirun = Path(python).parent / "mpirun"
        cmd = [mpirun, "-n", str(procs)] + cmd
    dt, _ = run(cmd, env=thread_env(1), log=log)
    r = json.loads(out.read_text())
    r["python_process_s"] = dt
    return r


def differences(mm, fx, landmarks):
    ua, ub = mm["displacement_mm"], fx["displacement_mm"]
    d = [math.dist(a, b) for a, b in zip(ua, ub)]
    lm = {k: math.dist(mm["landmarks"][k], fx["landmarks"][k]) for k in landmarks}
    return {
        "max_nodal_mm": max(d),
        "rms_nodal_mm": math.sqrt(sum(x * x for x in d) / len(d)),
        "landmark_mm": lm,
        "max_landmark_mm": max(lm.values()) if lm else float("nan"),
    }


def fmt(x, digits=3):
    return f"{x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.environ.get("MAMMASIM_BIN",
                                                    str(REPO / "target/release/mammasim")))
    ap.add_argument("--python", default=sys.executable, help="python of the FEniCSx venv")
    ap.add_argument("--sizes", default="20", help="phantom edge lengths, mm (comma separated)")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--th-reps", type=int, default=1, help="timed Taylor-Hood solves")
    ap.add_argument("--threads", default="1", help="mammasim threads / FEniCSx MPI processes")
    ap.add_argument("--elements", default="tet4,default",
                    help="tet4 (vs P1) and/or default (vs Taylor-Hood)")
    ap.add_argument("--pc", default="lu", help="MUMPS factorization(s) for P1: lu, cholesky")
    ap.add_argument("--th-max-tets", type=int, default=40000,
                    help="skip default vs Taylor-Hood on meshes with more tets (P2 LU cost)")
    ap.add_argument("--work", default=str(HERE / "out"))
    args = ap.parse_args()

    binary = Path(args.bin)
    if not binary.exists():
        raise SystemExit(f"no mammasim binary at {binary}: `cargo build --release` first, "
                         "or give MAMMASIM_BIN / --bin")
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    log = work / "log.txt"
    base = json.loads((REPO / "examples/breast_gravity.json").read_text())
    threads = [int(t) for t in args.threads.split(",")]
    elements = args.elements.split(",")
    pcs = args.pc.split(",")
    rows, records, parts = [], [], []

    for size in [s.strip() for s in args.sizes.split(",")]:
        mesh = work / f"phantom_{size}mm.json"
        run([binary, "phantom", "--edge-mm", size, "-o", mesh], log=log)
        m = json.loads(mesh.read_text())
        n_nodes, n_tets = len(m["nodes"]), len(m["tets"])
        fixed_sets = [f for f in base["fixed"]]
        n_fixed = len({n for f in fixed_sets for n in m["node_sets"][f]})
        for element in elements:
            if element != "tet4" and n_tets > args.th_max_tets:
                print(f"skipping {element} vs Taylor-Hood on {n_tets} tets (> --th-max-tets "
                      f"{args.th_max_tets})", file=sys.stderr)
                continue
            spec = dict(base)
            spec["mesh"] = {"file": mesh.name}
            spec["element"] = element
            spec_path = work / f"gravity_{size}mm_{element}.json"
            spec_path.write_text(json.dumps(spec, indent=1))
            fx_element = "p1" if element == "tet4" else "th"
            for t in threads:
                tag = f"{size}mm_{element}"
                mm = mammasim_runs(binary, spec_path, work, tag, t, args.reps, log)
                if mm["nodes"] != m["nodes"]:
                    raise SystemExit("mammasim's deformed.json nodes differ from the mesh file")
                for pc in (pcs if fx_element == "p1" else ["lu"]):
                    reps = args.reps if fx_element == "p1" else args.th_reps
                    fx = fenicsx_run(args.python, mesh, spec_path, fx_element, t, reps, work,
                                     f"{tag}_{pc}", ["--pc", pc], log)
                    if fx["input_nodes"] != n_nodes or fx["nodes"] != n_nodes:
                        raise SystemExit(f"node counts differ: mesh {n_nodes}, "
                                         f"FEniCSx {fx['nodes']}")
                    if fx["fixed_nodes"] != n_fixed:
                        raise SystemExit(f"fixed node counts differ: mammasim {n_fixed}, "
                                         f"FEniCSx {fx['fixed_nodes']}")
                    diff = differences(mm, fx, base.get("landmarks", []))
                    m_wall = median(mm["job_wall_s"])
                    m_proc = median(mm["process_s"])
                    f_wall = median(fx["wall_s"])
                    rec = {
                        "size_mm": size, "nodes": n_nodes, "tets": n_tets, "fixed": n_fixed,
                        "mammasim_element": mm["element"], "fenicsx_element": fx["element"],
                        "fenicsx_linear_solver": fx["linear_solver"], "threads": t,
                        "mammasim": {k: v for k, v in mm.items()
                                     if k not in ("nodes", "displacement_mm")},
                        "fenicsx": {k: v for k, v in fx.items() if k != "displacement_mm"},
                        "difference": diff, "ratio": f_wall / m_wall,
                    }
                    records.append(rec)
                    rows.append(
                        f"| gravity {size} mm ({n_tets} tets, {n_nodes} nodes) "
                        f"| {mm['element']} / {fx['element']} | {t} "
                        f"| {mm['equations']} / {fx['unknowns']} "
                        f"| {fmt(m_wall)} ({fmt(m_proc)}) "
                        f"| {fmt(f_wall)} ({fmt(median(fx['solve_s']))} + "
                        f"{fmt(median(fx['setup_s']))}; mesh {fmt(fx['mesh_s'])}, "
                        f"JIT warm-up {fmt(fx['warmup_s'])}) "
                        f"| {fx['linear_solver']} "
                        f"| **{f_wall / m_wall:.2f}** "
                        f"| {diff['max_landmark_mm']:.3e} "
                        f"| {diff['max_nodal_mm']:.3e} / {diff['rms_nodal_mm']:.3e} "
                        f"| {mm['newton_iterations']} / {fx['newton_iterations']} |")
                    print(rows[-1], file=sys.stderr)
                    mt = mm.get("timings") or {}
                    fb = fx.get("breakdown_per_solve_rank0") or {}
                    if mt and fb:
                        parts.append(
                            f"| gravity {size} mm | {mm['element']} / {fx['element']} | {t} "
                            f"| {fx['linear_solver']} "
                            f"| {fmt(mt['assembly_s'])} / "
                            f"{fmt(fb['jacobian_assembly_s'] + fb['residual_assembly_s'])} "
                            f"| {fmt(mt['factorization_s'])} ({mt['factorizations']}) / "
                            f"{fmt(fb['factorization_s'])} ({fx['newton_iterations']}) "
                            f"| {fmt(mt['solve_s'])} / {fmt(fb['triangular_solve_s'])} |")

    (work / "results.json").write_text(json.dumps(records, indent=1))
    print(f"\nreps: {args.reps} mammasim processes and {args.reps} FEniCSx solves per P1 row "
          f"({args.th_reps} per Taylor-Hood row), medians; FEniCSx builds the problem once "
          f"first (JIT compilation), not counted.\n")
    print("| problem | element mammasim / FEniCSx | threads (mammasim) = MPI processes "
          "(FEniCSx) | unknowns mammasim / FEniCSx | mammasim wall s: job (process) "
          "| FEniCSx wall s: problem + solve (solve + setup) | FEniCSx linear solver "
          "| ratio FEniCSx / mammasim | nipple difference mm | nodal difference max / RMS mm "
          "| Newton iterations mammasim / FEniCSx |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)
    if parts:
        print("\nWhere the time goes (the last mammasim run's `timings`; FEniCSx per timed "
              "solve from PETSc's event log, rank 0):\n")
        print("| problem | element | threads / processes | FEniCSx linear solver "
              "| assembly s mammasim / FEniCSx | factorization s (count) mammasim / FEniCSx "
              "| triangular solves (+ GMRES) s mammasim / FEniCSx |")
        print("|---|---|---|---|---|---|---|")
        for p in parts:
            print(p)
    print(f"\nfull records: {work / 'results.json'}")


if __name__ == "__main__":
    main()
