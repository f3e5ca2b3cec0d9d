"""The min-jerk blend, shared by the offline motions (``trajopt.intermediate``) and the
player's (``player.behaviours.stand_up``): 0 -> 1 with zero rate and acceleration at both
ends."""

from __future__ import annotations

import numpy as np


def min_jerk(s: np.ndarray | float) -> np.ndarray:
    """[-] b(s) = 10 s^3 - 15 s^4 + 6 s^5 of ``s`` clipped to [0, 1]."""
    x = np.clip(s, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)


def min_jerk_rate(s: np.ndarray | float) -> np.ndarray:
    """[-] b'(s) = 30 s^2 (1 - s)^2 of ``s`` clipped to [0, 1] (per unit of s)."""
    x = np.clip(s, 0.0, 1.0)
    return 30.0 * x**2 * (1.0 - x) ** 2
