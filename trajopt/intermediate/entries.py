"""The four intermediate motions: ``pre_down``, ``post_down``, ``pre_up``, ``post_up``.

Each joins the walker's nominal stance (``RobotModel.standing_configuration``: legs at
``STAND_LEG``, arm at ``ARM_FOLDED``) to a transition's end knot, in the manway frame:

* ``pre_down``: standing on the upper plate with the front feet ``walk_standoff`` behind
  the hole's near edge -> *down*'s first knot. The arm first puts the wheel on the plate
  ``wheel_rest`` behind that edge (the paper's "stable contact with the tray"), so that
  the front legs can move together on the wheel and the rear feet.
* ``post_down``: *down*'s last knot (feet and wheel on the lower plate) -> standing on the
  lower plate at the same base x, y and heading.
* ``pre_up``: that lower stance -> *up*'s first knot.
* ``post_up``: *up*'s last knot -> ``pre_down``'s start, the wheel again put on the plate
  first.

The order of the limbs and the body's shifts come from the contact-sequence MIQP
(:mod:`trajopt.intermediate.contact_sequence`); the continuous motion from
:class:`~trajopt.intermediate.motion_builder.MotionBuilder`, checked against the plates
(:func:`~trajopt.intermediate.clearance.motion_clearance`) and for its CoM margin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

import library
from models import ColumnGeometry, RobotModel
from models.robot_description import WHEEL_RADIUS
from models.robot_model import ARM_FOLDED
from trajopt.exceptions import ReachError, TrajoptError
from trajopt.intermediate.contact_band import scheduled_contacts
from trajopt.intermediate.contact_sequence import (
    ContactSequence,
    SequenceConfig,
    polygon_margin,
    solve_contact_sequence,
)
from trajopt.intermediate.limb_ik import place_limb
from trajopt.intermediate.limb_places import (
    ARM_LIMB_JOINTS,
    base_pose,
    limb_points,
    limb_q_indices,
    on_plate,
    sequence_problem,
)
from trajopt.intermediate.motion_builder import MotionBuilder, MotionTiming
from trajopt.intermediate.sequence_problem import LIMBS
from trajopt.intermediate.statics import LIBRARY_CONTACT, static_torques_and_forces
from trajopt.scene import ManwayScene

INTERMEDIATE_NAMES = ("pre_down", "post_down", "pre_up", "post_up")
KIND = {"pre_down": "pre_motion", "pre_up": "pre_motion"} | {
    "post_down": "post_motion",
    "post_up": "post_motion",
}
VERTICAL_TOUCH = 0.01  # [m] the wheel's last approach and first lift-off, straight down/up
# [s] ... quickly: touching a few mm early on a slow approach is an unplanned contact
VERTICAL_TOUCH_TIME = 0.16
LOW_WHEEL = WHEEL_RADIUS + 0.05  # [m] a wheel centre below this over the hole moves in lines
# arm seeds for the inverse kinematics of the wheel on the plate ahead [rad, m]
_WHEEL_DOWN_SEEDS = (np.array([0.0, 1.0, 0.0, 1.8]), np.array([0.0, 0.8, 0.05, 1.6]))


@dataclass(frozen=True, slots=True)
class IntermediateConfig:
    """Parameters of the intermediate motions.

    Attributes:
        walk_standoff: [m] the walker's front feet behind the hole's near edge at
            ``pre_down``'s start (the walker keeps them 5 cm outside the manway box).
        wheel_rest: [m] the wheel's centre behind the near edge when it rests on the
            upper plate.
        wheel_rest_side: [m] how far beside the base's line it rests (then 6 cm behind
            the edge, ahead of the arm's pivot: the arm's yaw spans +-92 deg) when
            straight ahead is out of the arm's reach.
        reach_margins: [m] the MIQP's reach box beyond each leg's start and target,
            tried in turn until the inverse kinematics reaches every point.
        clearance_margin: [m] every checked collision ball this far from the plates.
        support_check: [m] the CoM (pinocchio, every sample) at least this far inside the
            support polygon of the limbs on the ground; the MIQP plans 2 cm.
        sequence: the MIQP's parameters.
        timing: the segments' durations.
    """

    walk_standoff: float = 0.09
    wheel_rest: float = 0.09
    wheel_rest_side: float = 0.12
    reach_margins: tuple[float, ...] = (0.08, 0.06, 0.04)
    clearance_margin: float = 0.01
    support_check: float = 0.015
    sequence: SequenceConfig = field(default_factory=SequenceConfig)
    timing: MotionTiming = field(default_factory=MotionTiming)


@dataclass(frozen=True, slots=True)
class IntermediateMotion:
    """One built intermediate motion (manway frame).

    Attributes:
        name: entry name.
        kind: ``pre_motion`` or ``post_motion``.
        t: [s] (N,) sample times.
        q: (N, nq) samples.
        grounded: per sample, the limbs on the ground.
        sequence: the MIQP's solution.
        shares: per sample, (5,) each limb's load share in the statics.
        min_support_margin: [m] smallest CoM margin inside the support over the samples.
        min_clearance: [m] smallest clearance of a checked ball beyond the margin.
    """

    name: str
    kind: str
    t: np.ndarray
    q: np.ndarray
    grounded: list[frozenset[str]]
    sequence: ContactSequence
    min_support_margin: float
    shares: list[np.ndarray] = field(default_factory=list)
    min_clearance: float = float("nan")


def upper_stance(
    robot: RobotModel, scene: ManwayScene, q_ready: np.ndarray, config: IntermediateConfig
) -> np.ndarray:
    """The walker's stance on the upper plate behind the transition-ready pose ``q_ready``:
    same x and heading, front feet ``walk_standoff`` behind the hole's near edge."""
    x, _, yaw = base_pose(q_ready)
    q = robot.standing_configuration(x, 0.0, yaw)
    front = limb_points(robot, q)[1:3, 1].min()  # feet ahead along -y: the smaller y
    q[1] = scene.hole_width / 2 + config.walk_standoff - front
    return q


