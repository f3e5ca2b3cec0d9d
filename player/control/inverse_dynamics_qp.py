"""``InverseDynamicsQP``: the paper's whole-body inverse-dynamics QP (QP_FBC), torques eliminated.

The paper's problem, in :math:`(\\ddot q, \\tau, F)` with F the ground forces on the feet
(world axes) and :math:`S` the selection of the actuated joints:

.. math::

    \\min \\ \\|\\ddot q^d - \\ddot q\\|^2_{W_{\\ddot q}} + \\|\\tau\\|^2_{W_\\tau}
    + \\|F\\|^2_{W_c} \\quad \\text{s.t.} \\\\
    M \\ddot q + h = S^\\top \\tau + J_c^\\top F, \\quad
    J_i \\ddot q + \\dot J_i v = 0 \\ (i \\text{ in stance}), \\quad
    F \\in \\mathcal{FC}, \\quad |\\tau| \\le \\tau_{max}.

The actuated rows of the dynamics give the torques, :math:`\\tau = T x + t_0` with
:math:`x = (\\ddot q, F)`, :math:`T = [M_a, -J_{c,a}^\\top]` and :math:`t_0 = h_a`, so the QP
solved here is in x alone (nv + 12 variables) with, as equalities, the unactuated rows u
(floating base and passive wheel) :math:`M_u \\ddot q - J_{c,u}^\\top F = -h_u` and, per foot,
the contact rows (stance) or :math:`F_i = 0` (swing) -- the structure never changes, so the
solver stays warm across stance changes. Inequalities: :math:`-\\tau_{max} - t_0 \\le T x \\le
\\tau_{max} - t_0`; the friction pyramid :math:`|F_{x}|, |F_{y}| \\le \\mu' F_z` with
:math:`\\mu' = \\mu / \\sqrt 2` (inscribed in the cone) or :math:`\\mu`; and
:math:`f_{z,min} \\le F_z \\le f_{z,max}` for a stance foot. Half the paper's cost is,
up to a constant, :math:`\\tfrac12 x^\\top H x + g^\\top x` with
:math:`H = \\mathrm{diag}(W_{\\ddot q}, W_c) + T^\\top W_\\tau T` and
:math:`g = -W_{\\ddot q} \\ddot q^d \\oplus 0 + T^\\top W_\\tau t_0`.

Solved by proxsuite's dense ProxQP, warm-started from the previous tick, with one solver per
stance set: its preconditioner, computed at the set's first use, is kept (recomputing it
costs ~190 us), and a preconditioner computed for another stance set made warm-started
solves report false primal infeasibility. Measured in ``bench/bench_control.py`` (same run,
2 loaded cores): this 35-variable form solves in ~100 us at the median against ~140 us for
the paper's 51-variable form in (qdd, tau, F), hence the elimination.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import proxsuite

from models.robot_model import RobotModel
from player.control.contact_dynamics import ContactDynamics
from player.control.exceptions import InfeasibleQPError

N_FEET = 4
_INFINITY = 1e20  # [-] bound that proxsuite treats as absent
_WARM = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
_COLD = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS
_SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
_BITS = 1 << np.arange(N_FEET)  # stance set -> solver key
_ALL_FEET = (1 << N_FEET) - 1  # key of the four-foot stance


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
    eps_abs: float = 1e-7  # [-] proxsuite absolute tolerance on the residuals
    max_iter: int = 1000  # proxsuite iterations per solve


@dataclass(slots=True)
class InverseDynamicsProblem:
    """QP data: :math:`\\min \\tfrac12 x^\\top H x + g^\\top x` s.t. :math:`A x = b` and
    :math:`lower \\le C x \\le upper`.

    Also holds the torque map ``T`` (the first rows of ``C``), ``t0`` (tau = T x + t0
    [N m or N]) and the stance set.
    Arrays are the controller's buffers, overwritten every tick; ``copy`` them to keep.
    """

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    T: np.ndarray
    t0: np.ndarray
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
        iterations: solver iterations of this solve.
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
        self.nv, self.n_act = nv, n_act
        self.n = n = nv + 3 * N_FEET
        actuated = np.asarray(robot.actuated_v_indices)
        self.unactuated = np.setdiff1d(np.arange(nv), actuated)
        contiguous = bool(np.all(np.diff(actuated) == 1))
        self.actuated = slice(actuated[0], actuated[-1] + 1) if contiguous else actuated
        n_u = self.unactuated.size
        # Unactuated rows of M as (destination, source) slice pairs: a slice copy is several
        # times cheaper than a fancy-indexed take at this size.
        self._unactuated_blocks = tuple(
            (slice(start, start + size), slice(index, index + size))
            for start, index, size in _runs(self.unactuated)
        )
        self.n_eq = n_u + 3 * N_FEET
        self.n_in = n_act + 5 * N_FEET
        self.tau_max = robot.tau_max
        C = np.zeros((self.n_in, n))
        self.problem = InverseDynamicsProblem(
            H=np.zeros((n, n)),
            g=np.zeros(n),
            A=np.zeros((self.n_eq, n)),
            b=np.zeros(self.n_eq),
            C=C,
            lower=np.zeros(self.n_in),
            upper=np.zeros(self.n_in),
            T=C[:n_act],
            t0=np.zeros(n_act),
            stance=np.ones(N_FEET, dtype=bool),
        )
        self.weights = np.zeros(n)  # diag(W_qdd, W_c) over x = (qdd, F)
        self.weights[:6] = config.weight_acceleration_base
        self.weights[6:nv] = config.weight_acceleration_joint
        wheel = [
            robot.joint_v_index(name)
            for name in robot.joint_names
            if name not in robot.actuated_joint_names
        ]
        self.weights[wheel] = config.weight_acceleration_wheel
        self.weights[nv:] = config.weight_force
        self._H_diagonal = self.problem.H.reshape(-1)[:: n + 1]  # a view of diag(H)
        self._TtW = np.zeros((n, n_act))
        self._scratch_n = np.zeros(n)
        self._fill_constant_rows()
        self._stance_flags: list[bool] = []  # p.stance as a list, for a cheap comparison
        self._key = 0  # solver key of the stance set
        self._set_stance(np.ones(N_FEET, dtype=bool))
        self._solvers: dict[int, proxsuite.proxqp.dense.QP] = {}
        self.retries = 0  # cold restarts after a failed warm-started solve
        self.x = np.zeros(n)
        self.solution = InverseDynamicsSolution(
            qdd=self.x[:nv], tau=np.zeros(n_act), force_feet_in_world=self.x[nv:].reshape(N_FEET, 3)
        )

    def _fill_constant_rows(self) -> None:
        """Friction-pyramid rows: fixed coefficients, only the bounds change with stance."""
        C, lower, upper = self.problem.C, self.problem.lower, self.problem.upper
        mu = self.friction / math.sqrt(2.0) if self.config.inscribed_pyramid else self.friction
        row = self.n_act
        for i in range(N_FEET):
            column = self.nv + 3 * i
            for axis in (0, 1):
                for sign in (1.0, -1.0):
                    C[row, column + axis] = sign
                    C[row, column + 2] = -mu
                    lower[row], upper[row] = -_INFINITY, 0.0
                    row += 1
        for i in range(N_FEET):
            C[row + i, self.nv + 3 * i + 2] = 1.0

    def _set_stance(self, stance: np.ndarray) -> None:
        """Force columns of the contact rows and normal-force bounds for a new stance set."""
        p, cfg, n_u, nv = self.problem, self.config, self.unactuated.size, self.nv
        p.stance[:] = stance
        self._stance_flags = p.stance.tolist()
        self._key = int(p.stance @ _BITS)
        p.A[n_u:, nv:] = 0.0
        normal_rows = self.n_act + 4 * N_FEET
        for i in range(N_FEET):
            if stance[i]:
                p.lower[normal_rows + i] = cfg.force_normal_min
            else:
                p.A[n_u + 3 * i : n_u + 3 * i + 3, nv + 3 * i : nv + 3 * i + 3] = np.eye(3)
                p.lower[normal_rows + i] = -cfg.force_normal_max
            p.upper[normal_rows + i] = cfg.force_normal_max
        self._swing_rows = n_u + np.flatnonzero(np.repeat(~p.stance, 3))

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
        """
        p, nv, n_act = self.problem, self.nv, self.n_act
        n_u = self.unactuated.size
        M, J, h, A, b = terms.M, terms.J, terms.h, p.A, p.b
        # Torque map T x + t0 (T is the first rows of C) and its bounds.
        p.T[:, :nv] = M[self.actuated]
        np.negative(J[:, self.actuated].T, out=p.T[:, nv:])
        p.t0[:] = h[self.actuated]
        np.subtract(-self.tau_max, p.t0, out=p.lower[:n_act])
        np.subtract(self.tau_max, p.t0, out=p.upper[:n_act])
        # Unactuated dynamics rows.
        for rows, source in self._unactuated_blocks:
            A[rows, :nv] = M[source]
            np.negative(J[:, source].T, out=A[rows, nv:])
            np.negative(h[source], out=b[rows])
        # Contact rows (stance) or zero force (swing); normal-force bounds.
        A[n_u:, :nv] = J
        np.negative(terms.Jdot_v, out=b[n_u:])
        if stance.tolist() != self._stance_flags:
            self._set_stance(stance)
        if self._key != _ALL_FEET:
            A[self._swing_rows, :nv] = 0.0
            b[self._swing_rows] = 0.0
        # Cost.
        np.multiply(p.T.T, self.config.weight_torque, out=self._TtW)
        np.matmul(self._TtW, p.T, out=p.H)
        self._H_diagonal += self.weights
        np.matmul(self._TtW, p.t0, out=p.g)
        np.multiply(self.weights[:nv], qdd_desired, out=self._scratch_n[:nv])
        p.g[:nv] -= self._scratch_n[:nv]
        return p

    def _new_solver(self) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(self.n, self.n_eq, self.n_in)
        qp.settings.eps_abs = self.config.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.config.max_iter
        qp.settings.initial_guess = _WARM
        return qp

    def solve(self) -> InverseDynamicsSolution:
        """Solve the problem last built, warm-started from the previous solution.

        One solver is kept per stance set (its preconditioner is computed at its first use);
        a failed warm-started solve is retried once from a cold start with a fresh
        preconditioner before giving up.

        Raises:
            InfeasibleQPError: the solver did not converge (infeasible problem, iteration
                limit, or non-finite result); the error carries a copy of the problem.
        """
        p, key = self.problem, self._key
        qp = self._solvers.get(key)
        if qp is None:
            qp = self._solvers[key] = self._new_solver()
            qp.init(p.H, p.g, p.A, p.b, p.C, p.lower, p.upper)
        else:
            qp.update(H=p.H, g=p.g, A=p.A, b=p.b, C=p.C, l=p.lower, u=p.upper)
        qp.solve()
        if not self._solved(qp):
            self.retries += 1
            qp.settings.initial_guess = _COLD
            qp.update(
                H=p.H, g=p.g, A=p.A, b=p.b, C=p.C, l=p.lower, u=p.upper, update_preconditioner=True
            )
            qp.solve()
            qp.settings.initial_guess = _WARM
            if not self._solved(qp):
                status = qp.results.info.status
                raise InfeasibleQPError(
                    f"inverse-dynamics QP not solved: status {status.name}, primal residual "
                    f"{qp.results.info.pri_res:.3g}, stance {p.stance.tolist()}",
                    p.copy(),
                    status.name,
                )
        results = qp.results
        self.x[:] = results.x
        np.matmul(p.T, self.x, out=self.solution.tau)
        self.solution.tau += p.t0
        self.solution.iterations = results.info.iter
        return self.solution

    @staticmethod
    def _solved(qp: proxsuite.proxqp.dense.QP) -> bool:
        results = qp.results
        return results.info.status == _SOLVED and math.isfinite(float(results.x.sum()))


def _runs(indices: np.ndarray) -> list[tuple[int, int, int]]:
    """Runs of consecutive indices as (position in ``indices``, first index, length)."""
    runs: list[tuple[int, int, int]] = []
    for position, index in enumerate(indices.tolist()):
        if runs and runs[-1][1] + runs[-1][2] == index:
            start, first, size = runs[-1]
            runs[-1] = (start, first, size + 1)
        else:
            runs.append((position, index, 1))
    return runs
