"""The supported tray spacings (``trajopt.scene.SUPPORTED_TRAY_SPACING``): the library built
from scratch and verified in MuJoCo for columns that differ from the default only in their
tray spacing, 20, 22, 24 and 26 in (each as ``make library COLUMN=FILE`` would, into a
temporary directory): per entry (transitions and intermediate motions) its solve time,
IPOPT iterations or SCIP nodes, and the verdict of every (entry, tray) play; per spacing
the build plus verify time, or the build's refusal (a spacing outside
``SUPPORTED_TRAY_SPACING``: value 0, the reason in the note)."""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from models import RobotModel
from models.column import DEFAULT_COLUMN_FILE, load_column
from player.verification.verify import verify_library
from trajopt.build import build_library
from trajopt.exceptions import TrajoptError

SPACINGS = (20.0, 22.0, 24.0, 26.0)  # [in]


def _figure(value: float, unit: str, note: str) -> dict:
    return {"value": float(value), "unit": unit, "note": note}


def _column_file(folder: Path, inches: float) -> Path:
    """The default column file with its tray spacing set to ``inches`` (as a user writes
    one for ``make library COLUMN=FILE``; every tray's height follows from it)."""
    text = DEFAULT_COLUMN_FILE.read_text()
    default = 'tray_spacing = "22 in"'
    if default not in text:
        raise RuntimeError(f"{DEFAULT_COLUMN_FILE} no longer says {default}")
    path = folder / f"column_{inches:.0f}in.toml"
    path.write_text(text.replace(default, f'tray_spacing = "{inches:g} in"'))
    return path


def run() -> dict[str, dict]:
    figures: dict[str, dict] = {}
    robot = RobotModel()
    for inches in SPACINGS:
        tag = f"spacing_{inches:.0f}in"
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            directory = Path(folder) / "library"
            column = load_column(_column_file(Path(folder), inches))
            try:
                rows, _ = build_library(column, directory)
            except TrajoptError as error:
                figures[f"{tag}_built"] = _figure(0, "-", f"refused: {error}")
                continue
            results = verify_library(robot, column, directory)
        figures[f"{tag}_built"] = _figure(
            sum(row.written is not None for row in rows), "-", f"of {len(rows)} entries written"
        )
        figures[f"{tag}_build_and_verify_time"] = _figure(
            time.perf_counter() - start, "s", "make library COLUMN=FILE: the build plus verify"
        )
        for row in rows:
            figures[f"{tag}_{row.name}_solve_time"] = _figure(
                row.solve_time, "s", f"{row.status}, max violation {row.max_violation:.1e}"
            )
            figures[f"{tag}_{row.name}_iterations"] = _figure(
                row.iterations, "-", "IPOPT iterations, or SCIP nodes for an intermediate motion"
            )
            plays = [r.verdict for r in results if r.verdict.entry == row.name]
            failed = "; ".join(f"tray {v.tray}: {', '.join(v.failed)}" for v in plays if v.failed)
            figures[f"{tag}_{row.name}_verified"] = _figure(
                sum(v.passed for v in plays),
                "-",
                f"of {len(plays)} trays passed verify" + (f" ({failed})" if failed else ""),
            )
    return figures
