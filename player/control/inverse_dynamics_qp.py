"""``InverseDynamicsQP``: the paper's whole-body inverse-dynamics QP (QP_FBC), in the torques.

The paper's problem, in :math:`(\\ddot q, \\tau, F)` with F the ground forces on the feet
(world axes) and :math:`S` the selection of the actuated joints:

.. math::

    \\min \\ \\|\\ddot q^d - \\ddot q\\|^2_{W_{\\ddot q}} + \\|\\tau\\|^2_{W_\\tau}
    + \\|F\\|^2_{W_c} \\quad \\text{s.t.} \\\\
    M \\ddot q + h = S^\\top \\tau + J_c^\\top F, \\quad
    J_i \\ddot q + \\dot J_i v = 0 \\ (i \\text{ in stance}), \\quad
    F \\in \\mathcal{FC}, \\quad |\\tau| \\le \\tau_{max}.

The equalities fix :math:`x = (\\ddot q, F)` for given torques (the constrained dynamics),
so the torques are the coordinates of their null space, the same ones every tick:
:math:`x = X \\tau + x_0`. With :math:`J` the stance rows of :math:`J_c` (swing rows zero,
:math:`F_i = 0` for a swing foot), :math:`\\Lambda^{-1} = J M^{-1} J^\\top` and
:math:`Y = J M^{-1}`,

.. math::

    F = -\\Lambda (Y S^\\top \\tau + \\dot J v - Y h), \\quad
    \\ddot q = M^{-1} (S^\\top \\tau - h) + Y^\\top F,

from pinocchio's :math:`M^{-1}` and a Cholesky factorisation of :math:`\\Lambda^{-1}`. The
QP solved is in :math:`\\tau` alone (n_act variables, no equalities), its cost divided by
:math:`W_\\tau`:

.. math::

    \\min_\\tau \\ \\tfrac12 \\tau^\\top H \\tau + g^\\top \\tau \\quad \\text{s.t.} \\quad
    -\\tau_{max} \\le \\tau \\le \\tau_{max}, \\quad l \\le C \\tau \\le u,

with :math:`W = \\mathrm{diag}(W_{\\ddot q}, W_c)`, :math:`H = I + X^\\top W X / W_\\tau`,
:math:`g = X^\\top W (x_0 - x^d) / W_\\tau` (:math:`x^d = (\\ddot q^d, 0)`), and
:math:`l \\le C \\tau \\le u` the friction pyramid :math:`|F_{x}|, |F_{y}| \\le \\mu' F_z`
(:math:`\\mu' = \\mu / \\sqrt 2`, inscribed in the cone, or :math:`\\mu`) and
:math:`f_{z,min} \\le F_z \\le f_{z,max}` of the stance feet, rows :math:`P x_F` of the
forces written in :math:`\\tau` (:math:`C = P X_F`, bounds shifted by :math:`P x_{0,F}`).

Solved exactly: the unconstrained minimiser :math:`-H^{-1} g` is the optimum when it meets
every bound (most ticks); otherwise Goldfarb and Idnani's dual active-set method
(the ``quadprog`` package) solves it with the bounds (1.2 % of the ticks while walking,
at most 3 bounds active). Both are exact up to rounding (~1e-8
relative to a tight reference solve, against ~4e-6 for proxsuite at eps_abs = 1e-7) and
keep no state between ticks, so a stance change costs nothing extra. Measured with
``python -m bench`` (load ~3 on the 2 cores): build and solve ~54 us at the median, p99
~190-230 us, against ~130-160 us and ~360-400 us in the same period for the previous
35-variable form in :math:`(\\ddot q, F)` solved by proxsuite warm-started.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import quadprog
from scipy.linalg import lapack

from models.robot_model import RobotModel
from player.control.contact_dynamics import ContactDynamics
from player.control.exceptions import InfeasibleQPError

N_FEET = 4
_INFINITY = 1e20  # [-] a bound this large is absent


@dataclass(frozen=True, slots=True)
class InverseDynamicsConfig:
    """Weights, force bounds and solver settings of the inverse-dynamics QP.

    Weights are relative to the joint-acceleration weight; the cost is in (rad/s^2)^2.
    """

    weight_acceleration_base: float = 10.0  # [-] on the six floating-base accelerations
    weight_acceleration_joint: float = 1.0  # [-] on the joint accelerations
    weight_acceleration_wheel: float = 1e-3  # [-] on the passive wheel's acceleration
    weight_torque: float = 1e-4  # [(rad/s^2)^2 / (N m)^2]
    weight_force: float = 1e-4  # [(rad/s^2)^2 / N^2]
    force_normal_min: float = 5.0  # [N] least normal force of a stance foot
    force_normal_max: float = 400.0  # [N] largest normal force of a stance foot
    inscribed_pyramid: bool = True  # pyramid inside the friction cone (mu / sqrt 2)


@dataclass(slots=True)
class InverseDynamicsProblem:
    """QP data: :math:`\\min \\tfrac12 \\tau^\\top H \\tau + g^\\top \\tau` s.t.
    :math:`|\\tau| \\le \\tau_{max}` and :math:`lower \\le C \\tau \\le upper`.

    Also holds the map ``x = X tau + x0`` to :math:`x = (\\ddot q, F)` [m/s^2, rad/s^2, N]
    and the stance set. Arrays are the controller's buffers, overwritten every tick;
    ``copy`` them to keep.
    """

    H: np.ndarray
    g: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    tau_max: np.ndarray
    X: np.ndarray
    x0: np.ndarray
    stance: np.ndarray

    def copy(self) -> InverseDynamicsProblem:
        """A deep copy, e.g. to carry in an exception."""
        return InverseDynamicsProblem(*(np.array(getattr(self, f)) for f in self.__slots__))


@dataclass(slots=True)
class InverseDynamicsSolution:
    """Optimal accelerations, torques and forces; views into the controller's buffers.

    Attributes:
        qdd: (nv,) accelerations, pinocchio order (base linear/angular in the base frame)
            [m/s^2, rad/s^2].
        tau: (n_act,) motor torques [N m or N], ``actuated_joint_names`` order.
        force_feet_in_world: (4, 3) [N] force of the ground on each foot, world axes.
        iterations: active-set steps of this solve (0: no bound active).
    """

    qdd: np.ndarray
    tau: np.ndarray
    force_feet_in_world: np.ndarray
    iterations: int = 0


class InverseDynamicsQP:
    """Build (in place, every tick) and solve the whole-body QP.

    Args:
        robot: the robot model.
        friction: [-] Coulomb coefficient mu of feet on the plate (``ColumnGeometry.friction``).
        config: weights and bounds.

    Attributes:
        pyramid: (20, 12) rows P of the friction pyramid (4 a foot) and normal forces (1 a
            foot) over the stacked foot forces [N -> N].
        pyramid_lower: (20,) [N] lower bounds of ``pyramid @ F`` for the stance set.
        pyramid_upper: (20,) [N] upper bounds.
    """

    def __init__(
        self,
        robot: RobotModel,
        friction: float,
        config: InverseDynamicsConfig = InverseDynamicsConfig(),
    ) -> None:
        if not friction > 0.0:
            raise ValueError(f"friction must be positive, got {friction}")
        self.robot, self.friction, self.config = robot, friction, config
        nv, n_act = robot.nv, len(robot.actuated_joint_names)
        nf = 3 * N_FEET
        self.nv, self.n_act, self.n = nv, n_act, n_act
        self.n_in = 5 * N_FEET
        n_x = nv + nf
        self.tau_max = robot.tau_max
        # [S^T, -h, J^T] -> M^-1 [S^T, -h, J^T]; the S^T columns never change.
        self._rhs_mass = np.zeros((nv, n_act + 1 + nf))
        self._rhs_mass[np.asarray(robot.actuated_v_indices), np.arange(n_act)] = 1.0
        self._mass_solved = np.zeros((nv, n_act + 1 + nf))
        self._contact = np.zeros((nf, n_act + 1 + nf))  # J M^-1 [S^T, -h, J^T]
        self._rhs_force = np.zeros((nf, n_act + 1), order="F")
        self._J = np.zeros((nf, nv))  # stance rows of the foot Jacobians, swing rows zero
        self._Jdot_v = np.zeros(nf)
        self._map = np.zeros((n_x, n_act + 1))  # [X, x0]
        self._weighted = np.zeros((n_x, n_act + 1))  # W [X, x0 - x^d] / W_tau
        self._x_desired = np.zeros(n_x)
        self._cost = np.zeros((n_act, n_act + 1))  # [H, g]
        self._pyramid_map = np.zeros((self.n_in, n_act + 1))  # P [X_F, x0_F]
        # All rows D = [I; C] with their bounds, for the feasibility check and the active set.
        self._rows = np.zeros((n_act + self.n_in, n_act))
        self._rows[:n_act] = np.eye(n_act)
        self._lower_all = np.zeros(n_act + self.n_in)
        self._upper_all = np.zeros(n_act + self.n_in)
        self._lower_all[:n_act], self._upper_all[:n_act] = -self.tau_max, self.tau_max
        self._row_values = np.zeros(n_act + self.n_in)
        self.weights = np.zeros(n_x)  # diag(W_qdd, W_c) over x = (qdd, F), over W_tau
        self.weights[:6] = config.weight_acceleration_base
        self.weights[6:nv] = config.weight_acceleration_joint
        wheel = [
            robot.joint_v_index(name)
            for name in robot.joint_names
            if name not in robot.actuated_joint_names
        ]
        self.weights[wheel] = config.weight_acceleration_wheel
        self.weights[nv:] = config.weight_force
        self.weights /= config.weight_torque
        self._weights_column = self.weights[:, None]
        self.problem = InverseDynamicsProblem(
            H=self._cost[:, :n_act],
            g=self._cost[:, n_act],
            C=self._rows[n_act:],
            lower=self._lower_all[n_act:],
            upper=self._upper_all[n_act:],
            tau_max=self.tau_max,
            X=self._map[:, :n_act],
            x0=self._map[:, n_act],
            stance=np.ones(N_FEET, dtype=bool),
        )
        self._H_diagonal = self._cost.reshape(-1)[:: n_act + 2]  # a view of diag(H)
        self.pyramid = np.zeros((self.n_in, nf))  # P: friction and normal-force rows
        self.pyramid_lower = np.zeros(self.n_in)
        self.pyramid_upper = np.zeros(self.n_in)
        self._fill_pyramid()
        self._stance_flags: list[bool] = []  # p.stance as a list, for a cheap comparison
        self._all_stance = True
        self._swing_rows = np.zeros(0, dtype=int)
        self._set_stance(np.ones(N_FEET, dtype=bool))
        self.x = np.zeros(n_x)
        self.solution = InverseDynamicsSolution(
            qdd=self.x[:nv], tau=np.zeros(n_act), force_feet_in_world=self.x[nv:].reshape(N_FEET, 3)
        )

    def _fill_pyramid(self) -> None:
        """Friction-pyramid rows P: fixed coefficients, only the bounds change with stance."""
        P = self.pyramid
        mu = self.friction / math.sqrt(2.0) if self.config.inscribed_pyramid else self.friction
        row = 0
        for i in range(N_FEET):
            for axis in (0, 1):
                for sign in (1.0, -1.0):
                    P[row, 3 * i + axis] = sign
                    P[row, 3 * i + 2] = -mu
                    row += 1
        for i in range(N_FEET):
            P[row + i, 3 * i + 2] = 1.0

    def _set_stance(self, stance: np.ndarray) -> None:
        """Bounds of the pyramid rows for a new stance set (none for a swing foot)."""
        p, cfg = self.problem, self.config
        p.stance[:] = stance
        self._stance_flags = p.stance.tolist()
        self._all_stance = bool(p.stance.all())
        self._swing_rows = np.flatnonzero(np.repeat(~p.stance, 3))
        lower, upper = self.pyramid_lower, self.pyramid_upper
        normal = 4 * N_FEET
        for i in range(N_FEET):
            friction = slice(4 * i, 4 * i + 4)
            lower[friction] = -_INFINITY
            upper[friction] = 0.0 if stance[i] else _INFINITY
            lower[normal + i] = cfg.force_normal_min if stance[i] else -_INFINITY
            upper[normal + i] = cfg.force_normal_max if stance[i] else _INFINITY

    def build(
        self, terms: ContactDynamics, qdd_desired: np.ndarray, stance: np.ndarray
    ) -> InverseDynamicsProblem:
        """Fill the QP for the current state's terms, desired accelerations and stance set.

        Args:
            terms: rigid-body terms already updated at the measured state.
            qdd_desired: (nv,) desired accelerations [m/s^2, rad/s^2].
            stance: (4,) bool, True for a foot in contact.

        Returns:
            The problem (the controller's buffers).

        Raises:
            InfeasibleQPError: the contact-space inverse inertia is not positive definite
                (singular stance Jacobian).
        """
        p, nv, n_act = self.problem, self.nv, self.n_act
        if stance.tolist() != self._stance_flags:
            self._set_stance(stance)
        J, Jdot_v = terms.J, terms.Jdot_v
        if not self._all_stance:
            J, Jdot_v = self._J, self._Jdot_v
            J[:] = terms.J
            Jdot_v[:] = terms.Jdot_v
            J[self._swing_rows] = 0.0
            Jdot_v[self._swing_rows] = 0.0
        # Constrained dynamics: [X, x0].
        rhs, mass_solved = self._rhs_mass, self._mass_solved
        rhs[:, n_act + 1 :] = J.T
        np.negative(terms.h, out=rhs[:, n_act])
        np.matmul(terms.Minv, rhs, out=mass_solved)  # M^-1 [S^T, -h, J^T]
        contact = self._contact
        np.matmul(J, mass_solved, out=contact)  # [Y S^T, -Y h, Lambda^-1]
        inverse_inertia = contact[:, n_act + 1 :]
        if not self._all_stance:
            inverse_inertia[self._swing_rows, self._swing_rows] = 1.0  # F_i = 0
        rhs_force = self._rhs_force
        np.negative(contact[:, : n_act + 1], out=rhs_force)
        rhs_force[:, n_act] -= Jdot_v
        _, forces, info = lapack.dposv(inverse_inertia, rhs_force)  # [X_F, x0_F]
        if info != 0:
            self._raise_singular("the contact-space inverse inertia")
        mapping = self._map
        np.matmul(mass_solved[:, n_act + 1 :], forces, out=mapping[:nv])
        mapping[:nv] += mass_solved[:, : n_act + 1]
        mapping[nv:] = forces
        # Cost, over W_tau.
        weighted = self._weighted
        np.multiply(mapping, self._weights_column, out=weighted)
        self._x_desired[:nv] = qdd_desired
        self._x_desired *= self.weights
        weighted[:, n_act] -= self._x_desired
        np.matmul(p.X.T, weighted, out=self._cost)
        self._H_diagonal += 1.0
        # Pyramid rows in tau.
        pyramid_map = self._pyramid_map
        np.matmul(self.pyramid, mapping[nv:], out=pyramid_map)
        p.C[:] = pyramid_map[:, :n_act]
        np.subtract(self.pyramid_lower, pyramid_map[:, n_act], out=p.lower)
        np.subtract(self.pyramid_upper, pyramid_map[:, n_act], out=p.upper)
        return p

    def _raise_singular(self, what: str) -> None:
        p = self.problem
        raise InfeasibleQPError(
            f"inverse-dynamics QP not built: {what} is not positive definite, "
            f"stance {p.stance.tolist()}",
            p.copy(),
            "SINGULAR",
        )

    def solve(self) -> InverseDynamicsSolution:
        """Solve the problem last built: the unconstrained minimiser if it meets every bound,
        else the dual active set from there.

        Raises:
            InfeasibleQPError: the problem is infeasible, or the active set hit its
                iteration cap; the error carries a copy of the problem.
        """
        p, tau = self.problem, self.solution.tau
        _, minimiser, info = lapack.dposv(p.H, p.g)
        if info != 0:
            self._raise_singular("H")
        np.negative(minimiser, out=tau)
        values = self._row_values
        np.matmul(self._rows, tau, out=values)
        iterations = 0
        if not (np.all(values >= self._lower_all) and np.all(values <= self._upper_all)):
            iterations = self._solve_bounded(tau)
        np.matmul(p.X, tau, out=self.x)
        self.x += p.x0
        self.solution.iterations = iterations
        return self.solution

    def _solve_bounded(self, tau: np.ndarray) -> int:
        """The optimum with bounds active, by quadprog (Goldfarb and Idnani's dual
        active set), into ``tau``; returns its iterations. Allocates: it runs on the few
        ticks where the unconstrained minimiser violates a bound."""
        p = self.problem
        low = self._lower_all > -_INFINITY / 2
        up = self._upper_all < _INFINITY / 2
        C = np.vstack([self._rows[low], -self._rows[up]]).T
        b = np.concatenate([self._lower_all[low], -self._upper_all[up]])
        try:
            x, _, _, iterations, _, _ = quadprog.solve_qp(p.H.copy(), -p.g, C, b, 0)
        except ValueError as error:  # quadprog: "constraints are inconsistent"
            self._raise_infeasible(f"PRIMAL_INFEASIBLE ({error})")
        tau[:] = x
        return int(iterations[0])

    def _raise_infeasible(self, status: str) -> None:
        p = self.problem
        raise InfeasibleQPError(
            f"inverse-dynamics QP not solved: status {status}, stance {p.stance.tolist()}",
            p.copy(),
            status,
        )