def lower_stance(robot: RobotModel, scene: ManwayScene, q_landed: np.ndarray) -> np.ndarray:
    """The walker's stance on the lower plate at the base x, y and heading of ``q_landed``."""
    x, y, yaw = base_pose(q_landed)
    return robot.standing_configuration(x, y, yaw, ground_height=-scene.spacing)


def _grounded(robot: RobotModel, scene: ManwayScene, q: np.ndarray) -> set[str]:
    down = on_plate(limb_points(robot, q), scene)
    return {limb for limb, d in zip(LIMBS, down, strict=True) if d}


def _wheel_joints_at(
    robot: RobotModel, q: np.ndarray, point: np.ndarray, what: str, near: np.ndarray | None
) -> np.ndarray:
    """The arm's joints with the wheel's centre at ``point``, the posture nearest ``near``
    (default: boom forward and down, fork pointing down at the plate; the posture nearest
    the walking pose has the boom straight down and through the plate)."""
    arm = limb_q_indices(robot, "wheel")
    seed = q.copy()
    seed[arm] = _WHEEL_DOWN_SEEDS[0] if near is None else near
    found = place_limb(
        robot, seed, "wheel", point, seeds=_WHEEL_DOWN_SEEDS, what=what, fork_down=near is None
    )
    return found[arm]


def _wheel_off(builder: MotionBuilder, point: np.ndarray) -> np.ndarray:
    """[m] (3,) where the wheel approaches ``point`` on its plate from (and lifts off to),
    relative to it: ``wheel_lift`` up and as much horizontally away from the arm's pivot
    (ahead along the heading if it is right below). Straight up from a point close to the
    pivot, the folded arm would have to fold past its wrist's limit."""
    pivot = pin_frame_position(builder.robot, builder.q, ARM_LIMB_JOINTS[0])
    away = point[:2] - pivot[:2]
    if np.linalg.norm(away) < 0.01:
        yaw = builder.base_pose()[3]
        away = np.array([np.cos(yaw), np.sin(yaw)])
    away /= np.linalg.norm(away)
    lift = builder.timing.wheel_lift
    return np.array([lift * away[0], lift * away[1], lift])


