"""Exceptions raised by the ``player`` package."""


class PlayerError(Exception):
    """Base class of every error raised by ``player``."""


class SensorError(PlayerError):
    """A sensor reading is unusable (NaN, inf, wrong shape); the message names it."""


class BackendError(PlayerError):
    """The simulator or the robot failed, or was used out of order (a link fault)."""


class EstimatorError(PlayerError):
    """The robot state cannot be made from the measurements."""


class BehaviourError(PlayerError):
    """A behaviour cannot go on (bad start state, bad input); the message says why."""


class FallError(PlayerError):
    """The measured state says the robot has fallen (tilt or height); the joints are damped."""
