"""``Damp``: pure joint damping, the safe command when the state cannot be trusted.

The command is ``kp = 0, dq = 0, tau = 0, kd > 0``: the motor drivers damp each joint from
their own encoders, so it needs no state estimate and no model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from player.backends.base import DAMP_TIME, DAMPING
from player.behaviours.base import Behaviour, Status
from player.messages import MotorCommand, RobotState


@dataclass(frozen=True, slots=True)
class DampConfig:
    """Damping gain and length."""

    damping: float = DAMPING  # [N m s / rad or N s / m] every joint
    duration: float = DAMP_TIME  # [s] done after this long


class Damp(Behaviour):
    """Damps every joint for ``config.duration``.

    Args:
        n_act: number of motors.
        config: gain and duration.
    """

    name = "damp"

    def __init__(self, n_act: int, config: DampConfig = DampConfig()) -> None:
        super().__init__()
        self.config = config
        self.command = MotorCommand.damping(np.full(n_act, config.damping))

    def tick(self, state: RobotState) -> MotorCommand | None:
        if state.time - self.start_time >= self.config.duration - 1e-9:
            self.finish(Status.DONE, "damped for the set time")
            return None
        return self.command
