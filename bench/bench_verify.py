"""Time of ``python -m player verify`` on the committed library (the second half of
``make library``): every entry played in MuJoCo at every tray where it applies, judged and
recorded, in a copy of the library so the committed verdicts are not touched."""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path

import library
from models.column import default_column
from models.robot_model import RobotModel
from player.verification.verify import verify_library


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def run() -> dict[str, dict]:
    with tempfile.TemporaryDirectory() as folder:
        directory = Path(folder)
        for path in library.DATA_DIR.glob("*.npz"):
            shutil.copy(path, directory / path.name)
        start = time.perf_counter()
        results = verify_library(RobotModel(), default_column(), directory)
        seconds = time.perf_counter() - start
    passed = sum(r.verdict.passed for r in results)
    return {
        "library_verify_time": _figure(
            seconds, "s", f"verify the committed library: {len(results)} plays in MuJoCo"
        ),
        "library_verify_passed": _figure(passed, "-", f"of {len(results)} (entry, tray) pairs"),
    }
