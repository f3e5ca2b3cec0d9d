"""``WholeBodyController``: IK -> inverse-dynamics QP -> Euler integration -> joint impedance.

Per tick, for the measured state (q, v) and a :class:`WholeBodyReference`:

1. :class:`InverseKinematics` (closed form per leg) gives q^d, v^d, a^d;
2. desired accelerations, the floating base handled by pinocchio's ``difference``:
   :math:`\\ddot q^d = a^d + K_p (q^d \\ominus q) + K_d (v^d - v)`;
3. :class:`InverseDynamicsQP` (the paper's QP_FBC) gives
   :math:`\\ddot q^\\star, \\tau^\\star, F^\\star`;
4. :class:`JointIntegrator` integrates :math:`\\ddot q^\\star` to q^n, v^n;
5. the motor command :math:`(q^n, v^n, K_p^{imp}, K_d^{imp}, \\tau^\\star)`: the motor
   drivers apply :math:`\\mathrm{clip}(\\tau^\\star + K_p^{imp} (q^n - q) + K_d^{imp} (v^n - v),
   \\pm \\tau_{max})` on the actuated joints (joint impedance on the drivers).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from models.robot_model import RobotModel
from player.control.contact_dynamics import ContactDynamics
from player.control.inverse_dynamics_qp import (
    InverseDynamicsConfig,
    InverseDynamicsQP,
    InverseDynamicsSolution,
)
from player.control.inverse_kinematics import InverseKinematics, InverseKinematicsConfig
from player.control.joint_gains import JointGains
from player.control.joint_integrator import JointIntegrator, JointIntegratorConfig
from player.control.reference import WholeBodyReference
from player.indexing import as_slice
from player.messages import MotorCommand, RobotState

PARTS = ("ik", "terms", "build", "solve", "impedance")  # names of ``timings`` entries


@dataclass(frozen=True, slots=True)
class TaskGains:
    """Gains of the desired accelerations :math:`\\ddot q^d` (per unit mass: 1/s^2, 1/s)."""

    kp_base_position: float = 100.0  # [1/s^2]
    kd_base_position: float = 20.0  # [1/s]
    kp_base_orientation: float = 100.0  # [1/s^2]
    kd_base_orientation: float = 20.0  # [1/s]
    kp_joint: float = 100.0  # [1/s^2] legs and arm
    kd_joint: float = 20.0  # [1/s]


@dataclass(frozen=True, slots=True)
class WholeBodyControllerConfig:
    """Settings of the whole-body controller and of its parts."""

    task: TaskGains = TaskGains()
    impedance: JointGains = JointGains(kp=20.0, kd=0.5, kp_linear=1000.0, kd_linear=20.0)
    ik: InverseKinematicsConfig = InverseKinematicsConfig()
    qp: InverseDynamicsConfig = InverseDynamicsConfig()
    integrator: JointIntegratorConfig = JointIntegratorConfig()


@dataclass
class WholeBodyController:
    """The locomotion controller of the paper (sec. III-C).

    Args:
        robot: the robot model.
        friction: [-] foot-plate Coulomb coefficient (``ColumnGeometry.friction``).
        dt: [s] its own period: the backend's ``dt`` times the periods it is solved
            every (:data:`player.locomotion.stack.CONTROLLER_TICKS`).
        config: gains and settings.

    Attributes:
        timings: (5,) [s] duration of each part of the last tick, in ``PARTS`` order.
        solution: the QP's optimum of the last tick.
        command: the motor command of the last tick (reused buffers).
        tau: (n_act,) [N m or N] the torque that command demands at the measured state,
            before the drivers clip it.
        torque_ratio: [-] max |tau| / tau_max of the last tick, before any clip.
    """

    robot: RobotModel
    friction: float
    dt: float
    config: WholeBodyControllerConfig = field(default_factory=WholeBodyControllerConfig)

    def __post_init__(self) -> None:
        robot, cfg = self.robot, self.config
        self.ik = InverseKinematics(robot, cfg.ik)
        self.terms = ContactDynamics(robot)
        self.qp = InverseDynamicsQP(robot, self.friction, cfg.qp)
        n_act = len(robot.actuated_joint_names)
        self.integrator = JointIntegrator(n_act, self.dt, cfg.integrator)
        self.act_v = as_slice(np.asarray(robot.actuated_v_indices))
        self.act_q = as_slice(
            np.array([robot.joint_q_index(n) for n in robot.actuated_joint_names])
        )
        self.tau_max = robot.tau_max
        self._tau_min = -self.tau_max
        self.kp_imp, self.kd_imp = cfg.impedance.vectors(robot)
        task = cfg.task
        self.kp_task = np.zeros(robot.nv)
        self.kd_task = np.zeros(robot.nv)
        self.kp_task[:3], self.kd_task[:3] = task.kp_base_position, task.kd_base_position
        self.kp_task[3:6], self.kd_task[3:6] = task.kp_base_orientation, task.kd_base_orientation
        self.kp_task[self.act_v], self.kd_task[self.act_v] = task.kp_joint, task.kd_joint
        self.qdd_desired = np.zeros(robot.nv)
        self.tau = np.zeros(n_act)
        self.torque_ratio = 0.0
        self.command = MotorCommand.zeros(n_act)
        self.command.kp[:] = self.kp_imp
        self.command.kd[:] = self.kd_imp
        self.timings = np.zeros(len(PARTS))
        self._scratch_v = np.zeros(robot.nv)
        self._scratch_act = np.zeros(n_act)
        self._started = False

    @property
    def solution(self) -> InverseDynamicsSolution:
        """The QP's optimum of the last tick (qdd*, tau*, foot forces); reused buffers."""
        return self.qp.solution

    def reset(self, state: RobotState) -> None:
        """Warm start the IK and restart the integrator at the measured state."""
        self.ik.reset(state.q)
        self.integrator.reset(state.q[self.act_q], state.v[self.act_v])
        self._started = True

    def compute(self, state: RobotState, reference: WholeBodyReference) -> MotorCommand:
        """The motor command for this tick; the returned object is reused.

        Raises:
            InfeasibleQPError: the QP has no solution this tick (the caller should hold).
            UnreachableFootError: a foot target that no leg posture reaches.
        """
        if not self._started:
            self.reset(state)
        q, v, clock = state.q, state.v, time.perf_counter
        start = clock()
        self.ik.solve(reference, q)
        after_ik = clock()
        self.terms.update(q, v)
        after_terms = clock()
        qdd = self.qdd_desired
        np.multiply(self.kp_task, pin.difference(self.robot.model, q, self.ik.q_d), out=qdd)
        np.subtract(self.ik.v_d, v, out=self._scratch_v)
        self._scratch_v *= self.kd_task
        qdd += self._scratch_v
        qdd += self.ik.a_d
        self.qp.build(self.terms, qdd, reference.stance)
        after_build = clock()
        solution = self.qp.solve()
        after_solve = clock()
        q_act, v_act = q[self.act_q], v[self.act_v]
        integrator = self.integrator
        integrator.step(solution.qdd[self.act_v], q_act, v_act)
        command = self.command
        command.q[:] = integrator.q_n
        command.dq[:] = integrator.v_n
        command.tau[:] = solution.tau
        tau, scratch = self.tau, self._scratch_act
        np.multiply(self.kp_imp, integrator.q_error, out=tau)  # q^n - q
        np.multiply(self.kd_imp, integrator.v_error, out=scratch)  # v^n - v
        tau += scratch
        tau += solution.tau
        np.abs(tau, out=scratch)
        scratch /= self.tau_max
        self.torque_ratio = float(scratch.max())
        end = clock()
        timings = self.timings
        timings[0] = after_ik - start
        timings[1] = after_terms - after_ik
        timings[2] = after_build - after_terms
        timings[3] = after_solve - after_build
        timings[4] = end - after_solve
        return command
