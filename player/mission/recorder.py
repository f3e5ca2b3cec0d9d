"""``MissionRecorder``: what a mission log holds beyond the runner's states and events.

A tick hook of :class:`~player.mission.driver.MissionDriver`. Numeric series as JSON at
``series_rate`` (decimated from the 1 kHz control rate): the motor command, and while
walking the filtered base velocity, the whole-body QP's solve time and the tick time.
Foxglove's schemas at ``scene_rate``: ``foxglove.FrameTransforms`` (world -> base, base ->
every link, from pinocchio's kinematics of the measured configuration) and
``foxglove.SceneUpdate``: the whole scene drawn so far, every tray with its manway box,
the footholds' buffer and the filter's ellipse and circle (refit when perception updates
them), and each tray's planned and landed footholds. It is re-sent whole at the scene
rate, so a viewer that seeks anywhere in the log finds it; it is encoded again only when
an entity changes, and zstd stores each chunk's repeats for a few bytes each.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.spatial.transform import Rotation

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from player.gait import FootstepPlannerConfig
from player.logging import McapLogger, topics
from player.logging.foxglove import (
    FrameTransformsWriter,
    footholds_entity,
    scene_update,
    tray_entity,
)
from player.messages import MotorCommand, RobotState
from player.mission.driver import MissionDriver
from player.safety import ManwayBarrier, RimBarrier

LANDED_RGBA = (0.55, 0.1, 0.75, 1.0)
PLANNED_RGBA = (1.0, 0.6, 0.0, 0.6)


def _ellipse(barrier: ManwayBarrier, n: int = 64) -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    c, s = math.cos(barrier.yaw), math.sin(barrier.yaw)
    u, w = barrier.semi_axis_long * np.cos(angle), barrier.semi_axis_short * np.sin(angle)
    return barrier.center_in_world + np.column_stack([c * u - s * w, s * u + c * w])


def _circle(barrier: RimBarrier, n: int = 96) -> np.ndarray:
    angle = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    return barrier.center_in_world + barrier.radius * np.column_stack(
        [np.cos(angle), np.sin(angle)]
    )


class MissionRecorder:
    """Records a running mission into ``log``.

    Args:
        log: the mission's log.
        robot: the robot model (the links' kinematics).
        column: the column drawn.
        driver: the mission (its current tray, walk and filter).
        series_rate: [Hz] of the JSON series.
        scene_rate: [Hz] of the transforms and scene updates.
    """

    def __init__(
        self,
        log: McapLogger,
        robot: RobotModel,
        column: ColumnGeometry,
        driver: MissionDriver,
        series_rate: float = 100.0,
        scene_rate: float = 50.0,
    ) -> None:
        self.log, self.robot, self.column, self.driver = log, robot, column, driver
        self.series_period, self.scene_period = 1.0 / series_rate, 1.0 / scene_rate
        self._next_series = self._next_scene = -math.inf
        self._data = robot.model.createData()
        bodies = [k for k, f in enumerate(robot.model.frames) if f.type == pin.FrameType.BODY]
        self._base = next(k for k in bodies if robot.model.frames[k].parentJoint == 1)
        links = [k for k in bodies if k != self._base]
        self._frames = [self._base, *links]
        self._poses = np.zeros((len(self._frames), 4, 4))
        self._tf = FrameTransformsWriter([robot.model.frames[k].name for k in links])
        self._drawn: dict[int, object] = {}  # tray -> the manway barrier drawn
        self._walk: object | None = None
        self._landed: list[np.ndarray] = []
        self._planned: list[np.ndarray] = []
        self._counts = (0, 0)
        self._tray = -1
        self._buffer = FootstepPlannerConfig().manway_buffer
        # The whole scene as last drawn: entity id -> entity, and its encoding, re-sent
        # at the scene rate (so a player seeking anywhere finds it) and rebuilt on change.
        self._entities: dict[str, Any] = {}
        self._scene_message: Any = None
        self._scene_bytes = b""

    def on_tick(self, state: RobotState, command: MotorCommand) -> None:
        """The driver's tick hook."""
        time = state.time
        if time >= self._next_series:
            self._next_series = time + self.series_period
            self.log.log(topics.COMMAND, time, q=command.q, dq=command.dq, kp=command.kp,
                         kd=command.kd, tau=command.tau)  # fmt: skip
            if self.driver.estimator is not None and self.driver.truth is not None:
                truth = self.driver.truth()  # the truth beside the estimate
                self.log.log(topics.TRUTH, time, q=truth.q, v=truth.v)
            stack = self.driver.stack
            if self.driver.walking and stack is not None:
                self.log.log(
                    topics.WALK,
                    time,
                    velocity=stack.walker.velocity,
                    qp_solve_us=float(stack.controller.timings[3] * 1e6),
                    tick_us=self.driver.runner.last_tick_time * 1e6,
                )
        if time >= self._next_scene:
            self._next_scene = time + self.scene_period
            self._transforms(state)
            self._scene(time)

    def _transforms(self, state: RobotState) -> None:
        """world -> base from q, base -> every link from pinocchio's kinematics, batched."""
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, state.q)
        poses = self._poses
        for row, frame in enumerate(self._frames):
            poses[row] = data.oMf[frame].homogeneous
        base_rotation, base_position = poses[0, :3, :3], poses[0, :3, 3]
        # in the base: R_b^T R_i and R_b^T (p_i - p_b)
        rotations = np.einsum("ji,njk->nik", base_rotation, poses[:, :3, :3])
        positions = (poses[:, :3, 3] - base_position) @ base_rotation
        positions[0] = state.q[:3]
        quaternions = Rotation.from_matrix(rotations).as_quat()  # x, y, z, w
        quaternions[0] = state.q[3:7]
        message = self._tf.fill(state.time, positions, quaternions)
        self.log.log_protobuf(topics.TRANSFORMS, state.time, message)

    def _scene(self, time: float) -> None:
        driver, column = self.driver, self.column
        entities = []
        stack = driver.stack
        if stack is not None:
            tray = driver.tray
            barrier = stack.walker.filter.manway
            if barrier is not None and self._drawn.get(tray) is not barrier:
                self._drawn[tray] = barrier
                manway = column.trays[tray].manway
                center = column.manway_center_in_world(tray)[:2]
                entities.append(
                    tray_entity(
                        time,
                        tray,
                        column.center,
                        column.tray_radius,
                        column.trays[tray].height,
                        column.plate_thickness,
                        (center, manway.yaw, manway.length, manway.width),
                        self._buffer,
                        _ellipse(barrier),
                        _circle(stack.walker.filter.rim)
                        if stack.walker.filter.rim
                        else np.zeros((0, 2)),
                    )  # fmt: skip
                )
            if tray != self._tray:  # a new tray: its own footholds
                self._tray, self._landed, self._planned = tray, [], []
        walk = driver.current_walk
        if walk is not None:
            if walk is not self._walk:
                self._walk, self._counts = walk, (0, 0)
            landed, planned = len(walk.landed), len(walk.planned)
            if (landed, planned) != self._counts:
                self._landed += [p for _, p in walk.landed[self._counts[0] :]]
                self._planned += [p for _, p in walk.planned[self._counts[1] :]]
                self._counts = (landed, planned)
                name = f"tray{self._tray}"
                landed_points, planned_points = np.array(self._landed), np.array(self._planned)
                entities.append(
                    footholds_entity(time, f"{name} landed", landed_points, LANDED_RGBA)
                )
                entities.append(
                    footholds_entity(time, f"{name} planned", planned_points, PLANNED_RGBA, 0.02)
                )
        if entities:
            self._entities.update((entity.id, entity) for entity in entities)
            self._scene_message = scene_update(self._entities.values())
            self._scene_bytes = self._scene_message.SerializeToString()
        if self._scene_message is not None:
            self.log.log_protobuf(topics.SCENE, time, self._scene_message, self._scene_bytes)
