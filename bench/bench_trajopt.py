"""Solve time and iterations of each transition at full resolution, from scratch.

Writes no library file (``build_library(write=False)``). Target (issue 3): each transition
under 60 s on the 2-core CI machine, the whole library under 5 minutes.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from models import default_column
from trajopt.build import build_library

STAGES = {  # what each transition's solve time covers (trajopt.pipeline)
    "down": "keyframes + rough-cover + fine-cover collocation",
    "up": "fine-cover collocation seeded by down reversed",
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
    return figures
