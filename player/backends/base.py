"""``Backend``: the one interface between the player and a robot, simulated or real.

A backend is reset once, then stepped every ``dt`` with a :class:`MotorCommand`; it returns
a :class:`Measurement` of what the robot senses. It validates what it receives and
delivers (raising :class:`~player.exceptions.BackendError` for a bad command and
:class:`~player.exceptions.SensorError` for a bad reading, each naming the field) and, on
:meth:`damp`, switches the motors to pure damping. Use it as a context manager so the
hardware or simulator is released on any exit::

    with MujocoBackend(column, robot) as backend:
        measurement = backend.reset()
        while ...:
            measurement = backend.step(command)
"""

from __future__ import annotations

import abc
import math
import sys
from typing import Self

import numpy as np

from player.backends.camera import DepthCamera
from player.exceptions import BackendError, SensorError
from player.messages import MOTOR_COMMAND_FIELDS, Measurement, MotorCommand

DAMPING = 1.0  # [N m s / rad or N s / m] per-joint gain of the safe damping command
DAMP_TIME = 1.0  # [s] how long the joints are damped after a fault or an operator's stop


class Backend(abc.ABC):
    """A robot the player can drive.

    Attributes:
        dt: [s] control period: the one the player's loop, controllers and safety filter use.
        depth_camera: the robot's depth camera, or ``None`` if it has none.
    """

    dt: float
    depth_camera: DepthCamera | None = None

    @abc.abstractmethod
    def reset(self) -> Measurement:
        """Bring the robot to its initial state and return the first measurement."""

    @abc.abstractmethod
    def step(self, command: MotorCommand) -> Measurement:
        """Send ``command`` to the motors for one period and return the new measurement."""

    @abc.abstractmethod
    def damp(self) -> Measurement:
        """Apply the safe damping command for one period and return the new measurement."""

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the hardware or simulator; safe to call more than once."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_state(q: np.ndarray, v: np.ndarray) -> None:
    """Raise :class:`SensorError` if q or v holds NaN or inf, naming the first bad entry."""
    check_finite(("q", q), ("v", v))


def check_finite(*named: tuple[str, np.ndarray]) -> None:
    """Raise :class:`SensorError` naming the first non-finite entry of the named vectors."""
    if all(math.isfinite(float(vector.sum())) for _, vector in named):
        return  # the fast path: a sum is finite only if every entry is
    for name, vector in named:
        bad = ~np.isfinite(vector)
        if bad.any():
            index = int(np.flatnonzero(bad)[0])
            raise SensorError(f"sensor value {name}[{index}] is {vector[index]}: not finite")


def describe_bad_command(
    fields: np.ndarray, what: str = "not finite", bound: float = sys.float_info.max
) -> str:
    """Name the first entry of a command's fields (5, n) (rows in
    :data:`~player.messages.MOTOR_COMMAND_FIELDS` order) whose magnitude is NaN or over
    ``bound``: ``"motor command kd[3] is nan: <what>; nothing sent"``. Called only once a
    cheap test has failed (it allocates)."""
    for name, row in zip(MOTOR_COMMAND_FIELDS, fields, strict=True):
        bad = np.flatnonzero(~(np.abs(row) <= bound))
        if bad.size:
            return f"motor command {name}[{bad[0]}] is {row[bad[0]]}: {what}; nothing sent"
    return f"motor command is {what}; nothing sent"


def check_command_shape(command: MotorCommand, n: int) -> None:
    """Raise :class:`BackendError` naming the first field of ``command`` that is not an
    ``(n,)`` array (the caller sends nothing)."""
    shape = (n,)
    if (
        command.q.shape == shape
        and command.dq.shape == shape
        and command.kp.shape == shape
        and command.kd.shape == shape
        and command.tau.shape == shape
    ):
        return
    for name in MOTOR_COMMAND_FIELDS:
        got = np.shape(getattr(command, name))
        if got != shape:
            raise BackendError(
                f"motor command {name} must have {n} entries, got shape {got}; nothing sent"
            )
