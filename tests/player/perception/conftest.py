"""Scenes, views and truths shared by the perception tests.

Rendering needs ``MUJOCO_GL=egl`` on a machine without a display; it is set here as a
default before MuJoCo's GL context is first created.
"""

from __future__ import annotations

import math
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from models.column import ColumnGeometry, column_from_dict, default_column  # noqa: E402
from models.mujoco_scene import ROOT_JOINT, build_scene  # noqa: E402
from models.robot_model import RobotModel  # noqa: E402
from models.state_conversion import StateConversion  # noqa: E402
from player.backends.depth_renderer import DepthRenderer  # noqa: E402
from player.perception import transform_camera_to_world  # noqa: E402


@dataclass
class View:
    """One clean render and the camera pose the player would use with it."""

    clean: np.ndarray
    transform_camera_to_world: np.ndarray
    transform_from_mujoco: np.ndarray


class Scene:
    """A column in MuJoCo with a depth renderer; places the robot and renders."""

    def __init__(self, column: ColumnGeometry, robot: RobotModel) -> None:
        self.column = column
        self.robot = robot
        self.model = build_scene(column)
        self.data = mujoco.MjData(self.model)
        self.conversion = StateConversion.from_mujoco(robot, self.model, ROOT_JOINT)
        self.renderer = DepthRenderer(self.model)

    def view(self, x: float, y: float, yaw: float, tray: int = 0) -> View:
        """Stand the robot at world (x, y, yaw) on ``tray`` (kinematics only) and render."""
        q = self.robot.standing_configuration(
            x, y, yaw, ground_height=self.column.trays[tray].height
        )
        self.data.qpos[:] = self.conversion.q_to_qpos(q)
        mujoco.mj_forward(self.model, self.data)
        return View(
            self.renderer.render(self.data),
            transform_camera_to_world(self.robot, q),
            self.renderer.transform_camera_to_world(self.data),
        )

    def facing_manway(
        self, tray: int, distance: float, offset: float = 0.0, yaw_error: float = 0.0
    ) -> tuple[float, float, float]:
        """Base pose (x, y, yaw) at ``distance`` [m] from tray ``tray``'s manway centre,
        across its long side, shifted ``offset`` [m] along it, turned ``yaw_error`` [rad]."""
        manway = self.column.trays[tray].manway
        center = self.column.manway_center_in_world(tray)[:2]
        # Face the hole from the side of the tray centre.
        facing = manway.yaw - 0.5 * math.pi
        direction = np.array([math.cos(facing), math.sin(facing)])
        if direction @ (center - np.asarray(self.column.center)) < 0.0:
            facing += math.pi
            direction = -direction
        along = np.array([math.cos(manway.yaw), math.sin(manway.yaw)])
        base = center - distance * direction + offset * along
        return float(base[0]), float(base[1]), facing + yaw_error


def modified_column() -> ColumnGeometry:
    """Three trays whose manways are moved and rotated away from the default layout."""
    return column_from_dict(
        {
            "robot_start": ["-18 in", "-4 in", "0 deg"],
            "trays": [
                {
                    "manway_center": ["9 in", "3 in"],
                    "manway_yaw": "75 deg",
                    "studs": [["-26 in", "-14 in"], ["-26 in", "14 in"]],
                },
                {
                    "manway_center": ["-8 in", "-4 in"],
                    "manway_yaw": "110 deg",
                    "studs": [["24 in", "-12 in"], ["24 in", "12 in"]],
                },
                {
                    "manway_center": ["10 in", "0 in"],
                    "manway_yaw": "90 deg",
                    "studs": [["-28 in", "0 in"]],
                },
            ],
        },
        source="<modified test column>",
    )


@pytest.fixture(scope="session")
def robot() -> RobotModel:
    return RobotModel()


@pytest.fixture(scope="session")
def default_scene(robot: RobotModel) -> Scene:
    return Scene(default_column(), robot)


@pytest.fixture(scope="session")
def modified_scene(robot: RobotModel) -> Scene:
    return Scene(modified_column(), robot)


def vertex_error(vertices_in_world: np.ndarray, truth_xy: np.ndarray) -> float:
    """Largest x-y distance [m] between estimated and true corners, best cyclic match."""
    return min(
        float(np.linalg.norm(np.roll(vertices_in_world[:, :2], k, axis=0) - truth_xy, axis=1).max())
        for k in range(4)
    )
