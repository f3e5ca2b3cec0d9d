"""``python -m player report DIR``: the paper's Fig. 5 per tray, drawn from a run's log.

For each tray the mission stood on, one row: left, the tray from above (rim, manway box
and its foothold buffer, the barriers' zero sets) with the measured base path coloured by
mission state and the landed footholds per leg; right, h1 and h2 of the paper's barriers
on the true geometry at the measured base over time, with the spans where the filter was
lifted (the walk to the transition-ready spot and the library playbacks) shaded. Written
as ``report.png`` and one self-contained ``report.html`` (the figure, the summary table
and a 3D replay of the whole mission, Meshcat's static page inlined, which opens offline).
Everything is computed from ``mission.mcap`` and ``summary.json``. Visualisation only.
"""

from __future__ import annotations

import base64
import contextlib
import html
import io
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from models.column import ColumnGeometry  # noqa: E402
from models.robot_description import LEG_NAMES  # noqa: E402
from models.rotations import yaw_from_xyzw  # noqa: E402
from player.gait import FootstepPlannerConfig  # noqa: E402
from player.logging import read_log, topics  # noqa: E402
from player.mission.states import MissionState  # noqa: E402
from player.safety import barriers_of_tray  # noqa: E402

REPLAY_FRAMES = 600  # configurations in the 3D replay (about 3 MB of page)
REPLAY_FPS = 5.0  # [Hz] its playback rate
REPLAY_CAMERA = (-1.9, -1.7, 1.5)  # [m] from the middle tray's centre: the whole column
LIFTED = {MissionState.PRE_MOTION.value, MissionState.TRANSITION.value,
          MissionState.POST_MOTION.value}  # fmt: skip
COLOURS = {
    MissionState.SEARCHING.value: "tab:gray",
    MissionState.INSPECTION.value: "tab:blue",
    MissionState.GO_TO_MANWAY.value: "tab:orange",
    MissionState.PRE_MOTION.value: "tab:purple",
    MissionState.TRANSITION.value: "tab:red",
    MissionState.POST_MOTION.value: "tab:pink",
    MissionState.GO_TO_SAFE.value: "tab:green",
    MissionState.HALT.value: "black",
}


def _box(center: np.ndarray, yaw: float, half_long: float, half_short: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1], [1, 1]]) * [half_long, half_short]
    return corners @ np.array([[c, s], [-s, c]]) + center


def _spans(events: list[dict], end: float) -> list[tuple[float, float, str, int]]:
    """(start, end [s], state, tray) of each state visit, from the log's state events."""
    changes = [e for e in events if e.get("text") == "state"]
    spans = []
    for k, change in enumerate(changes):
        stop = changes[k + 1]["t"] if k + 1 < len(changes) else end
        spans.append((change["t"], stop, change["state"], int(change["tray"])))
    return spans


def _lifted(events: list[dict], spans: list[tuple[float, float, str, int]]) -> list[tuple]:
    """[s] (start, end) spans with the safety filter lifted: playbacks, and the walks
    logged with the filter off."""
    lifted = [(a, b) for a, b, state, _ in spans if state in LIFTED]
    off = None
    for event in events:
        if event.get("text") != "filter":
            continue
        on = bool(event.get("manway")) and bool(event.get("rim"))
        if not on and off is None:
            off = event["t"]
        elif on and off is not None:
            lifted.append((off, event["t"]))
            off = None
    if off is not None:
        lifted.append((off, spans[-1][1] if spans else off))
    return lifted


