"""The committed plans, replayed without physics, keep the robot out of the plates.

Every millisecond of each library trajectory (sampled as the player samples it, mapped to
the world for tray 0) is posed in the MuJoCo scene, and MuJoCo's own collision detection
checks the robot's collision primitives against the plates. Only the contact geoms (the
foot spheres and the roller wheel) may touch. A plan that fails here cannot play: the
controller would have to push a leg through steel.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

import library
from models import RobotModel, default_column
from models.mujoco_scene import ROOT_JOINT, build_scene
from models.state_conversion import StateConversion

PENETRATION_MAX = 0.001  # [m] deepest overlap allowed between a non-contact geom and a plate
STEP = 0.001  # [s] replay step


def deepest_plate_overlap(name: str) -> tuple[float, str, float]:
    """(deepest overlap [m], geom, time [s]) of a non-contact geom with a plate."""
    robot, column = RobotModel(), default_column()
    trajectory = library.trajectory_in_world(library.load(name), column, 0)
    sampler = library.TrajectorySampler(trajectory)
    q, v, tau = sampler.buffers()
    model = build_scene(column)
    data = mujoco.MjData(model)
    conversion = StateConversion.from_mujoco(robot, model, ROOT_JOINT)
    contact_geoms = {
        g
        for g in range(model.ngeom)
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        or "wheel" in model.body(model.geom_bodyid[g]).name
    }
    worst = (0.0, "", 0.0)
    for t in np.arange(trajectory.start_time, trajectory.end_time, STEP):
        sampler.sample(t, q, v, tau)
        data.qpos[:] = conversion.q_to_qpos(q)
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        for contact in data.contact[: data.ncon]:
            g1, g2 = int(contact.geom1), int(contact.geom2)
            robot_geom = g2 if model.geom_bodyid[g1] == 0 else g1
            world = 0 in (model.geom_bodyid[g1], model.geom_bodyid[g2])
            if world and robot_geom not in contact_geoms and -contact.dist > worst[0]:
                worst = (
                    -float(contact.dist),
                    model.geom(robot_geom).name,
                    t - trajectory.start_time,
                )
    return worst


@pytest.mark.parametrize("name", ["down", "up"])
def test_plan_keeps_every_body_out_of_the_plates(name: str) -> None:
    depth, geom, t = deepest_plate_overlap(name)
    assert depth <= PENETRATION_MAX, (
        f"{name}: {geom} {depth * 1e3:.1f} mm inside a plate at t = {t:.2f} s"
    )
