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

Every segment's duration is a floor: the segment is built over it and, if a joint then
moves between two samples faster than :data:`RATE_FRACTION` of the model's velocity limit
(``RobotModel().model.velocityLimit``; the lead screw's 0.1 m/s is the one that binds),
built again over a duration scaled from that rate (:meth:`MotionBuilder._timed`). A
segment whose rate does not come down when slowed (a jump between IK postures at one
sample) raises :class:`~trajopt.exceptions.TrajoptError`: it is never clipped.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from models import RobotModel
from models.blend import min_jerk
from models.rotations import yaw_from_xyzw
from trajopt.exceptions import TrajoptError
from trajopt.intermediate.limb_ik import place_limb
from trajopt.intermediate.limb_places import limb_points, limb_q_indices
from trajopt.intermediate.sequence_problem import LIMBS

ARM = "wheel"
# [-] every joint's rate between two samples at most this fraction of its velocity limit
RATE_FRACTION = 0.9
_RETIMES = 6  # times a segment is built again, slower, before it is declared a jump


@dataclass(frozen=True, slots=True)
class MotionTiming:
    """Durations and heights of the segments. The durations are floors: a segment that
    would move a joint faster than :data:`RATE_FRACTION` of its limit is slowed down.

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

    def rate_ratio(self, q: list[np.ndarray] | np.ndarray) -> tuple[float, int, int]:
        """The largest joint rate between consecutive samples ``q`` (``dt`` apart) as a
        fraction of the joint's velocity limit; with the sample pair and the joint (its
        velocity index) where it is reached."""
        model = self.robot.model
        limit = model.velocityLimit[6:]
        worst, at, joint = 0.0, 0, 6
        for k in range(len(q) - 1):
            ratio = np.abs(pin.difference(model, q[k], q[k + 1])[6:]) / (self.timing.dt * limit)
            j = int(np.argmax(ratio))
            if ratio[j] > worst:
                worst, at, joint = float(ratio[j]), k, 6 + j
        return worst, at, joint

    def _timed(
        self, duration: float, path: Callable[[int], list[np.ndarray]], segment: str
    ) -> list[np.ndarray]:
        """The samples ``path(n)`` of a segment (``n`` samples after the current one, at
        ``min_jerk(k / n)`` along a path that does not depend on ``n``), ``n`` from
        ``duration`` or, where a joint would then move faster than :data:`RATE_FRACTION`
        of its velocity limit, from the duration scaled by that rate (a min-jerk's rates
        scale with 1 / duration).

        Raises:
            TrajoptError: slowed down, the rate did not come down with the duration: a
                jump (an IK branch change) at one sample; names the segment, the joint,
                the time in the segment and the rate.
        """
        n = self._n(duration)
        previous = math.inf
        for _ in range(_RETIMES):
            samples = path(n)
            ratio, at, joint = self.rate_ratio([self.q, *samples])
            if ratio <= RATE_FRACTION:
                return samples
            if ratio > 0.7 * previous:
                break
            previous = ratio
            n = math.ceil(n * ratio / RATE_FRACTION * 1.02)
        model = self.robot.model
        name = self.robot.joint_names[joint - 6]
        raise TrajoptError(
            f"{self._what(segment)}: {name} moves at {ratio:.2f} times its velocity limit "
            f"({model.velocityLimit[joint]:g}) at {at * self.timing.dt:.2f} s into the segment "
            f"({n} samples), and slowing the segment does not bring it down (a jump)"
        )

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

        def path(n: int) -> list[np.ndarray]:
            out, q = [], self.q
            for k in range(1, n + 1):
                q = q.copy()
                self._set_base(q, start + (goal - start) * min_jerk(k / n))
                q = self._hold_grounded(q, None, "body shift")
                out.append(q)
            return out

        samples = self._timed(
            self.timing.shift if duration is None else duration, path, "body shift"
        )
        for q in samples:
            self._append(q)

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
        names = "+".join(targets)

        def path(n: int) -> list[np.ndarray]:
            out, q = [], self.q
            for k in range(1, n + 1):
                tau = k / n
                up = min_jerk(tau / 0.25)
                across = min_jerk((tau - 0.25) / 0.5)
                down = min_jerk((tau - 0.75) / 0.25)
                for leg, target in targets.items():
                    start = starts[leg]
                    apex = max(start[2], target[2]) + t.swing_height
                    point = start + (target - start) * across
                    point[2] = start[2] + (apex - start[2]) * up - (apex - target[2]) * down
                    q = place_limb(self.robot, q, leg, point, what=self._what(f"{names} swing"))
                for limb, point in self.anchor.items():
                    if point is not None and limb not in targets:
                        q = place_limb(
                            self.robot,
                            q,
                            limb,
                            point,
                            what=self._what(f"{names} swing"),
                            fork_down=False,
                        )
                out.append(q)
            return out

        samples = self._timed(t.swing, path, f"{names} swing")
        for k, q in enumerate(samples):
            if k == len(samples) - 1:
                for leg, target in targets.items():
                    self.anchor[leg] = np.asarray(target, dtype=float).copy()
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
        goal = np.asarray(joints, dtype=float)

        def path(n: int) -> list[np.ndarray]:
            out: list[np.ndarray] = []
            for k in range(1, n + 1):
                q = (out[-1] if out else self.q).copy()
                q[idx] = start + (goal - start) * min_jerk(k / n)
                out.append(self._hold_grounded(q, None, "arm move"))
            return out

        samples = self._timed(self.timing.arm if duration is None else duration, path, "arm move")
        for k, q in enumerate(samples):
            if k == len(samples) - 1 and lands:
                self.anchor[ARM] = limb_points(self.robot, q)[0]
            self._append(q)
        if lands:
            self.transfer([ARM], 1.0)

    def move_wheel(
        self,
        point: np.ndarray,
        grounded_at_end: bool,
        posture: np.ndarray | None = None,
        duration: float | None = None,
        posture_to: np.ndarray | None = None,
    ) -> None:
        """The wheel's centre along a straight line to ``point`` (3,) [m]; it lifts off
        at the first sample if it was on the plate, and is on it after the last if
        ``grounded_at_end``. ``posture``: the arm's joints to stay nearest (then the fork
        is not kept pointing down), e.g. the neighbouring entry's. ``posture_to``: the
        arm's joints at ``point`` to end in; the posture stayed nearest goes min-jerk from
        the current joints to them along the line (the fork term off), so that the arm
        changes posture at a bounded rate instead of jumping to the fork-down posture at
        the first sample, as the fork-down IK does from a posture it did not choose."""
        start = limb_points(self.robot, self.q)[0]
        if self.anchor[ARM] is not None:
            self.transfer([ARM], 0.0)
        self.anchor[ARM] = None
        idx = self._indices[ARM]
        held = self.q[idx].copy()

        def path(n: int) -> list[np.ndarray]:
            out, q = [], self.q
            for k in range(1, n + 1):
                s = min_jerk(k / n)
                near = posture
                if posture_to is not None:
                    near = held + (np.asarray(posture_to) - held) * s
                q = place_limb(
                    self.robot,
                    q,
                    ARM,
                    start + (point - start) * s,
                    preferred=near,
                    what=self._what("wheel line"),
                    fork_down=near is None,
                )
                q = self._hold_grounded(q, ARM, "wheel line")
                out.append(q)
            return out

        samples = self._timed(
            self.timing.wheel_line if duration is None else duration, path, "wheel line"
        )
        for k, q in enumerate(samples):
            if k == len(samples) - 1 and grounded_at_end:
                self.anchor[ARM] = np.asarray(point, dtype=float).copy()
            self._append(q)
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
        start = self.q.copy()

        def path(n: int) -> list[np.ndarray]:
            out = [pin.integrate(model, start, gap * float(min_jerk(k / n))) for k in range(1, n)]
            return [*out, q_final.copy()]

        hold = self._n(self.timing.settle / 2)
        for q in self._timed(self.timing.settle / 2, path, "settle"):
            self._append(q)
        for _ in range(hold):
            self._append(q_final.copy())

    def final_gap(self, q_final: np.ndarray) -> float:
        """[rad or m] the largest joint or base-position gap between now and ``q_final``."""
        gap = pin.difference(self.robot.model, self.q, q_final)
        return float(max(np.abs(gap[6:]).max(), np.abs(self.q[:3] - q_final[:3]).max()))
