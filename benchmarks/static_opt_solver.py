"""Benchmark: each frame's static-optimisation QP, solved exactly (bounded least squares, the
workbench's solver) against OSQP (the solver it replaced), on the same frames in one run.

Every frame of the chosen clips is set up once (muscle and contact matrices, the balance, which
feet stand: the defaults of ``static_optimization``) and handed to both solvers. Printed per
clip: seconds per frame of each, frames each failed on, the ratio of the objectives (the
exact solver's over OSQP's; OSQP may end with the balance violated slightly, and then below 1)
and OSQP's largest balance violation (N or N m). Clip 0026 stands on both feet most of the
time, where OSQP converges slowly; 0047 runs.

Run: python benchmarks/static_opt_solver.py [--clips 0047,0026]   (needs ``pip install osqp``)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

OSQP_SETTINGS = dict(verbose=False, eps_abs=1e-6, eps_rel=1e-6, max_iter=20000, polishing=True)
OSQP_RETRY_ITERATIONS = 200_000


def osqp_solve(muscle, contact, rhs, open_columns, weights, residual_weight, reserve_weight,
               epsilon, bounds=None):
    """The QP in its original form (residuals and reserves as unknowns), solved by OSQP as the
    workbench did until December 2026 (going on for more iterations, then solved again with the
    step size adapted every 25 iterations)."""
    import osqp
    from scipy import sparse

    from workbench.inverse.qp import ROOT_DOFS

    n_muscles, n_contact, nv = muscle.shape[1], contact.shape[1], muscle.shape[0]
    equality = np.hstack([muscle, contact, np.eye(nv)])
    cost = np.concatenate([2 * weights, np.full(n_contact, 2 * epsilon),
                           np.full(ROOT_DOFS, 2 * residual_weight),
                           np.full(nv - ROOT_DOFS, 2 * reserve_weight)])
    constraints = sparse.vstack([sparse.csc_matrix(equality),
                                 sparse.eye(n_muscles + n_contact, n_muscles + n_contact + nv)])
    low, high = bounds if bounds is not None else (np.zeros(n_muscles), np.ones(n_muscles))
    lower = np.concatenate([rhs, low, np.zeros(n_contact)])
    upper = np.concatenate([rhs, high, np.where(open_columns, np.inf, 0.0)])
    arguments = (sparse.diags(cost, format="csc"), np.zeros(len(cost)), constraints.tocsc(),
                 lower, upper)
    problem = osqp.OSQP()
    problem.setup(*arguments, **OSQP_SETTINGS)
    result = problem.solve(raise_error=False)
    if "maximum iterations" in str(result.info.status).lower():  # go on from where it stopped
        problem.update_settings(max_iter=OSQP_RETRY_ITERATIONS)
        result = problem.solve(raise_error=False)
    if "maximum iterations" in str(result.info.status).lower():
        problem = osqp.OSQP()
        problem.setup(*arguments, **{**OSQP_SETTINGS, "max_iter": OSQP_RETRY_ITERATIONS,
                                     "adaptive_rho_interval": 25})
        result = problem.solve(raise_error=False)
    return result.x, result.info.status not in ("solved", "solved inaccurate")


def objective(x, n_muscles, n_contact, weights, residual_weight, reserve_weight, epsilon):
    from workbench.inverse.qp import ROOT_DOFS

    pyramid, rest = x[n_muscles:n_muscles + n_contact], x[n_muscles + n_contact:]
    return float((weights * x[:n_muscles] ** 2).sum() + epsilon * (pyramid ** 2).sum()
                 + residual_weight * (rest[:ROOT_DOFS] ** 2).sum()
                 + reserve_weight * (rest[ROOT_DOFS:] ** 2).sum())


def frames_of(model, clip):
    """Each frame's QP arguments, captured from ``static_optimization`` with its defaults."""
    from workbench.control import static_optimization as module

    captured, solve = [], module.solve_frame

    def capture(*arguments):
        captured.append(arguments)
        return solve(*arguments)

    module.solve_frame = capture
    try:
        module.static_optimization(model, clip)
    finally:
        module.solve_frame = solve
    return captured


def compare(frames) -> dict:
    from workbench.inverse.qp import solve_frame

    seconds, failed = {"exact": 0.0, "osqp": 0.0}, {"exact": 0, "osqp": 0}
    ratios, violation = [], 0.0
    for arguments in frames:
        muscle, contact, rhs = arguments[:3]
        sizes = (muscle.shape[1], contact.shape[1])
        values = {}
        for name, solver in (("exact", solve_frame), ("osqp", osqp_solve)):
            start = time.perf_counter()
            values[name], bad = solver(*arguments)
            seconds[name] += time.perf_counter() - start
            failed[name] += int(bad)
        x = values["osqp"]
        balance = muscle @ x[:sizes[0]] + contact @ x[sizes[0]:sum(sizes)] + x[sum(sizes):]
        violation = max(violation, float(np.abs(balance - rhs).max()))
        ratios.append(objective(values["exact"], *sizes, *arguments[4:8])
                      / objective(x, *sizes, *arguments[4:8]))
    return dict(seconds=seconds, failed=failed, ratios=np.array(ratios), violation=violation)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", default="0047,0026")
    args = parser.parse_args()
    from workbench.build import build_model
    from workbench.clips import load_clip

    model = build_model("full")
    print(f"{'clip':6s} {'frames':>6s} {'exact s/frame':>14s} {'OSQP s/frame':>13s} "
          f"{'x faster':>9s} {'failed exact/OSQP':>18s} "
          f"{'objective ratio median [min, max]':>34s} {'OSQP balance':>13s}")
    for name in args.clips.split(","):
        frames = frames_of(model, load_clip(name))
        result = compare(frames)
        per = {k: v / len(frames) for k, v in result["seconds"].items()}
        ratios = result["ratios"]
        failed = f"{result['failed']['exact']}/{result['failed']['osqp']}"
        print(f"{name:6s} {len(frames):6d} {per['exact']:14.4f} {per['osqp']:13.4f} "
              f"{per['osqp'] / per['exact']:9.1f} {failed:>18s} "
              f"{np.median(ratios):14.6f} [{ratios.min():.6f}, {ratios.max():.6f}] "
              f"{result['violation']:13.1e}")


if __name__ == "__main__":
    main()
