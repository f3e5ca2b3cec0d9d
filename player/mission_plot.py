"""``python -m player plot LOG``: a picture of a mission log (like the paper's Fig. 5).

Top: the tray seen from above with the manway, the footholds' buffer, the plate rim, the
CBF's ellipse and circle, the filter's base point phi, the measured base path and every
foothold. Bottom: h1 and h2 over time. Visualisation only: nothing in the loop imports it.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from models.column import ColumnGeometry  # noqa: E402
from player.gait import FootstepPlannerConfig  # noqa: E402
from player.locomotion import WalkerConfig  # noqa: E402
from player.logging import read_log, topics  # noqa: E402
from player.safety import ManwayBarrier, SafetyFilterConfig  # noqa: E402


def _box(center: np.ndarray, yaw: float, half_long: float, half_short: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * [half_long, half_short]
    return corners @ np.array([[c, s], [-s, c]]) + center


def plot_mission(
    log_path: str | Path, column: ColumnGeometry, out_path: str | Path, tray_index: int = 0
) -> Path:
    """Draw the mission in ``log_path`` on ``column``'s tray; write a PNG to ``out_path``."""
    records = read_log(log_path)
    states, barriers = records.get(topics.STATE, []), records.get(topics.CBF, [])
    if not states or not barriers:
        raise ValueError(f"{log_path}: no {topics.STATE} or {topics.CBF} records to plot")
    base = np.array([r["q"][:2] for r in states])
    t = np.array([r["t"] for r in barriers])
    phi = np.array([r["phi"] for r in barriers])
    h1 = np.array([r["h1"] for r in barriers])
    h2 = np.array([r["h2"] for r in barriers])
    feet = np.array([r["target"][:2] for r in records.get(topics.FOOTHOLD, [])]).reshape(-1, 2)
    buffer_width = FootstepPlannerConfig().manway_buffer  # [m] the footholds' buffer

    figure, (top, bottom) = plt.subplots(
        2, 1, figsize=(7, 9), gridspec_kw={"height_ratios": [3, 1]}
    )
    tray = column.trays[tray_index]
    center = np.asarray(column.center)
    angle = np.linspace(0, 2 * math.pi, 200)
    top.plot(
        center[0] + column.tray_radius * np.cos(angle),
        center[1] + column.tray_radius * np.sin(angle),
        "k-",
        label="plate rim",
    )
    config = SafetyFilterConfig()
    rim = column.tray_radius - config.base_rim_margin
    top.plot(center[0] + rim * np.cos(angle), center[1] + rim * np.sin(angle), "k:", label="h2 = 0")
    manway_center = center + np.asarray(tray.manway.center_in_tray)
    half_l, half_w = tray.manway.length / 2, tray.manway.width / 2
    hole = _box(manway_center, tray.manway.yaw, half_l, half_w)
    top.fill(hole[:, 0], hole[:, 1], color="tab:blue", alpha=0.3, label="manway")
    buffer = _box(manway_center, tray.manway.yaw, half_l + buffer_width, half_w + buffer_width)
    top.plot(buffer[:, 0], buffer[:, 1], "r-", label=f"manway + {100 * buffer_width:.0f} cm")
    barrier = ManwayBarrier.from_vertices(
        column.manway_vertices_in_world(tray_index),
        config.manway_margin_long,
        config.manway_margin_short,
    )
    deviation = WalkerConfig().base_deviation  # [m] the filter's bound on |base - phi|
    inner = rim - deviation
    top.plot(
        center[0] + inner * np.cos(angle),
        center[1] + inner * np.sin(angle),
        ":",
        color="0.6",
        label="the filter's h2 = 0 for phi",
    )
    grown = ManwayBarrier.from_vertices(
        column.manway_vertices_in_world(tray_index),
        config.manway_margin_long,
        config.manway_margin_short,
        deviation,
    )
    x, y = np.meshgrid(np.linspace(-1, 1, 300) + center[0], np.linspace(-1, 1, 300) + center[1])
    for shape, style, label in (
        (barrier, "--", "h1 = 0 (the measured base stays out)"),
        (grown, ":", f"the filter's h1 = 0 for phi (grown by {100 * deviation:.1f} cm)"),
    ):
        values = np.vectorize(lambda a, b, s=shape: s.value(np.array([a, b])))(x, y)
        top.contour(x, y, values, levels=[0.0], colors="tab:green", linestyles=style)
        top.plot([], [], style, color="tab:green", label=label)
    top.plot(phi[:, 0], phi[:, 1], "-", color="tab:orange", label="filter base point phi")
    top.plot(base[:, 0], base[:, 1], "-", color="0.3", lw=0.8, label="measured base")
    if len(feet):
        top.plot(feet[:, 0], feet[:, 1], "o", ms=3, color="tab:purple", label="footholds")
    top.set_aspect("equal")
    top.set_xlabel("x [m]")
    top.set_ylabel("y [m]")
    top.legend(loc="lower left", fontsize=7)
    top.set_title(f"tray {tray_index}: route, barriers and footholds")
    bottom.plot(t, h1, label="filter's h1 at phi (grown ellipse)")
    bottom.plot(t, h2, label="filter's h2 at phi (shrunk circle) [m^2]")
    bottom.axhline(0.0, color="k", lw=0.5)
    bottom.set_xlabel("t [s]")
    bottom.legend(fontsize=8)
    bottom.set_yscale("symlog", linthresh=1e-2)
    figure.tight_layout()
    out_path = Path(out_path)
    figure.savefig(out_path, dpi=110)
    plt.close(figure)
    return out_path
