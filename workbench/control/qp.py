"""One frame's static-optimisation QP (the problem of ``static_optimization``'s docstring),
solved by OSQP: activations, contact pyramid weights, root residuals and joint reserves."""

from __future__ import annotations

import numpy as np
from scipy import sparse

ROOT_DOFS = 6
"""The root's free joint: three slides and three hinges carry the residuals."""
RETRY_ITERATIONS = 200_000
"""OSQP iterations a frame gets when the first 20,000 did not converge (it then continues from
where it stopped: redundant foot contact points make some frames converge slowly)."""


SOLVER = dict(verbose=False, eps_abs=1e-6, eps_rel=1e-6, max_iter=20000, polishing=True)
"""OSQP's settings; a frame that still has not converged after ``RETRY_ITERATIONS`` is solved
again adapting the step size every 25 iterations (0026's frame 3 on the repaired paths)."""


def solve_frame(muscle, contact, rhs, open_columns, weights, residual_weight, reserve_weight,
                epsilon, bounds=None) -> tuple[np.ndarray, bool]:
    """The QP's solution x (activations, pyramid weights, then the nv root residuals and
    reserves) and whether it failed. ``muscle`` (nv x muscles) and ``contact`` (nv x pyramid
    weights) map unknowns to generalised forces that must sum to ``rhs`` (nv); pyramid weights
    outside ``open_columns`` are held at 0; ``bounds``: (low, high) activations, else [0, 1]."""
    import osqp

    n_muscles, n_contact, nv = muscle.shape[1], contact.shape[1], muscle.shape[0]
    equality = np.hstack([muscle, contact, np.eye(nv)])  # last nv: root residuals, then reserves
    cost = np.concatenate([2 * weights, np.full(n_contact, 2 * epsilon),
                           np.full(ROOT_DOFS, 2 * residual_weight),
                           np.full(nv - ROOT_DOFS, 2 * reserve_weight)])
    upper_contact = np.where(open_columns, np.inf, 0.0)
    constraints = sparse.vstack([sparse.csc_matrix(equality),
                                 sparse.eye(n_muscles + n_contact, n_muscles + n_contact + nv)])
    low, high = bounds if bounds is not None else (np.zeros(n_muscles), np.ones(n_muscles))
    lower = np.concatenate([rhs, low, np.zeros(n_contact)])
    upper = np.concatenate([rhs, high, upper_contact])
    arguments = (sparse.diags(cost, format="csc"), np.zeros(len(cost)), constraints.tocsc(),
                 lower, upper)
    problem = osqp.OSQP()
    problem.setup(*arguments, **SOLVER)
    result = problem.solve(raise_error=False)
    if "maximum iterations" in str(result.info.status).lower():  # slow, not infeasible: go on
        problem.update_settings(max_iter=RETRY_ITERATIONS)
        result = problem.solve(raise_error=False)
    if "maximum iterations" in str(result.info.status).lower():  # step size adapted more often
        problem = osqp.OSQP()
        problem.setup(*arguments, **{**SOLVER, "max_iter": RETRY_ITERATIONS,
                                     "adaptive_rho_interval": 25})
        result = problem.solve(raise_error=False)
    if "interrupt" in str(result.info.status).lower():  # OSQP catches Ctrl-C itself
        raise KeyboardInterrupt
    solved = result.info.status in ("solved", "solved inaccurate")
    return result.x, not solved
