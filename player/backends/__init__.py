"""Backends: the one seam between the player and a robot (paper sec. IV's hardware).

``Backend`` (``reset``, ``step(MotorCommand) -> Measurement``, ``damp``, ``close``) with
its implementations, one per file: ``MujocoBackend`` (the column in MuJoCo, with its
rendered, noisy depth camera) and ``MockBackend`` (scripted, for unit tests). A
``StateSource`` turns measurements into the ``RobotState`` controllers read. Only this
package imports a simulator; ``SimulationBackend`` holds what only a simulator can do.
``MujocoBackend`` is imported lazily so that using the interfaces loads no MuJoCo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from player.backends.base import DAMP_TIME, DAMPING, Backend, check_finite, check_state
from player.backends.camera import DepthCamera
from player.backends.mock import MockBackend
from player.backends.simulation import SimulationBackend
from player.backends.state_source import StateSource, TrueStateSource

if TYPE_CHECKING:
    from player.backends.mujoco import MujocoBackend, MujocoBackendConfig

__all__ = [
    "DAMPING",
    "DAMP_TIME",
    "Backend",
    "DepthCamera",
    "MockBackend",
    "MujocoBackend",
    "MujocoBackendConfig",
    "SimulationBackend",
    "StateSource",
    "TrueStateSource",
    "check_finite",
    "check_state",
]


def __getattr__(name: str) -> Any:
    if name in ("MujocoBackend", "MujocoBackendConfig"):
        from player.backends import mujoco as module

        return getattr(module, name)
    raise AttributeError(f"module 'player.backends' has no attribute {name!r}")
