"""The Lagrangian Hessian of a collocation NLP, its clearance rows assembled from blocks.

IPOPT needs ``triu(∇²_x L)`` with ``L = λ_f f + λ_g^T g``. CasADi generates it by
differentiating the whole expanded SX graph twice, and most of that graph is the
clearance rows of :func:`trajopt.collocation.build_transition_problem` (in the fine NLP
about seven times as many as all the other rows). Every collision check point calls the
same function, though: at a knot, ``c(Q_j)``, and inside an interval,
``c(interpolate(Q_j, Q_j+1, s))`` for a few fixed fractions ``s``. Its Hessian block

.. math::

    B_s(z, \\lambda) = \\nabla^2_z\\, \\lambda^T \\mathrm{vec}\\, c(q_s(z)), \\qquad
    z = (Q_j, Q_{j+1}),

is generated once per fraction, evaluated at every check point of that fraction by one
``map``, and scattered into the Hessian's nonzeros by a constant sparse matrix (the
multipliers of the rows a check leaves out are zero). The other rows and the cost keep
CasADi's SX Hessian. The result is the full SX Hessian up to rounding
(``tests/trajopt/test_hessian.py``), generated and evaluated in less time
(``docs/trajopt-tuning.md``).
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from trajopt.collocation import TransitionProblem, check_configuration, required_entries
from trajopt.exceptions import TrajoptError
from trajopt.knot_functions import KnotFunctions


def _indices(symbol: cs.MX, of: cs.MX, size: int) -> np.ndarray:
    """Positions in ``of`` (a vector symbol of length ``size``) of the entries of
    ``symbol``, a selection of it (same shape as ``symbol``)."""
    picked = cs.Function("indices", [of], [symbol])(np.arange(size, dtype=float))
    return np.asarray(picked, dtype=float).round().astype(int).reshape(symbol.shape, order="F")


def _check_blocks(knots: KnotFunctions, problem: TransitionProblem) -> dict[int, cs.Function]:
    """Per check index k (0: the knot, k >= 1: fraction k / (checks + 1) inside the
    interval), ``(z, geometry, lam) -> B_k`` (full symmetric block)."""
    cfg = problem.config
    collision = knots.collisions[cfg.cover]
    n_entries = collision.size1_out(0) * collision.size2_out(0)
    q0, q1 = cs.SX.sym("q0", knots.nq), cs.SX.sym("q1", knots.nq)
    geometry, lam = cs.SX.sym("geometry", 4), cs.SX.sym("lam", n_entries)
    blocks = {}
    for k in range(cfg.collision_checks + 1):
        z = q0 if k == 0 else cs.vertcat(q0, q1)
        q = check_configuration(cs.horzcat(q0, q1), 0, k, cfg.collision_checks)
        clearance = cs.vec(collision(q, geometry, cfg.collision_margin, problem.far_wall))
        block = cs.hessian(cs.dot(lam, clearance), z)[0]
        blocks[k] = cs.Function(f"clearance_hessian_{k}", [z, geometry, lam], [block])
    return blocks


def lagrangian_hessian(problem: TransitionProblem, knots: KnotFunctions) -> cs.Function:
    """``(x, p, lam_f, lam_g) -> triu(∇²_x L)`` of ``problem``'s NLP, for ``nlpsol``'s
    ``hess_lag`` option (see the module docstring)."""
    opti = problem.opti
    nx, ng, n_par = opti.nx, opti.ng, opti.np
    first, last = problem.clearance_rows
    checks = required_entries(problem.phases, problem.config, problem.static)
    if last - first != sum(len(e) for e in checks.values()):
        raise TrajoptError(f"clearance rows {first}..{last} do not match the required entries")
    # every other row and the cost: CasADi's SX Hessian
    nlp = cs.Function("nlp", [opti.x, opti.p], [opti.f, opti.g]).expand()
    xs, ps = cs.SX.sym("x", nx), cs.SX.sym("p", n_par)
    f, g = nlp(xs, ps)
    lam_f_s, lam_g_s = cs.SX.sym("lam_f"), cs.SX.sym("lam_g", ng)
    others = list(range(first)) + list(range(last, ng))
    lagrangian = lam_f_s * f + cs.dot(lam_g_s[others], g[others])
    rest = cs.Function(
        "rest_hessian", [xs, ps, lam_f_s, lam_g_s], [cs.triu(cs.hessian(lagrangian, xs)[0])]
    )
    # the clearance rows: one block per check point
    q_index = _indices(problem.q, opti.x, nx)  # (nq, n_knots)
    geometry_index = _indices(problem.geometry, opti.p, n_par).ravel().tolist()
    x, p = cs.MX.sym("x", nx), cs.MX.sym("p", n_par)
    lam_f, lam_g = cs.MX.sym("lam_f"), cs.MX.sym("lam_g", ng)
    blocks = _check_blocks(knots, problem)
    n_entries = blocks[0].size1_in(2)
    rows, cols, weights, values = [], [], [], []
    row, offset = first, 0
    by_fraction: dict[int, list[tuple[int, list[int], int]]] = {k: [] for k in blocks}
    for (j, k), entries in checks.items():
        by_fraction[k].append((j, entries, row))
        row += len(entries)
    for k, points in by_fraction.items():
        if not points:
            continue
        n = len(points)
        knots_of = [q_index[:, j : j + (2 if k else 1)].ravel(order="F") for j, _, _ in points]
        z_index = np.stack(knots_of, axis=1)  # (nz, n): Q_j (and Q_j+1) of each point
        lam_rows = [i * n_entries + e for i, (_, entries, _) in enumerate(points) for e in entries]
        lam_cols = [r0 + m for _, entries, r0 in points for m in range(len(entries))]
        select = cs.DM(cs.Sparsity.triplet(n_entries * n, ng, lam_rows, lam_cols), 1.0)
        lam = cs.reshape(cs.mtimes(select, lam_g), n_entries, n)
        z = cs.reshape(x[z_index.ravel(order="F").tolist()], *z_index.shape)
        out = blocks[k].map(n)(z, cs.repmat(p[geometry_index], 1, n), lam)
        values.append(out.nz[:])
        r, c = (np.asarray(a) for a in blocks[k].sparsity_out(0).get_triplet())
        nnz = len(r)
        for i in range(n):  # symmetric block: each off-diagonal pair lands twice in triu
            gr, gc = z_index[r, i], z_index[c, i]
            rows.append(np.minimum(gr, gc))
            cols.append(np.maximum(gr, gc))
            weights.append(np.where(r == c, 1.0, 0.5))
        offset += n * nnz
    rows_a, cols_a = np.concatenate(rows), np.concatenate(cols)
    pattern = cs.Sparsity.triplet(nx, nx, rows_a.tolist(), cols_a.tolist())
    slot = {rc: i for i, rc in enumerate(zip(*pattern.get_triplet(), strict=True))}
    target = [slot[rc] for rc in zip(rows_a.tolist(), cols_a.tolist(), strict=True)]
    scatter = cs.DM(
        cs.Sparsity.triplet(pattern.nnz(), offset, target, list(range(offset))),
        np.concatenate(weights),
    )
    clearance = cs.MX(pattern, cs.mtimes(scatter, cs.vertcat(*values)))
    hessian = rest(x, p, lam_f, lam_g) + clearance
    return cs.Function(
        "lagrangian_hessian",
        [x, p, lam_f, lam_g],
        [hessian],
        ["x", "p", "lam_f", "lam_g"],
        ["hess_gamma_x_x"],
    )
