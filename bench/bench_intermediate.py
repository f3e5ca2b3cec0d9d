"""The intermediate motions: each contact-sequence MIQP's SCIP time, branch-and-bound nodes
and horizon (target: under 0.5 s each), the wall time of its whole solve (cvxpy's
canonicalisation included), and the time to build all four entries from the committed
transitions (plan, motion, checks; no file written). MuJoCo's step time is the usual
reference for the machine's speed (``mujoco_step_median`` of bench_models)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import library
from models import RobotModel, default_column
from trajopt.intermediate import build_intermediates


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    robot = RobotModel()
    column = default_column()
    down, up = (
        library.load(n, robot_hash=robot.content_hash, column=column) for n in ("down", "up")
    )
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        built = build_intermediates(column, Path(folder), down, up, write=False)
    total = time.perf_counter() - start
    figures: dict[str, dict] = {}
    for name, (motion, _, elapsed) in built.items():
        sequence = motion.sequence
        order = " -> ".join("+".join(m) for m in sequence.moves())
        figures[f"miqp_{name}_solve"] = _figure(
            sequence.solve_time, "s", f"SCIP, winning horizon ({order})"
        )
        figures[f"miqp_{name}_wall"] = _figure(
            sequence.total_time, "s", "every horizon tried, cvxpy build and canonicalisation"
        )
        figures[f"miqp_{name}_nodes"] = _figure(sequence.nodes, "-", "SCIP branch-and-bound")
        figures[f"miqp_{name}_horizon"] = _figure(
            sequence.horizon, "steps", f"tried {list(sequence.horizons_tried)}"
        )
        figures[f"intermediate_{name}_build"] = _figure(
            elapsed, "s", f"MIQP, IK motion ({motion.t[-1]:.1f} s long), CoM and clearance checks"
        )
    figures["intermediate_build_total"] = _figure(
        total, "s", "all four entries from the committed transitions (robot model load included)"
    )
    return figures
