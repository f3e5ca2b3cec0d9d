r"""The paper's MIQP (its eq. "MIQP", section "Intermediate Motions"): which limb moves when.

Steps :math:`k = 1..\ell`. For limb :math:`i` (wheel, FL, FR, RL, RR) a binary
:math:`s_{ik}` says it is at its target after step :math:`k` (:math:`s_{i1} = 0`,
:math:`s_{ik} \ge s_{i,k-1}`), and the paper's integer is

.. math::

    c_{ik} = w_i (s_{ik} - s_{i,k-1}) \in \{0, w_i\}, \quad w = (2, 1, 1, 2, 2),
    \qquad \sum_i c_{i1} = \sum_i c_{i\ell} = 0, \quad \sum_i c_{ik} = 2 \ (1 < k < \ell),

so each middle step moves the wheel, one rear leg, or both front legs together. Each limb
carries its joints :math:`q_{ik} \in [\underline q_i, \overline q_i]` (the model's
limits) with the paper's :math:`c_i S_i (q_t - q^{(k)}) = 0` and "a limb not selected
stays", as big-M with :math:`\sigma_{ik} = s_{ik} - s_{i,k-1}`:

.. math::

    |q_{ik} - q_{t,i}| \le M_q (1 - \sigma_{ik}), \qquad
    |q_{ik} - q_{i,k-1}| \le M_q \sigma_{ik}, \qquad M_q = \overline q_i - \underline q_i,

:math:`M_q` being the largest difference two joint values within the limits can have.
Its contact point is at its start place :math:`a_i` or its target place :math:`g_i`
(manway frame, x-y): :math:`p_{ik} = a_i + s_{ik} (g_i - a_i)`.

Each step has a base pose :math:`b_k = (x_k, y_k, \psi_k)`, :math:`b_1` the start. In
step :math:`k` the body first shifts from :math:`b_{k-1}` to :math:`b_k` on every limb
down, then the selected limbs swing. A limb is in contact during step :math:`k` at its
start place if :math:`s_{ik} = 0` and that place is on a plate, at its target place if
:math:`s_{i,k-1} = 1` and that place is on a plate.

**Centre of mass with margin** :math:`m` (linearised): the CoM is
:math:`r_k = (x_k, y_k) + R_t (c_0 + \sum_i s_{ik}\,\Delta c_i) + (\psi_k - \psi_t)\,
R_t' c_0`, the base-frame CoM :math:`c_0` at the start joints shifted by
:math:`\Delta c_i` per limb at its target joints (pinocchio's CoM), and the rotation
linearised about the target heading :math:`\psi_t` (|error| :math:`\le \delta^2 |c_0|/2`
for :math:`|\psi_k - \psi_t| \le \delta`). The disk of radius :math:`m` about
:math:`r_k` is inside the support polygon if the eight vertices
:math:`r_k + (m / \cos(\pi/8))\, u_v` of the octagon circumscribing it are convex
combinations of the contact points:

.. math::

    r_k + \tfrac{m}{\cos(\pi/8)} u_v = \sum_i \lambda^{a}_{vik} a_i + \lambda^{g}_{vik} g_i,
    \quad \sum_i \lambda^a_{vik} + \lambda^g_{vik} = 1, \quad
    0 \le \lambda^a_{vik} \le 1 - s_{ik}, \quad 0 \le \lambda^g_{vik} \le s_{i,k-1},

for both CoMs of the step (with the moving limbs at their start, :math:`s_{i,k-1}`, and
at their target, :math:`s_{ik}`), and :math:`\lambda = 0` on places off a plate. Here
the big-M of the logic is 1, the bound of a convex weight. As the support during the
shift contains both steps' supports and the polygon is convex, the CoM stays inside
during the shift too.

**Reach**: a limb's contact point, in the base frame about its anchor, stays in a box
whenever it is on the ground at that place (the rotation linearised as above):

.. math::

    \ell_i - M_r (1 - z) \le R(\psi_k)^\top (p - (x_k, y_k)) - h_i \le u_i + M_r (1 - z),

with :math:`z = 1 - s_{i,k-1}` for :math:`p = a_i` (it is there at least until it
lifts in step :math:`k`) and :math:`z = s_{ik}` for :math:`p = g_i`; :math:`M_r` bounds
the left side's magnitude over the base's box (:attr:`SequenceConfig.base_slack` about
the start and target) and is stated in :meth:`ContactSequencePlan.big_m`.

**Objective**: the paper's :math:`(q_t - q^{(\ell)})^\top Q (q_t - q^{(\ell)})`. Its base
part is zero: the last base pose is constrained to the target, the neighbouring entry's
first knot, which the entry must meet within 1 mm anyway. Its joint part is exactly
linear in the binaries, as :math:`q_{i\ell}` can only be :math:`q_{0,i}` or
:math:`q_{t,i}`: :math:`\sum_i Q \|q_{t,i} - q_{0,i}\|^2 (1 - s_{i\ell})`. Added to it,
:math:`\varepsilon \sum_k \|b_k - b_{k-1}\|_1` (:attr:`SequenceConfig.shift_weight`,
:attr:`SequenceConfig.yaw_shift_weight`) so that the body does not wander where the
paper leaves it free. So the MIQP as solved has a linear objective (a MILP, still solved
by SCIP): given to SCIP through cvxpy as squares, the same terms become second-order
cones that took SCIP 2-10 s instead of 0.1 s (docs/trajopt-tuning.md).

**Horizon**: from the fewest steps that could move every limb whose place changes,
:math:`\ell = 2 + \lceil U / 2 \rceil` (:math:`U = \sum w_i` over those limbs), up to
:attr:`SequenceConfig.max_horizon`; the first horizon whose optimum has every such limb
at its target wins. None: :class:`~trajopt.exceptions.SequenceError` naming the horizons.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from trajopt.exceptions import SequenceError
from trajopt.intermediate.sequence_problem import LIMB_WEIGHTS, LIMBS, SequenceProblem

_OCTAGON = np.array(
    [(math.cos(a), math.sin(a)) for a in np.arange(8) * math.pi / 4.0]
)  # unit directions u_v


@dataclass(frozen=True, slots=True)
class SequenceConfig:
    """Parameters of the contact-sequence MIQP.

    Attributes:
        support_margin: [m] m, the CoM's distance inside the support polygon.
        yaw_bound: [rad] delta, |psi_k - psi_t| allowed (the linearisation's range).
        base_slack: [m] the base stays in the box of its start and target, grown by this.
        max_horizon: [-] the largest horizon tried (2 + 8 / 2 = 6 moves every limb once).
        joint_weight: [1/rad^2] Q of the joints in the paper's terminal term.
        shift_weight: [1/m] epsilon on the body's travel between steps (L1, x and y).
        yaw_shift_weight: [1/rad] the same on its turning.
        time_limit: [s] SCIP's time limit per horizon.
        scip_settings: SCIP parameters. No cut-separation rounds at the root: on these
            problems (1 to 25 nodes) SCIP spent 0.6-1.2 s of its 0.6-1.2 s there, against
            0.1-0.2 s without (docs/intermediate-motions.md).
    """

    support_margin: float = 0.035
    yaw_bound: float = 0.15
    base_slack: float = 0.10
    max_horizon: int = 6
    joint_weight: float = 10.0
    shift_weight: float = 1.0
    yaw_shift_weight: float = 0.3
    time_limit: float = 20.0
    scip_settings: tuple[tuple[str, int | float], ...] = (("separating/maxroundsroot", 0),)


@dataclass(frozen=True, slots=True)
class ContactSequence:
    """The optimal contact sequence.

    Attributes:
        problem: what was solved.
        c: (horizon, 5) the paper's integers c_i^(k), columns in :data:`LIMBS` order.
        at_target: (horizon, 5) bool, limb i at its target after step k.
        base: [m, m, rad] (horizon, 3) base x, y, yaw per step (manway frame).
        margin: [m] (horizon,) the CoM's distance inside its support at each step, from
            the same linearised CoM (inf where a step has no support constraint).
        objective: the optimum's objective value.
        solve_time: [s] SCIP's time on the winning horizon.
        total_time: [s] wall time of all horizons tried, problem building included.
        nodes: [-] SCIP's branch-and-bound nodes on the winning horizon.
        horizons_tried: the horizons tried, in order.
        big_m: name -> value of each big-M constant used.
    """

    problem: SequenceProblem
    c: np.ndarray
    at_target: np.ndarray
    base: np.ndarray
    margin: np.ndarray
    objective: float
    solve_time: float
    total_time: float
    nodes: int
    horizons_tried: tuple[int, ...]
    big_m: dict[str, float] = field(default_factory=dict)

    @property
    def horizon(self) -> int:
        """[-] the number of steps ell."""
        return int(self.c.shape[0])

    def moves(self) -> list[tuple[str, ...]]:
        """The limbs moved at each middle step, e.g. ``[("wheel",), ("FL", "FR"), ...]``."""
        return [
            tuple(LIMBS[i] for i in range(len(LIMBS)) if self.c[k, i] > 0)
            for k in range(1, self.horizon - 1)
        ]


@dataclass
class ContactSequencePlan:
    """The MIQP of one horizon, built (cvxpy) and ready to solve.

    Attributes:
        horizon: [-] ell.
        cvx: the cvxpy problem.
        s: (5, ell) boolean variable, limb at target after step k.
        base: (3, ell) variable, base x, y, yaw per step.
        com: the (2, ell) CoM expressions (moving limbs at their targets).
        joint_limits: (lower, upper) arrays per limb used for M_q.
        big_m: name -> value of each big-M used.
    """

    horizon: int
    cvx: cp.Problem
    s: cp.Variable
    base: cp.Variable
    com: list[cp.Expression]
    big_m: dict[str, float]


def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def _rotation_derivative(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[-s, -c], [c, -s]])


def build_sequence_plan(
    problem: SequenceProblem,
    joints_start: list[np.ndarray],
    joints_target: list[np.ndarray],
    joint_limits: list[tuple[np.ndarray, np.ndarray]],
    horizon: int,
    config: SequenceConfig = SequenceConfig(),
) -> ContactSequencePlan:
    """Build the MIQP for ``horizon`` steps (see the module docstring).

    Args:
        problem: the places, anchors, reach boxes and CoM data.
        joints_start: per limb, its joint values at the start [rad or m].
        joints_target: per limb, its joint values at the target.
        joint_limits: per limb, (lower, upper) joint limits from the robot model.
        horizon: ell >= 2.
        config: the parameters.
    """
    n, L = len(LIMBS), horizon
    w = np.array(LIMB_WEIGHTS, dtype=float)
    a, g = problem.limb_start, problem.limb_target
    yaw_t = float(problem.base_target[2])
    R_t, dR_t = _rotation(yaw_t), _rotation_derivative(yaw_t)

    s = cp.Variable((n, L), boolean=True)
    base = cp.Variable((3, L))
    q = [cp.Variable((len(joints_start[i]), L)) for i in range(n)]
    cons: list[cp.Constraint] = [s[:, 0] == 0, base[:, 0] == problem.base_start]
    if L >= 2:
        cons.append(s[:, 1:] >= s[:, :-1])
    c = cp.multiply(w[:, None], s[:, 1:] - s[:, :-1]) if L >= 2 else None
    if c is not None:
        cons.append(cp.sum(c[:, -1]) == 0)
        if L > 2:
            cons.append(cp.sum(c[:, :-1], axis=0) == 2)

    # the base's box (also what the reach big-M is derived from)
    corners = np.vstack([problem.base_start[:2], problem.base_target[:2]])
    base_lo = corners.min(axis=0) - config.base_slack
    base_hi = corners.max(axis=0) + config.base_slack
    cons += [base[:2, :] >= base_lo[:, None], base[:2, :] <= base_hi[:, None]]
    cons.append(cp.abs(base[2, :] - yaw_t) <= config.yaw_bound)

    big_m: dict[str, float] = {"convex weight": 1.0}
    for i in range(n):
        lower, upper = joint_limits[i]
        m_q = upper - lower  # the largest |q - q'| within the limits
        big_m[f"M_q {LIMBS[i]}"] = float(np.max(m_q))
        cons += [q[i] >= lower[:, None], q[i] <= upper[:, None], q[i][:, 0] == joints_start[i]]
        for k in range(1, L):
            sigma = s[i, k] - s[i, k - 1]
            cons += [
                cp.abs(q[i][:, k] - joints_target[i]) <= cp.multiply(m_q, 1 - sigma),
                cp.abs(q[i][:, k] - q[i][:, k - 1]) <= cp.multiply(m_q, sigma),
            ]

    # reach: R(psi)^T (p - b) - h in [lo, hi] while the limb is on the ground at p
    m_scale = config.support_margin / math.cos(math.pi / 8.0)
    for i in range(n):
        for place, on_plate in (
            (a[i], problem.start_on_plate[i]),
            (g[i], problem.target_on_plate[i]),
        ):
            if not on_plate:
                continue
            # |R^T (p - b) - h| <= |p - b| + |h| over the base box, plus the box's own bound
            far = max(
                np.linalg.norm(place - np.array([x, y]))
                for x in (base_lo[0], base_hi[0])
                for y in (base_lo[1], base_hi[1])
            )
            m_r = (
                far
                + np.linalg.norm(problem.anchor_in_base[i])
                + float(np.max(np.abs(np.hstack([problem.reach_low[i], problem.reach_high[i]]))))
            )
            big_m[f"M_r {LIMBS[i]}"] = max(big_m.get(f"M_r {LIMBS[i]}", 0.0), float(m_r))
    for k in range(L):
        for i in range(n):
            for side, place, on_plate in (
                ("start", a[i], problem.start_on_plate[i]),
                ("target", g[i], problem.target_on_plate[i]),
            ):
                if not on_plate:
                    continue
                # on the ground at its start until it lifts in step k; at its target
                # from step k on
                z = (1 - s[i, max(k - 1, 0)]) if side == "start" else s[i, k]
                rel = place - problem.base_target[:2]
                offset = (
                    R_t.T @ (place[:, None] - base[:2, k : k + 1])[:, 0]
                    + (base[2, k] - yaw_t) * (dR_t.T @ rel)
                    - problem.anchor_in_base[i]
                )
                m_r = big_m[f"M_r {LIMBS[i]}"]
                cons += [
                    offset >= problem.reach_low[i] - m_r * (1 - z),
                    offset <= problem.reach_high[i] + m_r * (1 - z),
                ]

    # centre of mass in the support polygon, margin by the circumscribed octagon
    com_exprs: list[cp.Expression] = []
    for k in range(L):
        prev = s[:, k - 1] if k >= 1 else s[:, 0]
        for moved, s_com in ((False, prev), (True, s[:, k])):
            offset = problem.com_in_base_start + problem.com_shift_in_base.T @ s_com
            com = (
                base[:2, k]
                + R_t @ offset
                + (base[2, k] - yaw_t) * (dR_t @ problem.com_in_base_start)
            )
            if moved:
                com_exprs.append(com)
            lam_a = cp.Variable((8, n), nonneg=True)
            lam_g = cp.Variable((8, n), nonneg=True)
            for i in range(n):
                if problem.start_on_plate[i]:
                    cons.append(lam_a[:, i] <= 1 - s[i, k])
                else:
                    cons.append(lam_a[:, i] == 0)
                if problem.target_on_plate[i] and k >= 1:
                    cons.append(lam_g[:, i] <= s[i, k - 1])
                else:
                    cons.append(lam_g[:, i] == 0)
            cons.append(cp.sum(lam_a, axis=1) + cp.sum(lam_g, axis=1) == 1)
            for v in range(8):
                vertex = com + m_scale * _OCTAGON[v]
                cons.append(vertex == a.T @ lam_a[v, :] + g.T @ lam_g[v, :])

    # the paper's terminal term: q_{i,ell} is q_{0,i} or q_{t,i} (the big-M rows above), so
    # ||q_t - q^(ell)||_Q^2 = sum_i Q ||q_{t,i} - q_{0,i}||^2 (1 - s_{i,ell}) exactly; the base
    # part is zero, the last base being the target (the neighbouring entry's first knot)
    cons.append(base[:, L - 1] == problem.base_target)
    terminal = sum(
        config.joint_weight
        * float(np.sum((joints_target[i] - joints_start[i]) ** 2))
        * (1 - s[i, L - 1])
        for i in range(n)
    )
    objective = (
        terminal
        + config.shift_weight * cp.sum(cp.abs(base[:2, 1:] - base[:2, :-1]))
        + (config.yaw_shift_weight * cp.sum(cp.abs(base[2, 1:] - base[2, :-1])))
    )
    return ContactSequencePlan(
        L, cp.Problem(cp.Minimize(objective), cons), s, base, com_exprs, big_m
    )


def polygon_margin(point: np.ndarray, points: np.ndarray) -> float:
    """[m] signed distance of ``point`` inside the convex hull of ``points`` (2D); -inf
    for fewer than three points or collinear ones."""
    if len(points) < 3:
        return -math.inf
    try:
        hull = ConvexHull(points)
    except QhullError:
        return -math.inf
    # hull.equations: n . x + d <= 0 inside, n unit
    return float(-np.max(hull.equations[:, :2] @ point + hull.equations[:, 2]))


def solve_contact_sequence(
    problem: SequenceProblem,
    joints_start: list[np.ndarray],
    joints_target: list[np.ndarray],
    joint_limits: list[tuple[np.ndarray, np.ndarray]],
    config: SequenceConfig = SequenceConfig(),
) -> ContactSequence:
    """Solve the MIQP with SCIP, growing the horizon until every limb reaches its target.

    Raises:
        SequenceError: no horizon up to ``config.max_horizon`` moves every limb whose
            place changes with the CoM kept in its support and every foot in reach; the
            message names the entry, the horizons tried and the limbs left behind.
    """
    must_move = ~problem.already_there()
    for i in range(len(LIMBS)):
        must_move[i] |= not np.allclose(joints_start[i], joints_target[i], atol=1e-6)
    units = int(np.dot(np.array(LIMB_WEIGHTS), must_move))
    if must_move[1] != must_move[2]:
        units += 1  # the front legs move together: the other one is re-placed with it
    first = 2 + math.ceil(units / 2)
    tried: list[int] = []
    statuses: list[str] = []
    t0 = time.perf_counter()
    for horizon in range(first, config.max_horizon + 1):
        tried.append(horizon)
        plan = build_sequence_plan(
            problem, joints_start, joints_target, joint_limits, horizon, config
        )
        settings = {"limits/time": config.time_limit, **dict(config.scip_settings)}
        plan.cvx.solve(solver=cp.SCIP, scip_params=settings)
        statuses.append(str(plan.cvx.status))
        if plan.cvx.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            continue
        s = np.round(plan.s.value).astype(bool)
        if not np.all(s[must_move, -1]):
            continue
        return _sequence(problem, plan, s, time.perf_counter() - t0, tuple(tried))
    left = [LIMBS[i] for i in range(len(LIMBS)) if must_move[i]]
    raise SequenceError(
        f"{problem.name}: no contact sequence moves {', '.join(left)} to their targets with "
        f"the CoM {config.support_margin * 100:.1f} cm inside the support and every foot in "
        f"reach: horizons {tried} tried (SCIP: {', '.join(statuses)}); the largest is "
        f"max_horizon = {config.max_horizon}",
        problem=problem,
    )


def _sequence(
    problem: SequenceProblem,
    plan: ContactSequencePlan,
    s: np.ndarray,
    total_time: float,
    tried: tuple[int, ...],
) -> ContactSequence:
    w = np.array(LIMB_WEIGHTS)
    at_target = s.T.copy()  # (ell, 5)
    c = np.zeros_like(at_target, dtype=int)
    c[1:] = w * (at_target[1:].astype(int) - at_target[:-1].astype(int))
    base = np.asarray(plan.base.value).T.copy()
    margins = np.full(plan.horizon, math.inf)
    for k in range(plan.horizon):
        down = []
        for i in range(len(LIMBS)):
            if problem.start_on_plate[i] and not at_target[k, i]:
                down.append(problem.limb_start[i])
            if problem.target_on_plate[i] and k >= 1 and at_target[k - 1, i]:
                down.append(problem.limb_target[i])
        com = np.asarray(plan.com[k].value)
        margins[k] = polygon_margin(com, np.array(down))
    stats = plan.cvx.solver_stats
    model = (stats.extra_stats or {}).get("model") if stats is not None else None
    nodes = int(model.getNNodes()) if model is not None else -1
    return ContactSequence(
        problem=problem,
        c=c,
        at_target=at_target,
        base=base,
        margin=margins,
        objective=float(plan.cvx.value),
        solve_time=float(stats.solve_time or 0.0) if stats is not None else math.nan,
        total_time=total_time,
        nodes=nodes,
        horizons_tried=tried,
        big_m=dict(plan.big_m),
    )
