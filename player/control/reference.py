"""``WholeBodyReference``: what the locomotion loop asks of the whole-body controller."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from player.control.exceptions import InvalidReferenceError

N_FEET = 4


def _zeros3() -> np.ndarray:
    return np.zeros(3)


def _zeros43() -> np.ndarray:
    return np.zeros((N_FEET, 3))


@dataclass(frozen=True, slots=True)
class WholeBodyReference:
    """Base pose and velocity, foot targets and the stance set for one control tick.

    Feet are in ``RobotModel.foot_frames`` order (FL, FR, RL, RR); foot positions are those of
    the foot-sphere centres. Stance feet should be given at their current footholds (their
    velocity and acceleration are ignored: a stance foot is held by the contact constraint).

    Attributes:
        position_base_in_world: (3,) [m] trunk origin.
        rotation_base_to_world: (3, 3) trunk orientation.
        stance: (4,) bool, True for a foot in contact.
        position_feet_in_world: (4, 3) [m] foot targets.
        velocity_feet_in_world: (4, 3) [m/s] swing-foot velocity references.
        acceleration_feet_in_world: (4, 3) [m/s^2] swing-foot acceleration feed-forward.
        velocity_base_in_world: (3,) [m/s] trunk linear velocity.
        angular_velocity_base_in_world: (3,) [rad/s] trunk angular velocity.
        acceleration_base_in_world: (3,) [m/s^2] trunk linear acceleration feed-forward.
    """

    position_base_in_world: np.ndarray
    rotation_base_to_world: np.ndarray
    stance: np.ndarray
    position_feet_in_world: np.ndarray
    velocity_feet_in_world: np.ndarray = field(default_factory=_zeros43)
    acceleration_feet_in_world: np.ndarray = field(default_factory=_zeros43)
    velocity_base_in_world: np.ndarray = field(default_factory=_zeros3)
    angular_velocity_base_in_world: np.ndarray = field(default_factory=_zeros3)
    acceleration_base_in_world: np.ndarray = field(default_factory=_zeros3)

    def check(self) -> None:
        """Raise :class:`InvalidReferenceError` naming the first malformed field."""
        shapes = {
            "position_base_in_world": (3,),
            "rotation_base_to_world": (3, 3),
            "stance": (N_FEET,),
            "position_feet_in_world": (N_FEET, 3),
            "velocity_feet_in_world": (N_FEET, 3),
            "acceleration_feet_in_world": (N_FEET, 3),
            "velocity_base_in_world": (3,),
            "angular_velocity_base_in_world": (3,),
            "acceleration_base_in_world": (3,),
        }
        for name, shape in shapes.items():
            value = np.asarray(getattr(self, name))
            if value.shape != shape:
                raise InvalidReferenceError(
                    f"reference {name} must have shape {shape}, got {value.shape}"
                )
            if name != "stance" and not np.all(np.isfinite(value)):
                raise InvalidReferenceError(f"reference {name} is not finite: {value}")
        if int(np.count_nonzero(self.stance)) < 3:
            raise InvalidReferenceError(
                f"reference stance must hold at least three feet, got {self.stance}"
            )
