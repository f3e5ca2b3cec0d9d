"""``JointIntegrator``: Euler integration of the optimal accelerations to q^n, v^n.

Per tick of length dt, for the actuated joints, with leaks toward the measured (q, v) that
keep the integrated references from drifting (time constants 1 / (2 pi f)):

.. math::

    v^n \\leftarrow (1 - \\alpha_v) v^n + \\alpha_v v + \\ddot q^\\star dt, \\qquad
    q^n \\leftarrow (1 - \\alpha_q) q^n + \\alpha_q q + v^n dt,

with :math:`\\alpha = 1 - e^{-2 \\pi f dt}`, then :math:`|v^n - v| \\le \\Delta v_{max}` and
:math:`|q^n - q| \\le \\Delta q_{max}` so that the impedance law's correction stays bounded.
Computed as the errors themselves, e.g. :math:`v^n - v = (1 - \\alpha_v)(v^n - v) +
\\ddot q^\\star dt` (the same recursion in fewer array operations), which the impedance law
reads as ``v_error`` and ``q_error``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class JointIntegratorConfig:
    """Leak frequencies and error bounds of the acceleration integrator."""

    velocity_leak_frequency: float = 5.0  # [Hz] pull of v^n toward the measured v
    position_leak_frequency: float = 1.0  # [Hz] pull of q^n toward the measured q
    max_velocity_error: float = 1.0  # [rad/s or m/s] bound on |v^n - v|
    max_position_error: float = 0.05  # [rad or m] bound on |q^n - q|


class JointIntegrator:
    """Integrated joint references q^n, v^n (n_act,), updated in place.

    Args:
        n: number of joints.
        dt: [s] control period.
        config: leaks and bounds.
    """

    def __init__(
        self, n: int, dt: float, config: JointIntegratorConfig = JointIntegratorConfig()
    ) -> None:
        self.dt, self.config = dt, config
        self.alpha_v = 1.0 - math.exp(-2.0 * math.pi * config.velocity_leak_frequency * dt)
        self.alpha_q = 1.0 - math.exp(-2.0 * math.pi * config.position_leak_frequency * dt)
        self.q_n = np.zeros(n)
        self.v_n = np.zeros(n)
        self.q_error = np.zeros(n)  # [rad or m] q^n - q after the last step
        self.v_error = np.zeros(n)  # [rad/s or m/s] v^n - v after the last step
        self._keep_v = 1.0 - self.alpha_v
        self._keep_q = 1.0 - self.alpha_q
        self._scratch = np.zeros(n)

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Start from the measured joint positions q (n,) and rates v (n,)."""
        self.q_n[:] = q
        self.v_n[:] = v
        self.q_error[:] = 0.0
        self.v_error[:] = 0.0

    def step(self, qdd: np.ndarray, q: np.ndarray, v: np.ndarray) -> None:
        """One Euler step with accelerations qdd (n,) from measured q (n,), v (n,)."""
        cfg, scratch, dt = self.config, self._scratch, self.dt
        error = self.v_error  # (1 - alpha_v)(v^n - v) + qdd dt, bounded
        np.subtract(self.v_n, v, out=error)
        error *= self._keep_v
        np.multiply(qdd, dt, out=scratch)
        error += scratch
        _clip(error, cfg.max_velocity_error)
        np.add(v, error, out=self.v_n)
        error = self.q_error  # (1 - alpha_q)(q^n - q) + v^n dt, bounded
        np.subtract(self.q_n, q, out=error)
        error *= self._keep_q
        np.multiply(self.v_n, dt, out=scratch)
        error += scratch
        _clip(error, cfg.max_position_error)
        np.add(q, error, out=self.q_n)


def _clip(values: np.ndarray, bound: float) -> None:
    """Clip values (n,) to [-bound, bound] in place."""
    np.minimum(np.maximum(values, -bound, out=values), bound, out=values)
