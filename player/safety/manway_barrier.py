r"""``ManwayBarrier``: the ellipse CBF :math:`h_1` that keeps the base off the manway.

From the four vertices :math:`v_1 \dots v_4` of the rectangular manway (world x-y) we take
its centre :math:`\bar\varphi` (the vertices' mean), the long and short sides
:math:`L_l, L_s` and the yaw :math:`\theta` of the long side. With the paper's

.. math::

    A = \begin{bmatrix}
        \frac{\cos^2\theta}{a^2} + \frac{\sin^2\theta}{b^2} &
        \left(\frac{1}{a^2} - \frac{1}{b^2}\right)\cos\theta\sin\theta \\
        \left(\frac{1}{a^2} - \frac{1}{b^2}\right)\cos\theta\sin\theta &
        \frac{\sin^2\theta}{a^2} + \frac{\cos^2\theta}{b^2}
    \end{bmatrix},\quad
    B = -2\bar\varphi^\top A,\quad c = \bar\varphi^\top A \bar\varphi - 1,

the barrier and its gradient are

.. math::

    h_1(\varphi) = \varphi^\top A \varphi + B \varphi + c
                 = (\varphi - \bar\varphi)^\top A (\varphi - \bar\varphi) - 1,
    \qquad \nabla h_1(\varphi) = 2 A \varphi + B^\top.

:math:`h_1` is dimensionless, negative inside the ellipse.

Semi-axes. The paper writes :math:`a = L_l + \varepsilon_l`, :math:`b = L_s + \varepsilon_s`.
We want the ellipse to contain the manway grown by the robot's half-size margins
:math:`\rho_l, \rho_s` [m], i.e. the rectangle of half-sides
:math:`l' = L_l/2 + \rho_l`, :math:`s' = L_s/2 + \rho_s`. An ellipse with the same axes
contains that rectangle iff :math:`l'^2/a^2 + s'^2/b^2 \le 1`; the smallest-area one
(the affine image of a square's circumcircle) has

.. math::

    a = \sqrt{2}\,(L_l/2 + \rho_l), \qquad b = \sqrt{2}\,(L_s/2 + \rho_s),

which is the paper's form with :math:`\varepsilon_l = a - L_l = \sqrt2 \rho_l -
(1 - 1/\sqrt2) L_l` (so :math:`a \approx L_l` for a small margin: the paper's
:math:`a = L_l + \varepsilon` with the *full* side length is consistent with this).
Taking :math:`a = L_l/2 + \varepsilon` instead would leave the rectangle's corners outside
the ellipse for any margin below :math:`(\sqrt2 - 1) L_l/2`.

Clearance. The filter's point :math:`\varphi` is not where the robot is: the measured base
is :math:`\varphi` plus the gait's sway plus tracking error, within a bound :math:`d`. So
that :math:`h_1 \ge 0` holds at the measured base, the filter can use an ellipse
:math:`E' \supseteq E \oplus B_d` (the paper's ellipse grown by :math:`d` in every
direction): then :math:`h_1'(\varphi) \ge 0` and :math:`|p - \varphi| \le d` give
:math:`h_1(p) \ge 0`. With support functions :math:`\sigma_E(u) = \sqrt{a^2u_1^2 + b^2u_2^2}`
(unit :math:`u` in the ellipse's axes), :math:`E'` with :math:`b' = b + d` contains the
grown set iff for all :math:`t = u_1^2 \in [0, 1]`

.. math:: a'^2 t + b'^2 (1 - t) \ge \big(\sqrt{a^2 t + b^2 (1 - t)} + d\big)^2,

and :meth:`ManwayBarrier.from_vertices` takes the smallest such :math:`a'` (the maximum over
a fine grid of :math:`t`, plus 1e-9 m). :math:`a' = a + d, b' = b + d` would not do: the
inequality fails between the axes (by 2.4 mm for the default manway and a 0.1 m bound).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from player.safety.exceptions import SafetyFilterError

_RECTANGLE_TOLERANCE = 0.05  # [-] relative mismatch of opposite sides accepted from perception


@dataclass(frozen=True, slots=True)
class ManwayBarrier:
    """The ellipse barrier :math:`h_1` around one manway (world frame).

    Attributes:
        center_in_world: [m] (2,) ellipse centre, the manway's centre.
        yaw: [rad] angle from the world x axis to the manway's long side.
        semi_axis_long: [m] a, along the long side.
        semi_axis_short: [m] b, along the short side.
        A: [1/m^2] (2, 2) quadratic form of the paper.
        B: [1/m] (2,) linear term of the paper.
        c: [-] constant term of the paper.
    """

    center_in_world: np.ndarray
    yaw: float
    semi_axis_long: float
    semi_axis_short: float
    A: np.ndarray
    B: np.ndarray
    c: float

    @classmethod
    def from_ellipse(
        cls, center_in_world: np.ndarray, yaw: float, semi_axis_long: float, semi_axis_short: float
    ) -> ManwayBarrier:
        """Build A, B, c exactly as the paper writes them.

        Raises:
            SafetyFilterError: A semi-axis is not positive and finite.
        """
        for name, value in (
            ("semi_axis_long", semi_axis_long),
            ("semi_axis_short", semi_axis_short),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise SafetyFilterError(f"ManwayBarrier: {name} must be positive, got {value}")
        center = np.array(center_in_world, dtype=float).reshape(2)
        cos, sin = math.cos(yaw), math.sin(yaw)
        ia2, ib2 = 1.0 / semi_axis_long**2, 1.0 / semi_axis_short**2
        off = (ia2 - ib2) * cos * sin
        A = np.array([[cos**2 * ia2 + sin**2 * ib2, off], [off, sin**2 * ia2 + cos**2 * ib2]])
        B = -2.0 * center @ A
        c = float(center @ A @ center - 1.0)
        for array in (center, A, B):
            array.setflags(write=False)
        return cls(center, float(yaw), float(semi_axis_long), float(semi_axis_short), A, B, c)

    @classmethod
    def from_vertices(
        cls,
        vertices_in_world: np.ndarray,
        margin_long: float,
        margin_short: float,
        clearance: float = 0.0,
    ) -> ManwayBarrier:
        """Build the barrier from the manway's four corners, in order around the rectangle.

        Args:
            vertices_in_world: [m] (4, 2) corners (either orientation), e.g. from
                ``ColumnGeometry.manway_vertices_in_world`` or the perception stack.
            margin_long: [m] rho_l, robot half-size margin added along the long side.
            margin_short: [m] rho_s, margin added along the short side.
            clearance: [m] d, the ellipse grown to contain every point within d of the
                paper's ellipse (see the module docstring); 0 gives the paper's.

        Raises:
            SafetyFilterError: The vertices are not a rectangle (degenerate, unordered or
                sides mismatched by more than ``_RECTANGLE_TOLERANCE``) or a margin is
                negative.
        """
        v = np.asarray(vertices_in_world, dtype=float)
        if v.shape != (4, 2) or not np.all(np.isfinite(v)):
            raise SafetyFilterError(f"manway vertices must be a finite (4, 2) array, got {v.shape}")
        for name, value in (
            ("margin_long", margin_long),
            ("margin_short", margin_short),
            ("clearance", clearance),
        ):
            if not (math.isfinite(value) and value >= 0.0):
                raise SafetyFilterError(f"ManwayBarrier: {name} must be >= 0, got {value}")
        edges = np.roll(v, -1, axis=0) - v
        lengths = np.hypot(edges[:, 0], edges[:, 1])
        side_a, side_b = 0.5 * (lengths[0] + lengths[2]), 0.5 * (lengths[1] + lengths[3])
        if min(side_a, side_b) <= 1e-6:
            raise SafetyFilterError(f"manway vertices are degenerate: side lengths {lengths}")
        mismatch = max(abs(lengths[0] - lengths[2]) / side_a, abs(lengths[1] - lengths[3]) / side_b)
        diagonals = (np.hypot(*(v[2] - v[0])), np.hypot(*(v[3] - v[1])))
        expected = math.hypot(side_a, side_b)
        if mismatch > _RECTANGLE_TOLERANCE or any(
            abs(d - expected) > _RECTANGLE_TOLERANCE * expected for d in diagonals
        ):
            raise SafetyFilterError(
                f"manway vertices are not an ordered rectangle: sides {lengths}, "
                f"diagonals {diagonals}"
            )
        long_edge = edges[0] - edges[2] if side_a >= side_b else edges[1] - edges[3]
        yaw = math.atan2(long_edge[1], long_edge[0])
        yaw = (yaw + 0.5 * math.pi) % math.pi - 0.5 * math.pi  # an ellipse has yaw mod pi
        length, width = max(side_a, side_b), min(side_a, side_b)
        a = math.sqrt(2.0) * (0.5 * length + margin_long)
        b = math.sqrt(2.0) * (0.5 * width + margin_short)
        return cls.from_ellipse(v.mean(axis=0), yaw, *grown_semi_axes(a, b, clearance))

    def value(self, position_in_world: np.ndarray) -> float:
        """h1 [-] at a base position [m] (2,)."""
        p = np.asarray(position_in_world, dtype=float)
        return float(p @ self.A @ p + self.B @ p + self.c)

    def gradient(self, position_in_world: np.ndarray) -> np.ndarray:
        """Gradient of h1 [1/m] (2,) at a base position [m] (2,)."""
        return 2.0 * self.A @ np.asarray(position_in_world, dtype=float) + self.B


def grown_semi_axes(a: float, b: float, clearance: float) -> tuple[float, float]:
    """Semi-axes [m] (a', b') of an ellipse that contains the ellipse (a, b) grown by
    ``clearance`` [m] in every direction, with b' = b + clearance and a' the smallest that
    does (see the module docstring). The axes may come in either order."""
    if clearance == 0.0:
        return a, b
    swap = a < b
    if swap:
        a, b = b, a
    t = np.linspace(1e-6, 1.0, 20001)
    grown = (np.sqrt(a * a * t + b * b * (1.0 - t)) + clearance) ** 2
    b_grown = b + clearance
    a_grown = math.sqrt(float(np.max((grown - b_grown**2 * (1.0 - t)) / t))) + 1e-9
    return (b_grown, a_grown) if swap else (a_grown, b_grown)
