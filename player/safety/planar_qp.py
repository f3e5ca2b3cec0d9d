r"""Exact closed-form solver of the filter's 2-variable QP, with hierarchical relaxation.

The problem, for :math:`\nu \in \mathbb{R}^2` and up to two half-planes
:math:`g_i^\top \nu \ge b_i` (:math:`g_i = \nabla h_i`, :math:`b_i = -\alpha_i h_i`):

.. math::

    \min_\nu \|\nu - k\|^2 \quad \text{s.t.} \quad
    g_1^\top \nu \ge b_1,\; g_2^\top \nu \ge b_2,\; \nu_{\min} \le \nu \le \nu_{\max}.

Relaxation (Lee, Kim and Ames 2023, hierarchical relaxation): constraint 1 has priority
over constraint 2. Stage 1 keeps :math:`b_1` if the box admits it, otherwise lowers it to
:math:`m_1 = \max_{\nu \in \text{box}} g_1^\top \nu` (the least violation of :math:`h_1`).
Stage 2 does the same for :math:`b_2` over the box intersected with the (possibly
relaxed) half-plane 1: :math:`m_2 = \max g_2^\top \nu` over that polygon, found at its
vertices. Stage 3 solves the QP above with the relaxed offsets. Inside the safe set
(:math:`h_i \ge 0`, :math:`b_i \le 0`) :math:`\nu = 0` is feasible whenever the box holds
0, so relaxation only happens from unsafe states.

Inside the safe set with one half-plane cutting off the clipped reference (most binding
ticks), the optimum over the box and that half-plane, on its line, is returned at once when
it meets the other half-plane: a subset's optimum feasible for the whole problem is its
optimum. Otherwise stage 3 enumerates active sets exactly: the optimum is, for the active subset
:math:`S \subseteq \{1, 2\}` of half-planes, the minimiser of the distance with the lines
of :math:`S` as equalities and the box: :math:`S = \emptyset` is a clip of :math:`k`, one
line is a 1-D clip along it, two lines their intersection. Each candidate is optimal for
its restricted problem, so the nearest feasible candidate is the global optimum.

All arithmetic is on Python floats: nothing is allocated but the returned tuple.
"""

from __future__ import annotations

_TINY_GRADIENT = 1e-18  # [(unit of g)^2] below this a half-plane is treated as 0 >= b
_FEASIBILITY_TOLERANCE = 1e-10  # [unit of g nu] slack accepted when checking a candidate

PlanarSolution = tuple[float, float, bool, bool, bool, bool]
"""(nu_x, nu_y, relaxed_1, relaxed_2, active_1, active_2)."""


def _chord(
    px: float,
    py: float,
    gx: float,
    gy: float,
    lo_x: float,
    hi_x: float,
    lo_y: float,
    hi_y: float,
) -> tuple[bool, float, float]:
    """Interval [t_lo, t_hi] of p + t (-gy, gx) inside the box; (nonempty, t_lo, t_hi)."""
    tol = _FEASIBILITY_TOLERANCE
    dx, dy = -gy, gx
    t_lo, t_hi = -1e300, 1e300
    if dx != 0.0:
        t1, t2 = (lo_x - px) / dx, (hi_x - px) / dx
        if t1 > t2:
            t1, t2 = t2, t1
        t_lo, t_hi = max(t_lo, t1), min(t_hi, t2)
    elif px < lo_x - tol or px > hi_x + tol:
        return False, 0.0, 0.0
    if dy != 0.0:
        t1, t2 = (lo_y - py) / dy, (hi_y - py) / dy
        if t1 > t2:
            t1, t2 = t2, t1
        t_lo, t_hi = max(t_lo, t1), min(t_hi, t2)
    elif py < lo_y - tol or py > hi_y + tol:
        return False, 0.0, 0.0
    if t_lo > t_hi:
        if t_lo > t_hi + tol:
            return False, 0.0, 0.0
        t_lo = t_hi = 0.5 * (t_lo + t_hi)
    return True, t_lo, t_hi


