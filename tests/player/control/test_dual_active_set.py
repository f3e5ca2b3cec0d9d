"""The dual active set against proxsuite on random QPs with many active bounds."""

import numpy as np
import proxsuite
from scipy.linalg import lapack

from player.control.dual_active_set import ActiveSetStatus, DualActiveSet


def random_qp(rng, n=8, m=6):
    root = rng.normal(size=(n, n))
    H = root @ root.T + 0.1 * np.eye(n)
    g = rng.normal(scale=5.0, size=n)
    D = np.vstack([np.eye(n), rng.normal(size=(m, n))])
    lower = np.concatenate([-np.ones(n), rng.uniform(-2.0, -0.5, m)])
    upper = np.concatenate([np.ones(n), rng.uniform(0.5, 2.0, m)])
    return H, g, D, lower, upper


def test_matches_proxsuite_with_active_bounds():
    rng = np.random.default_rng(0)
    solver = DualActiveSet(14, 8)
    for _ in range(50):
        H, g, D, lower, upper = random_qp(rng)
        factor, tau, info = lapack.dposv(H, -g)
        assert info == 0
        assert solver.solve(factor, tau, D, lower, upper) is ActiveSetStatus.SOLVED
        qp = proxsuite.proxqp.dense.QP(8, 0, 14)
        qp.settings.eps_abs, qp.settings.eps_rel = 1e-11, 0.0
        qp.init(H, g, None, None, D, lower, upper)
        qp.solve()
        np.testing.assert_allclose(tau, qp.results.x, atol=1e-7)
        assert solver.active, "the random problems should have active bounds"


def test_reports_infeasible_bounds():
    rng = np.random.default_rng(1)
    H, g, D, lower, upper = random_qp(rng)
    D[-1] = D[0]
    lower[-1], upper[-1] = 3.0, 4.0  # row 0 is within [-1, 1]
    factor, tau, _ = lapack.dposv(H, -g)
    status = DualActiveSet(14, 8).solve(factor, tau, D, lower, upper)
    assert status is ActiveSetStatus.PRIMAL_INFEASIBLE
