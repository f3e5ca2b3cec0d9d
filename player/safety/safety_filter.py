r"""``SafetyFilter``: the CBF-QP (QP1) of the paper, solved in closed form each tick.

The reduced-order model is the base position :math:`\varphi \in \mathbb{R}^2` (world x-y)
driven by the velocity command :math:`\nu` that the gait tracks. The paper calls it a
double integrator but writes the CBF conditions on :math:`\nu` directly, i.e.
:math:`\dot\varphi = \nu` and :math:`\dot h_i(\varphi, \nu) = \nabla h_i(\varphi)^\top \nu`.
Each tick, with the goal :math:`\xi`:

.. math::

    \nu^* = \arg\min_{\nu_{\min} \le \nu \le \nu_{\max}} \|K_\varphi(\xi - \varphi) - \nu\|^2
    \quad\text{s.t.}\quad
    \nabla h_1^\top \nu \ge -\alpha_1 h_1, \quad
    \nabla h_2^\top \nu \ge -\alpha_2 (h_2 - \delta),

with :math:`h_1` the manway ellipse (:mod:`player.safety.manway_barrier`), :math:`h_2` the
rim circle (:mod:`player.safety.rim_barrier`) and :math:`\delta` the sampled-data margin

.. math::

    \delta = \frac{\Delta t\, \|\nu\|_{\max}^2}{\alpha_2},

with :math:`\Delta t` the control period ``dt`` at which the command is held (the
backend's, given by the caller). A zero-order hold over :math:`\Delta t` gives
:math:`h_2^+ = h_2 + \Delta t \nabla h_2^\top \nu - \Delta t^2 \|\nu\|^2 \ge
(1 - \alpha_2 \Delta t)\, h_2`, so the sampled loop keeps :math:`h_2 \ge 0` exactly when
:math:`\alpha_2 \Delta t \le 1`; :math:`h_1`, convex, gives
:math:`h_1^+ \ge (1 - \alpha_1 \Delta t)\, h_1` with no margin. ``dt = 0`` gives the
paper's continuous-time condition exactly.

Priority: falling into the manway drops the robot onto the tray below, whereas the rim is
the column wall, so :math:`h_1` ranks above :math:`h_2`. When the box cannot satisfy both
(only possible from a state outside the safe set, e.g. after a perception update or when
a CBF is switched back on), :math:`h_1` is kept (or its violation minimised), then
:math:`h_2`'s violation is minimised, then the distance to the reference
(:mod:`player.safety.planar_qp`). The result says so and counters count it.

Use: build once with the backend's control period, ``SafetyFilter.from_column(column,
tray_index, backend.dt)``, then each tick::

    result = safety_filter.solve(position_base_in_world[:2], goal_in_world)
    nu = (result.velocity_x, result.velocity_y)  # [m/s] world

and per mission phase ``safety_filter.enable(manway=False, rim=True)``.
"""

from __future__ import annotations

import logging
import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from player.safety.config import SafetyFilterConfig
from player.safety.exceptions import SafetyFilterError
from player.safety.manway_barrier import ManwayBarrier
from player.safety.planar_qp import solve_planar_cbf_qp
from player.safety.rim_barrier import RimBarrier

if TYPE_CHECKING:
    from models.column import ColumnGeometry

_LOG = logging.getLogger(__name__)
_new_tuple = tuple.__new__  # builds a NamedTuple without its Python-level __new__


class SafetyFilterResult(NamedTuple):
    """One tick of the filter (immutable; a NamedTuple is ~5x cheaper to build than a
    frozen dataclass, which matters at 1 kHz).

    Attributes:
        velocity_x: [m/s] nu_x, safe base velocity command, world x.
        velocity_y: [m/s] nu_y, world y.
        h1: [-] manway barrier at the base (inf when no manway is set).
        h2: [m^2] rim barrier at the base (inf when no tray is set).
        manway_active: h1's condition is enforced and binding at the optimum.
        rim_active: h2's condition is enforced and binding at the optimum.
        manway_relaxed: h1's condition could not be met inside the box and was relaxed.
        rim_relaxed: h2's condition could not be met together with h1 and was relaxed.
    """

    velocity_x: float
    velocity_y: float
    h1: float
    h2: float
    manway_active: bool
    rim_active: bool
    manway_relaxed: bool
    rim_relaxed: bool

    @property
    def relaxed(self) -> bool:
        """Whether any CBF condition was relaxed this tick."""
        return self.manway_relaxed or self.rim_relaxed

    def velocity_in_world(self) -> np.ndarray:
        """nu [m/s] (2,) as a new array."""
        return np.array((self.velocity_x, self.velocity_y))


