"""Running the mission command as a user does, in a subprocess: exit code, printed lines,
and the run folder (summary, log, report)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from models.column import DEFAULT_COLUMN_FILE
from player.logging import read_log

ROOT = Path(__file__).resolve().parents[3]


@dataclass
class Run:
    """One finished ``python -m player mission`` run."""

    code: int
    out: str
    err: str
    folder: Path

    @property
    def summary(self) -> dict:
        return json.loads((self.folder / "summary.json").read_text())

    def log(self) -> dict:
        return read_log(self.folder / "mission.mcap")

    @property
    def progress(self) -> list[str]:
        """The state-change lines."""
        return [line for line in self.out.splitlines() if " s sim " in line and "->" in line]


def environment() -> dict[str, str]:
    return {**os.environ, "MUJOCO_GL": "egl", "OPENBLAS_NUM_THREADS": "1"}


def run_mission(folder: Path, *args: str, timeout: float = 1800) -> Run:
    """``python -m player mission --out folder *args``, waited for."""
    done = subprocess.run(
        [sys.executable, "-m", "player", "mission", "--out", str(folder), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env=environment(),
    )
    return Run(done.returncode, done.stdout, done.stderr, folder)


def start_mission_and_wait_for(
    folder: Path, text: str, *args: str, sigint_ignored: bool = False
) -> subprocess.Popen:
    """``python -m player mission --out folder *args`` started, once it has printed a line
    holding ``text`` (e.g. the search's state change); the caller stops it.
    ``sigint_ignored``: start it as a background job is started, SIGINT ignored."""
    child = subprocess.Popen(
        [sys.executable, "-m", "player", "mission", "--out", str(folder), *args],
        stdout=subprocess.PIPE,
        text=True,
        cwd=ROOT,
        env=environment(),
        preexec_fn=(lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
        if sigint_ignored
        else None,
    )
    assert child.stdout is not None
    for line in child.stdout:
        if text in line:
            return child
    child.kill()
    raise AssertionError(f"the mission ended before printing {text!r}")


def write_mission(path: Path, body: str, column: Path = DEFAULT_COLUMN_FILE) -> Path:
    """A mission file at ``path`` in the default column (``body``: the rest of it)."""
    path.write_text(f'column = "{column}"\n{body}')
    return path


SHORT = """
direction = "down"
start_pose = ["-22 in", "0 in", "0 deg"]
safe_location = [0.70, 0.2]
[[inspect]]
tray = 0
waypoints = []
"""

ONE_TRAY_DOWN = """
direction = "down"
start_pose = ["-22 in", "0 in", "0 deg"]
safe_location = [0.75, 0.1]
[[inspect]]
tray = 0
waypoints = []
[[inspect]]
tray = 1
waypoints = []
"""