def pin_frame_position(robot: RobotModel, q: np.ndarray, joint: str) -> np.ndarray:
    """[m] (3,) the origin of joint ``joint`` at ``q``."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    return np.array(data.oMi[robot.model.getJointId(joint)].translation)


def _route_arm(builder: MotionBuilder, joints: np.ndarray) -> None:
    """Move the arm (yaw, pitch, extension, wrist) to ``joints``. From the walking pose the
    wrist unfolds first, the boom still level, and into it the wrist folds last: moved
    together, the fork swung down through the plate ahead."""
    robot = builder.robot
    arm = limb_q_indices(robot, "wheel")
    wrist = ARM_LIMB_JOINTS.index("arm_wrist_joint")
    stow = np.array([ARM_FOLDED[n] for n in ARM_LIMB_JOINTS])
    now = builder.q[arm]
    half = builder.timing.arm / 2
    if np.allclose(now, stow, atol=1e-3):
        first = now.copy()
        first[wrist] = joints[wrist]
        builder.move_arm(first, half)
        builder.move_arm(joints, half)
    elif np.allclose(joints, stow, atol=1e-3):
        first = joints.copy()
        first[wrist] = now[wrist]
        builder.move_arm(first, half)
        builder.move_arm(joints, half)
    else:
        builder.move_arm(joints)


def _put_wheel_down(
    builder: MotionBuilder, point: np.ndarray, what: str, near: np.ndarray | None = None
) -> None:
    """Arm to above ``point`` (posture nearest ``near``), then the wheel down onto it."""
    above = point + _wheel_off(builder, point)
    now = limb_points(builder.robot, builder.q)[0]
    if now[2] < LOW_WHEEL and near is None:
        # from low over the hole: up, then across at that height, not on a joint-space
        # arc that dips over the edge
        builder.move_wheel(np.array([*now[:2], above[2]]), False)
        builder.move_wheel(above, False)
    else:
        _route_arm(builder, _wheel_joints_at(builder.robot, builder.q, above, what, near))
    touch = point + [0.0, 0.0, VERTICAL_TOUCH]
    if near is None:
        # the last centimetre straight down: a wheel that touches early while still
        # moving sideways rolls on the plate
        builder.move_wheel(touch, grounded_at_end=False)
        builder.move_wheel(point, grounded_at_end=True, duration=VERTICAL_TOUCH_TIME)
    elif _arc_lowest(builder, near) >= point[2]:
        # onto the neighbouring entry's posture exactly, in joint space
        builder.move_arm(near, builder.timing.wheel_line, lands=True)
    else:
        # that arc takes the wheel below its point before it lands (5 mm at 24 in: it
        # touched 25 ms early in MuJoCo): along lines instead, in the posture nearest
        # ``near``, which ends in ``near`` on the point
        builder.move_wheel(touch, grounded_at_end=False, posture=near)
        builder.move_wheel(point, grounded_at_end=True, posture=near, duration=VERTICAL_TOUCH_TIME)


ARC_SAMPLES = 50  # [-] samples of a joint-space arm arc checked by _arc_lowest


def _arc_lowest(builder: MotionBuilder, joints: np.ndarray) -> float:
    """[m] the lowest height of the wheel's centre on the joint-space arc of the arm from
    its joints now to ``joints``, the rest of the robot held."""
    arm = limb_q_indices(builder.robot, "wheel")
    q, start = builder.q.copy(), builder.q[arm].copy()
    lowest = np.inf
    for s in np.linspace(0.0, 1.0, ARC_SAMPLES + 1):
        q[arm] = start + (np.asarray(joints) - start) * s
        lowest = min(lowest, float(limb_points(builder.robot, q)[0][2]))
    return lowest


def _lift_wheel(builder: MotionBuilder) -> None:
    """The wheel straight up off its plate point in the posture it stands in, then up and
    away (:func:`_wheel_off`) while the arm goes to the fork-down posture there.

    The wheel may have been put down by a transition, in a posture the fork-down IK would
    not choose: asked at the first sample of the lift, that IK jumped to its own posture
    in one sample (``post_down``: the lead screw 0.039 -> 0 m in 20 ms, 20 times its
    0.1 m/s limit). So the first centimetre keeps the posture, and the posture then goes
    min-jerk to the fork-down one along the second line, at a rate-bounded duration."""
    robot = builder.robot
    arm = limb_q_indices(robot, "wheel")
    point = limb_points(robot, builder.q)[0]
    builder.move_wheel(
        point + [0.0, 0.0, VERTICAL_TOUCH],
        False,
        posture=builder.q[arm].copy(),
        duration=VERTICAL_TOUCH_TIME,
    )
    above = point + _wheel_off(builder, point)
    fork_down = place_limb(robot, builder.q, "wheel", above, what=builder.name + " (lift-off)")
    builder.move_wheel(above, False, posture_to=fork_down[arm])


def _rest_point(
    builder: MotionBuilder, scene: ManwayScene, config: IntermediateConfig
) -> np.ndarray:
    """[m] (3,) the wheel's point on the upper plate, ``wheel_rest`` behind the near edge:
    ahead of the base, or beside it (``wheel_rest_side``) where ahead is too close to the
    arm's pivot for the folded arm to reach.

    Raises:
        TrajoptError: no candidate is reachable, approach included.
    """
    x, _, _, yaw = builder.base_pose()
    lateral = np.array([-np.sin(yaw), np.cos(yaw)])
    errors = []
    edge = scene.hole_width / 2
    side = config.wheel_rest_side
    for offset, behind in ((0.0, config.wheel_rest), (side, 0.06), (-side, 0.06)):
        point = np.array([x + offset * lateral[0], edge + behind, WHEEL_RADIUS])
        try:
            for target in (point, point + _wheel_off(builder, point)):
                _wheel_joints_at(builder.robot, builder.q, target, builder.name, None)
        except TrajoptError as error:
            errors.append(str(error))
            continue
        return point
    raise TrajoptError(f"{builder.name}: no point on the plate for the wheel: " + "; ".join(errors))


def build_motion(
    name: str,
    robot: RobotModel,
    scene: ManwayScene,
    q_start: np.ndarray,
    q_target: np.ndarray,
    config: IntermediateConfig = IntermediateConfig(),
) -> IntermediateMotion:
    """Plan and build one intermediate motion from ``q_start`` to ``q_target``.

    If the wheel is off the plate at both ends, the arm first puts it on the upper plate
    ``wheel_rest`` behind the hole's near edge. The MIQP's reach boxes only approximate
    the legs' workspace: when the inverse kinematics then finds a foot out of reach, the
    plan is made again with the next, tighter of ``config.reach_margins``.

    Raises:
        SequenceError: no contact sequence (names the horizons and limbs).
        TrajoptError: a limb cannot reach a point (names the limb and the step, for
            every reach margin tried), or the CoM margin check fails (names the sample).
    """
    failures = []
    for reach in config.reach_margins:
        try:
            return _build_motion(name, robot, scene, q_start, q_target, config, reach)
        except ReachError as error:
            failures.append(f"reach margin {reach * 100:.0f} cm: {error}")
    raise TrajoptError(f"{name}: " + "; ".join(failures))


def _build_motion(
    name: str,
    robot: RobotModel,
    scene: ManwayScene,
    q_start: np.ndarray,
    q_target: np.ndarray,
    config: IntermediateConfig,
    reach_margin: float,
) -> IntermediateMotion:
    builder = MotionBuilder(robot, q_start, _grounded(robot, scene, q_start), config.timing, name)
    target_grounded = _grounded(robot, scene, q_target)
    if builder.anchor["wheel"] is None and "wheel" not in target_grounded:
        _put_wheel_down(
            builder, _rest_point(builder, scene, config), f"{name} step 0 (wheel to the plate)"
        )
    problem, js, jt, limits = sequence_problem(
        name, robot, scene, builder.q, q_target, reach_margin
    )
    sequence = solve_contact_sequence(problem, js, jt, limits, config.sequence)
    targets = limb_points(robot, q_target)
    z0, z1 = builder.q[2], q_target[2]
    last = sequence.horizon - 1
    for k in range(1, sequence.horizon):
        builder.step = k
        x, y, yaw = sequence.base[k]
        builder.shift(np.array([x, y, z0 + (z1 - z0) * k / last, yaw]))
        moving = [LIMBS[i] for i in range(len(LIMBS)) if sequence.c[k, i] > 0]
        legs = {limb: targets[LIMBS.index(limb)] for limb in moving if limb != "wheel"}
        if legs:
            builder.swing_legs(legs)
        if "wheel" in moving:
            if builder.anchor["wheel"] is not None:
                _lift_wheel(builder)
            if "wheel" in target_grounded:
                _put_wheel_down(
                    builder,
                    targets[0],
                    f"{name} step {k} (wheel to its target)",
                    q_target[limb_q_indices(robot, "wheel")],
                )
            else:
                if targets[0][2] < LOW_WHEEL:
                    # the wheel's target is low, over the hole: across at the lift's
                    # height first, not on a joint-space arc that dips over the edge
                    lifted = limb_points(robot, builder.q)[0]
                    builder.move_wheel(np.array([*targets[0][:2], lifted[2]]), False)
                _route_arm(builder, q_target[limb_q_indices(robot, "wheel")])
    gap = builder.final_gap(q_target)
    if gap > 0.02:
        raise TrajoptError(f"{name}: the sequence ends {gap:.3f} (m or rad) from its target")
    builder.settle(q_target, target_grounded)
    q = np.array(builder.samples)
    margin = _support_margins(robot, q, builder.grounded)
    if margin < config.support_check:
        raise TrajoptError(
            f"{name}: the CoM comes within {margin * 100:.1f} cm of its support polygon's "
            f"edge (at least {config.support_check * 100:.1f} cm asked)"
        )
    t = np.arange(len(q)) * config.timing.dt
    return IntermediateMotion(
        name, KIND[name], t, q, builder.grounded, sequence, margin, builder.shares
    )


def _support_margins(robot: RobotModel, q: np.ndarray, grounded: list[frozenset[str]]) -> float:
    data = robot.model.createData()
    worst = np.inf
    for qk, down in zip(q, grounded, strict=True):
        com = pin.centerOfMass(robot.model, data, qk)[:2]
        points = limb_points(robot, qk)[[LIMBS.index(limb) for limb in LIMBS if limb in down], :2]
        worst = min(worst, polygon_margin(com, points))
    return float(worst)


def intermediate_targets(
    robot: RobotModel,
    scene: ManwayScene,
    down_q: np.ndarray,
    up_q: np.ndarray,
    config: IntermediateConfig = IntermediateConfig(),
) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """name -> (start, target) configurations of the four motions, from the transitions'
    knots ``down_q``, ``up_q`` (N, nq), manway frame."""
    upper = upper_stance(robot, scene, down_q[0], config)
    lower = lower_stance(robot, scene, down_q[-1])
    arm = limb_q_indices(robot, "wheel")
    spin = robot.joint_q_index("arm_wheel_joint")  # passive: kept as the transition left it
    for q, knot in ((upper, down_q[0]), (lower, down_q[-1])):
        q[arm] = [ARM_FOLDED[n] for n in ARM_LIMB_JOINTS]
        q[spin] = knot[spin]
    return {
        "pre_down": (upper, down_q[0]),
        "post_down": (down_q[-1], lower),
        "pre_up": (lower, up_q[0]),
        "post_up": (up_q[-1], upper),
    }


def to_library_trajectory(
    motion: IntermediateMotion, robot: RobotModel, column: ColumnGeometry
) -> library.Trajectory:
    """The library entry (manway frame, stamped) of a built intermediate motion.

    ``v`` is the finite difference of consecutive samples (pinocchio's ``difference``,
    base twist in the base frame), zero at the last; ``tau`` and the contact forces are
    static (:mod:`trajopt.intermediate.statics`); the schedule merges the samples' contact
    sets (:func:`~trajopt.intermediate.contact_band.scheduled_contacts`: the limbs on the
    ground and those within the touch band of their point).
    """
    model = robot.model
    q, t = motion.q, motion.t
    v = np.zeros((len(q), model.nv))
    for k in range(len(q) - 1):
        v[k] = pin.difference(model, q[k], q[k + 1]) / (t[k + 1] - t[k])
    tau, forces = static_torques_and_forces(robot, q, motion.grounded, motion.shares)
    phases: list[library.ContactPhase] = []
    start = 0
    scheduled = scheduled_contacts(robot, q, motion.grounded)
    names = [frozenset(LIBRARY_CONTACT[limb] for limb in g) for g in scheduled]
    # a contact is on over [t_k, t_k+1] when it is on the ground at both ends
    interval = [names[k] & names[k + 1] for k in range(len(q) - 1)]
    for k in range(1, len(interval) + 1):
        if k == len(interval) or interval[k] != interval[start]:
            phases.append(library.ContactPhase(float(t[start]), float(t[k]), interval[start]))
            start = k
    sequence = motion.sequence
    notes = (
        f"frame: manway; contact sequence (MIQP, horizon {sequence.horizon}, SCIP "
        f"{sequence.solve_time:.3f} s, {sequence.nodes} nodes): "
        + ", ".join("+".join(m) for m in sequence.moves())
        + f"; CoM margin >= {motion.min_support_margin * 100:.1f} cm (pinocchio)"
    )
    solver = library.SolverReport(
        status="Solve_Succeeded",
        iterations=int(sequence.nodes),
        objective=float(sequence.objective),
        max_constraint_violation=0.0,
        solve_time=float(sequence.total_time),
    )
    metadata = library.TrajectoryMetadata.stamp(
        name=motion.name,
        kind=motion.kind,
        robot_hash=robot.content_hash,
        column=column,
        solver=solver,
        notes=notes,
    )
    return library.Trajectory(
        metadata, t.astype(float), q.copy(), v, tau, forces, library.ContactSchedule(tuple(phases))
    )