def _line_candidate(
    kx: float,
    ky: float,
    gx: float,
    gy: float,
    b: float,
    g2: float,
    lo_x: float,
    hi_x: float,
    lo_y: float,
    hi_y: float,
) -> tuple[bool, float, float]:
    """Nearest point to k on the line g.nu = b inside the box; (found, x, y).

    The same interval logic as :func:`_chord`, inlined: this runs on every binding tick.
    """
    tol = _FEASIBILITY_TOLERANCE
    shift = (b - gx * kx - gy * ky) / g2
    px, py = kx + shift * gx, ky + shift * gy  # projection of k on the line: t = 0
    t_lo, t_hi = -1e300, 1e300
    if gy != 0.0:  # x = px - t gy
        t1, t2 = (px - lo_x) / gy, (px - hi_x) / gy
        t_lo, t_hi = (t1, t2) if t1 < t2 else (t2, t1)
    elif px < lo_x - tol or px > hi_x + tol:
        return False, 0.0, 0.0
    if gx != 0.0:  # y = py + t gx
        t1, t2 = (lo_y - py) / gx, (hi_y - py) / gx
        if t1 > t2:
            t1, t2 = t2, t1
        if t1 > t_lo:
            t_lo = t1
        if t2 < t_hi:
            t_hi = t2
    elif py < lo_y - tol or py > hi_y + tol:
        return False, 0.0, 0.0
    if t_lo > t_hi + tol:
        return False, 0.0, 0.0
    t = 0.0 if t_lo <= 0.0 <= t_hi else (t_lo if t_lo > 0.0 else t_hi)
    return True, px - t * gy, py + t * gx


def _box_max(gx: float, gy: float, lo_x: float, hi_x: float, lo_y: float, hi_y: float):
    """(max of g.nu over the box, argmax x, argmax y)."""
    x = hi_x if gx > 0.0 else lo_x
    y = hi_y if gy > 0.0 else lo_y
    return gx * x + gy * y, x, y


