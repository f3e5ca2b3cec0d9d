"""``Runner``: the one tick loop of the player, stepping a behaviour on a backend.

Each tick: the behaviour makes the motor command from the latest state, the backend
applies it for one period and returns a measurement, the state source turns that into
the next state. The runner times each tick, tracks the torque each command demands
before the drivers clip it, writes the log (if a sink is given), hands events to a
callback, and handles faults by class:

- a controller or behaviour failure (:class:`~player.control.ControlError`,
  :class:`~player.exceptions.BehaviourError`, or a behaviour ending ``FAILED``): hold the
  last measured configuration under joint impedance for ``hold_time``;
- a sensor, link or estimator fault (:class:`~player.exceptions.SensorError`,
  :class:`~player.exceptions.BackendError`, :class:`~player.exceptions.EstimatorError`),
  a detected fall (:class:`~player.exceptions.FallError`, e.g. raised by ``on_tick``)
  or any unexpected error: damp the joints for ``damp_time`` (the state cannot be
  trusted, so no model-based command).

It prints nothing: progress reaches the caller through ``on_event``.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from models.robot_model import RobotModel
from player.backends.base import DAMP_TIME, Backend
from player.backends.state_source import StateSource, TrueStateSource
from player.behaviours.base import Behaviour, Event, LogSink, Status
from player.behaviours.hold import Hold
from player.control.exceptions import ControlError
from player.exceptions import (
    BackendError,
    BehaviourError,
    EstimatorError,
    FallError,
    SensorError,
)
from player.logging import topics
from player.messages import Measurement, MotorCommand, RobotState


@dataclass(frozen=True, slots=True)
class RunnerConfig:
    """Fault handling of the loop."""

    hold_time: float = 1.0  # [s] joint impedance hold after a controller/behaviour failure
    damp_time: float = DAMP_TIME  # [s] joint damping after a sensor, link or estimator fault


class Fault(enum.Enum):
    """Why a run ended early."""

    NONE = "none"
    CONTROL = "control"  # controller or behaviour: held
    SENSOR = "sensor"  # sensor, link or estimator: damped


@dataclass(frozen=True, slots=True)
class RunResult:
    """How one behaviour's run ended.

    Attributes:
        status: the behaviour's final status (``FAILED`` after any fault).
        reason: the behaviour's reason, or the fault's message.
        fault: the class of fault handled, if any.
        state: the last state measured (before any hold or damping).
        ticks: control periods stepped for the behaviour.
        max_torque_ratio: [-] largest |demanded tau| / tau_max, before the drivers' clip.
        time_over_torque_limit: [s] total time a demanded torque exceeded its limit.
        max_tick_time: [s] longest wall time of one tick (command + backend step).
    """

    status: Status
    reason: str
    fault: Fault
    state: RobotState
    ticks: int
    max_torque_ratio: float
    time_over_torque_limit: float
    max_tick_time: float

    @property
    def ok(self) -> bool:
        """Whether the behaviour finished ``DONE`` without a fault."""
        return self.status is Status.DONE and self.fault is Fault.NONE


_CONTROL_FAULTS = (ControlError, BehaviourError)
_SENSOR_FAULTS = (SensorError, BackendError, EstimatorError, FallError)


class Runner:
    """Steps behaviours on a backend, one after the other, from where the last one left.

    Args:
        backend: the robot.
        robot: the robot model (torque limits; the hold after a failure).
        source: makes states from measurements (default: the simulator's true state).
        config: fault handling.
        log: where the records go, if anywhere.
        on_event: called with each event (the runner's and the behaviours').
        on_tick: called after every tick with the new state and the command stepped.

    Attributes:
        state: the latest state.
        measurement: the latest measurement.
        last_tick_time: [s] wall time of the last tick (command + step + state).
        last_command_time: [s] the part of it the behaviour took to make the command.
    """

    def __init__(
        self,
        backend: Backend,
        robot: RobotModel,
        source: StateSource | None = None,
        config: RunnerConfig = RunnerConfig(),
        log: LogSink | None = None,
        on_event: Callable[[Event], None] | None = None,
        on_tick: Callable[[RobotState, MotorCommand], None] | None = None,
    ) -> None:
        self.backend, self.config, self.log = backend, config, log
        self.source = source or TrueStateSource()
        self.on_event, self.on_tick = on_event, on_tick
        self.robot = robot
        self.tau_max = robot.tau_max
        self._demanded = np.zeros_like(self.tau_max)
        self._scratch = np.zeros_like(self.tau_max)
        self.state: RobotState | None = None
        self.measurement: Measurement | None = None
        self.last_tick_time = self.last_command_time = 0.0

    # ------------------------------------------------------------------------ start
    def reset(self) -> RobotState:
        """Reset the backend and the state source; returns the first state."""
        return self.adopt(self.backend.reset())

    def adopt(self, measurement: Measurement) -> RobotState:
        """Start from ``measurement`` (e.g. after a simulation harness placed the robot)."""
        self.measurement = measurement
        self.state = self.source.reset(measurement)
        return self.state

    def event(self, time_: float, text: str, **fields: object) -> None:
        """Log and report an event."""
        self._report(Event(time_, text, dict(fields)))

    # -------------------------------------------------------------------------- run
    def run(self, behaviour: Behaviour) -> RunResult:
        """Step ``behaviour`` until it finishes or a fault ends it (then hold or damp)."""
        if self.state is None or self.measurement is None:
            raise BackendError("Runner.run called before reset/adopt")
        dt = self.backend.dt
        state = self.state
        ticks, ratio, over, slowest = 0, 0.0, 0, 0.0
        fault, reason = Fault.NONE, ""
        clock = time.perf_counter
        log, on_tick = self.log, self.on_tick
        try:
            behaviour.start(state, dt)
            self._drain(behaviour)
            while True:
                start = clock()
                command = behaviour.tick(state)
                if command is None:
                    break
                commanded = clock()
                measured = self.measurement
                demanded = command.demanded_torque(
                    measured.joint_position, measured.joint_velocity, self._demanded, self._scratch
                )
                np.abs(demanded, out=self._scratch)
                self._scratch /= self.tau_max
                peak = float(self._scratch.max())
                if not math.isfinite(peak):
                    raise BehaviourError(
                        f"{behaviour.name}: the command demands a non-finite torque"
                    )
                ratio = max(ratio, peak)
                over += peak > 1.0
                self.measurement = self.backend.step(command)
                state = self.state = self.source.update(self.measurement)
                ticks += 1
                end = clock()
                elapsed = end - start
                self.last_tick_time, self.last_command_time = elapsed, commanded - start
                slowest = max(slowest, elapsed)
                if log is not None:
                    log.log_sample(topics.STATE, state.time, q=state.q, v=state.v, tau=demanded)
                    behaviour.log(log, state)
                if behaviour.events:
                    self._drain(behaviour)
                if on_tick is not None:
                    on_tick(state, command)
        except _CONTROL_FAULTS as error:
            fault, reason = Fault.CONTROL, f"{behaviour.name}: {error}"
        except Exception as error:  # sensor, link, estimator, or a bug: the state is suspect
            fault = Fault.SENSOR
            kind = "" if isinstance(error, _SENSOR_FAULTS) else f"{type(error).__name__}: "
            reason = f"{behaviour.name}: {kind}{error}"
        last = state
        if fault is Fault.NONE and behaviour.status is Status.FAILED:
            fault_reason = behaviour.reason
            self._report(Event(state.time, "behaviour failed", {"text_detail": fault_reason}))
            self._hold(state)
        elif fault is Fault.CONTROL:
            self._report(Event(state.time, "fault", {"text_detail": reason, "action": "hold"}))
            self._hold(state)
        elif fault is Fault.SENSOR:
            self._report(Event(state.time, "fault", {"text_detail": reason, "action": "damp"}))
            self.damp()
        status = Status.FAILED if fault is not Fault.NONE else behaviour.status
        return RunResult(
            status=status,
            reason=reason or behaviour.reason,
            fault=fault,
            state=last,
            ticks=ticks,
            max_torque_ratio=ratio,
            time_over_torque_limit=over * dt,
            max_tick_time=slowest,
        )

    # ----------------------------------------------------------------------- faults
    def _hold(self, state: RobotState) -> None:
        """Hold ``state``'s configuration for ``hold_time``; damp if that faults too."""
        hold = Hold(self.robot, state.q)
        try:
            hold.start(state, self.backend.dt)
            for _ in range(int(round(self.config.hold_time / self.backend.dt))):
                command = hold.tick(state)
                if command is None:
                    break
                self.measurement = self.backend.step(command)
                state = self.state = self.source.update(self.measurement)
                if self.log is not None:
                    self.log.log_sample(topics.STATE, state.time, q=state.q, v=state.v)
        except Exception as error:
            self._report(
                Event(state.time, "fault", {"text_detail": f"hold: {error}", "action": "damp"})
            )
            self.damp()

    def damp(self) -> None:
        """Damp the joints for ``damp_time``, whatever the sensors say meanwhile (after a
        fault, or on an operator's command)."""
        for _ in range(int(round(self.config.damp_time / self.backend.dt))):
            try:
                self.measurement = self.backend.damp()
            except _SENSOR_FAULTS:
                continue  # the motors were damped; only the reading failed
            if self.log is not None:  # what the robot did while damped is on the record
                m = self.measurement
                if m.true_state is not None:
                    state = m.true_state
                    self.log.log_sample(topics.STATE, state.time, q=state.q, v=state.v)
        try:
            if self.measurement is not None:
                self.state = self.source.update(self.measurement)
        except _SENSOR_FAULTS:
            pass  # keep the last good state

    def _drain(self, behaviour: Behaviour) -> None:
        for event in behaviour.events:
            self._report(event)
        behaviour.events.clear()

    def _report(self, event: Event) -> None:
        if self.log is not None:
            self.log.event(event.time, event.text, **event.fields)
        if self.on_event is not None:
            self.on_event(event)
