"""``SafetyFilterConfig``: the tuned numbers of the CBF safety filter, with defaults.

The control period is not one of them: :class:`player.safety.SafetyFilter` takes it as
``dt`` from the caller (the backend's), so it has one home.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from player.safety.exceptions import SafetyFilterError


@dataclass(frozen=True, slots=True)
class SafetyFilterConfig:
    """Parameters of :class:`player.safety.SafetyFilter` (world frame, SI).

    Attributes:
        gain_x: [1/s] k_phi_x of the reference P controller k = K_phi (xi - phi).
        gain_y: [1/s] k_phi_y.
        alpha_manway: [1/s] slope of the linear class-K function alpha_1(h) = alpha_1 h.
        alpha_rim: [1/s] slope of alpha_2.
        velocity_min: [m/s] (x, y) lower bounds nu_min of the base velocity command.
        velocity_max: [m/s] (x, y) upper bounds nu_max.
        manway_margin_long: [m] rho_l, the robot's half-size added to the manway's half
            length before the ellipse is fitted (see :mod:`player.safety.manway_barrier`).
        manway_margin_short: [m] rho_s, the same across the manway.
        base_rim_margin: [m] epsilon of h2: the base point stays within
            tray_radius - base_rim_margin of the tray centre.
        base_deviation: [m] d, a bound on the distance from the filter's point phi to the
            measured base (the gait's sway plus tracking error). Both barriers are tightened
            by it (the ellipse grown by d in every direction, the circle shrunk by d), so that
            h1, h2 >= 0 hold at the measured base, not only at phi; 0 gives the paper's
            barriers on phi. The locomotion stack sets it from the walker's sway limit.
        enable_manway: whether h1 is enforced at start (switchable per mission phase).
        enable_rim: whether h2 is enforced at start.
    """

    gain_x: float = 0.5
    gain_y: float = 0.5
    alpha_manway: float = 1.0
    alpha_rim: float = 1.0
    velocity_min: tuple[float, float] = (-0.1, -0.1)
    velocity_max: tuple[float, float] = (0.1, 0.1)
    manway_margin_long: float = 0.05
    manway_margin_short: float = 0.05
    base_rim_margin: float = 0.20
    base_deviation: float = 0.0
    enable_manway: bool = True
    enable_rim: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            if any(isinstance(v, bool) != (f.type == "bool") for v in values):
                raise SafetyFilterError(f"SafetyFilterConfig.{f.name}: wrong type {value!r}")
            if f.type != "bool" and not all(math.isfinite(v) for v in values):
                raise SafetyFilterError(f"SafetyFilterConfig.{f.name}: must be finite, got {value}")
        for name in ("gain_x", "gain_y", "alpha_manway", "alpha_rim"):
            if getattr(self, name) <= 0.0:
                raise SafetyFilterError(f"SafetyFilterConfig.{name}: must be positive")
        for name in (
            "manway_margin_long",
            "manway_margin_short",
            "base_rim_margin",
            "base_deviation",
        ):
            if getattr(self, name) < 0.0:
                raise SafetyFilterError(f"SafetyFilterConfig.{name}: must be >= 0")
        for axis in range(2):
            if not self.velocity_min[axis] <= 0.0 <= self.velocity_max[axis]:
                raise SafetyFilterError(
                    "SafetyFilterConfig.velocity_min/velocity_max: the box must contain 0 "
                    f"(axis {axis}: [{self.velocity_min[axis]}, {self.velocity_max[axis]}])"
                )

    @property
    def speed_max_squared(self) -> float:
        """|nu|_max^2 [m^2/s^2], the largest squared speed the velocity box allows."""
        return max(self.velocity_min[0] ** 2, self.velocity_max[0] ** 2) + max(
            self.velocity_min[1] ** 2, self.velocity_max[1] ** 2
        )
