r"""``place_limb``: a limb's joints that put its contact point at a point, by pinocchio.

A bounded nonlinear least-squares problem on the limb's own joints (the base and the other
limbs fixed), solved by SciPy's trust-region-reflective method within the model's joint
limits:

.. math::

    \min_{q_l \in [\underline q_l, \overline q_l]}
    \|p(q_l) - p^\star\|^2 + \rho^2 \|q_l - q_{\mathrm{pref}}\|^2
    + \kappa^2 (x_{\mathrm{fork}} \cdot e_z + 1)^2,

:math:`p` the contact point (pinocchio forward kinematics) and the small :math:`\rho`
choosing among the arm's postures (4 joints for 3 coordinates) the one nearest the
preferred; for the arm, the :math:`\kappa` term keeps the fork pointing down at the wheel,
so that it stays clear of the plate the wheel is on (its x axis
:math:`x_{\mathrm{fork}}` along :math:`-e_z`), and a second solve without it then puts
the wheel on the point exactly. Several seeds (the given joints, the preferred ones,
extra ones) are tried and the best kept.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from models import RobotModel
from trajopt.exceptions import ReachError
from trajopt.intermediate.limb_places import WHEEL_BODY, limb_q_indices

IK_TOLERANCE = 5e-4  # [m] the largest contact-point error accepted
POSTURE_WEIGHT = 1e-3  # [m/rad] rho
FORK_WEIGHT = 0.03  # [m] kappa: the arm's fork kept pointing down (its x axis along -z)
FORK_FRAME = "arm_fork"


def _frame(robot: RobotModel, limb: str) -> int:
    return robot.model.getFrameId(WHEEL_BODY if limb == "wheel" else f"{limb}_foot")


def place_limb(
    robot: RobotModel,
    q: np.ndarray,
    limb: str,
    point: np.ndarray,
    preferred: np.ndarray | None = None,
    seeds: Sequence[np.ndarray] = (),
    what: str = "",
    fork_down: bool = True,
) -> np.ndarray:
    """A copy of ``q`` with ``limb``'s joints moved so its contact point is at ``point``.

    Args:
        robot: the model.
        q: (nq,) configuration (its base and other limbs are kept; its limb joints are
            the first seed).
        limb: one of ``wheel, FL, FR, RL, RR``.
        point: [m] (3,) target of the contact point (foot sphere centre, wheel centre),
            in the frame of ``q``'s base pose.
        preferred: the limb's preferred joints; default its joints in ``q``.
        seeds: more starting joints to try.
        what: context for the error message (the entry and step).
        fork_down: for the arm, keep its fork pointing down (else only the posture).

    Raises:
        ReachError: the point is not reached within :data:`IK_TOLERANCE`; the message
            names the limb, the point and the remaining error.
    """
    model = robot.model
    data = model.createData()
    qi = limb_q_indices(robot, limb)
    lower, upper = model.lowerPositionLimit[qi], model.upperPositionLimit[qi]
    frame = _frame(robot, limb)
    work = q.copy()
    pref = work[qi].copy() if preferred is None else np.asarray(preferred, dtype=float)

    fork = model.getFrameId(FORK_FRAME) if limb == "wheel" else -1
    with_fork = [fork >= 0 and fork_down]

    def residual(x: np.ndarray) -> np.ndarray:
        work[qi] = x
        pin.forwardKinematics(model, data, work)
        pin.updateFramePlacement(model, data, frame)
        terms = [data.oMf[frame].translation - point, POSTURE_WEIGHT * (x - pref)]
        if with_fork[0]:
            pin.updateFramePlacement(model, data, fork)
            terms.append([FORK_WEIGHT * (data.oMf[fork].rotation[2, 0] + 1.0)])
        return np.concatenate(terms)

    best_x, best_error = q[qi].copy(), np.inf
    for seed in (q[qi], pref, *seeds):
        start = np.clip(np.asarray(seed, dtype=float), lower + 1e-9, upper - 1e-9)
        fit = least_squares(residual, start, bounds=(lower, upper), xtol=1e-12, ftol=1e-12)
        error = float(np.linalg.norm(residual(fit.x)[:3]))
        if error < best_error:
            best_x, best_error = fit.x, error
        if best_error <= IK_TOLERANCE * 0.1:
            break
    if with_fork[0]:
        # then the point exactly, the posture held near the one found
        with_fork[0] = False
        pref = best_x.copy()
        fit = least_squares(residual, best_x, bounds=(lower, upper), xtol=1e-12, ftol=1e-12)
        best_x, best_error = fit.x, float(np.linalg.norm(residual(fit.x)[:3]))
    if best_error > IK_TOLERANCE:
        raise ReachError(
            f"{what}{': ' if what else ''}{limb} cannot reach ({point[0]:.3f}, {point[1]:.3f}, "
            f"{point[2]:.3f}) m: {best_error * 1000:.1f} mm short"
        )
    out = q.copy()
    out[qi] = best_x
    return out
