"""Foxglove's well-known schemas (``foxglove_schemas_protobuf``), built from the player's
numbers so Foxglove shows a mission log without ROS: ``foxglove.Log`` for events,
``foxglove.FrameTransforms`` for the robot's links, ``foxglove.SceneUpdate`` for the column,
the barriers and the footholds. Pure message building; :class:`McapLogger` writes them.

Frames: ``world`` (the column's; z up), ``base`` (the trunk), and one frame per robot link
named as in the robot model.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CubePrimitive_pb2 import CubePrimitive
from foxglove_schemas_protobuf.CylinderPrimitive_pb2 import CylinderPrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
from foxglove_schemas_protobuf.Log_pb2 import Log
from foxglove_schemas_protobuf.Point3_pb2 import Point3
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.SpherePrimitive_pb2 import SpherePrimitive
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp
from numpy.typing import ArrayLike

_ERRORS = ("fault", "behaviour failed")


def stamp(time: float) -> Timestamp:
    """A protobuf timestamp of ``time`` [s] robot time."""
    seconds = int(math.floor(time))
    return Timestamp(seconds=seconds, nanos=int(round((time - seconds) * 1e9)) % 1_000_000_000)


def foxglove_log(time: float, text: str, fields: dict) -> Log:
    """An event as a ``foxglove.Log``: faults as errors, a halt as a warning."""
    level = Log.ERROR if text in _ERRORS else Log.INFO
    if text == "state" and fields.get("state") == "halt":
        level = Log.WARNING
    detail = ", ".join(
        f"{k}={v}" for k, v in fields.items() if isinstance(v, str | int | float | bool)
    )
    return Log(
        timestamp=stamp(time),
        level=level,
        message=f"{text}: {detail}" if detail else text,
        name="player",
    )


def transform(
    time: float, parent: str, child: str, translation: ArrayLike, xyzw: ArrayLike
) -> FrameTransform:
    """One ``foxglove.FrameTransform``: ``child``'s pose in ``parent`` ([m], quaternion)."""
    x, y, z, w = (float(c) for c in np.asarray(xyzw))
    translation = np.asarray(translation, dtype=float)
    return FrameTransform(
        timestamp=stamp(time),
        parent_frame_id=parent,
        child_frame_id=child,
        translation=Vector3(
            x=float(translation[0]), y=float(translation[1]), z=float(translation[2])
        ),  # fmt: skip
        rotation=Quaternion(x=x, y=y, z=z, w=w),
    )


def frame_transforms(
    time: float, q: np.ndarray, links: Iterable[tuple[str, np.ndarray, np.ndarray]]
) -> FrameTransforms:
    """world -> base from the configuration ``q`` (pinocchio: x, y, z, qx, qy, qz, qw, ...)
    and base -> each link from ``links`` (name, [m] (3,), quaternion xyzw (4,))."""
    message = FrameTransforms(transforms=[transform(time, "world", "base", q[:3], q[3:7])])
    message.transforms.extend(transform(time, "base", n, p, r) for n, p, r in links)
    return message


class FrameTransformsWriter:
    """One ``foxglove.FrameTransforms`` message (world -> base, base -> each of ``links``)
    built once and refilled in place: building 28 nested messages afresh cost 260 us a
    time, refilling about a fifth of that.

    Args:
        links: the link frames' names, in the order their poses will be given.
    """

    def __init__(self, links: Sequence[str]) -> None:
        self.message = FrameTransforms(
            transforms=[transform(0.0, "world", "base", (0, 0, 0), (0, 0, 0, 1))]
            + [transform(0.0, "base", name, (0, 0, 0), (0, 0, 0, 1)) for name in links]
        )

    def fill(self, time: float, positions: np.ndarray, quaternions: np.ndarray) -> FrameTransforms:
        """The message at ``time`` [s] with the base's pose in the world and the links' in
        the base: ``positions`` [m] (1 + n, 3), ``quaternions`` xyzw (1 + n, 4), base first."""
        seconds = int(math.floor(time))
        nanos = int(round((time - seconds) * 1e9)) % 1_000_000_000
        for item, p, r in zip(
            self.message.transforms, positions.tolist(), quaternions.tolist(), strict=True
        ):
            item.timestamp.seconds, item.timestamp.nanos = seconds, nanos
            t, o = item.translation, item.rotation
            t.x, t.y, t.z = p
            o.x, o.y, o.z, o.w = r
        return self.message