def draw_report(log_path: str | Path, column: ColumnGeometry, out_path: str | Path) -> Path:
    """Draw the run in ``log_path`` on ``column``; write the PNG ``out_path``.

    Raises:
        ValueError: the log has no states or no state changes to draw.
    """
    records = read_log(log_path)
    states, events = records.get(topics.STATE, []), records.get(topics.EVENT, [])
    if not states or not any(e.get("text") == "state" for e in events):
        raise ValueError(f"{log_path}: no {topics.STATE} records or no mission state changes")
    t = np.array([r["t"] for r in states])
    base = np.array([r["q"][:2] for r in states])
    truth = records.get(topics.TRUTH, [])
    belief_t, belief = t, np.array([r["q"] for r in states])
    if truth:  # an estimator run: the robot is judged where it truly was
        t = np.array([r["t"] for r in truth])
        base = np.array([r["q"][:2] for r in truth])
    spans = _spans(events, float(t[-1]))
    lifted = _lifted(events, spans)
    trays = sorted({tray for *_, tray in spans}, key=[tray for *_, tray in spans].index)
    landed = records.get(topics.LANDED, [])
    buffer_width = FootstepPlannerConfig().manway_buffer

    rows = len(trays) + (1 if truth else 0)
    figure, axes = plt.subplots(
        rows, 2, figsize=(13, 5.2 * rows), squeeze=False,
        gridspec_kw={"width_ratios": [1, 1.4]},
    )  # fmt: skip
    if truth:
        _draw_estimate_errors(axes[-1], belief_t, belief, truth, spans)
    angle = np.linspace(0, 2 * math.pi, 200)
    center = np.asarray(column.center)
    for row, tray_index in enumerate(trays):
        top, right = axes[row]
        tray = column.trays[tray_index]
        mine = [(a, b, s) for a, b, s, k in spans if k == tray_index]
        # the tray, the hole, the buffer, the barriers' zero sets
        rim_x = center[0] + column.tray_radius * np.cos(angle)
        top.plot(rim_x, center[1] + column.tray_radius * np.sin(angle), "k-", label="plate rim")
        manway_center = center + np.asarray(tray.manway.center_in_tray)
        half_l, half_w = tray.manway.length / 2, tray.manway.width / 2
        hole = _box(manway_center, tray.manway.yaw, half_l, half_w)
        top.fill(hole[:, 0], hole[:, 1], color="tab:blue", alpha=0.25, label="manway")
        grown = _box(manway_center, tray.manway.yaw, half_l + buffer_width, half_w + buffer_width)
        top.plot(
            grown[:, 0], grown[:, 1], "r-", lw=1, label=f"+ {100 * buffer_width:.0f} cm buffer"
        )
        manway, rim = barriers_of_tray(column, tray_index)
        x, y = np.meshgrid(np.linspace(-1, 1, 200) + center[0], np.linspace(-1, 1, 200) + center[1])
        for shape, style in ((manway, "--"), (rim, ":")):
            values = np.vectorize(lambda a, b, s=shape: s.value(np.array([a, b])))(x, y)
            top.contour(x, y, values, levels=[0.0], colors="tab:green", linestyles=style)
        top.plot([], [], "--", color="tab:green", label="h1 = 0, h2 = 0")
        # the base path, coloured by state
        seen = set()
        for a, b, state in mine:
            inside = (t >= a) & (t <= b)
            if not inside.any():
                continue
            label = None if state in seen else state
            seen.add(state)
            top.plot(base[inside, 0], base[inside, 1], "-", lw=1.2,
                     color=COLOURS.get(state, "0.5"), label=label)  # fmt: skip
        # the landed footholds, per leg, while on this tray
        for leg, marker in zip(LEG_NAMES, "o^sv", strict=True):
            here = [r for r in landed if any(a <= r["t"] <= b for a, b, _ in mine)]
            points = np.array([r["position"][:2] for r in here if r["leg"] == leg]).reshape(-1, 2)
            if len(points):
                top.plot(
                    points[:, 0], points[:, 1], marker, ms=3, mfc="none", label=f"{leg} landed"
                )
        top.set_aspect("equal")
        top.set_xlim(center[0] - 1.0, center[0] + 1.0)
        top.set_ylim(center[1] - 1.0, center[1] + 1.0)
        top.set_xlabel("x [m]")
        top.set_ylabel("y [m]")
        top.set_title(f"tray {tray_index}: measured base by state, landed footholds")
        top.legend(loc="lower left", fontsize=6, ncol=2)
        # h1, h2 at the measured base over this tray's time
        if mine:
            start, stop = mine[0][0], mine[-1][1]
            inside = (t >= start) & (t <= stop)
            h1 = [manway.value(p) for p in base[inside]]
            h2 = [rim.value(p) for p in base[inside]]
            right.plot(t[inside], h1, label="h1 at the measured base (true corners)")
            right.plot(t[inside], h2, label="h2 at the measured base [m^2]")
            for a, b in lifted:
                if b > start and a < stop:
                    right.axvspan(max(a, start), min(b, stop), color="0.85", lw=0)
            right.axvspan(start, start, color="0.85", label="filter lifted")
            right.set_xlim(start, stop)
        right.axhline(0.0, color="k", lw=0.5)
        right.set_xlabel("t [s]")
        right.set_title(f"tray {tray_index}: barriers at the measured base")
        right.legend(fontsize=7)
    figure.tight_layout()
    out_path = Path(out_path)
    figure.savefig(out_path, dpi=90)
    plt.close(figure)
    return out_path


