"""Unit conversion: the one place where the paper's inches become metres.

Everything inside the toolkit is SI (metres, radians, seconds, kilograms). The column
description files may write lengths with a unit suffix (``"22 in"``), which
:func:`parse_length` converts once, here.
"""

from __future__ import annotations

import math

INCH = 0.0254  # [m] exact, by definition of the international inch
DEGREE = math.pi / 180.0  # [rad]

_LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": INCH}
_ANGLE_UNITS = {"rad": 1.0, "deg": DEGREE}


def _parse(value: object, units: dict[str, float], kind: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"expected a {kind}, got a boolean")
    if isinstance(value, int | float):
        result = float(value)
    elif isinstance(value, str):
        parts = value.split()
        if len(parts) != 2 or parts[1] not in units:
            raise ValueError(
                f"expected a {kind} like '1.5 {next(iter(units))}' with a unit in "
                f"{sorted(units)}, got {value!r}"
            )
        try:
            result = float(parts[0]) * units[parts[1]]
        except ValueError:
            raise ValueError(f"expected a number before the unit, got {value!r}") from None
    else:
        raise ValueError(f"expected a {kind}, got {type(value).__name__}")
    if not math.isfinite(result):
        raise ValueError(f"expected a finite {kind}, got {value!r}")
    return result


def parse_length(value: object) -> float:
    """Convert a length to metres.

    Args:
        value: A number (already in metres) or a string ``"<number> <unit>"`` with
            unit ``m``, ``cm``, ``mm`` or ``in``.

    Returns:
        The length in metres.

    Raises:
        ValueError: If the value is not a finite length.
    """
    return _parse(value, _LENGTH_UNITS, "length")


def parse_angle(value: object) -> float:
    """Convert an angle to radians (a number is already radians; ``"90 deg"`` works too)."""
    return _parse(value, _ANGLE_UNITS, "angle")
