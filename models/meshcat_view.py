"""Meshcat view of the robot in the column (visualisation only; nothing imports it at run time).

The robot is drawn with its meshes by pinocchio's ``MeshcatVisualizer``; the plates as
triangle meshes of the same convex pieces MuJoCo collides with.
"""

from __future__ import annotations

import math

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mt
import numpy as np
from meshcat.animation import Animation
from pinocchio.visualize import MeshcatVisualizer

from models.column import ColumnGeometry
from models.mujoco_scene import PLATE_RGBA, STUD_RGBA, plate_pieces
from models.robot_model import RobotModel

CAMERA_OFFSET = (-1.1, -0.9, 0.7)  # [m] from the base: behind, to the right, above
BODY_RGBA = (0.2, 0.4, 0.9, 1.0)  # the light robot's trunk and legs
ARM_RGBA = (1.0, 0.45, 0.0, 1.0)  # ... and its arm (orange, as in the meshes)


def _rgb(rgba: tuple[float, ...]) -> int:
    r, g, b = (int(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def _prism(polygon: np.ndarray, top: float, thickness: float) -> mg.TriangularMeshGeometry:
    """A convex polygon (k, 2) extruded downwards from height ``top`` [m]."""
    k = len(polygon)
    upper = np.column_stack([polygon, np.full(k, top)])
    lower = upper - [0.0, 0.0, thickness]
    vertices = np.vstack([upper, lower])
    faces = [[0, i, i + 1] for i in range(1, k - 1)]
    faces += [[k, k + i + 1, k + i] for i in range(1, k - 1)]
    for i in range(k):
        j = (i + 1) % k
        faces += [[i, k + i, j], [j, k + i, k + j]]
    return mg.TriangularMeshGeometry(vertices, np.array(faces))


class ColumnViewer:
    """A Meshcat scene of the column and the robot.

    Args:
        column: the column to draw.
        robot: the robot model (built if not given).
        zmq_url: an existing meshcat-server to use; a new one is started if ``None``.
        light: draw the robot with its collision shapes instead of its meshes (for pages
            saved to a file, e.g. a mission's replay).
    """

    def __init__(
        self,
        column: ColumnGeometry,
        robot: RobotModel | None = None,
        zmq_url: str | None = None,
        light: bool = False,
    ) -> None:
        self.column = column
        self.robot = robot or RobotModel()
        self.viewer = meshcat.Visualizer(zmq_url=zmq_url) if zmq_url else meshcat.Visualizer()
        self._draw_column()
        # light: the collision shapes (boxes, cylinders, spheres) stand in for the meshes,
        # so a saved page is kilobytes, not the meshes' 27 MB
        shapes = self.robot.visual_model
        if light:
            shapes = self.robot.collision_model.copy()
            for shape in shapes.geometryObjects:
                arm = shape.name.startswith("arm")
                shape.meshColor = np.array(ARM_RGBA if arm else BODY_RGBA)
        self.robot_view = MeshcatVisualizer(self.robot.model, self.robot.collision_model, shapes)
        self.robot_view.initViewer(viewer=self.viewer, loadModel=False)
        self.robot_view.loadViewerModel(rootNodeName="robot")

    @property
    def url(self) -> str:
        """The address to open in a browser."""
        return self.viewer.url()

    def _draw_column(self) -> None:
        plate = mg.MeshLambertMaterial(color=_rgb(PLATE_RGBA))
        stud = mg.MeshLambertMaterial(color=_rgb(STUD_RGBA))
        for tray in self.column.trays:
            node = self.viewer["column"][f"tray{tray.index}"]
            for k, polygon in enumerate(plate_pieces(self.column, tray.index)):
                node[f"plate{k}"].set_object(
                    _prism(polygon, tray.height, self.column.plate_thickness), plate
                )
            for k, (x, y) in enumerate(tray.studs):
                cylinder = mg.Cylinder(self.column.stud_height, self.column.stud_radius)
                node[f"stud{k}"].set_object(cylinder, stud)
                pose = mt.translation_matrix(
                    [
                        self.column.center[0] + x,
                        self.column.center[1] + y,
                        tray.height + self.column.stud_height / 2,
                    ]
                )
                node[f"stud{k}"].set_transform(pose @ mt.rotation_matrix(math.pi / 2, [1, 0, 0]))

    def display(self, q: np.ndarray) -> None:
        """Show the robot at configuration q (pinocchio order)."""
        self.robot_view.display(q)

    def frame_robot(
        self, q: np.ndarray, offset: tuple[float, float, float] = CAMERA_OFFSET
    ) -> None:
        """Point Meshcat's camera at the robot's base in configuration ``q`` from ``offset``
        [m] (world x, y, z from the base), and hide the ground grid (at z = 0 it would cut
        through the column). Meshcat's own default looks at the world origin from beside
        it, below the top plate, with the robot a few pixels tall."""
        target = np.asarray(q[:3], dtype=float)
        self.viewer["/Cameras/default"].set_transform(mt.translation_matrix(target))
        x, y, z = offset
        # the camera node sits in Meshcat's y-up frame: world (x, y, z) is (x, z, -y) there
        self.viewer["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])
        self.viewer["/Grid"].set_property("visible", False)

    def replay_html(self, configurations: np.ndarray, fps: float) -> str:
        """A self-contained HTML page (Meshcat's static page, three.js inlined) that plays
        the robot through ``configurations`` (k, nq) at ``fps`` [Hz], offline."""
        animation = Animation(default_framerate=fps)
        view = self.robot_view
        live = view.viewer
        try:
            for k, q in enumerate(configurations):
                with animation.at_frame(self.viewer, k) as frame:
                    view.viewer = frame  # pinocchio writes the placements into the frame
                    view.display(q)
        finally:
            view.viewer = live
        self.viewer.set_animation(animation, play=True, repetitions=1)
        return self.viewer.static_html()

    def draw_arrow(
        self,
        name: str,
        origin: np.ndarray,
        vector: np.ndarray,
        color: int = 0xFF2020,
        scale: float = 0.004,
    ) -> None:
        """Draw (or move) a line from ``origin`` along ``vector`` [m] (e.g. a force [N] x scale)."""
        points = np.column_stack([origin, origin + scale * np.asarray(vector)]).astype(np.float32)
        self.viewer["arrows"][name].set_object(
            mg.Line(mg.PointsGeometry(points), mg.LineBasicMaterial(color=color, linewidth=3))
        )
