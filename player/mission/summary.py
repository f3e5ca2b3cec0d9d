"""``summary.json`` of a mission: what it did, measured, in one flat-ish JSON object.

Two runs with the same seed give the same summary except the timing fields
(:data:`TIMING_FIELDS`).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from library.metadata import code_version
from player.mission.driver import MissionResult

TIMING_FIELDS = ("wall_time_s", "realtime_factor", "max_tick_us", "p99_tick_us", "p50_tick_us")


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None


def _json_safe(value: object) -> object:
    """``value`` with every non-finite float (nothing measured, or no bound) as None and
    numpy scalars as Python numbers, so the file is strict JSON."""
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float):
        return _finite(value)
    return value


def summary(result: MissionResult, seed: int, mission_file: str, column_file: str) -> dict:
    """The summary of ``result`` (SI units; None where nothing was measured)."""
    ticks = np.frombuffer(result.tick_times, dtype=float) if result.tick_times else np.zeros(1)
    data = {
        "success": result.success,
        "halted": result.halted,
        "states": [
            {
                "state": v.state.value,
                "tray": v.tray,
                "start": v.start,
                "end": v.end,
                "figure": v.figure,
            }
            for v in result.visits
        ],
        "trays_inspected": result.trays_inspected,
        "waypoints": result.waypoints,
        "transitions": result.transitions,
        "min_h1": _finite(result.min_h1),
        "min_h2": _finite(result.min_h2),
        "unsafe_footholds": result.unsafe_footholds,
        "landed_footholds": result.landed_footholds,
        "fell": result.fell,
        "damped": result.damped,
        "max_tick_us": float(ticks.max() * 1e6),
        "p99_tick_us": float(np.percentile(ticks, 99) * 1e6),
        "p50_tick_us": float(np.percentile(ticks, 50) * 1e6),
        "sim_time_s": result.sim_time,
        "wall_time_s": result.wall_time,
        "realtime_factor": result.sim_time / result.wall_time if result.wall_time else None,
        "seed": seed,
        "mission": mission_file,
        "column": column_file,
        "code_version": code_version(),
        "library_entries": result.entries,
        # on the estimator only: its errors against the simulator's truth
        "estimation": result.estimation or None,
        "max_estimate_error": result.max_estimate_error if result.estimation else None,
    }
    return _json_safe(data)  # type: ignore[return-value]


def write_summary(data: dict, path: str | Path) -> Path:
    """Write ``data`` as JSON to ``path``; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n")
    return path
