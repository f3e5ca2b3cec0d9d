"""The A1 backend's UDP link on loopback, against the lockstep MuJoCo emulator.

The emulator (:class:`~player.backends.a1_emulator.A1Emulator`) serves in a thread of this
process and runs one physics period per command, so a round trip holds the emulator's
own work (decode, one MuJoCo period with its sensors, encode) besides the link's. The
walk is the estimator's (``EstimatedStateSource``) through the safety layer, as a real
run would be, with the backend's sends paced on a 1 ms grid of the wall clock (as on the
robot), so a deadline is met when a period ends on its slot. Quote the times beside this
run's ``mujoco_step_median``: the machine is shared.
"""

from __future__ import annotations

import math
import time

import numpy as np

from models.column import default_column
from models.robot_model import RobotModel
from player.backends.a1 import A1Backend, A1BackendConfig
from player.backends.a1_emulator import A1Emulator, EmulatorConfig
from player.backends.arm_bus import EmulatorArmBus
from player.backends.base import Backend
from player.backends.safety_layer import SafetyLayer
from player.backends.safety_limits import SafetyLimits
from player.behaviours import Hold, WalkTo
from player.behaviours.hold import HoldConfig
from player.estimation import EstimatedStateSource, StartPose
from player.locomotion import LocomotionStack
from player.messages import Measurement, MotorCommand, RobotState
from player.runner import Runner

N_ROUND_TRIPS = 3000  # standing steps timed
LATE = 1500.0  # [us] a paced period this long: the step missed its slot (A1Backend's rule)
STAND_TIME = 3.0  # [s] of standing before the walk (with the walk, about 10 s)
WALK = 0.1  # [m] forward


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


class _Timed(Backend):
    """A backend whose ``step`` and ``damp`` calls are timed (``times`` [s])."""

    def __init__(self, inner: Backend) -> None:
        self.inner, self.dt = inner, inner.dt
        self.times: list[float] = []

    def reset(self) -> Measurement:
        return self.inner.reset()

    def step(self, command: MotorCommand) -> Measurement:
        start = time.perf_counter()
        measurement = self.inner.step(command)
        self.times.append(time.perf_counter() - start)
        return measurement

    def damp(self) -> Measurement:
        return self.inner.damp()

    def close(self) -> None:
        self.inner.close()


def _connect(robot: RobotModel, emulator: A1Emulator, pace: bool = False) -> A1Backend:
    host, port = emulator.address
    config = A1BackendConfig(
        robot_address=host,
        robot_port=port,
        local_port=0,
        receive_timeout=1.0,
        reset_timeout=5.0,
        pace=pace,
    )
    backend = A1Backend(robot, EmulatorArmBus((host, port)), config)
    emulator.stream_to(backend.local_address)
    emulator.start(max_seconds=600.0)
    return backend


def _round_trips(robot: RobotModel, emulator: A1Emulator) -> tuple[np.ndarray, float]:
    """[us] standing steps through the link, and the emulator's mean part of one."""
    with _connect(robot, emulator) as backend:
        first = backend.reset()
        q = robot.standing_configuration()
        state = RobotState(first.time, q, np.zeros(robot.nv))
        hold = Hold(robot, q)
        hold.start(state, backend.dt)
        command = hold.tick(state)
        if command is None:
            raise RuntimeError("Hold gave no command")
        samples = np.empty(N_ROUND_TRIPS)
        busy = emulator.counters.busy
        for k in range(N_ROUND_TRIPS):
            start = time.perf_counter()
            backend.step(command)
            samples[k] = time.perf_counter() - start
        emulator.stop()
        served = (emulator.counters.busy - busy) / N_ROUND_TRIPS
    return samples * 1e6, served * 1e6


