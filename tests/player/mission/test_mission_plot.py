"""The mission picture is drawn from a log; an empty log is refused by name."""

import numpy as np
import pytest

from models.column import default_column
from player.logging import McapLogger, topics
from player.mission_plot import plot_mission


def test_plot_writes_a_png(tmp_path):
    log_path = tmp_path / "mission.mcap"
    with McapLogger(log_path) as log:
        for k in range(50):
            q = np.zeros(24)
            q[:2] = (-0.5 + 0.01 * k, 0.0)
            log.log(topics.STATE, 0.1 * k, q=q)
            log.log(topics.CBF, 0.1 * k, phi=q[:2], h1=1.0 - 0.01 * k, h2=0.3)
        log.log(topics.FOOTHOLD, 1.0, leg="FL", target=np.array([-0.3, 0.1, 1.137]))
    out = plot_mission(log_path, default_column(), tmp_path / "mission.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20_000


def test_empty_log_is_refused(tmp_path):
    log_path = tmp_path / "empty.mcap"
    with McapLogger(log_path) as log:
        log.event(0.0, "start")
    with pytest.raises(ValueError, match="no /state or /cbf records"):
        plot_mission(log_path, default_column(), tmp_path / "x.png")
