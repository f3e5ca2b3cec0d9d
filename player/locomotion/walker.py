r"""``QuasiStaticWalker``: one leg at a time, the body shifted over the other three first.

Each tick the CBF safety filter turns the goal :math:`\xi` into a safe planar velocity
:math:`\nu` of the filter's base point :math:`\varphi` (world x-y), which is integrated,
:math:`\varphi \leftarrow \varphi + \nu\,dt`; :math:`h_1, h_2 \ge 0` hold for
:math:`\varphi`. The gait cycles the legs FL -> RR -> FR -> RL (the paper's
:math:`w_{FL} \to w_{BR} \to w_{FR} \to w_{BL}`, :data:`player.gait.SWING_ORDER`); each
leg's turn has

1. a *shift* phase (four feet in stance): the body sways by :math:`s` so that the centre
   of mass reaches the planner's body-shift target inside the conservative support
   triangle of the three feet that stay down;
2. a *swing* phase: the lifted foot follows the planner's cubic to its target (Raibert
   heuristic from :math:`\nu`, moved out of the manway box and inside the rim, reachable).

The base reference handed to the whole-body controller is
:math:`p_{base} = (\varphi + s,\ z_{tray} + z_{nominal})`. The heading turns toward a yaw
goal (:meth:`QuasiStaticWalker.turn_to`) by at most ``max_turn_per_step`` per leg turn: the
body yaws during the shift, with four feet down, and the lifted foot lands at its nominal
place for the new heading, so turning in place is the same gait with the footholds rotated.
Once the goal and the heading are reached and the feet are under the body, the walker stops
stepping and centres the body.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models.column import ColumnGeometry
from models.robot_model import RobotModel
from models.rotations import yaw_from_xyzw
from player.control import WholeBodyReference
from player.gait import FootstepPlan, FootstepPlanner, FootstepPlannerConfig
from player.messages import RobotState
from player.safety import SafetyFilter, SafetyFilterResult

TAU = 2.0 * math.pi


@dataclass(frozen=True, slots=True)
class WalkerConfig:
    """Posture and stopping rule of the quasi-static gait (timing is the planner's)."""

    base_height: float = 0.27  # [m] trunk origin above the plate's top surface
    arrival_speed: float = 0.005  # [m/s] below this filtered speed the goal counts as reached
    arrival_tolerance: float = 0.01  # [m] phi this close to the goal, standing: arrived
    settled_foot_error: float = 0.06  # [m] feet this close to nominal: stop stepping
    max_sway: float = 0.05  # [m] if the body would sway further from phi, phi waits
    sway_limit: float = 0.09  # [m] the body never sways further than this from phi (clamped)
    tracking_allowance: float = 0.015  # [m] bound on |measured base - its reference|
    max_speed: float = 0.028  # [m/s] |nu| the gait's steps can follow (scaled down beyond)
    max_shift_speed: float = 0.08  # [m/s] mean body speed of a shift; longer shifts last longer
    max_turn_per_step: float = 0.08  # [rad] heading change per leg turn (a foot lags 4 of them)
    heading_tolerance: float = 0.01  # [rad] heading this close to its goal: turned
    planner: FootstepPlannerConfig = FootstepPlannerConfig()

    @property
    def base_deviation(self) -> float:
        """[m] bound on |measured base - phi|: the sway limit plus the tracking allowance;
        the safety filter is tightened by it (``SafetyFilterConfig.base_deviation``)."""
        return self.sway_limit + self.tracking_allowance


def smoothstep(x: float) -> tuple[float, float]:
    """Blend 3x^2 - 2x^3 on [0, 1] and its derivative."""
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x), 6.0 * x * (1.0 - x)


