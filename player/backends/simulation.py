"""``SimulationBackend``: what only a simulator can do, for simulation harnesses.

Placing the robot at a state (to start a library trajectory at its first knot), asking
which robot geoms touch the world and what holds the robot up (its centre of mass, the
contacts' normal forces) are not things a real robot offers; only tests,
``verify`` and other simulation harnesses use them, never a behaviour or controller.
"""

from __future__ import annotations

import abc

import numpy as np

from player.backends.base import Backend
from player.messages import Measurement, SupportContacts


class SimulationBackend(Backend):
    """A backend that is a simulator."""

    @abc.abstractmethod
    def set_state(self, q: np.ndarray, v: np.ndarray) -> Measurement:
        """Place the robot at ``q, v`` (pinocchio conventions, world frame) and measure."""

    @abc.abstractmethod
    def contacts_with_world(self) -> list[tuple[str, str]]:
        """(robot geom, world geom) names of every contact between the robot and the world
        now, each pair once."""

    @abc.abstractmethod
    def contact_geoms(self) -> dict[str, tuple[str, ...]]:
        """The robot geoms of each library contact name (``FL_foot`` ... ``wheel_contact``)."""

    @abc.abstractmethod
    def body_touches_world(self, body: str) -> bool:
        """Whether a geom of robot body ``body`` is in contact with the world now."""

    @abc.abstractmethod
    def support_contacts(self) -> SupportContacts:
        """The robot's centre of mass, its contacts with the world and their normal forces,
        and where its supports are, now."""
