"""MCAP mission logs: round trip, decimation, and nothing lost when the loop fails."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from player.logging import McapLogger, McapLoggerConfig, read_log


def test_round_trip_and_decimation(tmp_path):
    path = tmp_path / "logs" / "run.mcap"
    with McapLogger(path, McapLoggerConfig(state_rate=100.0)) as log:
        for k in range(1000):  # 1 s at 1 kHz
            log.log_sample("/state", k * 1e-3, q=np.full(3, k, dtype=float))
        log.event(0.5, "phase", name="walk")
    records = read_log(path)
    states = records["/state"]
    assert len(states) == 100
    assert states[1]["q"] == [10.0, 10.0, 10.0]
    assert records["/event"] == [{"t": 0.5, "text": "phase", "name": "walk"}]


def test_exception_in_loop_still_leaves_a_readable_log(tmp_path):
    path = tmp_path / "crash.mcap"
    with pytest.raises(RuntimeError), McapLogger(path) as log:
        log.event(0.0, "start")
        raise RuntimeError("controller blew up")
    assert read_log(path)["/event"][0]["text"] == "start"


_WRITER = """
import sys, time
from player.logging import McapLogger
log = McapLogger(sys.argv[1])
t = 0.0
print("logging", flush=True)
while True:
    t += 0.001
    log.log_sample("/state", t, wall=time.time(), q=[0.1] * 26)
    time.sleep(0.0002)
"""


def test_a_killed_writer_leaves_a_log_readable_to_within_a_second(tmp_path: Path) -> None:
    """SIGKILL gives the logger no chance to finish the file: every record up to at most
    the flush period (0.5 s) before the kill must still be read back."""
    path = tmp_path / "killed.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(path)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert child.stdout is not None and child.stdout.readline().strip() == "logging"
        time.sleep(2.5)
        killed_at = time.time()
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    finally:
        child.kill()
    records = read_log(path)["/state"]
    assert len(records) > 100
    assert killed_at - records[-1]["wall"] < 1.0
    times = [r["t"] for r in records]
    assert times == sorted(times) and len(set(times)) == len(times)