class SafetyFilter:
    """The CBF safety filter; build once, call :meth:`solve` every tick.

    Attributes:
        config: the parameters.
        dt: [s] the control period at which each command is held.
        manway: the h1 barrier, or None before the manway is known.
        rim: the h2 barrier, or None.
        solve_count: ticks solved.
        manway_relaxation_count: ticks on which h1 was relaxed.
        rim_relaxation_count: ticks on which h2 was relaxed.
    """

    def __init__(
        self,
        dt: float,
        config: SafetyFilterConfig | None = None,
        manway: ManwayBarrier | None = None,
        rim: RimBarrier | None = None,
    ) -> None:
        """Filter with the given barriers (either may be set later).

        Args:
            dt: [s] control period at which the command is held (the backend's ``dt``);
                0 gives the continuous-time conditions.
            config: the parameters (defaults if None).
            manway: the h1 barrier, or None.
            rim: the h2 barrier, or None.

        Raises:
            SafetyFilterError: ``dt`` is negative, not finite, or too long for the class-K
                slopes (alpha * dt > 1).
        """
        self.config = config if config is not None else SafetyFilterConfig()
        c = self.config
        if isinstance(dt, bool) or not (math.isfinite(dt) and dt >= 0.0):
            raise SafetyFilterError(f"SafetyFilter dt: must be a finite time >= 0 [s], got {dt!r}")
        if dt * max(c.alpha_manway, c.alpha_rim) > 1.0:
            raise SafetyFilterError(
                f"SafetyFilter dt: alpha * dt must be <= 1 for the sampled loop to stay safe "
                f"(dt = {dt} s, alpha_manway = {c.alpha_manway} 1/s, alpha_rim = {c.alpha_rim} 1/s)"
            )
        self.dt = float(dt)
        self._gain_x, self._gain_y = c.gain_x, c.gain_y
        self._alpha_1, self._alpha_2 = c.alpha_manway, c.alpha_rim
        self._lo_x, self._lo_y = c.velocity_min
        self._hi_x, self._hi_y = c.velocity_max
        self._delta_2 = self.dt * c.speed_max_squared / c.alpha_rim
        self._enable_manway, self._enable_rim = c.enable_manway, c.enable_rim
        self.manway: ManwayBarrier | None = None
        self.rim: RimBarrier | None = None
        self._enable_1 = self._enable_2 = False
        self.set_manway_barrier(manway)
        self.set_rim_barrier(rim)
        self.solve_count = 0
        self.manway_relaxation_count = 0
        self.rim_relaxation_count = 0
        self._was_relaxed = False

    @classmethod
    def from_column(
        cls,
        column: ColumnGeometry,
        tray_index: int,
        dt: float,
        config: SafetyFilterConfig | None = None,
    ) -> SafetyFilter:
        """Filter for tray ``tray_index`` of a ``models.column.ColumnGeometry``.

        Args:
            column: the column geometry.
            tray_index: the tray the robot stands on.
            dt: [s] control period at which the command is held (the backend's ``dt``).
            config: the parameters (defaults if None).
        """
        config = config if config is not None else SafetyFilterConfig()
        manway, rim = barriers_of_tray(column, tray_index, config, config.base_deviation)
        return cls(dt, config, manway, rim)

    @property
    def rim_sampling_margin(self) -> float:
        """delta [m^2] = dt |nu|_max^2 / alpha_2, subtracted from h2 in its condition."""
        return self._delta_2

    # ------------------------------------------------------------------ configuration
    def set_manway_barrier(self, manway: ManwayBarrier | None) -> None:
        """Replace h1 (e.g. after a perception update); None removes it."""
        self.manway = manway
        if manway is None:
            self._A11 = self._A12 = self._A22 = self._mx = self._my = 0.0
        else:
            self._A11, self._A12 = float(manway.A[0, 0]), float(manway.A[0, 1])
            self._A22 = float(manway.A[1, 1])
            self._mx, self._my = (float(v) for v in manway.center_in_world)
        self._refresh_switches()

    def set_manway_vertices(self, vertices_in_world: np.ndarray) -> None:
        """Refit h1 to four perceived manway corners [m] (4, 2), world frame."""
        self.set_manway_barrier(
            ManwayBarrier.from_vertices(
                vertices_in_world,
                self.config.manway_margin_long,
                self.config.manway_margin_short,
                self.config.base_deviation,
            )
        )

    def set_rim_barrier(self, rim: RimBarrier | None) -> None:
        """Replace h2; None removes it."""
        self.rim = rim
        if rim is None:
            self._tx = self._ty = self._r2 = 0.0
        else:
            self._tx, self._ty = (float(v) for v in rim.center_in_world)
            self._r2 = rim.radius**2
        self._refresh_switches()

    def enable(self, manway: bool, rim: bool) -> None:
        """Switch each CBF on or off (the paper lifts both near the transition spot)."""
        self._enable_manway, self._enable_rim = bool(manway), bool(rim)
        self._refresh_switches()

    def _refresh_switches(self) -> None:
        self._enable_1 = self._enable_manway and self.manway is not None
        self._enable_2 = self._enable_rim and self.rim is not None

    @property
    def enabled(self) -> tuple[bool, bool]:
        """(h1 enforced, h2 enforced)."""
        return self._enable_manway, self._enable_rim

    # ------------------------------------------------------------------ every tick
    def solve(self, position_base_in_world, goal_in_world) -> SafetyFilterResult:
        """Safe velocity command toward a goal.

        Args:
            position_base_in_world: [m] phi, base x-y (a length-2 sequence or more; only
                the first two entries are read).
            goal_in_world: [m] xi, goal x-y.

        Returns:
            The command, both barriers and the active/relaxed flags.
        """
        px, py = float(position_base_in_world[0]), float(position_base_in_world[1])
        kx = self._gain_x * (float(goal_in_world[0]) - px)
        ky = self._gain_y * (float(goal_in_world[1]) - py)
        if self.manway is not None:
            dx, dy = px - self._mx, py - self._my
            ax, ay = self._A11 * dx + self._A12 * dy, self._A12 * dx + self._A22 * dy
            h1 = ax * dx + ay * dy - 1.0
            g1x, g1y = 2.0 * ax, 2.0 * ay
        else:
            h1, g1x, g1y = math.inf, 0.0, 0.0
        if self.rim is not None:
            ex, ey = px - self._tx, py - self._ty
            h2 = self._r2 - ex * ex - ey * ey
            g2x, g2y = -2.0 * ex, -2.0 * ey
        else:
            h2, g2x, g2y = math.inf, 0.0, 0.0
        use_1 = self._enable_1
        use_2 = self._enable_2
        b1 = -self._alpha_1 * h1 if use_1 else 0.0
        b2 = -self._alpha_2 * (h2 - self._delta_2) if use_2 else 0.0
        # fast path: the clipped reference satisfies both conditions (the common case)
        lo_x, hi_x, lo_y, hi_y = self._lo_x, self._hi_x, self._lo_y, self._hi_y
        nx = lo_x if kx < lo_x else (hi_x if kx > hi_x else kx)
        ny = lo_y if ky < lo_y else (hi_y if ky > hi_y else ky)
        if (not use_1 or g1x * nx + g1y * ny > b1) and (not use_2 or g2x * nx + g2y * ny > b2):
            self.solve_count += 1
            self._was_relaxed = False
            return _new_tuple(SafetyFilterResult, (nx, ny, h1, h2, False, False, False, False))
        nx, ny, relaxed_1, relaxed_2, active_1, active_2 = solve_planar_cbf_qp(
            kx, ky, g1x, g1y, b1, use_1, g2x, g2y, b2, use_2, lo_x, hi_x, lo_y, hi_y
        )
        self.solve_count += 1
        if relaxed_1 or relaxed_2:
            self.manway_relaxation_count += relaxed_1
            self.rim_relaxation_count += relaxed_2
            if not self._was_relaxed:
                _LOG.warning(
                    "safety filter relaxed %s at base (%.3f, %.3f) m: h1 = %.4f, h2 = %.4f m^2",
                    "h1" if relaxed_1 else "h2",
                    px,
                    py,
                    h1,
                    h2,
                )
            self._was_relaxed = True
        else:
            self._was_relaxed = False
        return _new_tuple(
            SafetyFilterResult, (nx, ny, h1, h2, active_1, active_2, relaxed_1, relaxed_2)
        )


def barriers_of_tray(
    column: ColumnGeometry,
    tray_index: int,
    config: SafetyFilterConfig | None = None,
    base_deviation: float = 0.0,
) -> tuple[ManwayBarrier, RimBarrier]:
    """h1 and h2 of tray ``tray_index`` on the column's true geometry, with ``config``'s
    margins, each tightened by ``base_deviation`` [m]. With 0 these are the paper's
    barriers, the ones a safety claim is judged by at the measured base; the filter uses
    them tightened by its bound on how far the base strays from its point."""
    config = config if config is not None else SafetyFilterConfig()
    manway = ManwayBarrier.from_vertices(
        column.manway_vertices_in_world(tray_index),
        config.manway_margin_long,
        config.manway_margin_short,
        base_deviation,
    )
    rim = RimBarrier.from_tray(
        column.tray_center_in_world(tray_index)[:2],
        column.tray_radius,
        config.base_rim_margin + base_deviation,
    )
    return manway, rim
