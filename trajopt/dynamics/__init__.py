"""CasADi dynamics of the robot, derived from the one pinocchio model and equal to it.

Why hand-written and not adam-robotics: the ``pin`` wheels ship no ``pinocchio.casadi``,
and adam-robotics 0.5.0 (the current PyPI release, evaluated on this robot) cannot load
it: after the missing ``<origin>`` tags are filled in, its CasADi CRBA and its NumPy
back-end both fail on the prismatic lead-screw joint (``StdJoint.motion_subspace``
stacks a length-3 zero vector per component). adam would also need a second parse of the
URDF, the rotor armature added by hand, a conversion from its mixed velocity
representation (or BODY_FIXED plus a base-transform input instead of a quaternion), and
the free-flyer ``integrate``/``difference`` written anyway. Walking pinocchio's own tree
(parents, joint placements, inertias, frames, armature, gravity) in CasADi takes ~850
lines with docstrings, cannot disagree with pinocchio on the model, and agrees with it
to 1e-13 at 50 random states (test bound 1e-8, ``tests/trajopt/dynamics``).

SX or MX (measured on this 2-core machine, 24/23-dim model): ``RobotDynamics`` builds in
0.2 s on SX (0.36 s on MX); one evaluation costs ~10 us for M (2021 SX instructions),
~15 us for the RNEA (3094), ~6 us for a frame Jacobian. In a 20-knot stance NLP (inverse
dynamics, trapezoidal ``difference``, fixed feet) IPOPT takes 41 ms per iteration with
``expand=True`` whether the functions were built on SX or MX, but 354 ms (SX) and
2.5 s (MX) without expand; one SX knot function ``map``-ped over MX knots sets up in 1.2 s
instead of 5.7 s but runs at 190 ms per iteration. Hence: build on SX (the default),
call the functions on ``casadi.Opti`` variables, solve with ``{"expand": True}``; the
one-off cost is the symbolic derivatives of the expanded NLP, ~0.25 s per knot.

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
