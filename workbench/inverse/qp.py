"""One frame's static-optimisation QP (the problem of ``static_optimization``'s docstring):
activations, contact pyramid weights, root residuals and joint reserves.

The residuals and reserves enter the balance with identity columns, so they are eliminated
(each is what the balance leaves over, ``rhs - muscle @ a - contact @ w``) and the QP becomes
a bounded least-squares problem in the activations and pyramid weights alone:

    min  Σ weight_i a_i² + ε Σ w_k² + residual_weight |r|² + reserve_weight |s|²
    subject to  low ≤ a ≤ high,  w ≥ 0 (closed pyramid columns held at 0),

solved exactly by SciPy's bounded-variable least squares (``lsq_linear(method="bvls")``, an
active-set method that ends at the optimum; where LAPACK's SVD inside it fails to converge,
as on single frames after residual reduction (which frames depends on the BLAS threads), the
trust-region method with LSMR, which needs no SVD, takes that frame instead, to a tolerance
of 1e-12). The balance then holds to rounding, with no
iteration limit to run into: OSQP, used before, took up to 200,000 iterations on frames with
both feet down and still gave up on some (39 of 202 frames of clip 0026 with toe stance).
"""

from __future__ import annotations

import numpy as np

ROOT_DOFS = 6
"""The root's free joint: three slides and three hinges carry the residuals."""


def _system(muscle, contact, rhs, columns, weights, residual_weight, reserve_weight, epsilon):
    """The least-squares matrix and target of the eliminated problem (module docstring)."""
    nv, n_muscles = muscle.shape
    rows = np.sqrt(np.concatenate([np.full(ROOT_DOFS, residual_weight),
                                   np.full(nv - ROOT_DOFS, reserve_weight)]))
    used = contact[:, columns]
    matrix = np.vstack([
        rows[:, None] * np.hstack([muscle, used]),
        np.hstack([np.diag(np.sqrt(weights)), np.zeros((n_muscles, len(columns)))]),
        np.hstack([np.zeros((len(columns), n_muscles)), np.sqrt(epsilon) * np.eye(len(columns))])])
    target = np.concatenate([rows * rhs, np.zeros(n_muscles + len(columns))])
    return matrix, target


def solve_frame(muscle, contact, rhs, open_columns, weights, residual_weight, reserve_weight,
                epsilon, bounds=None) -> tuple[np.ndarray, bool]:
    """The QP's solution x (activations, pyramid weights, then the nv root residuals and
    reserves) and whether it failed. ``muscle`` (nv x muscles) and ``contact`` (nv x pyramid
    weights) map unknowns to generalised forces that must sum to ``rhs`` (nv); pyramid weights
    outside ``open_columns`` are held at 0; ``bounds``: (low, high) activations, else [0, 1]."""
    from scipy.optimize import lsq_linear

    n_muscles, n_contact = muscle.shape[1], contact.shape[1]
    columns = np.flatnonzero(open_columns)
    matrix, target = _system(muscle, contact, rhs, columns, weights, residual_weight,
                             reserve_weight, epsilon)
    low, high = bounds if bounds is not None else (np.zeros(n_muscles), np.ones(n_muscles))
    low, high = np.asarray(low, float), np.asarray(high, float)
    pinned = high - low <= 1e-12  # bvls needs low < high: such an activation is fixed
    high = np.where(pinned, low + 1e-12, high)
    lower = np.concatenate([low, np.zeros(len(columns))])
    upper = np.concatenate([high, np.full(len(columns), np.inf)])
    try:
        solution = lsq_linear(matrix, target, method="bvls", bounds=(lower, upper))
    except np.linalg.LinAlgError:  # LAPACK's SVD inside BVLS, on rare frames (cyclic, moved)
        solution = lsq_linear(matrix, target, method="trf", bounds=(lower, upper), tol=1e-12,
                              lsq_solver="lsmr", lsmr_tol=1e-12, max_iter=10000)  # no SVD
    values = np.clip(solution.x, lower, upper)  # bvls may end a rounding error outside
    x = np.zeros(n_muscles + n_contact + muscle.shape[0])
    x[:n_muscles] = np.where(pinned, low, values[:n_muscles])
    x[n_muscles + columns] = values[n_muscles:]
    x[n_muscles + n_contact:] = rhs - muscle @ x[:n_muscles] - contact @ x[n_muscles:-len(rhs)]
    return x, not solution.success
