"""``python -m trajopt build``: exit codes and messages when it cannot finish."""

from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import IO

import pytest

import trajopt.build
from trajopt.__main__ import main


def test_an_interrupted_build_says_so_and_writes_nothing(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def interrupted(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(trajopt.build, "build_library", interrupted)
    assert main(["build", "--out", str(tmp_path)]) == 130
    assert "interrupted: no library file written" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_missing_column_file_is_named(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "nowhere.toml"
    assert main(["build", "--column", str(missing), "--out", str(tmp_path)]) == 2
    assert "nowhere.toml" in capsys.readouterr().err


# --------------------------------------------------------- Ctrl-C with real child processes
REPOSITORY = Path(__file__).resolve().parents[2]
STAGE_CHILD = "multiprocessing.spawn"  # in a stage child's command line (not the tracker's)


def _stat(pid: int) -> list[str] | None:
    """Fields 3.. of ``/proc/<pid>/stat`` (state first), None if the process is gone."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat[stat.rindex(")") + 2 :].split()


def _descendants(pid: int) -> dict[int, str]:
    """The processes below ``pid`` (by parent links in /proc), as {pid: start time}."""
    parents: dict[int, list[tuple[int, str]]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (fields := _stat(int(entry.name))) is not None:
            parents.setdefault(int(fields[1]), []).append((int(entry.name), fields[19]))
    found, todo = {}, [pid]
    while todo:
        for child, start in parents.get(todo.pop(), []):
            found[child] = start
            todo.append(child)
    return found


def _running(pid: int, start: str) -> bool:
    """Whether that process (same start time: not a reused pid) runs and is no zombie."""
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z" and fields[19] == start


def _forward(stream: IO[str], lines: queue.Queue[str | None]) -> None:
    """Every line of ``stream`` into ``lines``, then None at its end."""
    for line in stream:
        lines.put(line)
    lines.put(None)


def _command_line(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


@pytest.mark.slow
@pytest.mark.skipif(sys.platform != "linux", reason="reads the process tree from /proc")
@pytest.mark.parametrize(
    ("moment", "stage_children"),
    [
        ("[down: keyframes] iter", 1),  # IPOPT runs here, the rough stage builds in a child
        ("[down: collocation, fine cover] building", 2),  # rough solves, fine builds
    ],
)
def test_ctrl_c_ends_the_stage_processes_within_a_second(
    tmp_path: Path, moment: str, stage_children: int
) -> None:
    """``python -m trajopt build --coarse --only down`` as a subprocess, interrupted by a
    SIGINT to its process group (what Ctrl-C sends) once its stage children run: every
    stage child is gone within 1 s, the build says so, exits with 130 (within 60 s) and
    writes nothing, and no other child outlives it by more than 1 s.

    Measured: the children ended 0.00-0.27 s after the signal (multiprocessing's resource
    tracker last, as the parent exits); the cases took 15 and 38 s on the shared 2-core
    machine, most of it waiting for the moment. Not covered: a SIGINT while this process
    is inside CasADi's construction of the keyframe NLP, which it notices only when that
    returns (~2 s later, measured; the stage child still ends at once).
    """
    out = tmp_path / "library"
    out.mkdir()
    stderr_path = tmp_path / "stderr.txt"
    command = [sys.executable, "-m", "trajopt", "build", "--coarse", "--only", "down"]
    with stderr_path.open("w") as stderr:
        build = subprocess.Popen(
            [*command, "--out", str(out)],
            cwd=REPOSITORY,
            stdout=subprocess.PIPE,
            stderr=stderr,
            text=True,
            start_new_session=True,  # its own process group, as a terminal's job
        )
    lines: queue.Queue[str | None] = queue.Queue()
    reader = threading.Thread(target=_forward, args=(build.stdout, lines))
    reader.start()
    children: dict[int, str] = {}
    try:
        deadline = time.monotonic() + 180.0  # [s] the fine stage starts after ~15 s
        while (line := lines.get(timeout=max(deadline - time.monotonic(), 0.0))) is not None:
            if line.startswith(f"  {moment}"):
                break
        assert line is not None, f"the build ended before {moment!r}"
        stages: list[int] = []
        while len(stages) != stage_children and time.monotonic() < deadline:
            time.sleep(0.02)
            children = _descendants(build.pid)
            stages = [p for p in children if STAGE_CHILD in _command_line(p)]
        assert len(stages) == stage_children, (line, children)

        os.killpg(build.pid, signal.SIGINT)
        signalled = time.monotonic()
        staged = {p: s for p, s in children.items() if p in stages}
        while time.monotonic() - signalled < 1.0 and any(_running(p, s) for p, s in staged.items()):
            time.sleep(0.01)
        left = {p: _command_line(p) for p, s in staged.items() if _running(p, s)}
        assert not left, f"stage children still running 1 s after the SIGINT: {left}"
        # The parent notices the signal when CasADi's C++ returns: seconds, more under load.
        assert build.wait(timeout=60.0) == 130
        # multiprocessing's resource tracker ends with the parent (which, inside CasADi's
        # C++ at the signal, may take a few seconds more under load).
        exited = time.monotonic()
        while time.monotonic() - exited < 1.0 and any(_running(p, s) for p, s in children.items()):
            time.sleep(0.01)
        left = {p: _command_line(p) for p, s in children.items() if _running(p, s)}
        assert not left, f"still running 1 s after the build exited: {left}"
    finally:
        if build.poll() is None:
            os.killpg(build.pid, signal.SIGKILL)
            build.wait()
        for pid, start in children.items():  # only the build's own children, by pid
            if _running(pid, start):
                os.kill(pid, signal.SIGKILL)
        reader.join(timeout=10.0)
    assert "interrupted: no library file written" in stderr_path.read_text()
    assert list(out.iterdir()) == []