class QuasiStaticWalker:
    """Walks the robot on tray ``tray_index`` toward a goal, safely.

    Args:
        robot: the robot model.
        column: the column (tray height, rim and manway for the planner).
        tray_index: the tray walked on.
        safety_filter: the CBF filter of that tray.
        config: gait settings.

    Attributes:
        phi: [m] (2,) the filter's base point, world x-y.
        velocity: [m/s] (2,) the command applied to phi: the filter's, scaled to max_speed.
        look_yaw: [rad] yaw of the body relative to its walking heading, applied only while
            standing (set with :meth:`look`); look_yaw_rate [rad/s] its rate.
        sway: [m] (2,) body offset from phi, within ``config.sway_limit``.
        sway_clamps: shifts whose sway target had to be cut to that limit.
        footholds: [m] (4, 3) foot-sphere centres of the stance feet (FL, FR, RL, RR).
        stance: (4,) which feet are down.
        last_filter: the safety filter's result of the last tick.
        last_plan: the footstep plan of the current leg turn (None while standing).
        yaw: [rad] the body's walking heading now (blended toward ``yaw_goal`` in shifts).
        yaw_goal: [rad] the heading to turn to (:meth:`turn_to`); the start's by default.
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        tray_index: int,
        safety_filter: SafetyFilter,
        config: WalkerConfig = WalkerConfig(),
    ) -> None:
        self.robot = robot
        self.filter = safety_filter
        self.config = config
        self.planner = FootstepPlanner.from_column(column, tray_index, robot, config.planner)
        self.shift_duration = config.planner.shift_duration  # [s]
        self.swing_duration = config.planner.swing_duration  # [s]
        self.plate_height = column.trays[tray_index].height  # [m]
        self.dt = 0.0
        self._data = robot.model.createData()
        self._foot_ids = [robot.frame_id(f) for f in robot.foot_frames]
        self.phi = np.zeros(2)
        self.velocity = np.zeros(2)  # [m/s] nu applied to phi (filtered, speed-limited)
        self.look_yaw = 0.0  # [rad] body yaw offset while standing (the search sweep)
        self.look_yaw_rate = 0.0  # [rad/s] its rate
        self.sway = np.zeros(2)
        self.yaw = 0.0
        self.yaw_goal = 0.0
        self._yaw_start = self._yaw_target = 0.0
        self.footholds = np.zeros((4, 3))
        self.stance = np.ones(4, dtype=bool)
        self.last_filter: SafetyFilterResult | None = None
        self.last_plan: FootstepPlan | None = None
        self._phase_start = 0.0
        self._swinging = False
        self._sway_start = np.zeros(2)
        self._sway_target = np.zeros(2)
        self._com_offset = np.zeros(2)  # [m] CoM minus base origin, world x-y, this leg turn
        self._com_in_base = np.zeros(2)  # [m] the same in the base's heading frame
        self._base3 = np.zeros(3)
        self._waiting = False
        self._shift_now = self.shift_duration  # [s] duration of the current shift
        self.sway_clamps = 0  # shifts whose sway target was cut to config.sway_limit

    # -------------------------------------------------------------------------- set-up
    def start(self, state: RobotState, dt: float) -> None:
        """Take the measured footholds and base position as the walk's starting point."""
        self.dt = dt
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, state.q)
        for k, frame in enumerate(self._foot_ids):
            self.footholds[k] = data.oMf[frame].translation
        com = pin.centerOfMass(model, data, state.q)
        yaw = yaw_from_xyzw(state.q[3:7])
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = com[0] - state.q[0], com[1] - state.q[1]
        self._com_in_base[:] = (c * dx + s * dy, -s * dx + c * dy)  # turns with the heading
        self._com_offset[:] = (dx, dy)
        self.phi[:] = state.q[:2]
        self.sway[:] = 0.0
        self.yaw = self.yaw_goal = yaw_from_xyzw(state.q[3:7])
        self._yaw_start = self._yaw_target = self.yaw
        self.last_filter = None
        self.velocity[:] = 0.0
        self._begin_shift(state.time)

    def _measured_foot(self, state: RobotState, leg: int) -> np.ndarray:
        """[m] (3,) foot-sphere centre of ``leg`` at the measured configuration, world."""
        pin.framesForwardKinematics(self.robot.model, self._data, state.q)
        return self._data.oMf[self._foot_ids[leg]].translation.copy()

    def nominal_footholds(self) -> np.ndarray:
        """[m] (4, 2) where the feet stand, under the thighs, for the base at phi and the
        heading the current leg turn ends at."""
        c, s = math.cos(self._yaw_target), math.sin(self._yaw_target)
        nominal = np.array(
            [self.planner.reach.geometry.nominal_foot_in_base(i)[:2] for i in range(4)]
        )
        return self.phi + nominal @ np.array([[c, s], [-s, c]])

    def _begin_shift(self, time: float) -> None:
        self._swinging = False
        self._phase_start = time
        self.stance[:] = True
        self._sway_start[:] = self.sway
        self.yaw = self._yaw_start = self._yaw_target
        turn = math.remainder(self.yaw_goal - self.yaw, TAU)
        if abs(turn) > self.config.heading_tolerance:
            limit = self.config.max_turn_per_step
            self._yaw_target = self.yaw + min(max(turn, -limit), limit)
        nu = self._last_velocity()
        if self._settled(nu):
            self._waiting = False
            self.last_plan = None
            self._sway_target[:] = 0.0
            travel = float(np.hypot(*self._sway_start))
            self._shift_now = max(self.shift_duration, travel / self.config.max_shift_speed)
            return
        self._base3[:2] = self.phi
        self._base3[2] = self.plate_height + self.config.base_height
        c, s = math.cos(self._yaw_target), math.sin(self._yaw_target)
        bx, by = self._com_in_base
        self._com_offset[:] = (c * bx - s * by, s * bx + c * by)
        plan = self.planner.next_footstep(self.footholds, self._base3, self._yaw_target, nu)
        self.last_plan = plan
        phi_at_swing = self.phi + nu * self.shift_duration
        self._sway_target[:] = plan.body_shift_target_in_world - self._com_offset - phi_at_swing
        self._waiting = bool(np.hypot(*self._sway_target) > self.config.max_sway)
        if self._waiting:
            self._sway_target[:] = plan.body_shift_target_in_world - self._com_offset - self.phi
        reach = float(np.hypot(*self._sway_target))
        if reach > self.config.sway_limit:  # keep |p - phi| within the filter's bound
            self._sway_target *= self.config.sway_limit / reach
            self.sway_clamps += 1
        travel = float(np.hypot(*(self._sway_target - self._sway_start)))
        self._shift_now = max(self.shift_duration, travel / self.config.max_shift_speed)

    def _settled(self, nu: np.ndarray) -> bool:
        """Goal reached (filtered speed ~0), heading turned, and every foot near its
        nominal foothold."""
        if math.hypot(nu[0], nu[1]) > self.config.arrival_speed:
            return False
        if self.turning:
            return False
        error = np.linalg.norm(self.nominal_footholds() - self.footholds[:, :2], axis=1)
        return bool(np.all(error < self.config.settled_foot_error))

    def look(self, yaw: float, yaw_rate: float) -> None:
        """Turn the standing body by ``yaw`` [rad] from its heading, moving at ``yaw_rate``
        [rad/s] (the search sweep); ignored while stepping."""
        self.look_yaw, self.look_yaw_rate = yaw, yaw_rate

    def turn_to(self, yaw: float) -> None:
        """Turn the walking heading to ``yaw`` [rad, world] (the shorter way round), by
        stepping; takes effect at the next leg turn."""
        if not math.isfinite(yaw):
            raise ValueError(f"turn_to: heading must be finite, got {yaw}")
        self.yaw_goal = float(yaw)

    @property
    def turning(self) -> bool:
        """Whether the heading (or the current leg turn's target) is still off its goal."""
        tolerance = self.config.heading_tolerance
        return (
            abs(math.remainder(self.yaw_goal - self._yaw_target, TAU)) > tolerance
            or abs(math.remainder(self._yaw_target - self.yaw, TAU)) > 1e-9
        )

    def arrived(self, goal_in_world: np.ndarray) -> bool:
        """Whether the walk to ``goal_in_world`` [m] (2,) is over: standing, turned to
        ``yaw_goal``, with phi within ``config.arrival_tolerance`` of the goal."""
        if not self.standing or self.turning:
            return False
        dx, dy = self.phi[0] - goal_in_world[0], self.phi[1] - goal_in_world[1]
        return math.hypot(dx, dy) < self.config.arrival_tolerance

    @property
    def standing(self) -> bool:
        """Whether the walker has stopped stepping and centred the body over its feet."""
        return self.last_plan is None and float(np.abs(self.sway).max()) < 1e-4

    def _last_velocity(self) -> np.ndarray:
        """[m/s] (2,) the velocity applied to phi on the last tick."""
        return self.velocity.copy()

    # --------------------------------------------------------------------------- each tick
    def update(self, state: RobotState, goal_in_world: np.ndarray) -> WholeBodyReference:
        """Advance the gait by one tick and return the whole-body reference."""
        time = state.time
        result = self.filter.solve(self.phi, goal_in_world)
        self.last_filter = result
        nu_x, nu_y = result.velocity_x, result.velocity_y
        speed = math.hypot(nu_x, nu_y)
        if speed > self.config.max_speed:
            # Scaling a safe command towards zero keeps both CBF conditions (h >= 0):
            # grad h . (s nu) >= -s alpha h >= -alpha h for 0 <= s <= 1.
            scale = self.config.max_speed / speed
            nu_x, nu_y = nu_x * scale, nu_y * scale
        if self._waiting:
            nu_x = nu_y = 0.0  # the feet lag behind phi: let them catch up first
        self.velocity[0], self.velocity[1] = nu_x, nu_y
        self.phi[0] += nu_x * self.dt
        self.phi[1] += nu_y * self.dt

        elapsed = time - self._phase_start
        plan = self.last_plan
        if not self._swinging and elapsed >= self._shift_now:
            if plan is None:
                self._begin_shift(time)  # standing: look again whether to step
            else:
                self._swinging = True
                self._phase_start = time
                self.stance[plan.leg_index] = False
            elapsed = 0.0
        elif self._swinging and plan is not None and elapsed >= self.swing_duration:
            # Hold the foot where it really landed: a stance foot away from its true
            # foothold would be dragged by the contact constraint.
            self.footholds[plan.leg_index] = self._measured_foot(state, plan.leg_index)
            self._begin_shift(time)
            elapsed = 0.0
        plan = self.last_plan

        sway = self.sway
        if self._swinging:
            sway[:] = self._sway_target
            rate_x = rate_y = yaw_rate = 0.0  # [m/s], [rad/s]
            self.yaw = self._yaw_target
        else:  # on floats: this runs every tick
            blend, rate = smoothstep(elapsed / self._shift_now)
            (start_x, start_y), (target_x, target_y) = (
                self._sway_start.tolist(),
                self._sway_target.tolist(),
            )
            delta_x, delta_y = target_x - start_x, target_y - start_y
            sway[0], sway[1] = start_x + blend * delta_x, start_y + blend * delta_y
            rate = rate / self._shift_now
            rate_x, rate_y = rate * delta_x, rate * delta_y
            turn = self._yaw_target - self._yaw_start
            self.yaw = self._yaw_start + blend * turn
            yaw_rate = rate * turn

        feet = self.footholds.copy()
        feet_velocity = np.zeros((4, 3))
        feet_acceleration = np.zeros((4, 3))
        if self._swinging and plan is not None:
            leg = plan.leg_index
            p, v, a = plan.swing.sample(elapsed)
            feet[leg], feet_velocity[leg], feet_acceleration[leg] = p, v, a
        look, look_rate = (self.look_yaw, self.look_yaw_rate) if self.standing else (0.0, 0.0)
        c, s = math.cos(self.yaw + look), math.sin(self.yaw + look)
        return WholeBodyReference(
            position_base_in_world=np.array(
                [
                    self.phi[0] + sway[0],
                    self.phi[1] + sway[1],
                    self.plate_height + self.config.base_height,
                ]
            ),
            rotation_base_to_world=np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]),
            stance=self.stance.copy(),
            position_feet_in_world=feet,
            velocity_feet_in_world=feet_velocity,
            acceleration_feet_in_world=feet_acceleration,
            velocity_base_in_world=np.array([nu_x + rate_x, nu_y + rate_y, 0.0]),
            angular_velocity_base_in_world=np.array([0.0, 0.0, look_rate + yaw_rate]),
        )
