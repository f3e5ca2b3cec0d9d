"""Physics acceptance: the committed transitions played in MuJoCo by the transition controller.

Controller (the paper's transition stack): joint PD on the trajectory's ``q_d, v_d`` plus the
**optimised torque** ``tau_ff`` as feed-forward (gravity compensation alone cannot set how
the load is shared between the feet and the wheel),

    tau = tau_ff + Kp (q_d - q) + Kd (v_d - v),

clipped to the actuator limits. The run starts from the trajectory's first state and lasts
its duration plus a settling time at the final reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import pytest

import library
from models import RobotModel, default_column
from player.mujoco_backend import MujocoBackend

pytestmark = pytest.mark.slow
KP_LEG = 300.0  # [N m / rad] leg joints: stiff, the closed chains through the feet
KD_LEG = 5.0  # [N m s / rad]
KP_ARM = 150.0  # [N m / rad] arm yaw, pitch, wrist
KD_ARM = 3.0  # [N m s / rad]
KP_SCREW = 5000.0  # [N / m] lead screw
KD_SCREW = 200.0  # [N s / m]
SETTLE = 1.0  # [s] at the final reference after the trajectory ends


@dataclass(frozen=True, slots=True)
class Playback:
    """What the MuJoCo run measured.

    Attributes:
        final_q: (nq,) pinocchio state at the end.
        planned_final_q: (nq,) the trajectory's last knot (world frame).
        max_torque_ratio: [-] max over the run of |commanded tau| / tau_max before clipping.
        trunk_touched_plate: the trunk geom touched a plate.
        feet_heights: (4,) [m] world z of the foot spheres' lowest points at the end.
        max_tracking_error: [rad or m] max joint error during the run.
    """

    final_q: np.ndarray
    planned_final_q: np.ndarray
    max_torque_ratio: float
    trunk_touched_plate: bool
    feet_heights: np.ndarray
    max_tracking_error: float


def play_in_mujoco(name: str) -> Playback:
    robot = RobotModel()
    column = default_column()
    trajectory = library.trajectory_in_world(library.load(name), column, 0)
    sampler = library.TrajectorySampler(trajectory)
    q_d, v_d, tau_ff = sampler.buffers()
    backend = MujocoBackend(column, robot)
    backend.reset()
    model, data = backend.model, backend.data
    data.qpos[:] = backend.conversion.q_to_qpos(trajectory.q[0])
    data.qvel[:] = backend.conversion.v_to_qvel(trajectory.v[0], trajectory.q[0])
    mujoco.mj_forward(model, data)
    q_idx = np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])
    v_idx = robot.actuated_v_indices
    names = robot.actuated_joint_names
    kp = np.array(
        [
            KP_SCREW if n == "arm_extend_joint" else KP_ARM if n.startswith("arm") else KP_LEG
            for n in names
        ]
    )
    kd = np.array(
        [
            KD_SCREW if n == "arm_extend_joint" else KD_ARM if n.startswith("arm") else KD_LEG
            for n in names
        ]
    )
    trunk = model.geom("trunk").id if _has_geom(model, "trunk") else None
    trunk_body = model.body("trunk").id
    worst_ratio, worst_error, touched = 0.0, 0.0, False
    state = backend.state()
    steps = int(round((trajectory.duration + SETTLE) / backend.dt))
    for i in range(steps):
        t = min(trajectory.start_time + i * backend.dt, trajectory.end_time)
        sampler.sample(t, q_d, v_d, tau_ff)
        error = q_d[q_idx] - state.q[q_idx]
        tau = tau_ff + kp * error + kd * (v_d[v_idx] - state.v[v_idx])
        worst_ratio = max(worst_ratio, float(np.max(np.abs(tau) / robot.tau_max)))
        worst_error = max(worst_error, float(np.max(np.abs(error))))
        state = backend.step(np.clip(tau, -robot.tau_max, robot.tau_max))
        for c in range(data.ncon):
            contact = data.contact[c]
            bodies = {model.geom_bodyid[contact.geom1], model.geom_bodyid[contact.geom2]}
            if trunk_body in bodies and (trunk is None or trunk in (contact.geom1, contact.geom2)):
                other = (bodies - {trunk_body}).pop() if len(bodies) > 1 else None
                if other == 0:
                    touched = True
    feet = []
    for foot in robot.foot_frames:
        feet.append(_frame_height(robot, state.q, foot) - 0.02)
    return Playback(state.q, trajectory.q[-1], worst_ratio, touched, np.array(feet), worst_error)


def _has_geom(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name) >= 0


def _frame_height(robot: RobotModel, q: np.ndarray, frame: str) -> float:
    import pinocchio as pin

    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return float(data.oMf[robot.frame_id(frame)].translation[2])


def _roll_pitch(q: np.ndarray) -> tuple[float, float]:
    x, y, z, w = q[3:7]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return float(roll), float(pitch)


UP_FAILS = pytest.mark.xfail(
    strict=True,
    reason="up: a front foot catches the upper plate's edge while climbing (joint error "
    "~1 rad at t = 6 s) and the robot falls back at t = 8.5 s",
)
TRUNK_GRAZES = pytest.mark.xfail(
    strict=True,
    reason="down: a trunk corner (not covered by the trunk's collision balls) grazes the far "
    "part of the upper plate at t = 8.7 s (0.04 mm penetration)",
)


@pytest.fixture(scope="module")
def playbacks() -> dict[str, Playback]:
    return {name: play_in_mujoco(name) for name in ("down", "up") if name in library.available()}


def _playback(playbacks: dict[str, Playback], name: str) -> Playback:
    if name not in playbacks:
        pytest.skip(f"no committed trajectory {name!r}: the optimiser has not produced it yet")
    return playbacks[name]


@pytest.mark.parametrize(
    ("name", "target_tray"), [("down", 1), pytest.param("up", 0, marks=UP_FAILS)]
)
def test_transition_reaches_the_target_tray(
    playbacks: dict[str, Playback], name: str, target_tray: int
) -> None:
    """All four feet on the target plate, level, within 5 cm of the plan, torques in limits."""
    result = _playback(playbacks, name)
    height = default_column().trays[target_tray].height
    np.testing.assert_allclose(result.feet_heights, height, atol=0.01)
    roll, pitch = _roll_pitch(result.final_q)
    assert abs(roll) < 0.2 and abs(pitch) < 0.2
    assert np.linalg.norm(result.final_q[:3] - result.planned_final_q[:3]) < 0.05
    assert result.max_torque_ratio <= 1.0


@pytest.mark.parametrize("name", [pytest.param("down", marks=TRUNK_GRAZES), "up"])
def test_trunk_never_touches_the_plates(playbacks: dict[str, Playback], name: str) -> None:
    assert not _playback(playbacks, name).trunk_touched_plate
