"""The hardware interface: one ``Backend`` API for the simulator and the real robot."""

from __future__ import annotations

import abc
import math

import numpy as np

from player.messages import RobotState


class Backend(abc.ABC):
    """A robot the player can drive: reset it, then alternate ``step`` calls at ``dt``.

    Every backend validates its sensor data (raising :class:`player.exceptions.SensorError`
    that names the bad field) and, on :meth:`damp`, switches the motors to pure damping.
    """

    dt: float  # [s] control period

    @abc.abstractmethod
    def reset(self) -> RobotState:
        """Bring the robot to its initial state and return it."""

    @abc.abstractmethod
    def step(self, tau: np.ndarray) -> RobotState:
        """Apply motor torques (n_act,) [N m or N] for one period and return the new state."""

    @abc.abstractmethod
    def damp(self) -> RobotState:
        """Apply the safe damping command for one period and return the new state."""

    def depth_image(self) -> np.ndarray:
        """The depth camera's latest image (height, width) [m], 0 where a pixel is missing.

        Raises:
            SensorError: the backend has no depth camera or it failed.
        """
        from player.exceptions import SensorError

        raise SensorError(f"{type(self).__name__} has no depth camera")

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the hardware or simulator."""


def check_state(q: np.ndarray, v: np.ndarray) -> None:
    """Raise :class:`SensorError` if q or v holds NaN or inf, naming the first bad entry."""
    from player.exceptions import SensorError

    if math.isfinite(float(q.sum())) and math.isfinite(float(v.sum())):
        return  # the fast path: a sum is finite only if every entry is
    for name, vector in (("q", q), ("v", v)):
        bad = ~np.isfinite(vector)
        if bad.any():
            index = int(np.flatnonzero(bad)[0])
            raise SensorError(f"sensor value {name}[{index}] is {vector[index]}: not finite")
