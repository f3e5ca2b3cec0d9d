r"""``MotionBuilder``: a quasi-static multi-contact motion, sample by sample, by pinocchio IK.

The builder holds the current configuration and, for each limb on the ground, the point
it stands on (manway frame). Every segment appends samples ``dt`` apart:

* :meth:`MotionBuilder.shift`: the base moves (min-jerk in x, y, z and yaw) while every
  limb on the ground keeps its point (inverse kinematics per limb, warm-started);
* :meth:`MotionBuilder.swing_legs`: *lift, move, place*: each foot rises vertically to
  ``swing_height`` above its start, moves horizontally at that height, and comes down
  vertically on its target (both front legs at once when the sequence moves them
  together); the other limbs hold;
* :meth:`MotionBuilder.move_arm`: the arm's joints go min-jerk to given values (the wheel
  off the plate);
* :meth:`MotionBuilder.move_wheel`: the wheel's centre goes along a straight line
  (approach to or lift-off from its plate point);
* :meth:`MotionBuilder.settle`: the whole configuration blends min-jerk into a given
  one (the neighbouring entry's knot, a few mrad away), so the motion ends on it exactly.

Each sample records which limbs are on the ground; that becomes the contact schedule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import RobotModel
from models.rotations import yaw_from_xyzw
from trajopt.intermediate.limb_ik import place_limb
from trajopt.intermediate.limb_places import limb_points, limb_q_indices
from trajopt.intermediate.sequence_problem import LIMBS

ARM = "wheel"


def min_jerk(tau: np.ndarray | float) -> np.ndarray:
    """[-] the min-jerk blend 10 tau^3 - 15 tau^4 + 6 tau^5 of ``tau`` in [0, 1]."""
    x = np.clip(tau, 0.0, 1.0)
    return x**3 * (10.0 - 15.0 * x + 6.0 * x**2)


@dataclass(frozen=True, slots=True)
class MotionTiming:
    """Durations and heights of the segments.

    Attributes:
        dt: [s] sample spacing (the player interpolates linearly between samples).
        shift: [s] one body shift.
        swing: [s] one leg's lift, move and place.
        swing_height: [m] the foot's lift above its start (and its target).
        arm: [s] one joint-space move of the arm.
        wheel_line: [s] the wheel's approach to, or lift-off from, its plate point.
        wheel_lift: [m] how far above its plate point the wheel approaches from.
        transfer: [s] a limb's load handed to the others before it lifts (and taken back
            after it lands).
        settle: [s] the final blend onto the neighbouring entry's knot, then a hold.
    """

    dt: float = 0.02
    shift: float = 1.2
    swing: float = 1.2
    swing_height: float = 0.05
    arm: float = 2.0
    wheel_line: float = 0.8
    wheel_lift: float = 0.025
    transfer: float = 0.4
    settle: float = 0.6


class MotionBuilder:
    """Appends quasi-static segments to a motion that starts at ``q0`` (manway frame).

    Args:
        robot: the model.
        q0: (nq,) the first sample.
        grounded: the limbs (of :data:`LIMBS`) on the ground at ``q0``.
        timing: the durations.
        name: the entry's name, for error messages.
    """

    def __init__(
        self,
        robot: RobotModel,
        q0: np.ndarray,
        grounded: set[str],
        timing: MotionTiming = MotionTiming(),
        name: str = "",
    ) -> None:
        self.robot = robot
        self.timing = timing
        self.name = name
        self.q = q0.copy()
        points = limb_points(robot, q0)
        self.anchor: dict[str, np.ndarray | None] = {
            limb: points[i].copy() if limb in grounded else None for i, limb in enumerate(LIMBS)
        }
        self.samples: list[np.ndarray] = [q0.copy()]
        self.grounded: list[frozenset[str]] = [frozenset(grounded)]
        self.share = np.ones(len(LIMBS))  # [-] each limb's load share in the statics
        self.shares: list[np.ndarray] = [self.share.copy()]
        self.step = 0  # the MIQP step being built, for messages
        self._indices = {limb: limb_q_indices(robot, limb) for limb in LIMBS}

    # ------------------------------------------------------------------ helpers
    def _n(self, duration: float) -> int:
        return max(1, math.ceil(duration / self.timing.dt - 1e-9))

    def _what(self, segment: str) -> str:
        return f"{self.name} step {self.step} ({segment})"

    def _hold_grounded(self, q: np.ndarray, skip: str | None, segment: str) -> np.ndarray:
        for limb, point in self.anchor.items():
            if point is None or limb == skip:
                continue
            q = place_limb(self.robot, q, limb, point, what=self._what(segment), fork_down=False)
        return q

    def _append(self, q: np.ndarray) -> None:
        self.q = q
        self.samples.append(q.copy())
        self.grounded.append(frozenset(k for k, v in self.anchor.items() if v is not None))
        self.shares.append(self.share.copy())

    def transfer(self, limbs: list[str], to_share: float) -> None:
        """Hold still while the load share of ``limbs`` in the statics goes min-jerk to
        ``to_share`` (0: unloaded, before a lift-off; 1: loaded, after a touch-down), so
        that the feed-forward hands a limb's load to the others before it leaves, not at
        the instant it does."""
        idx = [LIMBS.index(limb) for limb in limbs]
        start = self.share[idx].copy()
        n = self._n(self.timing.transfer)
        for k in range(1, n + 1):
            self.share[idx] = start + (to_share - start) * min_jerk(k / n)
            self._append(self.q.copy())

    @staticmethod
    def _set_base(q: np.ndarray, pose: np.ndarray) -> None:
        q[:3] = pose[:3]
        q[3:7] = pin.Quaternion(pin.utils.rpyToMatrix(0.0, 0.0, float(pose[3]))).coeffs()

    def base_pose(self) -> np.ndarray:
        """[m, m, m, rad] (4,) x, y, z, yaw of the current base (roll and pitch are zero)."""
        return np.array([*self.q[:3], yaw_from_xyzw(self.q[3:7])])

    # ------------------------------------------------------------------ segments
    def shift(self, pose: np.ndarray, duration: float | None = None) -> None:
        """Move the base to ``pose`` = (x, y, z, yaw) [m, rad], every grounded limb held."""
        start = self.base_pose()
        goal = np.asarray(pose, dtype=float).copy()
        goal[3] = start[3] + math.remainder(goal[3] - start[3], 2 * math.pi)
        n = self._n(self.timing.shift if duration is None else duration)
        for k in range(1, n + 1):
            q = self.q.copy()
            self._set_base(q, start + (goal - start) * min_jerk(k / n))
            self._append(self._hold_grounded(q, None, "body shift"))

    def swing_legs(self, targets: dict[str, np.ndarray]) -> None:
        """Lift the feet of ``targets``' legs together, move each to its target (3,) [m]
        and place them; the other limbs hold."""
        starts = {}
        for leg in targets:
            start = self.anchor[leg]
            if start is None:
                raise ValueError(f"{self._what('swing')}: {leg} is not on the ground")
            starts[leg] = start
        self.transfer(list(targets), 0.0)
        for leg in targets:
            self.anchor[leg] = None
        t = self.timing
        n = self._n(t.swing)
        names = "+".join(targets)
        for k in range(1, n + 1):
            tau = k / n
            up = min_jerk(tau / 0.25)
            across = min_jerk((tau - 0.25) / 0.5)
            down = min_jerk((tau - 0.75) / 0.25)
            q = self.q
            for leg, target in targets.items():
                start = starts[leg]
                apex = max(start[2], target[2]) + t.swing_height
                point = start + (target - start) * across
                point[2] = start[2] + (apex - start[2]) * up - (apex - target[2]) * down
                q = place_limb(self.robot, q, leg, point, what=self._what(f"{names} swing"))
            if k == n:
                for leg, target in targets.items():
                    self.anchor[leg] = np.asarray(target, dtype=float).copy()
            skip = set(targets)
            for limb, point in self.anchor.items():
                if point is not None and limb not in skip:
                    q = place_limb(
                        self.robot,
                        q,
                        limb,
                        point,
                        what=self._what(f"{names} swing"),
                        fork_down=False,
                    )
            self._append(q)
        self.transfer(list(targets), 1.0)

    def move_arm(
        self, joints: np.ndarray, duration: float | None = None, lands: bool = False
    ) -> None:
        """Move the arm's joints (yaw, pitch, extension, wrist) min-jerk to ``joints``;
        with ``lands`` the wheel is on the plate after the last sample (a short approach
        onto a neighbouring entry's exact posture)."""
        if self.anchor[ARM] is not None:
            raise ValueError(f"{self._what('arm move')}: the wheel is on the plate; lift it first")
        idx = self._indices[ARM]
        start = self.q[idx].copy()
        n = self._n(self.timing.arm if duration is None else duration)
        for k in range(1, n + 1):
            q = self.q.copy()
            q[idx] = start + (np.asarray(joints) - start) * min_jerk(k / n)
            if k == n and lands:
                self.anchor[ARM] = limb_points(self.robot, q)[0]
            self._append(self._hold_grounded(q, None, "arm move"))
        if lands:
            self.transfer([ARM], 1.0)

    def move_wheel(
        self,
        point: np.ndarray,
        grounded_at_end: bool,
        posture: np.ndarray | None = None,
        duration: float | None = None,
    ) -> None:
        """The wheel's centre along a straight line to ``point`` (3,) [m]; it lifts off
        at the first sample if it was on the plate, and is on it after the last if
        ``grounded_at_end``. ``posture``: the arm's joints to stay nearest (then the fork
        is not kept pointing down), e.g. the neighbouring entry's."""
        start = limb_points(self.robot, self.q)[0]
        if self.anchor[ARM] is not None:
            self.transfer([ARM], 0.0)
        self.anchor[ARM] = None
        n = self._n(self.timing.wheel_line if duration is None else duration)
        for k in range(1, n + 1):
            target = start + (point - start) * min_jerk(k / n)
            q = place_limb(
                self.robot,
                self.q,
                ARM,
                target,
                preferred=posture,
                what=self._what("wheel line"),
                fork_down=posture is None,
            )
            if k == n and grounded_at_end:
                self.anchor[ARM] = np.asarray(point, dtype=float).copy()
            self._append(self._hold_grounded(q, ARM, "wheel line"))
        if grounded_at_end:
            self.transfer([ARM], 1.0)

    def settle(self, q_final: np.ndarray, grounded: set[str]) -> None:
        """Blend the whole configuration onto ``q_final`` and hold it; ``grounded`` must
        be the limbs on the ground there (the blend is a few mm, so nothing is held)."""
        missing = {k for k, v in self.anchor.items() if v is not None} ^ set(grounded)
        if missing:
            raise ValueError(
                f"{self._what('settle')}: the final contacts differ in {sorted(missing)}"
            )
        model = self.robot.model
        gap = pin.difference(model, self.q, q_final)
        n = self._n(self.timing.settle / 2)
        start = self.q.copy()
        for k in range(1, n + 1):
            self._append(pin.integrate(model, start, gap * float(min_jerk(k / n))))
        self.samples[-1] = q_final.copy()
        self.q = q_final.copy()
        for _ in range(n):
            self._append(q_final.copy())

    def final_gap(self, q_final: np.ndarray) -> float:
        """[rad or m] the largest joint or base-position gap between now and ``q_final``."""
        gap = pin.difference(self.robot.model, self.q, q_final)
        return float(max(np.abs(gap[6:]).max(), np.abs(self.q[:3] - q_final[:3]).max()))
