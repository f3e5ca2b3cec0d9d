"""``Behaviour``: one interface for every motion primitive the mission strings together.

A behaviour is started from a measured state, asked each tick for the motor command, and
reports whether it is running, done or failed (with a reason). :class:`player.runner.Runner`
is the only loop that steps one::

    behaviour.start(state, dt)
    while (command := behaviour.tick(state)) is not None:
        state = state_source.update(backend.step(command))
    behaviour.status, behaviour.reason

``tick`` returns ``None`` once the behaviour has finished (``status`` is then ``DONE`` or
``FAILED``); it raises :class:`~player.control.ControlError` or
:class:`~player.exceptions.BehaviourError` when it cannot produce a command at all.
"""

from __future__ import annotations

import abc
import enum
from dataclasses import dataclass, field
from typing import Any, Protocol

from player.messages import MotorCommand, RobotState


class Status(enum.Enum):
    """Where a behaviour is."""

    RUNNING = "running"
    DONE = "done"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class Event:
    """Something worth telling: a goal reached, the manway found, a fault.

    Attributes:
        time: [s] robot time.
        text: what happened, a short fixed phrase (``"manway found"``).
        fields: numbers, strings or arrays that go with it.
    """

    time: float
    text: str
    fields: dict[str, Any] = field(default_factory=dict)


class LogSink(Protocol):
    """Where records go (``player.logging.McapLogger`` is one)."""

    def log(self, topic: str, time: float, **fields: Any) -> None: ...

    def log_sample(self, topic: str, time: float, **fields: Any) -> None: ...

    def event(self, time: float, text: str, **fields: Any) -> None: ...


class Behaviour(abc.ABC):
    """A motion primitive.

    Attributes:
        name: short name for logs and reports.
        status: running, done or failed.
        reason: why it finished (empty while running).
        events: events raised since the runner last collected them.
    """

    name = "behaviour"

    def __init__(self) -> None:
        self.status = Status.RUNNING
        self.reason = ""
        self.events: list[Event] = []

    def start(self, state: RobotState, dt: float) -> None:
        """Begin from the measured ``state``; ``dt`` [s] is the backend's control period."""
        self.status, self.reason = Status.RUNNING, ""
        self.dt = dt
        self.start_time = state.time

    @abc.abstractmethod
    def tick(self, state: RobotState) -> MotorCommand | None:
        """The command for this period, or ``None`` when finished (see ``status``)."""

    def log(self, sink: LogSink, state: RobotState) -> None:  # noqa: B027 - optional hook
        """Write this tick's behaviour-specific records (called every tick, after ``tick``)."""

    def finish(self, status: Status, reason: str = "") -> None:
        """End the behaviour with ``status`` and ``reason``."""
        self.status, self.reason = status, reason

    def emit(self, time: float, text: str, **fields: Any) -> None:
        """Raise an event for the runner to log and report."""
        self.events.append(Event(time, text, fields))
