"""``StateSource``: turns measurements into the :class:`RobotState` the controllers read.

In simulation, :class:`TrueStateSource` passes the simulator's exact state on; a state
estimator (base pose and twist from the IMU and leg kinematics) plugs in behind the same
interface, so nothing downstream knows which one runs.
"""

from __future__ import annotations

import abc

from player.exceptions import EstimatorError
from player.messages import Measurement, RobotState


class StateSource(abc.ABC):
    """Makes one :class:`RobotState` per measurement."""

    @abc.abstractmethod
    def reset(self, measurement: Measurement) -> RobotState:
        """Start from ``measurement`` and return the first state."""

    @abc.abstractmethod
    def update(self, measurement: Measurement) -> RobotState:
        """The state at ``measurement.time``.

        Raises:
            EstimatorError: the state cannot be made from this measurement.
        """


class TrueStateSource(StateSource):
    """The simulator's ground truth (``Measurement.true_state``)."""

    def reset(self, measurement: Measurement) -> RobotState:
        return self.update(measurement)

    def update(self, measurement: Measurement) -> RobotState:
        state = measurement.true_state
        if state is None:
            raise EstimatorError(
                "the backend delivers no true state (a real robot): use a state estimator"
            )
        return state
