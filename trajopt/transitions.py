"""The two tray-to-tray transitions, their contact schedules and boundary poses.

All poses are in the transition frame of :mod:`trajopt.scene` (x = heading across the
hole's short side, origin at the hole's centre on the upper plate's top).

*down* starts from the **transition-ready pose**: at rest on the upper plate, base level,
heading +x, on the hole's centre line (y = 0), the arm in the pre-motion pose
:data:`ARM_PRE_MOTION` (boom pitched down ahead, fork pointing down), all four feet behind
the hole's near edge by at least ``CollocationConfig.edge_margin`` and each front foot at
least ``CollocationConfig.ready_feet_spacing`` ahead of its rear foot. Within these, the
base position and the legs are chosen by the keyframe NLP (a gathered stance close to the
edge: the rear feet must be near the edge while the front feet reach the lower plate); the
result is the first knot of the *down* file, which the pre-motion must reach.
:func:`ready_configuration` is only the seed (nominal stance, front feet
``READY_FEET_BEHIND_EDGE`` behind the edge). *down* ends at rest standing on the lower plate,
base level, heading +x, y = 0, the wheel on the plate ahead (the arm in contact); the exact
pose is the last knot of the file. *up* is the reverse climb: it starts exactly at the end
of *down* and ends exactly at the start of *down* (but for the free wheel angle).
In the committed library (``library.load(name).metadata.notes`` has them), *down* starts
with the base at (-0.353, 0, 0.238) m of the transition frame, level (its feet 6.5 cm
behind the hole's edge, ``CollocationConfig.ready_edge_margin``), and ends at
(0.110, 0, -0.294) m, level, standing on the lower plate with the wheel on it ahead; each
takes 10.9 s (the wheel touches down at 3.42 s, after a 40 ms approach).

Phases of *down* (F = front feet, R = rear feet, W = wheel):

1. ``reach``       F R on the upper plate; the arm reaches through the hole and brings
   the wheel to ``CollocationConfig.approach_height`` (6 mm) above the lower plate;
2. ``approach``    F R upper, one short interval (25-40 ms): the wheel comes down those
   last millimetres and touches the lower plate at its end (an approach phase,
   :class:`trajopt.schedule.Phase`; in *up*, reversed, the wheel's departure);
3. ``load_wheel``  F R upper + W: the wheel takes load on the lower plate;
4. ``front_down``  R upper + W: the front legs swing over the edge, the body pitches
   down into the hole, carried by the rear legs and the arm;
5. ``bridge``      R upper + F lower + W;
6. ``rear_down``   F lower + W: the rear legs leave the upper plate and come through;
7. ``stand``       F R lower + W: the body levels and comes to rest.

Why ``approach``: the player interpolates positions linearly between knots ~0.5 s apart;
with the wheel ``swing_lift`` above the plate one knot before touch-down, a few
millimetres of tracking error made it touch the plate 0.11 s early in MuJoCo
(``docs/trajopt-tuning.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import RobotModel
from models.robot_description import FOOT_FRAMES
from trajopt.scene import ManwayScene
from trajopt.schedule import Phase, reversed_schedule

READY_FEET_BEHIND_EDGE = 0.05  # [m] front feet behind the hole's near edge, ready pose
ARM_PRE_MOTION = {  # [rad, m] the arm's pose when the transition starts
    "arm_yaw_joint": 0.0,
    "arm_pitch_joint": 0.6,
    "arm_extend_joint": 0.0,
    "arm_wrist_joint": 1.0,
    "arm_wheel_joint": 0.0,
}
FRONT, REAR = FOOT_FRAMES[:2], FOOT_FRAMES[2:]


@dataclass(frozen=True, slots=True)
class TransitionSpec:
    """What to optimise for one library trajectory.

    Attributes:
        name: library name (``"down"``, ``"up"``).
        kind: library kind (``"transition_down"``...).
        phases: the contact schedule.
        end_mode: ``"level"`` or ``"pose"`` (see :func:`build_transition_problem`).
        start_mode: ``"ready"`` or ``"fixed"`` (idem).
    """

    name: str
    kind: str
    phases: tuple[Phase, ...]
    end_mode: str
    start_mode: str


def _feet(front: str | None, rear: str | None) -> dict[str, str]:
    feet = {f: front for f in FRONT if front} | {f: rear for f in REAR if rear}
    return {k: v for k, v in feet.items() if v is not None}


def down_phases() -> tuple[Phase, ...]:
    """The contact schedule of *down* at the library's resolution (21 intervals, ~0.5 s
    but the approach's one of 25-40 ms).

    It solves in about a minute and its trajectories play in MuJoCo; twice as many
    intervals cost about ten times the solve time (``docs/trajopt-tuning.md``).
    """
    return (
        Phase("reach", _feet("upper", "upper"), False, 4, (1.5, 5.0)),
        Phase("approach", _feet("upper", "upper"), False, 1, (0.025, 0.04), approach=True),
        Phase("load_wheel", _feet("upper", "upper"), True, 2, (0.4, 2.0)),
        Phase("front_down", _feet(None, "upper"), True, 5, (1.0, 5.0)),
        Phase("bridge", _feet("lower", "upper"), True, 2, (0.4, 2.0)),
        Phase("rear_down", _feet("lower", None), True, 5, (1.0, 5.0)),
        Phase("stand", _feet("lower", "lower"), True, 2, (0.5, 3.0)),
    )


def transition_specs(n_phases: int | None = None) -> dict[str, TransitionSpec]:
    """Specs of *down* and *up*; ``n_phases`` keeps only the first phases of *down*."""
    down = down_phases()[: n_phases or None]
    end = "level" if len(down) == len(down_phases()) else "free"
    return {
        "down": TransitionSpec("down", "transition_down", down, end, "ready"),
        "up": TransitionSpec("up", "transition_up", reversed_schedule(down), "pose", "fixed"),
    }


def coarse(phases: tuple[Phase, ...], factor: float = 0.5) -> tuple[Phase, ...]:
    """The schedule at a coarser resolution (at least 2 intervals per phase; an approach
    phase keeps its intervals)."""
    return tuple(
        p if p.approach else p.with_intervals(max(2, int(round(p.n_intervals * factor))))
        for p in phases
    )


def ready_configuration(robot: RobotModel, scene: ManwayScene) -> np.ndarray:
    """The transition-ready pose q (nq,) on the upper plate, transition frame."""
    q = robot.standing_configuration()
    for name, value in ARM_PRE_MOTION.items():
        q[robot.joint_q_index(name)] = value
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    front_x = max(data.oMf[robot.frame_id(f)].translation[0] for f in FRONT)
    q[0] = -scene.hole_width / 2 - READY_FEET_BEHIND_EDGE - front_x
    return q
