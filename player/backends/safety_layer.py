"""``SafetyLayer``: the last check between the player and any backend, every tick.

It wraps a :class:`~player.backends.base.Backend` and is one itself, so the runner drives it
like any robot. Each ``step`` it limits the command, and it watches the measurements and
the loop's timing; on a fault it latches pure damping.

What is limited (the bounds and their sources are in :mod:`player.backends.safety_limits`):

- ``q`` into the joint limits: the model's, for the legs intersected with the vendor's
  ``a1_const.h`` (the tighter); only where ``kp > 0`` (with ``kp = 0`` the target position
  does nothing, and the vendor's "no position loop" value ``PosStopF`` passes untouched);
- ``dq`` into +-the model's velocity limit, only where ``kd > 0`` (likewise ``VelStopF``);
- ``kp`` into [0, tau_max / 0.087 rad] (the vendor's PositionProtect 5 degrees; 2 cm for the
  lead screw) and ``kd`` into [0, tau_max / (0.1 v_max)];
- ``tau`` into +-``RobotModel.tau_max``;
- power, like the vendor's PowerProtect: the mechanical power the command demands,
  sum |tau_demanded_i dq_i| with the demanded torque ``tau + kp (q - q_m) + kd (dq - dq_m)``
  (before the drivers' clip) and ``q_m, dq_m`` from the last measurement, is kept under
  ``max_power`` by scaling ``kp``, ``kd`` and ``tau`` together by ``max_power / power``
  (the same impedance, softer; the estimate lands exactly on the limit). Not a fault.

The caller's command is never modified: it is copied into preallocated buffers and the
layer sends its own :class:`~player.messages.MotorCommand` (whose arrays it refills each
tick). Each clamp and each power-limited tick is counted (``clamp_counts`` per field: ticks
where that field was clamped; ``power_limited_ticks``) and reported through ``on_event`` the
first time and then at most once per ``event_period`` of robot time. A command with a NaN
or inf (or a value beyond 1e154) is refused with :class:`BackendError` naming the field;
nothing is sent that tick, and it does not latch (the command is bad, not the robot).

Faults, each latching damping (``damping_latched``, ``damping_reason``, ``faults[kind]``):

- ``non_finite``: a measurement with a NaN or inf in ``joint_position``, ``joint_velocity``,
  the IMU or ``foot_force`` (or in its time, or a reading of the wrong size): raises
  :class:`SensorError` naming the value;
- ``sensor_error``, ``backend_error``, ``unexpected_error``: the inner backend raised; the
  same exception is re-raised;
- ``stale``: ``stale_ticks`` measurements in a row whose ``time`` did not advance (the
  convention for "no new packet": a backend repeats its last measurement); fewer are
  passed on as they are; raises :class:`BackendError`;
- ``operator_stop``: a measurement says the operator holds the emergency stop
  (``Measurement.operator_stop``: the A1 remote's stop buttons), whichever call brought
  it: ``step`` (which then raises :class:`BackendError`; the command of that period was
  already sent), ``damp``, or ``reset``/``set_state`` (armed latched: nothing but damping
  is ever sent); the latch cannot be reset while it is held;
- ``watchdog``: more than ``max_missed_ticks`` consecutive periods between two ``step``
  calls (wall time, the injectable ``clock``) over ``deadline`` (1.5 dt by default); the
  motors get damping that tick instead of the command; raises :class:`BackendError`. A
  simulation that runs slower than real time must turn it off (``deadline=math.inf``).

The latch: while latched, every ``step`` sends the inner backend's ``damp()`` (kp 0, dq 0,
tau 0, kd > 0: never a torque spike) instead of the command, then raises
:class:`BackendError` saying damping is latched (or the damping tick's own error, e.g. the
:class:`SensorError` of a reading still NaN). So under :class:`player.runner.Runner` a
fault ends the behaviour through the runner's own sensor-fault path (it reports the fault
and calls ``damp()`` for ``damp_time``; this layer's ``damp()`` forwards and keeps watching
the measurements), and any later behaviour fails on its first tick instead of running
blind on limp motors. Only :meth:`SafetyLayer.reset_damping` (an explicit operator reset)
clears the latch, and it refuses while the cause persists: the last measurement seen (by
``step`` or ``damp``) is non-finite or stale, or the inner backend's last call raised.
``reset`` does not clear it.

Nothing reaches the motors before the first valid state: ``step`` before ``reset`` (or
``set_state``) returned a finite measurement raises :class:`BackendError`.

Forwarding: ``dt``, ``depth_camera``, ``damp`` and ``close`` go to the inner backend, and
so does any other attribute (``__getattr__``), so simulator-only methods (``true_state``,
``push``, ``support_contacts``, ...) stay reachable; they bypass the layer, which is
harmless for reads and disturbances. ``set_state`` is wrapped: it arms the layer like
``reset``. The layer is not a :class:`~player.backends.simulation.SimulationBackend`
(``isinstance`` checks see a plain backend).

Cost (``tests/player/backends/test_safety_layer.py`` prints it): one ``step`` adds about
14 us to the inner backend's in a tight loop over a trivial backend, about 20 us beside a
busier one (MockBackend: caches are colder), 4 us more when a don't-care target is out of
range (torque mode) and about 10 us more on a tick that clamps. No allocation on the
common path beyond the few floats numpy returns; strings are formatted only for events
and faults.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from models.robot_model import RobotModel
from player.backends.base import Backend, check_command_shape, describe_bad_command
from player.backends.camera import DepthCamera
from player.backends.safety_limits import FIELDS, CommandBounds, SafetyLimits, command_bounds
from player.exceptions import BackendError, SensorError
from player.messages import Measurement, MotorCommand

Q, DQ, KP, KD, TAU = range(5)  # rows of the command buffers, FIELDS order
FAULT_KINDS = (
    "non_finite",
    "sensor_error",
    "backend_error",
    "unexpected_error",
    "stale",
    "watchdog",
    "operator_stop",
    "bad_command",  # refused, not latched
)
_STOP_HELD = "the emergency stop is still held"
_HUGE = 1e154  # |x| beyond this squares to inf: such a value counts as non-finite
_SENSED = (  # the readings checked finite, in the order of the check's buffer
    "joint_position",
    "joint_velocity",
    "foot_force",
    "imu.orientation",
    "imu.angular_velocity",
    "imu.linear_acceleration",
)


class EventHook(Protocol):
    """Where the layer reports events: ``(robot time [s], text, **fields)``, the shape of
    :meth:`player.runner.Runner.event`."""

    def __call__(self, time: float, text: str, /, **fields: object) -> None: ...


class SafetyLayer(Backend):
    """Limits commands, watches measurements and the loop's timing, latches damping.

    Args:
        inner: the backend it protects (simulated or real).
        robot: the robot model (joint order and limits).
        limits: the limits (default: the constants of :mod:`~player.backends.safety_limits`).
        on_event: called with each event (first clamp of a field, latch, reset), e.g.
            ``runner.event``.
        clock: [s] wall clock of the watchdog (``time.perf_counter``; inject for tests).

    Attributes:
        bounds: per-motor bounds of every command field.
        deadline: [s] the watchdog's deadline between two ``step`` calls.
        damping_latched: whether every ``step`` sends damping until :meth:`reset_damping`.
        damping_reason: why it latched ("" when not latched).
        clamp_counts: field name -> ticks on which that field was clamped.
        power_limited_ticks: ticks whose command was scaled down for power.
        missed_deadlines: periods over the deadline (all, not only consecutive ones).
        faults: fault kind (:data:`FAULT_KINDS`) -> occurrences.
        ticks: commands sent (not counting damping).
    """

    def __init__(
        self,
        inner: Backend,
        robot: RobotModel,
        limits: SafetyLimits | None = None,
        on_event: EventHook | None = None,
        clock: Callable[[], float] = time.perf_counter,
    ) -> None:
        limits = limits or SafetyLimits()
        self._inner = inner
        self.dt = inner.dt
        self.limits = limits
        self.bounds: CommandBounds = command_bounds(robot, limits)
        self.deadline = limits.deadline_for(inner.dt)
        self._on_event = on_event
        self._clock = clock
        self._names = robot.actuated_joint_names
        n = len(self._names)
        self._n = n
        self._lower = self.bounds.lower()
        self._upper = self.bounds.upper()
        # Preallocated buffers: the caller's command copied in (raw), the one sent (out).
        self._raw = np.zeros((5, n))
        self._raw_flat = self._raw.reshape(-1)
        self._out = np.zeros((5, n))
        self._command = MotorCommand(*self._out)  # its arrays are views of the rows of out
        self._mask = np.zeros((5, n), dtype=bool)
        self._idle = np.zeros((2, n), dtype=bool)
        self._field_hit = np.zeros(5, dtype=bool)
        # Every checked reading of one measurement in one buffer (one finiteness test);
        # its head is q_m, dq_m of the last valid measurement.
        self._sizes = {name: size for name, size in zip(_SENSED, (n, n, 4, 4, 3, 3), strict=True)}
        self._sensed = np.zeros(sum(self._sizes.values()))
        self._measured = self._sensed[: 2 * n].reshape(2, n)  # a view
        self._error = np.zeros((2, n))
        self._power = np.zeros(n)
        self._ones = np.ones(n)
        # Views made once (a slice per tick costs as much as a small ufunc).
        self._targets, self._gains = self._out[:KP], self._out[KP:TAU]  # (q, dq), (kp, kd)
        self._tau, self._gains_and_tau = self._out[TAU], self._out[KP:]
        self._dq_measured = self._measured[1]
        self._error_q, self._error_dq = self._error
        self._raw_targets, self._mask_targets = self._raw[:KP], self._mask[:KP]
        self._max_power = limits.max_power
        self._max_missed = limits.max_missed_ticks
        self._stale_ticks = limits.stale_ticks
        # State of the robot as the layer last saw it.
        self._measurement: Measurement | None = None  # last valid (finite, fresh) one
        self._armed = False
        self._last_time = -math.inf  # [s] robot time of the last valid measurement
        self._stale = 0  # consecutive measurements whose time did not advance
        self._measurement_fault = ""  # what is wrong with the last measurement seen
        self._inner_error = ""  # what the inner backend's last call raised
        self._last_call: float | None = None  # [s] clock at the last step
        self._late = 0  # consecutive missed deadlines
        # The latch and the counters.
        self.damping_latched = False
        self.damping_reason = ""
        self._latched_text = ""
        self.clamp_counts: dict[str, int] = dict.fromkeys(FIELDS, 0)
        self.power_limited_ticks = 0
        self.missed_deadlines = 0
        self.faults: dict[str, int] = dict.fromkeys(FAULT_KINDS, 0)
        self.ticks = 0
        self._next_report: dict[str, float] = dict.fromkeys((*FIELDS, "power"), -math.inf)

    # ------------------------------------------------------------------ forwarding
    @property
    def inner(self) -> Backend:
        """The backend this layer protects."""
        return self._inner

    @property
    def depth_camera(self) -> DepthCamera | None:
        """The inner backend's depth camera."""
        return self._inner.depth_camera

    @depth_camera.setter
    def depth_camera(self, camera: DepthCamera | None) -> None:
        self._inner.depth_camera = camera

    @property
    def last_measurement(self) -> Measurement | None:
        """The last valid (finite, fresh) measurement the layer saw, if any."""
        return self._measurement

    def __getattr__(self, name: str) -> Any:
        """Anything else is the inner backend's (e.g. ``true_state``, ``push``): it bypasses
        the layer."""
        inner = self.__dict__.get("_inner")
        if inner is None:  # during construction, or an unpickled shell
            raise AttributeError(name)
        return getattr(inner, name)

    def close(self) -> None:
        """Close the inner backend."""
        self._inner.close()

    # ------------------------------------------------------------------------ start
    def reset(self) -> Measurement:
        """Reset the inner backend; arms the layer if its first measurement is finite.

        Raises:
            SensorError: the first measurement is not finite (the layer stays unarmed).
        """
        self._armed = False
        return self._arm(self._inner.reset(), "reset")

    def set_state(self, q: np.ndarray, v: np.ndarray) -> Measurement:
        """The inner simulator's ``set_state`` (simulation harnesses); arms like ``reset``."""
        self._armed = False
        inner: Any = self._inner  # a SimulationBackend, or AttributeError
        return self._arm(inner.set_state(q, v), "set_state")

    def _arm(self, measurement: Measurement, origin: str) -> Measurement:
        self._armed = False
        fault = self._check(measurement)
        if fault:
            raise SensorError(f"{origin}: {fault}; nothing is sent to the motors")
        self._take(measurement)
        self._late, self._last_call = 0, None
        self._measurement_fault = self._inner_error = ""
        self._armed = True
        if measurement.operator_stop:  # started with the stop held: latched before any send
            self._note_stop()
        return measurement

    # ------------------------------------------------------------------------- tick
    def step(self, command: MotorCommand) -> Measurement:
        """Limit ``command``, send it (or damping, if latched) and check the measurement.

        Raises:
            BackendError: before the first valid measurement; a non-finite or misshaped
                command (refused, nothing sent); damping latched now or before (the
                motors were damped); the watchdog or staleness tripped; or re-raised from
                the inner backend.
            SensorError: a non-finite measurement (latched), or re-raised from the inner
                backend.
        """
        if not self._armed:
            raise BackendError(
                "SafetyLayer.step before reset: no valid measurement yet, so nothing is sent "
                "to the motors"
            )
        now = self._clock()
        last, self._last_call = self._last_call, now
        if last is not None and now - last > self.deadline:
            self.missed_deadlines += 1
            self._late += 1
            if self._late > self._max_missed and not self.damping_latched:
                self.faults["watchdog"] += 1
                self._latch(
                    "watchdog",
                    f"watchdog: {self._late} periods in a row over the "
                    f"{self.deadline * 1e3:.3g} ms deadline (last {(now - last) * 1e3:.3g} ms)",
                )
        else:
            self._late = 0
        if self.damping_latched:
            self._damp_inner()
            raise BackendError(self._latched_text)
        sent = self._limit(command)
        try:
            measurement = self._inner.step(sent)
        except Exception as error:
            self._inner_failed(error)
            raise
        self._inner_error = ""
        self.ticks += 1
        # The common case inline: copy every checked reading into one buffer (its head
        # becomes q_m, dq_m), test it finite with one dot product (finite only if every
        # entry is, below 1e154), and the time fresh. _accept handles the rest.
        imu, sensed, t = measurement.imu, self._sensed, measurement.time
        try:
            np.concatenate(
                (
                    measurement.joint_position,
                    measurement.joint_velocity,
                    measurement.foot_force,
                    imu.orientation,
                    imu.angular_velocity,
                    imu.linear_acceleration,
                ),
                out=sensed,
            )
        except ValueError:  # a reading of the wrong size: _accept names it
            t = math.nan
        if math.isfinite(sensed.dot(sensed) + t) and t > self._last_time:
            self._measurement, self._last_time = measurement, t
            self._stale = 0
            self._measurement_fault = ""
        else:
            self._accept(measurement)
        if measurement.operator_stop:
            self._note_stop()
            raise BackendError(self._latched_text)
        return measurement

    def damp(self) -> Measurement:
        """The inner backend's damping for one period; the measurement is checked (a
        non-finite one latches and raises :class:`SensorError`, as in ``step``)."""
        self._last_call = None  # the watchdog times the control loop, not damping
        return self._damp_inner()

    def reset_damping(self) -> bool:
        """Clear the damping latch (an explicit operator reset).

        Returns:
            Whether the latch is clear now: ``False`` (latch kept, an event says why) while
            the cause persists: the last measurement seen is non-finite or stale or says
            the emergency stop is held, or the inner backend's last call raised. The
            watchdog restarts from the next ``step``.
        """
        if not self.damping_latched:
            return True
        cause = self._inner_error or self._measurement_fault
        if cause:
            self._event(
                "safety: damping reset refused", text_detail=cause, reason=self.damping_reason
            )
            return False
        self._event("safety: damping reset", reason=self.damping_reason)
        self.damping_latched = False
        self.damping_reason = self._latched_text = ""
        self._late, self._last_call, self._stale = 0, None, 0
        return True

    # ----------------------------------------------------------------- the command
    def _limit(self, command: MotorCommand) -> MotorCommand:
        """The command to send: ``command`` clamped and power-limited, in the layer's own
        buffers (``command`` is not touched)."""
        try:
            check_command_shape(command, self._n)
        except BackendError:
            self.faults["bad_command"] += 1
            raise
        raw, out = self._raw, self._out
        raw[Q] = command.q
        raw[DQ] = command.dq
        raw[KP] = command.kp
        raw[KD] = command.kd
        raw[TAU] = command.tau
        flat = self._raw_flat
        if not math.isfinite(flat.dot(flat)):  # finite iff every entry is (and < 1e154)
            self.faults["bad_command"] += 1
            raise BackendError(describe_bad_command(self._raw, bound=_HUGE))
        np.maximum(raw, self._lower, out=out)
        np.minimum(out, self._upper, out=out)
        if np.count_nonzero(np.not_equal(raw, out, out=self._mask)):
            self._clamped()
        # Power: sum |tau_demanded dq_m|, tau_demanded = kp (q - q_m) + kd (dq - dq_m) + tau.
        error, power = self._error, self._power
        np.subtract(self._targets, self._measured, out=error)  # q - q_m, dq - dq_m
        np.multiply(error, self._gains, out=error)  # times kp, kd
        np.add(self._error_q, self._error_dq, out=power)
        power += self._tau
        power *= self._dq_measured
        np.abs(power, out=power)
        total = float(power.dot(self._ones))
        if total > self._max_power:
            self._power_limited(total)
        return self._command

    def _clamped(self) -> None:
        """Some entry differs from the caller's: put back the don't-care targets (q where
        kp = 0, dq where kd = 0), then count each field really clamped and maybe report."""
        mask = self._mask
        np.less_equal(self._gains, 0.0, out=self._idle)  # clamped gains are >= 0
        np.copyto(self._targets, self._raw_targets, where=self._idle)
        np.not_equal(self._raw_targets, self._targets, out=self._mask_targets)
        if not np.count_nonzero(mask):  # only don't-care targets were out (torque mode)
            return
        np.logical_or.reduce(mask, axis=1, out=self._field_hit)
        time_ = self._last_time
        for row, (name, hit) in enumerate(zip(FIELDS, self._field_hit.tolist(), strict=True)):
            if not hit:
                continue
            self.clamp_counts[name] += 1
            if time_ >= self._next_report[name]:
                self._next_report[name] = time_ + self.limits.event_period
                joints = [self._names[j] for j in np.flatnonzero(mask[row])]
                self._event(
                    "safety: command clamped",
                    field=name,
                    ticks=self.clamp_counts[name],
                    joints=",".join(joints),
                )

    def _power_limited(self, power: float) -> None:
        """Scale kp, kd and tau so the estimated power is ``max_power``; count, report."""
        self._gains_and_tau *= self._max_power / power
        self.power_limited_ticks += 1
        time_ = self._last_time
        if time_ >= self._next_report["power"]:
            self._next_report["power"] = time_ + self.limits.event_period
            self._event(
                "safety: power limited",
                power=power,
                max_power=self._max_power,
                ticks=self.power_limited_ticks,
            )

    # ----------------------------------------------------------- the measurements
    def _damp_inner(self) -> Measurement:
        """Send the inner backend's damping and check what it measures."""
        try:
            measurement = self._inner.damp()
        except Exception as error:
            self._inner_failed(error)
            raise
        self._inner_error = ""
        self._accept(measurement)
        if measurement.operator_stop:  # pressed while damped: latched all the same
            self._note_stop()
        return measurement

    def _note_stop(self) -> None:
        """The last measurement says the operator holds the emergency stop: latch (once),
        and refuse a reset until a measurement without it comes in."""
        self._measurement_fault = _STOP_HELD
        if not self.damping_latched:
            self.faults["operator_stop"] += 1
            self._latch("operator_stop", "emergency stop: the operator holds the stop buttons")

    def _inner_failed(self, error: Exception) -> None:
        """The inner backend raised: latch (the caller re-raises the same error)."""
        self._inner_error = f"the backend raised {type(error).__name__}: {error}"
        if self.damping_latched:
            return
        if isinstance(error, SensorError):
            kind = "sensor_error"
        elif isinstance(error, BackendError):
            kind = "backend_error"
        else:
            kind = "unexpected_error"
        self.faults[kind] += 1
        self._latch(kind, self._inner_error)

    def _accept(self, measurement: Measurement) -> None:
        """Check a measurement from the inner backend: finite and fresh, else count, latch
        and raise."""
        fault = self._check(measurement)
        if fault:
            self._measurement_fault = fault
            if not self.damping_latched:
                self.faults["non_finite"] += 1
                self._latch("non_finite", fault)
            raise SensorError(fault)
        if measurement.time > self._last_time:
            self._take(measurement)
            return
        self._stale += 1
        self._measurement_fault = "stale measurement: its time did not advance"  # no format
        if self._stale >= self._stale_ticks and not self.damping_latched:
            self.faults["stale"] += 1
            self._latch(
                "stale",
                f"stale measurement: time {measurement.time} s has not advanced for "
                f"{self._stale} ticks",
            )
            raise BackendError(self._latched_text)

    def _take(self, measurement: Measurement) -> None:
        """``measurement`` is valid: the one commands are judged against from now on."""
        self._measurement, self._last_time = measurement, measurement.time
        self._measured[0] = measurement.joint_position
        self._measured[1] = measurement.joint_velocity
        self._stale = 0
        self._measurement_fault = ""

    def _check(self, m: Measurement) -> str:
        """What is wrong with the readings of ``m`` (a wrong size, a NaN, an inf, beyond
        1e154), or "" if nothing."""
        imu = m.imu
        named = (
            m.joint_position,
            m.joint_velocity,
            m.foot_force,
            imu.orientation,
            imu.angular_velocity,
            imu.linear_acceleration,
        )
        for (name, size), reading in zip(self._sizes.items(), named, strict=True):
            vector = np.asarray(reading, dtype=float)
            if vector.shape != (size,):
                return f"measurement {name} has shape {vector.shape}, not ({size},)"
            bad = np.flatnonzero(~(np.abs(vector) < _HUGE))
            if bad.size:
                return f"measurement {name}[{bad[0]}] is {vector[bad[0]]}: not finite"
        if not math.isfinite(m.time):
            return f"measurement time is {m.time}: not finite"
        return ""

    # ---------------------------------------------------------------------- latch
    def _latch(self, kind: str, reason: str) -> None:
        self.damping_latched = True
        self.damping_reason = reason
        self._latched_text = (
            f"damping latched ({reason}): the motors are damped until reset_damping()"
        )
        self._event("safety: damping latched", cause=kind, text_detail=reason, action="damp")

    def _event(self, text: str, **fields: object) -> None:
        if self._on_event is not None:
            time_ = self._last_time if math.isfinite(self._last_time) else 0.0
            self._on_event(time_, text, **fields)