def _draw_estimate_errors(
    axes: np.ndarray, belief_t: np.ndarray, belief: np.ndarray, truth: list[dict], spans: list
) -> None:
    """The estimate against the simulator's truth over the whole run (estimator runs)."""
    left, right = axes
    true_t = np.array([r["t"] for r in truth])
    true_q = np.array([r["q"] for r in truth])
    index = np.clip(np.searchsorted(belief_t, true_t), 0, len(belief_t) - 1)
    q = belief[index]
    position = 100 * np.hypot(q[:, 0] - true_q[:, 0], q[:, 1] - true_q[:, 1])  # [cm]
    yaw = np.degrees(
        np.abs(
            np.remainder(
                np.array(
                    [
                        yaw_from_xyzw(a[3:7]) - yaw_from_xyzw(b[3:7])
                        for a, b in zip(q, true_q, strict=True)
                    ]
                )
                + math.pi,
                2 * math.pi,
            )
            - math.pi
        )
    )
    for axis, values, label, target in (
        (left, position, "horizontal position error [cm]", 2.0),
        (right, yaw, "yaw error [deg]", 1.0),
    ):
        for a, b, state, _tray in spans:
            axis.axvspan(a, b, color=COLOURS.get(state, "0.5"), alpha=0.12, lw=0)
        axis.plot(true_t, values, "k-", lw=0.8)
        axis.axhline(target, color="r", lw=0.8, ls="--", label=f"target {target:g}")
        axis.set_xlabel("t [s]")
        axis.set_ylabel(label)
        axis.set_title(f"state estimate vs the simulator's truth: {label.split(' [')[0]}")
        axis.legend(fontsize=7)


def replay_html(log_path: str | Path, column: ColumnGeometry, frames: int = REPLAY_FRAMES) -> str:
    """The mission's 3D replay: Meshcat's self-contained page playing ``frames``
    configurations of the log's states, evenly spaced in time, at ``REPLAY_FPS``."""
    from models.meshcat_view import ColumnViewer
    from models.robot_model import RobotModel

    states = read_log(log_path).get(topics.STATE, [])
    if not states:
        return ""
    step = max(len(states) // frames, 1)
    configurations = np.array([r["q"] for r in states[::step]])
    with contextlib.redirect_stdout(io.StringIO()):  # Meshcat announces its server's URL
        viewer = ColumnViewer(column, RobotModel(), light=True)
    middle = column.trays[column.n_trays // 2].height
    viewer.frame_robot(np.array([*column.center, middle]), offset=REPLAY_CAMERA)
    return viewer.replay_html(configurations, REPLAY_FPS)


def write_report(run_dir: str | Path, column: ColumnGeometry, with_replay: bool = True) -> Path:
    """``report.png`` and ``report.html`` in ``run_dir`` (from its log and summary); the
    page embeds the 3D replay unless ``with_replay`` is False."""
    run_dir = Path(run_dir)
    png = draw_report(run_dir / "mission.mcap", column, run_dir / "report.png")
    summary_path = run_dir / "summary.json"
    data = json.loads(summary_path.read_text()) if summary_path.is_file() else {}
    image = base64.b64encode(png.read_bytes()).decode()
    rows = "".join(
        f"<tr><td>{html.escape(str(k))}</td><td>{html.escape(_cell(v))}</td></tr>"
        for k, v in data.items()
        if not isinstance(v, list | dict) or k == "halted"
    )
    states = "".join(
        f"<tr><td>{s['tray']}</td><td>{html.escape(s['state'])}</td><td>{_cell(s['start'])}</td>"
        f"<td>{_cell(s['end'])}</td><td>{html.escape(s['figure'] or '')}</td></tr>"
        for s in data.get("states", [])
    )
    replay = replay_html(run_dir / "mission.mcap", column) if with_replay else ""
    replay_part = (
        "<h2>3D replay</h2><p>The robot through the mission (Meshcat; drag to turn, "
        "scroll to zoom; the animation controls are under Open Controls).</p>"
        f'<iframe title="3D replay" srcdoc="{html.escape(replay)}" width="100%" '
        'height="640" style="border:0"></iframe>'
        if replay
        else ""
    )
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>Mission report</title>
<style>body{{font-family:sans-serif;margin:2em}}
td{{padding:2px 8px;border-bottom:1px solid #ddd}}</style>
</head><body>
<h1>Mission report: {"complete" if data.get("success") else "halted"}</h1>
<img alt="per-tray figure" src="data:image/png;base64,{image}" style="max-width:100%">
<h2>Summary</h2><table>{rows}</table>
<h2>States</h2><table><tr><th>tray</th><th>state</th><th>start [s]</th><th>end [s]</th>
<th>what ended it</th></tr>{states}</table>
{replay_part}
</body></html>
"""
    out = run_dir / "report.html"
    out.write_text(page)
    return out


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return json.dumps(value) if isinstance(value, dict | list) else str(value)
