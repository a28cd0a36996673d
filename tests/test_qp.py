"""One frame's QP (workbench.inverse.qp) checked by its optimality conditions, computed here."""

import numpy as np
import pytest

from workbench.inverse.qp import ROOT_DOFS, solve_frame

RESIDUAL, RESERVE, EPSILON = 1e3, 1e2, 1e-4


def _problem(seed: int, nv: int = 10, muscles: int = 14, contacts: int = 8):
    rng = np.random.default_rng(seed)
    muscle = rng.normal(scale=50.0, size=(nv, muscles))
    contact = rng.normal(scale=1.0, size=(nv, contacts))
    rhs = rng.normal(scale=200.0, size=nv)
    weights = rng.uniform(0.5, 2.0, muscles)
    return muscle, contact, rhs, weights


def _reduced_gradient(muscle, contact, rhs, weights, x):
    """Gradient of the objective with the residuals and reserves eliminated (s = rhs - M a - C w)."""
    n, k = muscle.shape[1], contact.shape[1]
    a, w = x[:n], x[n:n + k]
    rows = np.r_[np.full(ROOT_DOFS, RESIDUAL), np.full(len(rhs) - ROOT_DOFS, RESERVE)]
    left = rhs - muscle @ a - contact @ w
    return (np.r_[2 * weights * a, 2 * EPSILON * w]
            - 2 * np.hstack([muscle, contact]).T @ (rows * left))


@pytest.mark.parametrize("seed", range(5))
def test_solution_meets_the_balance_and_the_optimality_conditions(seed):
    """The balance holds exactly and, by the KKT conditions of a box-constrained convex problem,
    the gradient vanishes on free unknowns, is >= 0 at a lower bound and <= 0 at an upper one."""
    muscle, contact, rhs, weights = _problem(seed)
    open_columns = np.arange(contact.shape[1]) % 3 != 0  # some pyramid weights held at 0
    x, failed = solve_frame(muscle, contact, rhs, open_columns, weights, RESIDUAL, RESERVE,
                            EPSILON)
    n, k = muscle.shape[1], contact.shape[1]
    assert not failed
    balance = muscle @ x[:n] + contact @ x[n:n + k] + x[n + k:]
    assert np.allclose(balance, rhs, atol=1e-9 * np.abs(rhs).max())
    assert np.all(x[n:n + k][~open_columns] == 0) and np.all(x[n:n + k] >= 0)
    assert np.all((x[:n] >= 0) & (x[:n] <= 1))
    gradient = _reduced_gradient(muscle, contact, rhs, weights, x)
    scale = 1e-6 * np.abs(gradient).max()
    values, low, high = x[:n + k], np.zeros(n + k), np.r_[np.ones(n), np.full(k, np.inf)]
    unknown = np.r_[np.ones(n, bool), open_columns]  # held columns are not unknowns
    free = (values > low + 1e-9) & (values < high - 1e-9) & unknown
    assert np.abs(gradient[free]).max() < scale
    assert np.all(gradient[(values <= low + 1e-9) & unknown] > -scale)
    assert np.all(gradient[(values >= high - 1e-9) & unknown] < scale)
    assert free.any() and (values[:n] >= 1 - 1e-9).any()  # both kinds of condition exercised


def test_without_active_bounds_it_is_the_weighted_least_squares_solution():
    """Bounds wide enough to stay inactive: the closed-form minimiser of the quadratic."""
    muscle, contact, rhs, weights = _problem(7)
    rhs = rhs * 0.01
    bounds = (np.full(len(weights), -1e6), np.full(len(weights), 1e6))
    x, _ = solve_frame(muscle, contact[:, :0], rhs, np.zeros(0, bool), weights, RESIDUAL,
                       RESERVE, EPSILON, bounds)
    rows = np.r_[np.full(ROOT_DOFS, RESIDUAL), np.full(len(rhs) - ROOT_DOFS, RESERVE)]
    expected = np.linalg.solve(np.diag(weights) + muscle.T @ (rows[:, None] * muscle),
                               muscle.T @ (rows * rhs))
    assert np.allclose(x[:len(weights)], expected, rtol=1e-6, atol=1e-9)


def test_an_activation_pinned_by_its_bounds_is_held_there():
    muscle, contact, rhs, weights = _problem(3)
    low, high = np.zeros(len(weights)), np.ones(len(weights))
    low[2] = high[2] = 0.4
    x, failed = solve_frame(muscle, contact, rhs, np.ones(contact.shape[1], bool), weights,
                            RESIDUAL, RESERVE, EPSILON, (low, high))
    assert not failed and x[2] == 0.4


def test_a_frame_whose_bvls_fails_is_solved_by_the_trust_region_method(monkeypatch):
    """Where LAPACK's SVD inside BVLS does not converge (LinAlgError), the frame is solved by
    SciPy's trust-region method instead: the same optimum as BVLS gives when it works."""
    import scipy.optimize

    muscle, contact, rhs, weights = _problem(2)
    open_columns = np.ones(contact.shape[1], bool)
    arguments = (muscle, contact, rhs, open_columns, weights, RESIDUAL, RESERVE, EPSILON)
    exact, _ = solve_frame(*arguments)
    original = scipy.optimize.lsq_linear

    def failing_bvls(*args, method="trf", **kwargs):
        if method == "bvls":
            raise np.linalg.LinAlgError("SVD did not converge in Linear Least Squares")
        return original(*args, method=method, **kwargs)

    monkeypatch.setattr(scipy.optimize, "lsq_linear", failing_bvls)
    fallback, failed = solve_frame(*arguments)
    assert not failed
    assert np.allclose(fallback, exact, rtol=1e-5, atol=1e-6 * np.abs(exact).max())
