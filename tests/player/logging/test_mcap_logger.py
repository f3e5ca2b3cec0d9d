"""MCAP mission logs: round trip, decimation, and nothing lost when the loop fails."""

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
