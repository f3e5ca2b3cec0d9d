"""CasADi dynamics of the robot, derived from the one pinocchio model and equal to it.

Why hand-written and not adam-robotics: the ``pin`` wheels ship no ``pinocchio.casadi``,
and adam-robotics 0.5.0 (the current PyPI release, evaluated on this robot) cannot load
it: after the missing ``<origin>`` tags are filled in, its CasADi CRBA and its NumPy
back-end both fail on the prismatic lead-screw joint (``StdJoint.motion_subspace``
stacks a length-3 zero vector per component). adam would also need a second parse of the
URDF, the rotor armature added by hand, a conversion from its mixed velocity
representation (or BODY_FIXED plus a base-transform input instead of a quaternion), and
the free-flyer ``integrate``/``difference`` written anyway. Walking pinocchio's own tree
(parents, joint placements, inertias, frames, armature, gravity) in CasADi cannot
disagree with pinocchio on the model, and agrees with it at random states
(``tests/trajopt/dynamics``, bound 1e-8).

Use: build on SX (the default), call the functions on ``casadi.Opti`` variables, solve
with ``{"expand": True}``: IPOPT's iterations are then as fast whether the functions were
built on SX or MX, and several times faster than without expand or with one knot function
``map``-ped over the knots; the one-off cost is the symbolic derivatives of the expanded
NLP (the timings are in ``docs/trajopt-tuning.md``).

Public API::

    dyn = RobotDynamics.from_robot_model(RobotModel())
    dyn.mass_matrix(q); dyn.nonlinear_effects(q, v); dyn.inverse_dynamics(q, v, a)
    dyn.frame_placement("FL_foot")(q) -> (position_in_world, rotation_to_world)
    dyn.contact_kinematics(FOOT_FRAMES)(q, v) -> (P, J, Jdot_v)
"""

from trajopt.dynamics.exceptions import DynamicsError, UnknownFrameError, UnsupportedJointError
from trajopt.dynamics.kinematic_tree import FrameDescription, JointDescription, KinematicTree
from trajopt.dynamics.robot_dynamics import DynamicsConfig, RobotDynamics

__all__ = [
    "DynamicsConfig",
    "DynamicsError",
    "FrameDescription",
    "JointDescription",
    "KinematicTree",
    "RobotDynamics",
    "UnknownFrameError",
    "UnsupportedJointError",
]
