"""Trapezoidal direct collocation of a multi-phase transition, as a ``casadi.Opti`` NLP.

Scheme: **trapezoidal collocation** on the configuration manifold with accelerations as
knot variables and the dynamics imposed by inverse dynamics at every knot:

.. math::

    q_{k+1} = q_k \\oplus \\tfrac{h_p}{2}(v_k + v_{k+1}), \\qquad
    v_{k+1} = v_k + \\tfrac{h_p}{2}(a_k + a_{k+1}), \\qquad
    \\mathrm{rnea}(q_k, v_k, a_k) = S^T \\tau_k + \\textstyle\\sum_c J_c(q_k)^T f_{c,k}.

Why trapezoidal: every constraint (contacts, friction, balance, collisions, limits) is
imposed where the dynamics are, at the knots, with no interior collocation points
(Hermite-Simpson would double the knots and leave the mid-points' contacts implicit);
torques and forces are piecewise linear, which is how the player interpolates them; it is
second-order accurate, and inverse dynamics avoid ``M(q)^-1`` so the NLP stays sparse.

Phases share their boundary knot's ``q, v`` and have their own ``a, tau, f`` there (the
acceleration may jump when a contact is made or broken). At each knot of phase p:

* contact c on its plate: feet at a fixed stance point (one per stance), the wheel's
  contact point at z = -s with zero tangential velocity (rolling, no slip); on the lower
  plate inside the landing region ``solid_from <= x <= solid_to`` of the scene (beyond
  it the lower tray may end); a contact made at the phase's start arrives with zero
  velocity, and one broken at its end leaves with zero velocity (it stands still until
  it lifts): the constraints are then the same played backwards, so *down* reversed is
  a feasible point of *up*;
* friction pyramid ``|f_x|, |f_y| <= mu/sqrt(2) f_z``, ``f_min m g <= f_z <= f_max``: every
  active contact carries a share of the weight, so that none is lost to a small
  tracking error (docs/trajopt-tuning.md);
* balance: the CoM's ground projection ``com_margin`` inside every edge of the support
  polygon of the phase's contacts (counter-clockwise, :data:`POLYGON_ORDER`);
* an approach phase (:class:`trajopt.schedule.Phase`, ``approach``): the contact it
  brings to its plate is ``approach_height`` above it at the phase's far knot (its first
  knot before a touch-down, its last after a lift-off); ``swing_lift`` then applies one
  knot farther out, beyond the approach phase;
* every collision sphere clear of the plates (:mod:`trajopt.scene`), except a contact's
  own sphere from the plate it touches while it touches or approaches it (at every knot
  of its approach phase, so inside that phase's intervals too), at the knots and at
  ``collision_checks`` evenly spaced points inside each interval as the player
  interpolates it (positions and joints linear, the quaternion normalised-linear, which
  is the player's slerp at the midpoint and close to it elsewhere): with the near and
  side plates extended down to the lower one and the far one walled up, this keeps the
  interpolated motion out of them;
* joint position, velocity and torque limits, the wheel joint passive (no torque).

Cost: ``sum_p h_p sum_k (w_tau |tau/tau_max|^2 + w_f |f/mg|^2 + w_a |a|^2)
+ w_s sum |Δtau/tau_max|^2 + w_T sum T_p + w_post |legs_end - stance|^2``; the phase
durations ``T_p = N_p h_p`` are free within their bounds. With ``static=True`` the same
builder makes the quasi-static keyframe problem (v = a = 0, no integration) that seeds it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as cs
import numpy as np

from models import RobotModel
from trajopt.collision_spheres import (
    COLLISION_SPHERES,
    COVERS,
    CollisionSphere,
    contact_balls,
    sphere_index,
)
from trajopt.collocation_config import CollocationConfig
from trajopt.exceptions import ScheduleError
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.scene import PLATE_SOLIDS, SOLID_OF_SURFACE, ManwayScene
from trajopt.schedule import Phase, approached_contacts

Check = tuple[int, int]  # (knot j, k): k = 0 the knot j itself, k >= 1 inside (j, j + 1)


def check_points(n_knots: int, checks: int, static: bool) -> list[Check]:
    """Every place the NLP checks collisions: the knots and, unless ``static``, ``checks``
    points inside each interval."""
    points: list[Check] = []
    for j in range(n_knots):
        points.append((j, 0))
        if not static and j + 1 < n_knots:
            points += [(j, k) for k in range(1, checks + 1)]
    return points


def interpolate(q0: cs.MX, q1: cs.MX, fraction: float) -> cs.MX:
    """Configuration ``fraction`` of the way between two knots as the library sampler
    interpolates it (positions and joints linear, the quaternion normalised linear)."""
    mean = (1 - fraction) * q0 + fraction * q1
    quat = mean[3:7] / cs.sqrt(cs.sumsqr(mean[3:7]))
    return cs.vertcat(mean[0:3], quat, mean[7:])


def check_configuration(Q: cs.MX, j: int, k: int, checks: int) -> cs.MX:
    """Configuration at the check point ``(j, k)`` (:data:`Check`) of the knots' ``Q``
    (nq, n_knots): knot j itself for ``k = 0``, else the fraction ``k / (checks + 1)`` of
    the way to knot j + 1."""
    return Q[:, j] if k == 0 else interpolate(Q[:, j], Q[:, j + 1], k / (checks + 1))


@dataclass
class PhaseVariables:
    """Decision variables of one phase (``tau`` and ``f`` scaled by tau_max and m g)."""

    first_knot: int
    acceleration: cs.MX
    torque_scaled: cs.MX
    forces_scaled: dict[str, cs.MX]
    duration: cs.MX | float


@dataclass
class TransitionProblem:
    """A built NLP: set parameters and an initial guess, then :func:`solve_problem`.

    ``clearance_rows`` is the range ``[first, last)`` of the constraint rows that keep the
    collision spheres clear (in the order of :func:`required_entries`).
    """

    opti: cs.Opti
    phases: tuple[Phase, ...]
    static: bool
    q: cs.MX
    v: cs.MX | None
    phase_variables: list[PhaseVariables]
    q_start: cs.MX
    q_end: cs.MX
    geometry: cs.MX
    tau_max: np.ndarray
    weight: float
    config: CollocationConfig
    stance_points: dict[tuple[str, int], cs.MX] = field(default_factory=dict)
    clearance_rows: tuple[int, int] = (0, 0)

    @property
    def far_wall(self) -> float:
        """[m] How far the far box rises above the plate in the clearance rows (none in
        the static keyframe problem)."""
        return 0.0 if self.static else self.config.far_wall_height

    @property
    def n_knots(self) -> int:
        """Global knots (phase boundaries shared)."""
        return sum(p.n_intervals for p in self.phases) + 1


def _knot_contacts(phases: tuple[Phase, ...]) -> list[set[tuple[str, str]]]:
    """Per global knot, the (contact, plate) pairs touching there (union over the phases
    sharing it), and those an approach phase brings to their plate at each of its knots
    (:func:`trajopt.schedule.approached_contacts`): the pairs exempt from the clearance
    rows."""
    touching: list[set[tuple[str, str]]] = [
        set() for _ in range(sum(p.n_intervals for p in phases) + 1)
    ]
    start = 0
    for p, phase in enumerate(phases):
        approaching = {(c, plate) for c, plate, _ in approached_contacts(phases, p)}
        for k in range(phase.n_intervals + 1):
            touching[start + k] |= {(c, phase.surface_of(c)) for c in phase.active}
            touching[start + k] |= approaching
        start += phase.n_intervals
    return touching


def build_transition_problem(
    robot: RobotModel,
    knots: KnotFunctions,
    phases: tuple[Phase, ...],
    scene: ManwayScene,
    config: CollocationConfig | None = None,
    end_mode: str = "level",
    static: bool = False,
    start_mode: str = "fixed",
) -> TransitionProblem:
    """Build the NLP of ``phases`` (see the module docstring).

    Args:
        robot: the robot model (limits, selection).
        knots: its per-knot CasADi functions.
        phases: the contact schedule.
        scene: plate geometry; the NLP takes it as a parameter too, the lower plate's solid
            region is fixed at build time.
        config: margins and weights.
        end_mode: ``"level"`` (final base level, heading and lateral position as at the
            start, at rest), ``"pose"`` (the final q equals the ``q_end`` parameter but for
            the free wheel angle, at rest) or ``"free"`` (at rest only).
        static: build the quasi-static keyframe problem instead.
        start_mode: ``"fixed"`` (q at the first knot equals the ``q_start`` parameter) or
            ``"ready"`` (only the arm joints, the lateral position and the level, straight
            heading of ``q_start`` are imposed: base x, height and the legs are optimised).
    """
    cfg = config or CollocationConfig()
    opti = cs.Opti()
    nq, nv, na = knots.nq, knots.nv, knots.na
    n_knots = sum(p.n_intervals for p in phases) + 1
    weight = knots.weight
    tau_max = robot.tau_max
    mu = cfg.friction / np.sqrt(2.0)
    q_start, q_end, geometry = opti.parameter(nq), opti.parameter(nq), opti.parameter(4)
    spacing, half_width = geometry[0], geometry[3] / 2
    Q = opti.variable(nq, n_knots)
    V = None if static else opti.variable(nv, n_knots)
    zero_v = cs.DM.zeros(nv)

    def vel(j: int) -> cs.MX:
        return zero_v if V is None else V[:, j]

    problem = TransitionProblem(
        opti, phases, static, Q, V, [], q_start, q_end, geometry, tau_max, weight, cfg
    )
    # --------------------------------------------------------------- bounds and boundaries
    opti.subject_to(opti.bounded(robot.q_lower, Q[7:, :], robot.q_upper))
    if start_mode == "fixed":
        opti.subject_to(Q[:, 0] == q_start)
    elif start_mode == "ready":
        arm = slice(robot.joint_q_index("arm_yaw_joint"), nq)
        opti.subject_to(Q[1, 0] == q_start[1])
        opti.subject_to(Q[3:7, 0] == cs.DM([0.0, 0.0, 0.0, 1.0]))
        opti.subject_to(Q[arm, 0] == q_start[arm])
    else:
        raise ScheduleError(f"start_mode must be 'fixed' or 'ready', not {start_mode!r}")
    if end_mode not in ("level", "pose", "free"):
        raise ScheduleError(f"end_mode must be 'level', 'pose' or 'free', not {end_mode!r}")
    if V is not None:
        opti.subject_to(opti.bounded(-robot.v_max, V[6:, :], robot.v_max))
        opti.subject_to(opti.bounded(-cfg.base_speed_max, V[0:3, :], cfg.base_speed_max))
        opti.subject_to(opti.bounded(-cfg.base_rate_max, V[3:6, :], cfg.base_rate_max))
        opti.subject_to(V[:, 0] == 0)
        opti.subject_to(V[:, -1] == 0)
    wheel_q = robot.joint_q_index("arm_wheel_joint")
    if end_mode == "pose":
        keep = [i for i in range(nq) if i != wheel_q]
        opti.subject_to(Q[keep, -1] == q_end[keep])
    elif end_mode == "level":
        opti.subject_to(Q[3:6, -1] == 0)
        opti.subject_to(Q[1, -1] == q_start[1])

    # --------------------------------------------------------------------- phase variables
    cost = 0
    start = 0
    for p, phase in enumerate(phases):
        n = phase.n_intervals
        A = cs.DM.zeros(nv, n + 1) if static else opti.variable(nv, n + 1)
        TAU = opti.variable(na, n + 1)
        F = {c: opti.variable(3, n + 1) for c in phase.active}
        if static:
            T: cs.MX | float = float(np.mean(phase.duration))
        else:
            T = opti.variable()
            opti.subject_to(opti.bounded(phase.duration[0], T, phase.duration[1]))
            opti.set_initial(T, float(np.mean(phase.duration)))
            cost += cfg.weight_duration * T
        h = T / n
        problem.phase_variables.append(PhaseVariables(start, A, TAU, F, T))
        opti.subject_to(opti.bounded(-1, TAU, 1))
        for Fc in F.values():
            opti.subject_to(
                opti.bounded(cfg.normal_force_min, Fc[2, :], cfg.normal_force_max / weight)
            )
            for axis in (0, 1):
                opti.subject_to(Fc[axis, :] - mu * Fc[2, :] <= 0)
                opti.subject_to(-Fc[axis, :] - mu * Fc[2, :] <= 0)
        # stance points: one per foot per uninterrupted contact on one plate
        for c in phase.active:
            if c != "wheel" and not _continues(phases, p, c):
                point = opti.variable(3)
                problem.stance_points[(c, p)] = point
                height = 0 if phase.surface_of(c) == "upper" else -spacing
                opti.subject_to(point[2] == height)
                if phase.surface_of(c) == "upper":
                    # the ready stance (the first of a free start) keeps a wider margin: the
                    # walked approach may start the motion turned and pushed toward the hole
                    margin = cfg.edge_margin
                    if p == 0 and start_mode == "ready":
                        margin = max(margin, cfg.ready_edge_margin)
                    opti.subject_to(point[0] <= -half_width - margin)
                else:
                    opti.subject_to(
                        opti.bounded(
                            scene.lower_plate_solid_from + cfg.edge_margin,
                            point[0],
                            scene.lower_plate_solid_to - cfg.edge_margin,
                        )
                    )
        for k in range(n + 1):
            j = start + k
            qj, vj = Q[:, j], vel(j)
            f_all = cs.horzcat(
                *[F[c][:, k] * weight if c in F else cs.DM.zeros(3) for c in CONTACTS]
            )
            tau_k = TAU[:, k] * tau_max
            opti.subject_to(knots.dynamics_residual(qj, vj, A[:, k], tau_k, f_all) == 0)
            P, Pdot = knots.contact_points(qj, vj)
            for c in phase.active:
                ci = CONTACTS.index(c)
                if k == 0 and _continues(phases, p, c):
                    continue  # imposed at this shared knot by the previous phase
                if c == "wheel":
                    opti.subject_to(P[2, ci] == -spacing)
                    opti.subject_to(
                        opti.bounded(
                            scene.lower_plate_solid_from, P[0, ci], scene.lower_plate_solid_to
                        )
                    )
                    if not static:
                        opti.subject_to(Pdot[0:2, ci] == 0)
                    tilt = knots.orientation(qj)
                    opti.subject_to(opti.bounded(-cfg.axle_tilt_max, tilt[0], cfg.axle_tilt_max))
                    opti.subject_to(tilt[1] <= -cfg.fork_tilt_max)
                else:
                    key = stance_of_key(problem, c, p)
                    opti.subject_to(P[:, ci] == problem.stance_points[key])
                made = k == 0 and p > 0
                broken = k == n and p + 1 < len(phases) and c not in phases[p + 1].active
                if not static and (made or broken):
                    rows = [2] if c == "wheel" else [0, 1, 2]
                    opti.subject_to(Pdot[rows, ci] == 0)
            for c, plate in _swinging_near_plate(phases, p, k):
                ci = CONTACTS.index(c)
                height = 0 if plate == "upper" else -spacing
                opti.subject_to(P[2, ci] >= height + cfg.swing_lift)
            for c, plate, far_knot in approached_contacts(phases, p):
                if k == far_knot:
                    ci = CONTACTS.index(c)
                    height = 0 if plate == "upper" else -spacing
                    opti.subject_to(P[2, ci] == height + cfg.approach_height)
            _balance(opti, knots, phase, P, qj, cfg.com_margin)
            e = TAU[:, k]
            w = 0.5 if k in (0, n) else 1.0
            cost += w * h * cfg.weight_torque * cs.sumsqr(e)
            cost += w * h * cfg.weight_force * sum(cs.sumsqr(Fc[:, k]) for Fc in F.values())
            if not static:
                cost += w * h * cfg.weight_acceleration * cs.sumsqr(A[:, k])
            if k < n:
                cost += cfg.weight_smoothness * cs.sumsqr(TAU[:, k + 1] - TAU[:, k])
                if not static:
                    q_next = knots.integrate(qj, h / 2 * (V[:, j] + V[:, j + 1]))
                    opti.subject_to(Q[:, j + 1] == q_next)
                    opti.subject_to(V[:, j + 1] == V[:, j] + h / 2 * (A[:, k] + A[:, k + 1]))
        start += n

    if start_mode == "ready":  # a stance the locomotion stack can stand in
        first = phases[0]
        for front, rear in (("FL_foot", "RL_foot"), ("FR_foot", "RR_foot")):
            if front in first.feet and rear in first.feet:
                ahead = problem.stance_points[(front, 0)][0] - problem.stance_points[(rear, 0)][0]
                opti.subject_to(ahead >= cfg.ready_feet_spacing)
    # ------------------------------------------------------------------------- collisions
    collision = knots.collisions[cfg.cover]
    first_clearance_row = opti.ng
    for (j, k), entries in required_entries(phases, cfg, static).items():
        q_check = check_configuration(Q, j, k, cfg.collision_checks)
        clearance = cs.vec(collision(q_check, geometry, cfg.collision_margin, problem.far_wall))
        opti.subject_to(clearance[entries] >= 0)
    problem.clearance_rows = (first_clearance_row, opti.ng)
    for j in range(n_knots):
        if static and j > 0:
            opti.subject_to(cs.sumsqr(Q[3:7, j]) == 1)
        if static and j + 1 < n_knots:
            cost += cs.sumsqr(knots.difference(Q[:, j], Q[:, j + 1]))
    legs = slice(7, 19)
    stand = robot.standing_joints()[:12]
    cost += cfg.weight_posture * cs.sumsqr(Q[legs, -1] - stand)
    opti.minimize(cost)
    opti.set_value(geometry, scene.as_vector())
    return problem


def stance_of_key(problem: TransitionProblem, contact: str, phase: int) -> tuple[str, int]:
    """Key of the stance point that ``contact`` uses in ``phase``."""
    for p in range(phase, -1, -1):
        if (contact, p) in problem.stance_points:
            return (contact, p)
    raise KeyError(f"{contact} has no stance point in phase {phase}")


def _swinging_near_plate(phases: tuple[Phase, ...], p: int, k: int) -> list[tuple[str, str]]:
    """(contact, plate) for contacts that left that plate one knot ago or land on it next.

    They must be ``swing_lift`` above that plate there, so that the straight line to the
    contact knot (how the player interpolates) does not cut through the plate's edge. A
    contact with an approach phase lands (or left) at that phase's far knot instead,
    ``approach_height`` above the plate: the rule applies one knot before it (or after),
    and never inside the approach phase itself.
    """
    phase, n = phases[p], phases[p].n_intervals
    out: list[tuple[str, str]] = []
    if n < 2 or phase.approach:
        return out
    if k == 1 and p > 0:
        out += _landing(phases, p - 1, p, lifted=True)
    if k == n - 1 and p + 1 < len(phases):
        out += _landing(phases, p + 1, p, lifted=False)
    return out


def _landing(phases: tuple[Phase, ...], q: int, p: int, lifted: bool) -> list[tuple[str, str]]:
    """(contact, plate) of the contacts that phase ``p``'s neighbour ``q`` has on a plate
    and ``p`` has not (through ``q``'s approach if ``q`` is an approach phase): lifted
    off at ``p``'s start (``lifted``) or landing at its end."""
    if phases[q].approach:  # its far knot next to p: its last if before p, its first if after
        far_knot = phases[q].n_intervals if lifted else 0
        return [
            (c, plate)
            for c, plate, knot in approached_contacts(phases, q)
            if knot == far_knot and c not in phases[p].active
        ]
    neighbour, phase = phases[q], phases[p]
    return [
        (c, neighbour.surface_of(c))
        for c in CONTACTS
        if c in neighbour.active and c not in phase.active
    ]


def _continues(phases: tuple[Phase, ...], p: int, contact: str) -> bool:
    """Whether ``contact`` touches the same plate in phase p - 1 as in phase p."""
    if p == 0 or contact not in phases[p - 1].active:
        return False
    return phases[p - 1].surface_of(contact) == phases[p].surface_of(contact)


def required_entries(
    phases: tuple[Phase, ...], config: CollocationConfig, static: bool = False
) -> dict[Check, list[int]]:
    """Per check point (:func:`check_points`), the entries of
    the column-major clearance matrix the NLP must keep >= 0 (a check inside an interval
    exempts only the contacts touching at both its ends)."""
    touching = _knot_contacts(phases)
    spheres = COVERS[config.cover]
    n_knots = len(touching)
    out: dict[Check, list[int]] = {}
    for j, k in check_points(n_knots, config.collision_checks, static):
        touch = touching[j] if k == 0 else touching[j] & touching[j + 1]
        out[(j, k)] = _checked_entries(touch, spheres)
    return out


def _checked_entries(
    touching: set[tuple[str, str]], spheres: tuple[CollisionSphere, ...] = COLLISION_SPHERES
) -> list[int]:
    """Entries of the column-major (sphere, solid) clearance matrix that are constrained.

    A contact's balls (:func:`trajopt.collision_spheres.contact_balls`) are exempt only
    from the solid it touches (a foot on the upper plate from the near box, the wheel or
    a foot on the lower plate from the lower plate); they stay clear of every other
    solid, e.g. the wheel rolling below keeps off the upper plate's edge.
    """
    n = len(spheres)
    exempt = set()
    for contact, surface in touching:
        solid = PLATE_SOLIDS.index(SOLID_OF_SURFACE[surface])
        for ball in contact_balls(contact, spheres):
            exempt.add((sphere_index(ball, spheres), solid))
    return [
        col * n + row
        for col in range(len(PLATE_SOLIDS))
        for row in range(n)
        if (row, col) not in exempt
    ]


def _balance(
    opti: cs.Opti, knots: KnotFunctions, phase: Phase, P: cs.MX, q: cs.MX, margin: float
) -> None:
    """CoM ground projection ``margin`` [m] inside each edge of the support polygon."""
    com = knots.center_of_mass(q)[0:2]
    corners = [P[0:2, CONTACTS.index(c)] for c in phase.polygon]
    for i, a in enumerate(corners):
        b = corners[(i + 1) % len(corners)]
        edge = b - a
        cross = edge[0] * (com[1] - a[1]) - edge[1] * (com[0] - a[0])
        opti.subject_to(cross >= margin * cs.sqrt(cs.sumsqr(edge) + 1e-6))
