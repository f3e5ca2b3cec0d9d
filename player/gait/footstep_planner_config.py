"""``FootstepPlannerConfig``: the tuned numbers of the footstep planner, with defaults.

It holds no leg geometry: that comes from the robot model
(:meth:`player.gait.LegGeometry.from_robot_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.gait.exceptions import GaitError


@dataclass(frozen=True, slots=True)
class FootstepPlannerConfig:
    """Parameters of the quasi-static footstep planner.

    Attributes:
        swing_duration: [s] T_swing, one foot in the air.
        shift_duration: [s] T_shift, body shift before each lift.
        raibert_gain: [-] k on nu T_stance / 2.
        apex_height: [m] swing apex above the higher end.
        manway_buffer: [m] beta, growth of the manway box on every side (the paper's
            red box); footholds stay outside the grown box.
        foothold_rim_margin: [m] epsilon of the footholds: feet stay within
            tray_radius - foothold_rim_margin of the tray centre.
        support_margin: [m] m: the body-shift target keeps this distance from the
            stance triangle's sides.
        clearance: [m] a foot pushed out of the box lands this far beyond it.
        fallback_samples: [-] points per circle tried about the hip when the reach clamp
            and the safe set conflict.
        fallback_radius_ratios: [-] radii of those circles, as fractions of the outer
            radius of the reachable annulus.
    """

    swing_duration: float = 0.4
    shift_duration: float = 0.4
    raibert_gain: float = 1.0
    apex_height: float = 0.06
    manway_buffer: float = 0.05
    foothold_rim_margin: float = 0.05
    support_margin: float = 0.03
    clearance: float = 1e-3
    fallback_samples: int = 72
    fallback_radius_ratios: tuple[float, ...] = (0.98, 0.75, 0.5)

    def __post_init__(self) -> None:
        for name in ("swing_duration", "shift_duration"):
            if not getattr(self, name) > 0.0:
                raise GaitError(f"FootstepPlannerConfig.{name}: must be positive")
        for name in ("raibert_gain", "apex_height", "manway_buffer", "foothold_rim_margin",
                     "support_margin", "clearance"):  # fmt: skip
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise GaitError(f"FootstepPlannerConfig.{name}: must be >= 0, got {value}")
        if isinstance(self.fallback_samples, bool) or not (
            isinstance(self.fallback_samples, int) and self.fallback_samples >= 1
        ):
            raise GaitError(
                f"FootstepPlannerConfig.fallback_samples: must be an int >= 1, "
                f"got {self.fallback_samples!r}"
            )
        if not self.fallback_radius_ratios or not all(
            0.0 < ratio <= 1.0 for ratio in self.fallback_radius_ratios
        ):
            raise GaitError(
                "FootstepPlannerConfig.fallback_radius_ratios: need one or more ratios in "
                f"(0, 1], got {self.fallback_radius_ratios}"
            )

    @property
    def stance_duration(self) -> float:
        """[s] T_stance = 4 (T_shift + T_swing) - T_swing, a foot's time on the ground."""
        return 4.0 * (self.shift_duration + self.swing_duration) - self.swing_duration
