"""``KnotFunctions``: the per-knot CasADi functions the collocation NLP calls.

Built once on SX from :class:`trajopt.dynamics.RobotDynamics` and expanded, so every knot
of every phase calls the same small graphs (their derivatives are generated once).

Contacts are the points of the foot spheres and of the roller wheel that touch a plate
(the ball or wheel centre minus its radius along world z), as material points of the
calf or wheel body. For a body with LOCAL_WORLD_ALIGNED Jacobian ``(J_v, J_w)`` at its
centre, the contact point ``p_c = p - r e_z`` has

.. math::

    \\dot p_c = (J_v + r [e_z]_\\times J_w) v =: J_c v,

so the dynamics residual is

.. math::

    r(q, v, a, \\tau, f) = \\mathrm{rnea}(q, v, a) - S^T \\tau - \\sum_c J_c(q)^T f_c,

with ``f_c`` the world-frame force on the robot. The wheel's ``J_w`` includes the passive
wheel joint, so ``J_c v = 0`` tangentially is rolling without slip (the axle's speed
equals the wheel's spin times r) and ``J_c^T f`` loads the free wheel joint, which has no
torque: a passive roller transmits (almost) no force along its rolling direction.
"""

from __future__ import annotations

import casadi as cs
import numpy as np

from models import RobotModel
from models.robot_description import FOOT_FRAMES, FOOT_RADIUS, WHEEL_RADIUS
from trajopt.collision_spheres import COVERS
from trajopt.dynamics import RobotDynamics
from trajopt.scene import squared_distance_to_box, upper_plate_boxes

CONTACTS: tuple[str, ...] = (*FOOT_FRAMES, "wheel")
WHEEL_BODY_FRAME = "arm_wheel"  # origin on the axle, y along the axle
FORK_FRAME = "arm_fork"  # x from the wrist towards the wheel


def _contact_frames_and_radii() -> list[tuple[str, float]]:
    return [(f, FOOT_RADIUS) for f in FOOT_FRAMES] + [(WHEEL_BODY_FRAME, WHEEL_RADIUS)]


class KnotFunctions:
    """CasADi functions of one knot.

    Attributes:
        nq, nv, na: sizes of q, v and the actuated torques.
        dynamics_residual: ``(q, v, a, tau (na,), f (3, 5)) -> (nv,)`` [N, N m].
        contact_points: ``(q, v) -> (P (3, 5) [m], Pdot (3, 5) [m/s])`` of the contact
            material points, columns in :data:`CONTACTS` order.
        collision: ``(q, geometry (4,), margin, far_wall) -> (n_spheres, 5)`` clearances
            of :data:`trajopt.collision_spheres.COLLISION_SPHERES` (``far_wall`` [m]: how
            far the far box rises above the plate): for the four
            upper-plate boxes ``d^2 - (r + m)^2`` [m^2], for the lower plate
            ``p_z + s - r - m`` [m]; each must be >= 0.
        collisions: ``{cover: function}``, the same for each cover of
            :data:`trajopt.collision_spheres.COVERS` (``collision`` is ``"fine"``).
        orientation: ``q -> (axle_z, fork_x_z)``: world z of the wheel axle and of the fork.
        center_of_mass: ``q -> (3,)`` [m].
        integrate: ``(q, dv) -> q``.
        difference: ``(q0, q1) -> dv``.
        total_mass: [kg] the robot's mass.
        gravity: [m/s^2] magnitude of the robot model's gravity (pinocchio's
            ``model.gravity``, the one the dynamics residual uses).
        weight: [N] ``total_mass * gravity``, the scale of the NLP's contact forces.
    """

    def __init__(self, robot: RobotModel, dynamics: RobotDynamics | None = None) -> None:
        """Build the functions for ``robot`` (and its CasADi dynamics, built if not given)."""
        dyn = dynamics or RobotDynamics.from_robot_model(robot)
        self.nq, self.nv = dyn.nq, dyn.nv
        self.na = len(robot.actuated_joint_names)
        q = cs.SX.sym("q", self.nq)
        v = cs.SX.sym("v", self.nv)
        a = cs.SX.sym("a", self.nv)
        tau = cs.SX.sym("tau", self.na)
        f = cs.SX.sym("f", 3, len(CONTACTS))
        geometry = cs.SX.sym("geometry", 4)
        margin = cs.SX.sym("margin")
        far_wall = cs.SX.sym("far_wall")
        ez = cs.DM([0.0, 0.0, 1.0])
        skew_ez = cs.DM([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])

        points, velocities, jacobians = [], [], []
        for frame, radius in _contact_frames_and_radii():
            J = dyn.frame_jacobian(frame)(q)
            Jc = J[0:3, :] + radius * (skew_ez @ J[3:6, :])
            position = dyn.frame_placement(frame)(q)[0]
            points.append(position - radius * ez)
            velocities.append(Jc @ v)
            jacobians.append(Jc)
        S = cs.DM(robot.selection)
        residual = dyn.inverse_dynamics(q, v, a) - S.T @ tau
        for c, Jc in enumerate(jacobians):
            residual -= Jc.T @ f[:, c]
        self.dynamics_residual = cs.Function(
            "dynamics_residual",
            [q, v, a, tau, f],
            [residual],
            ["q", "v", "a", "tau", "f"],
            ["residual"],
        ).expand()
        self.contact_points = cs.Function(
            "contact_points",
            [q, v],
            [cs.horzcat(*points), cs.horzcat(*velocities)],
            ["q", "v"],
            ["P", "Pdot"],
        ).expand()

        boxes = upper_plate_boxes(geometry, far_wall)
        # Each cover's clearances share each body's kinematics: merging common
        # subexpressions ("cse") cuts the fine cover's instructions by more than half and
        # shortens the build of either cover's NLP (docs/trajopt-tuning.md).
        self.collisions: dict[str, cs.Function] = {}
        for cover, spheres in COVERS.items():
            rows = []
            for sphere in spheres:
                position, rotation = dyn.frame_placement(sphere.frame)(q)
                centre = position + rotation @ cs.DM(sphere.offset)
                clear = sphere.radius + margin
                row = [squared_distance_to_box(centre, c, h) - clear**2 for c, h in boxes]
                row.append(centre[2] + geometry[0] - clear)
                rows.append(cs.horzcat(*row))
            self.collisions[cover] = cs.Function(
                f"collision_{cover}",
                [q, geometry, margin, far_wall],
                [cs.vertcat(*rows)],
                ["q", "geometry", "margin", "far_wall"],
                ["clearance"],
                {"cse": True},
            )
        self.collision = self.collisions["fine"]

        axle = dyn.frame_placement(WHEEL_BODY_FRAME)(q)[1][:, 1]
        fork = dyn.frame_placement(FORK_FRAME)(q)[1][:, 0]
        self.orientation = cs.Function(
            "orientation", [q], [cs.vertcat(axle[2], fork[2])], ["q"], ["axle_z_fork_z"]
        ).expand()
        self.center_of_mass = dyn.center_of_mass
        self.integrate = dyn.integrate
        self.difference = dyn.difference
        self.total_mass = float(sum(j.mass for j in dyn.tree.joints))
        self.gravity = float(np.linalg.norm(dyn.tree.gravity))
        self.weight = self.total_mass * self.gravity

    def contact_points_numeric(self, q: np.ndarray) -> np.ndarray:
        """Contact points (3, 5) [m] at ``q``, for boundary poses and tests."""
        return np.asarray(self.contact_points(q, np.zeros(self.nv))[0])
