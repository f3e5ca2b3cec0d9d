"""Independent references for the filter's QP: cvxpy (QP and its hierarchy) and linprog."""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
from scipy.optimize import linprog


def jointly_feasible(G: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether some nu in [lo, hi] has G nu >= b + 1e-9 (strictly, to avoid ties)."""
    if len(b) == 0:
        return True
    result = linprog(
        np.zeros(2), A_ub=-G, b_ub=-(b + 1e-9), bounds=list(zip(lo, hi, strict=True)),
        method="highs",
    )  # fmt: skip
    return result.status == 0


def hierarchical_qp(
    k: np.ndarray, G: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Lexicographic solve: least violation of row 0 (linprog), then of row 1, then the
    distance to k (cvxpy)."""
    rows, offsets = [], []
    bounds = list(zip(lo, hi, strict=True))
    for row, offset in zip(G, b, strict=True):
        # max row . nu over the box and the rows kept so far
        result = linprog(
            -row, A_ub=-np.array(rows).reshape(-1, 2) if rows else None,
            b_ub=-np.array(offsets) if rows else None, bounds=bounds, method="highs",
        )  # fmt: skip
        rows.append(row)
        offsets.append(min(offset, -result.fun - 1e-10))
    nu = cp.Variable(2)
    constraints = [nu >= lo, nu <= hi]
    constraints += [row @ nu >= offset for row, offset in zip(rows, offsets, strict=True)]
    problem = cp.Problem(cp.Minimize(cp.sum_squares(nu - k)), constraints)
    try:  # tight tolerances: interior points otherwise stop ~1e-6 inside active bounds
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            problem.solve(solver=cp.CLARABEL, tol_gap_abs=1e-11, tol_gap_rel=1e-11, tol_feas=1e-11)
    except cp.error.SolverError:  # degenerate relaxed sets (a vertex, a sliver)
        problem.solve(solver=cp.CLARABEL)
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise RuntimeError(f"reference QP: {problem.status}")
    return np.asarray(nu.value)
