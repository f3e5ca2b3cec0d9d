"""Solve time and iterations of each transition at full resolution, from scratch.

Writes no library file (``build_library(write=False)``). Target (issue 3): each transition
under 60 s on the 2-core CI machine, the whole library under 5 minutes. The library is
built as ``make library`` builds it (each collocation NLP of *down* built in a child
process while the stage before it solves); *down* is then solved again in one process,
in the same run, for the gain of the background builds, and twice more as the library
builds it, for the spread of its time (this VM's speed varies by up to ~20 %).
"""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from models import default_column
from trajopt.build import build_library
from trajopt.pipeline import PipelineConfig

REPEATS = 2  # [-] extra solves of *down* for the spread of its time

STAGES = {  # what each transition's solve time covers (trajopt.pipeline.Transitions)
    "down": "wall time of keyframes + rough-cover + fine-cover collocation, each "
    "collocation NLP built on the second core while the stage before it solves",
    "up": "build + IPOPT of the fine-cover collocation seeded by down reversed",
}


def run() -> dict[str, dict]:
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as out:
        rows, _ = build_library(default_column(), Path(out), write=False)
    total = time.perf_counter() - start
    figures: dict[str, dict] = {
        "trajopt_library_total": {
            "value": total,
            "unit": "s",
            "note": "solve every transition from scratch (target < 300 s)",
        }
    }
    for row in rows:
        figures[f"trajopt_{row.name}_solve_time"] = {
            "value": row.solve_time,
            "unit": "s",
            "note": f"{STAGES.get(row.name, 'collocation')}, IPOPT {row.status} (target < 60 s)",
        }
        figures[f"trajopt_{row.name}_iterations"] = {
            "value": row.iterations,
            "unit": "-",
            "note": f"IPOPT iterations, max violation {row.max_violation:.1e}",
        }
    down = next(r for r in rows if r.name == "down")
    repeats = [down]
    for _ in range(REPEATS):
        with tempfile.TemporaryDirectory() as out:
            (again,), _ = build_library(default_column(), Path(out), only="down", write=False)
        repeats.append(again)
    times = [r.solve_time for r in repeats]
    figures["trajopt_down_solve_time_max"] = {
        "value": max(times),
        "unit": "s",
        "note": f"slowest of {len(times)} solves of down in this run (median "
        f"{statistics.median(times):.1f} s, fastest {min(times):.1f} s; iterations "
        f"{', '.join(str(r.iterations) for r in repeats)}; target < 60 s)",
    }
    with tempfile.TemporaryDirectory() as out:
        (one,), _ = build_library(
            default_column(), Path(out), only="down", config=PipelineConfig(background=False)
        )
    figures["trajopt_down_solve_time_one_process"] = {
        "value": one.solve_time,
        "unit": "s",
        "note": f"down with every NLP built in the process that solves it, {one.iterations} "
        f"iterations (background builds: {down.iterations})",
    }
    figures["trajopt_down_background_build_speedup"] = {
        "value": one.solve_time / down.solve_time,
        "unit": "x",
        "note": "down one-process time / with background builds, same run",
    }
    return figures