def _color(rgba: Sequence[float]) -> Color:
    return Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3])


def _pose(x: float, y: float, z: float, yaw: float = 0.0) -> Pose:
    return Pose(
        position=Vector3(x=x, y=y, z=z),
        orientation=Quaternion(z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
    )


def _loop(points: np.ndarray, z: float, rgba: Sequence[float], width: float) -> LinePrimitive:
    return LinePrimitive(
        type=LinePrimitive.LINE_LOOP,
        pose=_pose(0.0, 0.0, 0.0),
        thickness=width,
        points=[Point3(x=float(p[0]), y=float(p[1]), z=z) for p in points],
        color=_color(rgba),
    )


def tray_entity(
    time: float,
    index: int,
    center: Sequence[float],
    radius: float,
    height: float,
    thickness: float,
    manway: tuple[ArrayLike, float, float, float],
    buffer: float,
    ellipse: np.ndarray,
    circle: np.ndarray,
) -> SceneEntity:
    """Tray ``index``: the plate (a disc), the manway box (``manway``: centre [m] (2,), yaw
    [rad], length, width [m]) and its foothold buffer, and the filter's ellipse and circle
    (closed polylines [m] (k, 2) on the plate's surface). Lasts for the whole log."""
    hole, yaw, length, width = manway
    mx, my = (float(v) for v in np.asarray(hole))
    top = height + 0.002
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * 0.5
    rotation = np.array([[c, -s], [s, c]])

    def box(grow: float) -> np.ndarray:
        return (half * [length + 2 * grow, width + 2 * grow]) @ rotation.T + [mx, my]

    return SceneEntity(
        timestamp=stamp(time),
        frame_id="world",
        id=f"tray{index}",
        cylinders=[
            CylinderPrimitive(
                pose=_pose(float(center[0]), float(center[1]), height - thickness / 2),
                size=Vector3(x=2 * radius, y=2 * radius, z=thickness),
                bottom_scale=1.0,
                top_scale=1.0,
                color=_color((0.6, 0.6, 0.62, 0.5)),
            )
        ],
        cubes=[
            CubePrimitive(
                pose=_pose(mx, my, height, yaw),
                size=Vector3(x=length, y=width, z=thickness * 1.2),
                color=_color((0.1, 0.1, 0.1, 0.9)),
            )
        ],
        lines=[
            _loop(box(buffer), top, (0.9, 0.1, 0.1, 1.0), 0.006),
            _loop(ellipse, top, (0.1, 0.7, 0.2, 1.0), 0.006),
            _loop(circle, top, (0.1, 0.5, 0.9, 1.0), 0.006),
        ],
    )


def footholds_entity(
    time: float, name: str, points: np.ndarray, rgba: Sequence[float], size: float = 0.025
) -> SceneEntity:
    """Foothold points [m] (k, 3), world, as spheres (one entity, replaced when sent again)."""
    return SceneEntity(
        timestamp=stamp(time),
        frame_id="world",
        id=name,
        spheres=[
            SpherePrimitive(
                pose=_pose(float(p[0]), float(p[1]), float(p[2])),
                size=Vector3(x=size, y=size, z=size),
                color=_color(rgba),
            )
            for p in points
        ],
    )


def scene_update(entities: Iterable[SceneEntity]) -> SceneUpdate:
    """A ``foxglove.SceneUpdate`` adding or replacing ``entities``."""
    return SceneUpdate(entities=list(entities))
