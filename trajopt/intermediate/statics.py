r"""Feed-forward torques and contact forces of a quasi-static motion.

At each sample the robot is taken as static: the contact forces :math:`f` (world axes, at
the foot sphere centres and the wheel centre) are the least-norm ones that carry gravity,

.. math::

    f = \arg\min \sum_i \|f_i\|^2 / a_i^2 \quad \text{s.t.} \quad J_{c,b}^\top f = g_b,

(:math:`g` pinocchio's generalised gravity, :math:`J_{c,b}` the contacts' translation
Jacobian columns of the floating base; :math:`a_i \in (0, 1]` a limb's load share,
ramped to ~0 before it lifts off and back to 1 after it lands), and the joint torques are
the actuated rows of :math:`g - J_c^\top f`, the same model the player's gravity
feed-forward uses. Inertial terms are left out: the motions are slow (min-jerk segments
of 0.16-2 s).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import library
from models import RobotModel
from trajopt.intermediate.limb_places import WHEEL_BODY
from trajopt.intermediate.sequence_problem import LIMBS

MIN_SHARE = 0.02  # [-] a limb being unloaded still carries ~share^2 of an equal share
# the library's name of each limb's contact, LIMBS order
LIBRARY_CONTACT = {"wheel": "wheel_contact", **{leg: f"{leg}_foot" for leg in LIMBS[1:]}}


def static_torques_and_forces(
    robot: RobotModel,
    q: np.ndarray,
    grounded: list[frozenset[str]],
    shares: list[np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(tau (N, n_act) [N m or N], forces (N, 5, 3) [N], library contact order) of samples
    ``q`` (N, nq) with the limbs ``grounded[k]`` on the ground at sample ``k``, each
    weighted by its load share ``shares[k]`` (5,) in (0, 1] (LIMBS order; default 1)."""
    model = robot.model
    data = model.createData()
    act = robot.actuated_v_indices
    frames = {
        "wheel": model.getFrameId(WHEEL_BODY),
        **{leg: robot.frame_id(f"{leg}_foot") for leg in LIMBS[1:]},
    }
    column = {name: i for i, name in enumerate(library.CONTACT_NAMES)}
    tau = np.zeros((len(q), act.size))
    forces = np.zeros((len(q), len(library.CONTACT_NAMES), 3))
    for k, (qk, down) in enumerate(zip(q, grounded, strict=True)):
        gravity = pin.computeGeneralizedGravity(model, data, qk)
        limbs = [limb for limb in LIMBS if limb in down]
        if not limbs:
            raise ValueError(f"sample {k}: no limb on the ground")
        pin.computeJointJacobians(model, data, qk)
        pin.updateFramePlacements(model, data)
        J = np.vstack(
            [
                pin.getFrameJacobian(model, data, frames[limb], pin.LOCAL_WORLD_ALIGNED)[:3]
                for limb in limbs
            ]
        )
        # weighted least norm: min sum_i ||f_i||^2 / a_i^2, a_i the share (>= MIN_SHARE)
        a = (
            np.ones(len(limbs))
            if shares is None
            else np.array([max(float(shares[k][LIMBS.index(limb)]), MIN_SHARE) for limb in limbs])
        )
        scale = np.repeat(a, 3)
        A = J[:, :6].T * scale  # f = scale * y, y the least-norm solution of A y = g_b
        f = scale * np.linalg.lstsq(A, gravity[:6], rcond=None)[0]
        tau[k] = (gravity - J.T @ f)[act]
        for i, limb in enumerate(limbs):
            forces[k, column[LIBRARY_CONTACT[limb]]] = f[3 * i : 3 * i + 3]
    return tau, forces
