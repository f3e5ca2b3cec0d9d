"""Full-body control of the A1 with its roller arm (paper sec. III-C).

Two controllers, both returning a :class:`player.messages.MotorCommand` (per motor target
q, dq, gains kp, kd and feed-forward tau, in ``RobotModel.actuated_joint_names`` order):
the motor drivers apply the PD and clip to ``RobotModel.tau_max``. Each also exposes the
torque its command demands at the measured state before that clip (``tau``) and its
largest ratio to the limit (``torque_ratio``), so a bound on torque can be checked:

``WholeBodyController`` -- locomotion. Each tick::

    controller = WholeBodyController(robot, friction=column.friction, dt=backend.dt)
    controller.reset(state)                      # once, at the measured state
    reference = WholeBodyReference(
        position_base_in_world=..., rotation_base_to_world=...,   # [m], (3, 3)
        stance=np.array([True, True, True, False]),              # FL, FR, RL, RR
        position_feet_in_world=...,                              # (4, 3) [m] sphere centres
        velocity_feet_in_world=..., acceleration_feet_in_world=...,  # swing feet
        velocity_base_in_world=..., angular_velocity_base_in_world=...,
        acceleration_base_in_world=...)
    command = controller.compute(state, reference)   # IK -> QP_FBC -> Euler -> impedance
    measurement = backend.step(command)

``compute`` raises :class:`InfeasibleQPError` (a ``ControlError``, carrying the QP) when the
inverse-dynamics QP has no solution, and :class:`UnreachableFootError` for a foot target no
leg posture reaches; the caller (the runner) then holds the measured posture. Stance feet
must be given at their footholds; at least three feet must be in stance (``reference.check()``
validates shapes, finiteness and the stance count; ``compute`` does not, to save time). A
stance foot is held still by the QP, so flag a foot as in stance only once it is down (end
the swing on the surface, as the tests do); shift the CoM over the support triangle before
lifting a foot -- the controller does not plan that. The QP's optimum
(accelerations, torques tau*, ground forces) is ``controller.solution`` and the duration of
each part of the last tick ``controller.timings`` (``PARTS`` order).

``TransitionController`` -- transitions and intermediate motions (library trajectories)::

    controller = TransitionController(robot)
    command = controller.compute(state, q_desired, v_desired, tau_ff=None, stance=None)

PD on the actuated joints of (q_desired, v_desired) plus ``tau_ff``, or gravity compensation
(``FeedForward.GRAVITY``: the paper's tau_g; ``FeedForward.STANCE_GRAVITY``, the default:
what the stance feet do not carry) when ``tau_ff`` is None.
"""

from player.control.contact_dynamics import ContactDynamics
from player.control.exceptions import (
    ControlError,
    InfeasibleQPError,
    InvalidReferenceError,
    UnreachableFootError,
)
from player.control.inverse_dynamics_qp import (
    InverseDynamicsConfig,
    InverseDynamicsProblem,
    InverseDynamicsQP,
    InverseDynamicsSolution,
)
from player.control.inverse_kinematics import InverseKinematics, InverseKinematicsConfig
from player.control.joint_gains import JointGains
from player.control.joint_integrator import JointIntegrator, JointIntegratorConfig
from player.control.leg_kinematics import LegKinematics
from player.control.reference import WholeBodyReference
from player.control.transition_controller import FeedForward, TransitionController
from player.control.whole_body_controller import (
    PARTS,
    TaskGains,
    WholeBodyController,
    WholeBodyControllerConfig,
)

__all__ = [
    "PARTS",
    "ContactDynamics",
    "ControlError",
    "FeedForward",
    "InfeasibleQPError",
    "InvalidReferenceError",
    "InverseDynamicsConfig",
    "InverseDynamicsProblem",
    "InverseDynamicsQP",
    "InverseDynamicsSolution",
    "InverseKinematics",
    "InverseKinematicsConfig",
    "JointGains",
    "JointIntegrator",
    "JointIntegratorConfig",
    "LegKinematics",
    "TaskGains",
    "TransitionController",
    "UnreachableFootError",
    "WholeBodyController",
    "WholeBodyControllerConfig",
    "WholeBodyReference",
]
