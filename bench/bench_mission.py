"""The default mission end to end (``missions/default.toml``, seed 0), as ``make mission``
plays it: its realtime factor and tick percentiles, from the run's own summary; and the
wall time of ``make mission`` itself (the venv already built), timed around the command.

The mission's physics dominates: quote these beside this run's ``mujoco_step_median``.
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        env = {**os.environ, "MUJOCO_GL": "egl", "OPENBLAS_NUM_THREADS": "1"}
        start = time.perf_counter()
        subprocess.run(
            ["make", "-s", "mission", f"MISSION_ARGS=--out {out}"],
            cwd=ROOT, env=env, check=True, capture_output=True, timeout=3600,
        )  # fmt: skip
        wall = time.perf_counter() - start
        summary = json.loads((out / "summary.json").read_text())
        log_size = (out / "mission.mcap").stat().st_size
    if not summary["success"]:
        raise RuntimeError(f"the default mission halted: {summary['halted']}")
    return {
        "mission_realtime_factor": _figure(
            summary["realtime_factor"], "x", "default 3-tray mission: sim time / wall time"
        ),
        "mission_sim_time": _figure(summary["sim_time_s"], "s", "default mission, robot time"),
        "mission_tick_p50": _figure(summary["p50_tick_us"], "us", "mission tick (all states)"),
        "mission_tick_p99": _figure(summary["p99_tick_us"], "us", "mission tick (all states)"),
        "mission_tick_max": _figure(
            summary["max_tick_us"], "us", "slowest tick: a depth image and its detection"
        ),
        "make_mission_wall": _figure(wall, "s", "make mission, venv built, report included"),
        "mission_log_size": _figure(log_size / 1e6, "MB", "mission.mcap of the default mission"),
    }
