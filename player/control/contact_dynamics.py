"""``ContactDynamics``: the rigid-body terms the inverse-dynamics QP needs, in fixed buffers.

For the state (q, v) it fills

.. math::

    M(q) \\in \\mathbb{R}^{n_v \\times n_v}, \\quad M^{-1}(q), \\quad
    h(q, v) = C(q, v) v + g(q), \\quad
    J_c(q) = \\begin{bmatrix} J_1 \\\\ \\vdots \\\\ J_4 \\end{bmatrix}, \\quad
    \\dot J_c v = \\begin{bmatrix} \\ddot p_1 |_{\\ddot q = 0} \\\\ \\vdots \\end{bmatrix}

with :math:`J_i` (3, nv) the linear Jacobian of foot ``i``'s sphere centre in the
LOCAL_WORLD_ALIGNED frame (so :math:`\\dot p_i = J_i v` is its world velocity) and
:math:`\\dot J_i v` its classical (not spatial) acceleration at zero joint acceleration.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ContactDynamics:
    """Mass matrix, nonlinear effects and foot Jacobians of one robot, updated in place.

    Args:
        robot: the robot model; its own pinocchio ``Data`` is created here, once.

    Attributes:
        M: (nv, nv) joint-space inertia [kg, kg m, kg m^2].
        Minv: (nv, nv) its inverse, from pinocchio's articulated-body pass (cheaper than a
            dense factorisation of M at this size).
        h: (nv,) Coriolis, centrifugal and gravity terms [N, N m].
        J: (12, nv) stacked foot Jacobians, rows 3 i .. 3 i + 2 for foot i [m / rad or -].
        Jdot_v: (12,) stacked :math:`\\dot J_i v` [m/s^2].
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.foot_ids = tuple(robot.frame_id(f) for f in robot.foot_frames)
        nv, nf = robot.nv, len(self.foot_ids)
        self.M = np.zeros((nv, nv))
        self.Minv = np.zeros((nv, nv))
        self.h = np.zeros(nv)
        self.J = np.zeros((3 * nf, nv))
        self.Jdot_v = np.zeros(3 * nf)
        self._zero_acceleration = np.zeros(nv)

    def update(self, q: np.ndarray, v: np.ndarray) -> None:
        """Recompute every term at configuration q (nq,) and velocity v (nv,)."""
        model, data = self.model, self.data
        self.Minv[:] = pin.computeMinverse(model, data, q)  # first: it reuses data's buffers
        pin.forwardKinematics(model, data, q, v, self._zero_acceleration)
        self.M[:] = pin.crba(model, data, q)
        self.h[:] = pin.nonLinearEffects(model, data, q, v)
        pin.computeJointJacobians(model, data)
        for i, frame in enumerate(self.foot_ids):
            rows = slice(3 * i, 3 * i + 3)
            self.J[rows] = pin.getFrameJacobian(model, data, frame, _LWA)[:3]
            self.Jdot_v[rows] = pin.getFrameClassicalAcceleration(model, data, frame, _LWA).linear

    @property
    def position_feet_in_world(self) -> np.ndarray:
        """(4, 3) [m] foot-sphere centres at the last update, as a new array.

        Computed on access from the last update's kinematics: the controller does not need
        them, so the 1 kHz tick does not pay for them.
        """
        model, data = self.model, self.data
        return np.array(
            [pin.updateFramePlacement(model, data, frame).translation for frame in self.foot_ids]
        )
