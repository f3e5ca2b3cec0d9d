r"""``SwingTrajectory``: the cubic swing-foot reference of one quasi-static step.

With :math:`s = t / T \in [0, 1]` (clamped), the horizontal motion is the cubic with zero
end velocities, and the height two cubics through an apex :math:`h` above the higher end:

.. math::

    p_{xy}(t) = p_0 + (p_1 - p_0)\,\sigma(s), \qquad \sigma(s) = 3 s^2 - 2 s^3,

    p_z(t) = \begin{cases}
        z_0 + (z_a - z_0)\,\sigma(2 s) & s \le 1/2 \\
        z_a + (z_1 - z_a)\,\sigma(2 s - 1) & s > 1/2
    \end{cases}, \qquad z_a = \max(z_0, z_1) + h,

with velocities and accelerations from :math:`\sigma' = 6 s (1 - s)`,
:math:`\sigma'' = 6 - 12 s` and the chain rule (:math:`ds/dt = 1/T`, :math:`2/T` on each
half of :math:`p_z`). Positions are continuous, velocities vanish at both ends and at the
apex (vertically), accelerations jump at the apex.

Use, each tick of the swing::

    position, velocity, acceleration = swing.sample(t)  # [m], [m/s], [m/s^2], world

The three arrays are buffers owned by the trajectory, overwritten by the next call
(nothing is allocated per tick); copy them to keep them.
"""

from __future__ import annotations

import math

import numpy as np

from player.gait.exceptions import GaitError


class SwingTrajectory:
    """Swing of one foot from ``start`` to ``target`` (world frame) in ``duration``.

    Attributes:
        start_in_world: [m] (3,) lift-off foot position.
        target_in_world: [m] (3,) touchdown foot position.
        duration: [s] T.
        apex_height: [m] h, apex above the higher of the two ends.
    """

    def __init__(
        self,
        start_in_world: np.ndarray,
        target_in_world: np.ndarray,
        duration: float,
        apex_height: float,
    ) -> None:
        if not (math.isfinite(duration) and duration > 0.0):
            raise GaitError(f"SwingTrajectory.duration: must be positive, got {duration}")
        if not (math.isfinite(apex_height) and apex_height >= 0.0):
            raise GaitError(f"SwingTrajectory.apex_height: must be >= 0, got {apex_height}")
        self.start_in_world = np.array(start_in_world, dtype=float).reshape(3)
        self.target_in_world = np.array(target_in_world, dtype=float).reshape(3)
        if not math.isfinite(float(self.start_in_world.sum() + self.target_in_world.sum())):
            raise GaitError("SwingTrajectory: start and target must be finite")
        self.duration = float(duration)
        self.apex_height = float(apex_height)
        self._x0, self._y0, self._z0 = (float(v) for v in self.start_in_world)
        self._dx = float(self.target_in_world[0]) - self._x0
        self._dy = float(self.target_in_world[1]) - self._y0
        self._z1 = float(self.target_in_world[2])
        self._za = max(self._z0, self._z1) + self.apex_height
        self._position = np.empty(3)
        self._velocity = np.empty(3)
        self._acceleration = np.empty(3)

    @property
    def apex_in_world(self) -> float:
        """[m] z of the apex."""
        return self._za

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position [m], velocity [m/s] and acceleration [m/s^2] (3,) at time ``t`` [s]
        after lift-off; ``t`` is clamped to [0, T] (the foot rests before and after)."""
        T = self.duration
        s = min(max(t / T, 0.0), 1.0)
        inside = 0.0 < t / T < 1.0
        sigma, dsigma, ddsigma = s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s), 6.0 - 12.0 * s
        p, v, a = self._position, self._velocity, self._acceleration
        p[0], p[1] = self._x0 + self._dx * sigma, self._y0 + self._dy * sigma
        rate = dsigma / T if inside else 0.0
        curvature = ddsigma / (T * T) if inside else 0.0
        v[0], v[1] = self._dx * rate, self._dy * rate
        a[0], a[1] = self._dx * curvature, self._dy * curvature
        if s <= 0.5:
            u, z_from, rise = 2.0 * s, self._z0, self._za - self._z0
        else:
            u, z_from, rise = 2.0 * s - 1.0, self._za, self._z1 - self._za
        p[2] = z_from + rise * u * u * (3.0 - 2.0 * u)
        v[2] = rise * 6.0 * u * (1.0 - u) * 2.0 / T if inside else 0.0
        a[2] = rise * (6.0 - 12.0 * u) * 4.0 / (T * T) if inside else 0.0
        return p, v, a
