r"""``RimBarrier``: the circle CBF :math:`h_2` that keeps the base inside the tray.

.. math::

    h_2(\varphi) = (r_p - \epsilon)^2 - (\varphi - \bar x)^\top (\varphi - \bar x),
    \qquad \nabla h_2(\varphi) = -2 (\varphi - \bar x),

with :math:`r_p` the plate radius, :math:`\epsilon` the offset for the robot's body and
:math:`\bar x` the **tray** centre. The paper reuses the symbol :math:`\bar\varphi` of the
manway centre here; in our column the manway sits off the column axis, so the circle is
centred on the tray (from the column geometry, or the centre of the perceived polygon).
:math:`h_2` is in [m^2], negative outside the circle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.safety.exceptions import SafetyFilterError


@dataclass(frozen=True, slots=True)
class RimBarrier:
    """The circle barrier :math:`h_2` inside the tray edge (world frame).

    Attributes:
        center_in_world: [m] (2,) tray centre.
        radius: [m] r_p - epsilon, the radius the base must stay within.
    """

    center_in_world: np.ndarray
    radius: float

    @classmethod
    def from_tray(
        cls, center_in_world: np.ndarray, tray_radius: float, margin: float
    ) -> RimBarrier:
        """Circle of radius ``tray_radius - margin`` [m] about the tray centre [m] (2,).

        Args:
            center_in_world: [m] (2,) tray centre.
            tray_radius: [m] r_p, the plate radius.
            margin: [m] epsilon, the distance the base point keeps from the plate's edge
                (:attr:`SafetyFilterConfig.base_rim_margin`).

        Raises:
            SafetyFilterError: The margin leaves no room (radius <= 0) or a value is not finite.
        """
        radius = tray_radius - margin
        center = np.array(center_in_world, dtype=float).reshape(2)
        if not (math.isfinite(radius) and radius > 0.0 and np.all(np.isfinite(center))):
            raise SafetyFilterError(
                f"RimBarrier: tray_radius {tray_radius} m minus base rim margin {margin} m must be "
                "positive"
            )
        center.setflags(write=False)
        return cls(center, float(radius))

    def value(self, position_in_world: np.ndarray) -> float:
        """h2 [m^2] at a base position [m] (2,)."""
        d = np.asarray(position_in_world, dtype=float) - self.center_in_world
        return float(self.radius**2 - d @ d)

    def gradient(self, position_in_world: np.ndarray) -> np.ndarray:
        """Gradient of h2 [m] (2,) at a base position [m] (2,)."""
        return -2.0 * (np.asarray(position_in_world, dtype=float) - self.center_in_world)
