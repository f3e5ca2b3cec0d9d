"""``RobotDynamics``: CasADi functions of the robot's dynamics and kinematics.

Conventions are pinocchio's, exactly: ``q = [p_base_in_world (3), quat_base_to_world xyzw
(4), joints]`` and ``v = [v_base_in_base (3), omega_base_in_base (3), joint rates]``
(LOCAL base twist); Jacobians and drifts are LOCAL_WORLD_ALIGNED, rows ``[linear;
angular]``; generalised forces are ``[base wrench in base (6), joint torques / forces]``.

For a direct-collocation NLP, impose the dynamics with the inverse dynamics (cheap,
O(n) and sparse) rather than with ``M^-1``:

.. math::

    \\mathrm{rnea}(q, v, \\dot v) = S^T \\tau + \\sum_c J_c(q)^T \\lambda_c, \\qquad
    J_c(q) \\dot v + \\dot J_c v = 0 \\ \\text{(contact c, linear rows)}.

The functions are built once, on SX symbols by default; call them on ``casadi.Opti``
(MX) variables and solve with ``{"expand": True}`` so IPOPT sees one SX graph.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import casadi as cs
import pinocchio as pin

from models import RobotModel
from trajopt.dynamics import configuration_space, kinematics, rigid_body_dynamics
from trajopt.dynamics.exceptions import DynamicsError
from trajopt.dynamics.kinematic_tree import KinematicTree
from trajopt.dynamics.spatial import Expr


@dataclass(frozen=True, slots=True)
class DynamicsConfig:
    """How the CasADi functions are built.

    Attributes:
        symbol: ``"SX"`` (scalar graphs: fastest to build, evaluate and differentiate; the
            choice for IPOPT) or ``"MX"`` (matrix graphs: slower to evaluate, the same once
            expanded; for embedding in MX graphs that must not be expanded).
        cse: common-subexpression elimination when a function is created.
    """

    symbol: Literal["SX", "MX"] = "SX"
    cse: bool = True


class RobotDynamics:
    """The robot's dynamics as ``casadi.Function`` objects, equal to pinocchio's.

    Attributes:
        tree: the kinematic tree read from the pinocchio model.
        config: build options.
        nq: configuration size.
        nv: velocity size.
        mass_matrix: ``M(q) -> (nv, nv)`` [kg, kg m, kg m^2], armature included.
        nonlinear_effects: ``h(q, v) -> (nv,)`` [N, N m] = C(q, v) v + g(q).
        generalized_gravity: ``g(q) -> (nv,)`` [N, N m].
        inverse_dynamics: ``rnea(q, v, a) -> (nv,)`` [N, N m] = M(q) a + h(q, v).
        center_of_mass: ``com(q) -> (3,)`` [m] position of the CoM in world.
        integrate: ``integrate(q, dv) -> (nq,)``: q moved along dv (nv,) for unit time.
        difference: ``difference(q0, q1) -> (nv,)``: dv with integrate(q0, dv) = q1.
    """

    def __init__(self, model: pin.Model, config: DynamicsConfig | None = None) -> None:
        """Read the tree of ``model`` and build the frame-independent functions."""
        self.config = config or DynamicsConfig()
        if self.config.symbol not in ("SX", "MX"):
            raise DynamicsError(
                f"DynamicsConfig.symbol must be 'SX' or 'MX', not {self.config.symbol!r}"
            )
        self.tree = KinematicTree.from_pinocchio(model)
        self.nq, self.nv = self.tree.nq, self.tree.nv
        self._sym = cs.SX.sym if self.config.symbol == "SX" else cs.MX.sym
        tree = self.tree
        q, v, a = self._q(), self._v("v"), self._v("a")
        q1, dv = self._q("q1"), self._v("dv")
        zero = type(q).zeros(self.nv)
        self.mass_matrix = self._function(
            "mass_matrix", [q], [rigid_body_dynamics.crba(tree, q)], ["q"], ["M"]
        )
        self.nonlinear_effects = self._function(
            "nonlinear_effects",
            [q, v],
            [rigid_body_dynamics.rnea(tree, q, v, zero)],
            ["q", "v"],
            ["h"],
        )
        self.generalized_gravity = self._function(
            "generalized_gravity",
            [q],
            [rigid_body_dynamics.rnea(tree, q, zero, zero)],
            ["q"],
            ["g"],
        )
        self.inverse_dynamics = self._function(
            "inverse_dynamics",
            [q, v, a],
            [rigid_body_dynamics.rnea(tree, q, v, a)],
            ["q", "v", "a"],
            ["tau"],
        )
        _, world = kinematics.joint_placements(tree, q)
        self.center_of_mass = self._function(
            "center_of_mass",
            [q],
            [kinematics.center_of_mass(tree, world)],
            ["q"],
            ["position_com_in_world"],
        )
        self.integrate = self._function(
            "integrate",
            [q, dv],
            [configuration_space.integrate(tree, q, dv)],
            ["q", "dv"],
            ["q_next"],
        )
        self.difference = self._function(
            "difference",
            [q, q1],
            [configuration_space.difference(tree, q, q1)],
            ["q0", "q1"],
            ["dv"],
        )
        self._frame_cache: dict[tuple[str, tuple[str, ...]], cs.Function] = {}

    @classmethod
    def from_robot_model(
        cls, robot: RobotModel, config: DynamicsConfig | None = None
    ) -> RobotDynamics:
        """Build from the project's one robot model."""
        return cls(robot.model, config)

    # --------------------------------------------------------------------------- helpers
    def _q(self, name: str = "q") -> Expr:
        return self._sym(name, self.nq)

    def _v(self, name: str) -> Expr:
        return self._sym(name, self.nv)

    def _function(
        self,
        name: str,
        inputs: list[Expr],
        outputs: list[Expr],
        in_names: list[str],
        out_names: list[str],
    ) -> cs.Function:
        options = {"cse": True} if self.config.cse else {}
        return cs.Function(name, inputs, outputs, in_names, out_names, options)

    def _check_frames(self, names: Sequence[str]) -> tuple[str, ...]:
        if isinstance(names, str):
            names = (names,)
        for name in names:
            self.tree.frame(name)  # raises UnknownFrameError naming the frame
        return tuple(names)

    def _cached(
        self, kind: str, names: tuple[str, ...], build: Callable[[], cs.Function]
    ) -> cs.Function:
        key = (kind, names)
        if key not in self._frame_cache:
            self._frame_cache[key] = build()
        return self._frame_cache[key]

    # ---------------------------------------------------------------------------- frames
    def frame_placement(self, name: str) -> cs.Function:
        """``(q) -> (position_frame_in_world (3,) [m], rotation_frame_to_world (3, 3))``."""
        (name,) = self._check_frames(name)

        def build() -> cs.Function:
            q = self._q()
            _, world = kinematics.joint_placements(self.tree, q)
            R, p = kinematics.frame_placement(self.tree, world, name)
            return self._function(
                f"placement_{name}", [q], [p, R], ["q"], ["position_in_world", "rotation_to_world"]
            )

        return self._cached("placement", (name,), build)

    def frame_positions(self, names: Sequence[str]) -> cs.Function:
        """``(q) -> positions (3, k) [m]`` of frames ``names`` in world, one per column."""
        names = self._check_frames(names)

        def build() -> cs.Function:
            q = self._q()
            _, world = kinematics.joint_placements(self.tree, q)
            P = cs.horzcat(*[kinematics.frame_placement(self.tree, world, n)[1] for n in names])
            return self._function("frame_positions", [q], [P], ["q"], ["positions_in_world"])

        return self._cached("positions", names, build)

    def frame_jacobian(self, name: str) -> cs.Function:
        """``(q) -> J (6, nv)``: LOCAL_WORLD_ALIGNED Jacobian, rows [linear; angular]."""
        (name,) = self._check_frames(name)

        def build() -> cs.Function:
            q = self._q()
            _, world = kinematics.joint_placements(self.tree, q)
            J = kinematics.frame_jacobian(self.tree, world, name, q)
            return self._function(f"jacobian_{name}", [q], [J], ["q"], ["J"])

        return self._cached("jacobian", (name,), build)

    def frame_linear_jacobian(self, name: str) -> cs.Function:
        """``(q) -> J (3, nv)``: velocity of the frame origin in world, ``J v`` [m/s]."""
        (name,) = self._check_frames(name)

        def build() -> cs.Function:
            q = self._q()
            _, world = kinematics.joint_placements(self.tree, q)
            J = kinematics.frame_jacobian(self.tree, world, name, q)[0:3, :]
            return self._function(f"linear_jacobian_{name}", [q], [J], ["q"], ["J"])

        return self._cached("linear_jacobian", (name,), build)

    def frame_drift(self, name: str) -> cs.Function:
        """``(q, v) -> Jdot v (6,)`` [m/s^2; rad/s^2]: classical acceleration at ``a = 0``."""
        (name,) = self._check_frames(name)

        def build() -> cs.Function:
            q, v = self._q(), self._v("v")
            local, world = kinematics.joint_placements(self.tree, q)
            zero = type(q).zeros(self.nv)
            vel, acc = kinematics.forward_pass(self.tree, local, v, zero, cs.DM.zeros(3))
            drift = kinematics.frame_classical_acceleration(self.tree, world, vel, acc, name)
            return self._function(f"drift_{name}", [q, v], [drift], ["q", "v"], ["Jdot_v"])

        return self._cached("drift", (name,), build)

    def contact_kinematics(self, names: Sequence[str]) -> cs.Function:
        """``(q, v) -> (P (3, k) [m], J (3k, nv), Jdot v (3k,) [m/s^2])`` of point contacts.

        The rows of contact ``c`` are ``3c..3c+2`` (LOCAL_WORLD_ALIGNED, linear part), so
        ``J.T @ vertcat(f_1, .., f_k)`` maps world-frame contact forces [N] to v-space.
        """
        names = self._check_frames(names)

        def build() -> cs.Function:
            q, v = self._q(), self._v("v")
            local, world = kinematics.joint_placements(self.tree, q)
            zero = type(q).zeros(self.nv)
            vel, acc = kinematics.forward_pass(self.tree, local, v, zero, cs.DM.zeros(3))
            P = cs.horzcat(*[kinematics.frame_placement(self.tree, world, n)[1] for n in names])
            J = cs.vertcat(
                *[kinematics.frame_jacobian(self.tree, world, n, q)[0:3, :] for n in names]
            )
            drift = cs.vertcat(
                *[
                    kinematics.frame_classical_acceleration(self.tree, world, vel, acc, n)[0:3]
                    for n in names
                ]
            )
            return self._function(
                "contact_kinematics",
                [q, v],
                [P, J, drift],
                ["q", "v"],
                ["positions_in_world", "J", "Jdot_v"],
            )

        return self._cached("contacts", names, build)