def solve_planar_cbf_qp(
    kx: float,
    ky: float,
    g1x: float,
    g1y: float,
    b1: float,
    use_1: bool,
    g2x: float,
    g2y: float,
    b2: float,
    use_2: bool,
    lo_x: float,
    hi_x: float,
    lo_y: float,
    hi_y: float,
) -> PlanarSolution:
    """Solve the relaxed QP of the module docstring exactly.

    Args:
        kx, ky: the reference k (e.g. [m/s]).
        g1x, g1y, b1: half-plane 1, ``g1 . nu >= b1`` (higher priority).
        use_1: whether half-plane 1 is enforced.
        g2x, g2y, b2, use_2: half-plane 2 (lower priority).
        lo_x, hi_x, lo_y, hi_y: the box; lo <= hi on each axis.

    Returns:
        (nu_x, nu_y, relaxed_1, relaxed_2, active_1, active_2): the optimum, whether each
        offset had to be lowered, and whether each half-plane is binding at the optimum.
    """
    tol = _FEASIBILITY_TOLERANCE
    n1 = g1x * g1x + g1y * g1y
    n2 = g2x * g2x + g2y * g2y
    if (not use_1 or b1 <= 0.0) and (not use_2 or b2 <= 0.0):
        # Fast path, the common binding case: inside the safe set (nothing to relax) with
        # one half-plane cutting off the clipped reference. Then the optimum over the box
        # and that half-plane lies on its line; if it meets the other half-plane too it
        # is the optimum of the whole problem (a subset's optimum, feasible for it).
        cx, cy = min(max(kx, lo_x), hi_x), min(max(ky, lo_y), hi_y)
        ok_1 = not use_1 or g1x * cx + g1y * cy >= b1 - tol
        ok_2 = not use_2 or g2x * cx + g2y * cy >= b2 - tol
        found = False
        if ok_2 and not ok_1 and n1 > _TINY_GRADIENT:
            found, cx, cy = _line_candidate(kx, ky, g1x, g1y, b1, n1, lo_x, hi_x, lo_y, hi_y)
            found = found and (not use_2 or g2x * cx + g2y * cy >= b2 - tol)
        elif ok_1 and not ok_2 and n2 > _TINY_GRADIENT:
            found, cx, cy = _line_candidate(kx, ky, g2x, g2y, b2, n2, lo_x, hi_x, lo_y, hi_y)
            found = found and (not use_1 or g1x * cx + g1y * cy >= b1 - tol)
        if found:
            cx = min(max(cx, lo_x), hi_x)
            cy = min(max(cy, lo_y), hi_y)
            return (
                cx,
                cy,
                False,
                False,
                use_1 and abs(g1x * cx + g1y * cy - b1) <= 1e-9 * (1.0 + abs(b1)),
                use_2 and abs(g2x * cx + g2y * cy - b2) <= 1e-9 * (1.0 + abs(b2)),
            )
    relaxed_1 = relaxed_2 = False
    # ---------------------------------------------------------------- stage 1: h1 alone
    if use_1 and n1 <= _TINY_GRADIENT:
        relaxed_1 = b1 > tol
        use_1 = False  # 0 >= b1: either always true or relaxed to the vacuous 0 >= 0
    fallback_x, fallback_y = min(max(kx, lo_x), hi_x), min(max(ky, lo_y), hi_y)
    if (not use_1 or b1 <= 0.0) and (not use_2 or b2 <= 0.0):
        # inside the safe set: nu = 0 (in the box) meets both, nothing to relax
        fallback_x = fallback_y = 0.0
        use_1_relax = use_2_relax = False
    else:
        use_1_relax, use_2_relax = use_1, use_2
    if use_1_relax:
        m1, fallback_x, fallback_y = _box_max(g1x, g1y, lo_x, hi_x, lo_y, hi_y)
        if m1 < b1 - tol:
            relaxed_1, b1 = True, m1
    # ---------------------------------------------------------------- stage 2: h2 given h1
    if use_2 and n2 <= _TINY_GRADIENT:
        relaxed_2 = b2 > tol
        use_2 = False
    if use_2 and use_2_relax:
        if use_1:
            m2 = -1e300
            for cx, cy in ((lo_x, lo_y), (hi_x, lo_y), (hi_x, hi_y), (lo_x, hi_y)):
                if g1x * cx + g1y * cy >= b1 - tol:
                    value = g2x * cx + g2y * cy
                    if value > m2:
                        m2, fallback_x, fallback_y = value, cx, cy
            # the other vertices lie on line 1: the ends of its chord through the box
            px, py = b1 * g1x / n1, b1 * g1y / n1
            found, t_lo, t_hi = _chord(px, py, g1x, g1y, lo_x, hi_x, lo_y, hi_y)
            if found:
                for t in (t_lo, t_hi):
                    cx, cy = px - t * g1y, py + t * g1x
                    value = g2x * cx + g2y * cy
                    if value > m2:
                        m2, fallback_x, fallback_y = value, cx, cy
        else:
            m2, fallback_x, fallback_y = _box_max(g2x, g2y, lo_x, hi_x, lo_y, hi_y)
        if m2 < b2 - tol:
            relaxed_2, b2 = True, m2
    # ---------------------------------------------------------------- stage 3: projection
    best_x, best_y, best_d = fallback_x, fallback_y, 1e300
    cx, cy = min(max(kx, lo_x), hi_x), min(max(ky, lo_y), hi_y)
    if (not use_1 or g1x * cx + g1y * cy >= b1 - tol) and (
        not use_2 or g2x * cx + g2y * cy >= b2 - tol
    ):
        best_x, best_y, best_d = cx, cy, 0.0
    else:
        if use_1:
            found, cx, cy = _line_candidate(kx, ky, g1x, g1y, b1, n1, lo_x, hi_x, lo_y, hi_y)
            if found and (not use_2 or g2x * cx + g2y * cy >= b2 - tol):
                d = (cx - kx) ** 2 + (cy - ky) ** 2
                if d < best_d:
                    best_x, best_y, best_d = cx, cy, d
        if use_2:
            found, cx, cy = _line_candidate(kx, ky, g2x, g2y, b2, n2, lo_x, hi_x, lo_y, hi_y)
            if found and (not use_1 or g1x * cx + g1y * cy >= b1 - tol):
                d = (cx - kx) ** 2 + (cy - ky) ** 2
                if d < best_d:
                    best_x, best_y, best_d = cx, cy, d
        if use_1 and use_2:
            det = g1x * g2y - g1y * g2x
            if det * det > 1e-12 * n1 * n2:
                cx, cy = (b1 * g2y - b2 * g1y) / det, (g1x * b2 - g2x * b1) / det
                if lo_x - tol <= cx <= hi_x + tol and lo_y - tol <= cy <= hi_y + tol:
                    d = (cx - kx) ** 2 + (cy - ky) ** 2
                    if d < best_d:
                        best_x, best_y, best_d = cx, cy, d
    best_x = min(max(best_x, lo_x), hi_x)  # remove rounding past the box (<= tolerance)
    best_y = min(max(best_y, lo_y), hi_y)
    active_1 = use_1 and abs(g1x * best_x + g1y * best_y - b1) <= 1e-9 * (1.0 + abs(b1))
    active_2 = use_2 and abs(g2x * best_x + g2y * best_y - b2) <= 1e-9 * (1.0 + abs(b2))
    return best_x, best_y, relaxed_1, relaxed_2, active_1, active_2
