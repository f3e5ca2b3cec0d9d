"""Every Meshcat view opens framed on the robot: the page, rendered by headless Chromium
(WebGL on SwiftShader), shows the robot large (its orange arm's pixels counted), with
Meshcat's ground grid hidden. The pages are the ones the Meshcat server hands a browser
(``static_html``: the same scene, loaded without a live socket)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import matplotlib.image as image
import numpy as np
import pytest

import models.__main__ as models_main
import trajopt.viewer
from models import default_column
from models.meshcat_view import ColumnViewer
from models.robot_model import RobotModel

pytestmark = pytest.mark.slow

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
ROBOT_PIXELS = 2000  # of 1000 x 700: the robot fills a good part of the frame


def screenshot(page: Path, out: Path, height: int = 700) -> np.ndarray:
    """(h, w, 3) RGB in [0, 1] of ``page`` rendered by headless Chromium."""
    assert CHROMIUM, "the chromium package is needed (.ci/run installs it)"
    subprocess.run(
        [CHROMIUM, "--headless=new", "--no-sandbox", "--use-angle=swiftshader",
         "--enable-unsafe-swiftshader", f"--window-size=1000,{height}",
         "--virtual-time-budget=20000", f"--screenshot={out}", page.as_uri()],
        check=True, capture_output=True, timeout=180,
    )  # fmt: skip
    return image.imread(out)[:, :, :3]


def orange(pixels: np.ndarray) -> np.ndarray:
    """The robot arm's orange (meshes and the light view's shapes alike)."""
    r, g, b = pixels[..., 0], pixels[..., 1], pixels[..., 2]
    return (r > 0.75) & (g > 0.2) & (g < 0.65) & (b < 0.25)


def test_the_default_view_is_framed_on_the_robot(tmp_path: Path) -> None:
    robot, column = RobotModel(), default_column()
    viewer = ColumnViewer(column, robot)
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(x, y, yaw, column.trays[0].height)
    viewer.display(q)
    page = tmp_path / "framed.html"
    page.write_text(viewer.viewer.static_html())
    before = orange(screenshot(page, tmp_path / "before.png")).sum()  # Meshcat's own camera
    viewer.frame_robot(q)
    page.write_text(viewer.viewer.static_html())
    after = orange(screenshot(page, tmp_path / "after.png")).sum()
    assert after > ROBOT_PIXELS and after > 5 * max(before, 1), (before, after)


def test_show_and_trajopt_view_and_the_mission_view_frame_the_robot(monkeypatch) -> None:
    framed = []
    monkeypatch.setattr(ColumnViewer, "frame_robot", lambda self, q, **kw: framed.append(q[:3]))
    assert models_main.main(["show", "--seconds", "0"]) == 0
    trajopt.viewer.play("down", default_column(), loops=0)
    from player.mission.run import _viewer_hook

    robot, column = RobotModel(), default_column()
    q0 = robot.standing_configuration(0.0, 0.0, 0.0, column.trays[1].height)
    _viewer_hook(column, robot, q0, lambda _line: None)
    assert len(framed) == 3
    start = np.array([*column.robot_start[:2], column.trays[0].height])
    assert np.allclose(framed[0][:2], start[:2])  # on the robot, not the world origin
    assert framed[2][2] > column.trays[1].height
