"""The robot stands on the top tray in MuJoCo under the joint-impedance hold."""

import mujoco
import numpy as np
import pytest

from models import robot_description as rd
from models.column import default_column
from models.mujoco_scene import build_scene
from models.robot_model import RobotModel, base_roll_pitch
from player.backends import MujocoBackend
from player.behaviours import Hold


def test_stands_still_for_five_seconds():
    robot = RobotModel()
    backend = MujocoBackend(default_column(), robot)
    state = backend.reset().true_state
    hold = Hold(robot)
    hold.start(state, backend.dt)
    height0 = state.q[2]
    worst_tilt = 0.0
    for _ in range(int(round(5.0 / backend.dt))):
        state = backend.step(hold.tick(state)).true_state
        worst_tilt = max(worst_tilt, *map(abs, base_roll_pitch(state.q)))

    assert abs(state.q[2] - height0) < 0.01
    assert worst_tilt < 0.05
    model, data = backend.model, backend.data
    foot_geoms = {model.geom(f"{foot}_geom").id for foot in rd.FOOT_FRAMES}
    top_plates = {model.geom(f"tray0_plate{k}").id for k in range(4)}
    touching = set()
    for contact in data.contact[: data.ncon]:
        pair = {contact.geom1, contact.geom2}
        robot_side = pair & foot_geoms
        assert robot_side, f"a non-foot geom touches: {[model.geom(g).name for g in pair]}"
        assert pair - foot_geoms <= top_plates, "a foot touches something other than the top plate"
        touching |= robot_side
    assert touching == foot_geoms, "all four feet must be on the plate"


@pytest.mark.parametrize("tray", [0, 1, 2])
def test_plate_top_is_at_tray_height(tray):
    """A ray dropped onto solid plate hits its top surface at the tray's height."""
    column = default_column()
    model = build_scene(column)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    manway = column.trays[tray].manway
    # A point on solid plate just beyond the manway's long side.
    direction = np.array([-np.sin(manway.yaw), np.cos(manway.yaw)])
    xy = (
        np.asarray(column.center)
        + np.asarray(manway.center_in_tray)
        + direction * (manway.width / 2 + 0.1)
    )
    geomid = np.zeros(1, dtype=np.int32)
    start = np.array([xy[0], xy[1], column.trays[tray].height + 0.005])
    distance = mujoco.mj_ray(model, data, start, np.array([0, 0, -1.0]), None, 1, -1, geomid)
    assert model.geom(geomid[0]).name.startswith(f"tray{tray}_plate")
    assert distance == pytest.approx(0.005, abs=1e-6)
    # ...and a ray through the middle of the manway falls to the tray below (or the floor).
    hole = np.asarray(column.center) + np.asarray(manway.center_in_tray)
    start = np.array([hole[0], hole[1], column.trays[tray].height + 0.005])
    mujoco.mj_ray(model, data, start, np.array([0, 0, -1.0]), None, 1, -1, geomid)
    below = model.geom(geomid[0]).name
    assert below == "floor" or int(below[4]) > tray