def _walk(robot: RobotModel, emulator: A1Emulator) -> dict[str, np.ndarray | float]:
    """Stand, then walk, on the estimator through the safety layer and the link."""
    column = emulator.sim.column
    x, y, yaw = column.robot_start
    goal = np.array([x + WALK, y])
    backend = _connect(robot, emulator, pace=True)  # sends on the robot's 1 ms grid
    inner = _Timed(backend)
    layer = SafetyLayer(inner, robot, SafetyLimits(deadline=math.inf))
    outer = _Timed(layer)
    ends: list[float] = []
    with outer:
        source = EstimatedStateSource(robot, StartPose(x, y, yaw, column.trays[0].height))
        stack = LocomotionStack.create(column, robot, 0, outer.dt)

        def stance(_state: RobotState, _command: MotorCommand) -> None:
            np.copyto(source.plan.stance, stack.walker.stance)
            ends.append(time.perf_counter())

        runner = Runner(outer, robot, source, on_tick=stance)
        runner.reset()
        stood = 0  # loop periods while standing
        for behaviour in (
            Hold(robot, config=HoldConfig(duration=STAND_TIME)),
            WalkTo(stack, goal, time_budget=30.0),
        ):
            result = runner.run(behaviour)
            if not result.ok:
                raise RuntimeError(f"{behaviour.name} through the A1 link failed: {result.reason}")
            stood = stood or len(ends) - 1
        truth = emulator.sim.true_state().q
        sim_time = result.state.time
        timeouts = backend.link.timeouts
    layer_cost = (np.array(outer.times) - np.array(inner.times)) * 1e6
    periods = np.diff(ends) * 1e6
    return {
        "periods": periods,
        "stood": float(stood),
        "player": periods - np.array(outer.times[1:]) * 1e6,  # all but the backend's step
        "layer": layer_cost,
        "error": float(np.hypot(*(truth[:2] - goal))),
        "sim_time": sim_time,
        "timeouts": float(timeouts),
    }


def run() -> dict[str, dict]:
    column = default_column()
    robot = RobotModel()
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        trips, served = _round_trips(robot, emulator)
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        walk = _walk(robot, emulator)
    periods, layer = np.asarray(walk["periods"]), np.asarray(walk["layer"])
    player = np.asarray(walk["player"])
    met = periods <= LATE  # paced: a period ends on its slot unless a step came late
    stood = int(walk["stood"])
    trip_note = (
        f"A1Backend.step standing, {trips.size} steps on loopback: encode, send, the "
        "emulator's decode + one MuJoCo period + encode (a thread here), receive, decode"
    )
    walk_note = (
        f"{walk['sim_time']:.1f} s: {STAND_TIME:g} s standing, {WALK:g} m walk, estimator + "
        "safety layer + A1Backend (paced) + lockstep emulator in one process"
    )
    return {
        "a1_link_round_trip_p50": _figure(np.median(trips), "us", trip_note),
        "a1_link_round_trip_p99": _figure(np.percentile(trips, 99), "us", trip_note),
        "a1_link_emulator_share_mean": _figure(
            served, "us", "the emulator's part of a round trip (physics included), mean"
        ),
        "a1_link_deadlines_met": _figure(
            100.0 * met.mean(),
            "%",
            f"paced loop periods under 1.5 ms (a send on its 1 kHz slot) over {walk_note}",
        ),
        "a1_link_deadlines_met_standing": _figure(
            100.0 * met[:stood].mean(), "%", "the same, standing (Hold) only"
        ),
        "a1_link_deadlines_met_walking": _figure(
            100.0 * met[stood:].mean(), "%", "the same, walking (WalkTo) only"
        ),
        "a1_link_period_p50": _figure(np.median(periods), "us", f"loop period, {walk_note}"),
        "a1_link_period_p99": _figure(np.percentile(periods, 99), "us", "the same, p99"),
        "a1_link_player_p50": _figure(
            np.median(player),
            "us",
            "the loop period less the step through the safety layer and the link: behaviour, "
            "estimator, runner",
        ),
        "a1_link_safety_layer_p50": _figure(
            np.median(layer), "us", "SafetyLayer.step minus the A1Backend.step inside it, per tick"
        ),
        "a1_link_safety_layer_p99": _figure(np.percentile(layer, 99), "us", "the same, p99"),
        "a1_link_walk_goal_error": _figure(
            100.0 * float(walk["error"]),
            "cm",
            f"the walk's end from its goal, simulator's truth ({walk['timeouts']:g} timeouts)",
        ),
    }
