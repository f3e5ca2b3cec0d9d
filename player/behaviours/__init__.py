"""Behaviours: the motion primitives a mission strings together, each stepped by the runner.

``WalkTo`` (the walker and whole-body controller to a goal), ``SearchManway`` (the yaw
sweep with the manway accumulator), ``PlayTrajectory`` (a library entry through a tray's
manway), ``Hold`` (joint impedance about a configuration), ``StandUp`` (from the measured
posture to the stance, gains ramped) and ``Damp``. One interface
(:class:`Behaviour`): started from a measured state, a motor command per tick, a status
with a reason.
"""

from player.behaviours.base import Behaviour, Event, LogSink, Status
from player.behaviours.damp import Damp, DampConfig
from player.behaviours.hold import HOLD_GAINS, Hold, HoldConfig, static_gravity_torques
from player.behaviours.play_trajectory import TRANSITION_GAINS, PlaybackConfig, PlayTrajectory
from player.behaviours.search_manway import SearchManway
from player.behaviours.stand_up import StandUp, StandUpConfig
from player.behaviours.walk_to import WalkTo

__all__ = [
    "HOLD_GAINS",
    "TRANSITION_GAINS",
    "Behaviour",
    "Damp",
    "DampConfig",
    "Event",
    "Hold",
    "HoldConfig",
    "LogSink",
    "PlayTrajectory",
    "PlaybackConfig",
    "SearchManway",
    "StandUp",
    "StandUpConfig",
    "Status",
    "WalkTo",
    "static_gravity_torques",
]
