"""``DualActiveSet``: Goldfarb and Idnani's dual active-set method for a small dense QP.

The problem, with :math:`H \\succ 0` given by its Cholesky factor and D a stack of rows:

.. math::

    \\min_\\tau \\ \\tfrac12 \\tau^\\top H \\tau + g^\\top \\tau \\quad \\text{s.t.} \\quad
    l \\le D \\tau \\le u.

The method starts at the unconstrained minimiser :math:`-H^{-1} g` and, while a row is
violated, adds the most violated one as the one-sided constraint
:math:`n_p^\\top \\tau \\ge b_p` (:math:`n_p = \\pm d_p`), stepping in the primal
:math:`\\Delta\\tau = H^{-1} (n_p - N_A r)` and the dual :math:`(-r, 1)`, with
:math:`r = (N_A^\\top H^{-1} N_A)^{-1} N_A^\\top H^{-1} n_p`; a multiplier reaching zero first
drops its row from the active set A (partial step). Each full step raises the dual
objective, so no active set repeats and the method ends after finitely many steps with the
exact optimum (up to rounding), or proves the problem infeasible when a violated row can be
reached neither by a primal nor by a dual step (Goldfarb and Idnani, Math. Programming 27,
1983). All products go through the Gram matrix :math:`Q = D H^{-1} D^\\top`, computed once
per solve, so an iteration is a solve of the size of the active set (a few rows here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np
from scipy.linalg import lapack

_ABSENT = 1e19  # [-] a bound at or beyond this magnitude is no bound


class ActiveSetStatus(Enum):
    """How a :meth:`DualActiveSet.solve` ended."""

    SOLVED = "SOLVED"
    PRIMAL_INFEASIBLE = "PRIMAL_INFEASIBLE"  # a violated row is unreachable
    MAX_ITER = "MAX_ITER"  # the iteration cap was hit (degeneracy or bad conditioning)


@dataclass(frozen=True, slots=True)
class DualActiveSetConfig:
    """Stopping rules of the dual active-set method."""

    max_iter: int = 50  # [-] primal or dual steps per solve
    tolerance: float = 1e-9  # [-] violation allowed, relative to 1 + |bound|


class DualActiveSet:
    """Solve :math:`\\min \\tfrac12 \\tau^\\top H \\tau + g^\\top \\tau` s.t. ``lower <= D tau
    <= upper`` from the unconstrained minimiser, for D of fixed shape (m, n).

    Args:
        m: number of rows of D.
        n: number of variables.
        config: stopping rules.

    Attributes:
        active: row indices of the active set of the last solve.
        iterations: steps taken by the last solve.
    """

    def __init__(self, m: int, n: int, config: DualActiveSetConfig = DualActiveSetConfig()) -> None:
        self.m, self.n, self.config = m, n, config
        self._V = np.zeros((n, m), order="F")  # H^-1 D^T
        self._Q = np.zeros((m, m))  # D H^-1 D^T
        self._r = np.zeros(m)  # D tau
        self._slack = np.zeros(m)
        self._scratch = np.zeros(m)
        self.active: list[int] = []
        self._signs: list[float] = []  # +1: the lower bound is active, -1: the upper bound
        self._multipliers: list[float] = []
        self.iterations = 0

    def solve(
        self,
        factor: np.ndarray,
        tau: np.ndarray,
        D: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> ActiveSetStatus:
        """Move ``tau`` (in place) from the unconstrained minimiser to the constrained one.

        Args:
            factor: (n, n) upper Cholesky factor R of H (H = R^T R), as LAPACK's ``dposv``
                returns it.
            tau: (n,) on entry :math:`-H^{-1} g`, on exit the optimum.
            D: (m, n) constraint rows.
            lower: (m,) lower bounds (-inf or below -1e19 for none).
            upper: (m,) upper bounds.

        Returns:
            The status; ``tau`` is the optimum only for ``SOLVED``.
        """
        cfg = self.config
        V, Q, r, slack, scratch = self._V, self._Q, self._r, self._slack, self._scratch
        V[:], info = lapack.dpotrs(factor, D.T)
        if info != 0:
            return ActiveSetStatus.MAX_ITER
        np.matmul(D, V, out=Q)
        active, signs, multipliers = self.active, self._signs, self._multipliers
        active.clear()
        signs.clear()
        multipliers.clear()
        self.iterations = 0
        while True:
            np.matmul(D, tau, out=r)
            np.subtract(r, lower, out=slack)
            np.subtract(upper, r, out=scratch)
            lower_side = slack <= scratch
            np.minimum(slack, scratch, out=slack)
            slack[active] = math.inf
            p = int(np.argmin(slack))
            violation = float(slack[p])
            bound = float(lower[p] if lower_side[p] else upper[p])
            if violation >= -cfg.tolerance * (1.0 + abs(bound)) or abs(bound) >= _ABSENT:
                return ActiveSetStatus.SOLVED
            sign = 1.0 if lower_side[p] else -1.0
            multiplier_p = 0.0
            while True:  # steps toward satisfying row p
                self.iterations += 1
                if self.iterations > cfg.max_iter:
                    return ActiveSetStatus.MAX_ITER
                k = len(active)
                if k:
                    signs_a = np.array(signs)
                    q = Q[active, p] * (signs_a * sign)
                    S = Q[np.ix_(active, active)] * np.outer(signs_a, signs_a)
                    dual = np.linalg.solve(S, q)
                    curvature = float(Q[p, p] - q @ dual)
                    step_tau = sign * V[:, p] - V[:, active] @ (signs_a * dual)
                else:
                    dual = np.zeros(0)
                    curvature = float(Q[p, p])
                    step_tau = sign * V[:, p]
                full = -violation / curvature if curvature > 1e-12 * Q[p, p] else math.inf
                partial, leaving = math.inf, -1
                for j in range(k):
                    if dual[j] > 0.0 and multipliers[j] / dual[j] < partial:
                        partial, leaving = multipliers[j] / dual[j], j
                if full == math.inf and partial == math.inf:
                    return ActiveSetStatus.PRIMAL_INFEASIBLE
                step = min(full, partial)
                if full < math.inf:
                    tau += step * step_tau
                    violation += step * curvature
                for j in range(k):
                    multipliers[j] -= step * dual[j]
                multiplier_p += step
                if full <= partial:
                    active.append(p)
                    signs.append(sign)
                    multipliers.append(multiplier_p)
                    break
                del active[leaving], signs[leaving], multipliers[leaving]
