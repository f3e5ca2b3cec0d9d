"""``make mission``'s job end to end: the default three-tray mission, one physics episode.

The mission runs once per session, as a user runs it (``python -m player mission``), and
the tests judge what it printed, its summary, and, independently of the summary, its log:
safety on the measured robot against the true geometry, footholds where the feet really
landed, every transition's verdict.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from models import default_column
from player.gait import FootstepPlannerConfig
from player.logging import topics
from player.mission.states import MissionState
from player.safety import barriers_of_tray
from tests.player.mission.mission_runs import Run, run_mission

pytestmark = [pytest.mark.slow, pytest.mark.longest]

WAYPOINT_TOLERANCE = 0.05  # [m] measured base to each waypoint at arrival
READY_TOLERANCE = (0.01, math.radians(2.0))  # [m, rad] at the transition-ready spot


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Run:
    return run_mission(tmp_path_factory.mktemp("default") / "run")


def test_the_mission_completes_three_trays(run: Run) -> None:
    assert run.code == 0, run.out[-3000:] + run.err[-3000:]
    summary = run.summary
    assert summary["success"] and summary["halted"] is None and not summary["fell"]
    assert summary["trays_inspected"] == [0, 1, 2]
    assert "mission complete" in run.out


def test_every_transition_played_and_passed_its_verify_criteria(run: Run) -> None:
    transitions = run.summary["transitions"]
    names = [(t["name"], t["tray"]) for t in transitions]
    expected = [(f"{kind}down", tray) for tray in (0, 1) for kind in ("pre_", "", "post_")]
    assert names == expected
    assert all(t["success"] and not t["failures"] for t in transitions), transitions
    for t in transitions:
        assert t["measured"]["tilt"] < 0.2 and t["measured"]["contact_on_plate"] < 0.01
    entries = run.summary["library_entries"]
    assert len(entries) == 6 and all(e["verified"] and len(e["file_hash"]) == 64 for e in entries)


def test_every_command_passed_the_safety_layer_without_a_fault(run: Run) -> None:
    """The layer between the player and the motors (as on the robot) ran the whole mission:
    no fault latched damping, no command was power-limited, and no rate was clamped in the
    intermediate motions (the transitions sit on the lead screw's rate limit, within
    IPOPT's 1e-7 tolerance, so a clamp there is counted but changes nothing)."""
    layer = run.summary["safety_layer"]
    assert layer["faults"] == {} and not layer["damping_latched"], layer
    assert layer["power_limited_ticks"] == 0
    assert layer["clamps"]["tau"] == 0 and layer["clamps"]["kp"] == 0, layer


def test_every_waypoint_is_reached(run: Run) -> None:
    waypoints = run.summary["waypoints"]
    inspection = [w for w in waypoints if w["name"].startswith("waypoint")]
    assert len(inspection) == 12  # four per tray
    assert max(w["distance"] for w in waypoints) < WAYPOINT_TOLERANCE, waypoints
    ready = [w for w in waypoints if w["name"] == "transition-ready spot"]
    assert len(ready) == 2
    for w in ready:
        assert w["distance"] < READY_TOLERANCE[0] and w["heading"] < READY_TOLERANCE[1], w


def test_the_barriers_hold_at_the_measured_base(run: Run) -> None:
    summary = run.summary
    assert summary["min_h1"] >= 0.0 and summary["min_h2"] >= 0.0, summary
    assert summary["unsafe_footholds"] == 0 and summary["landed_footholds"] > 200


def test_the_log_shows_the_same_safety_independently(run: Run) -> None:
    """From the log alone (100 Hz states, the state changes, where each foot landed),
    against the true geometry of the tray the robot stood on."""
    records = run.log()
    column = default_column()
    changes = [e for e in records[topics.EVENT] if e["text"] == "state"]
    walking = {MissionState.SEARCHING.value, MissionState.INSPECTION.value,
               MissionState.GO_TO_SAFE.value}  # fmt: skip
    states = records[topics.STATE]
    t = np.array([r["t"] for r in states])
    checked = 0
    for k, change in enumerate(changes[:-1]):
        if change["state"] not in walking:
            continue
        manway, rim = barriers_of_tray(column, change["tray"])
        inside = (t >= change["t"]) & (t < changes[k + 1]["t"])
        for r in np.flatnonzero(inside):
            xy = np.array(states[r]["q"][:2])
            assert manway.value(xy) >= 0.0 and rim.value(xy) >= 0.0, (change, states[r]["t"])
            checked += 1
    assert checked > 100 * 300  # more than 300 s of walking with the filter on, at 100 Hz
    buffer = FootstepPlannerConfig().manway_buffer
    landed = records[topics.LANDED]
    tray_at = [(c["t"], c["tray"]) for c in changes]
    worst = math.inf
    for r in landed:
        tray = [tray for start, tray in tray_at if start <= r["t"]][-1]
        worst = min(worst, column.distance_outside_manway(tray, np.array(r["position"][:2])))
    assert worst >= buffer - 0.015, worst  # the planned buffer, within the landing error


def test_one_progress_line_per_state_change(run: Run) -> None:
    states = run.summary["states"]
    assert len(run.progress) == len(states)
    assert [s["state"] for s in states][-1] == MissionState.COMPLETE.value
    for line, visit in zip(run.progress, states, strict=True):
        assert line.split("->")[1].split(":")[0].strip() == visit["state"]
    # the paper's order on a middle tray: search (turned round), inspect, go to the manway,
    # search again there, the ready spot, then the three motions
    order = [s["state"] for s in states if s["tray"] == 1]
    assert order[:6] == [
        MissionState.SEARCHING.value,
        MissionState.INSPECTION.value,
        MissionState.GO_TO_MANWAY.value,
        MissionState.SEARCHING.value,
        MissionState.GO_TO_MANWAY.value,
        MissionState.PRE_MOTION.value,
    ]


def test_the_run_folder_has_the_report_and_the_mission_is_faster_than_real_time(run: Run) -> None:
    folder: Path = run.folder
    assert (folder / "report.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = (folder / "report.html").read_text()
    assert "data:image/png;base64," in page and "locomotion (inspection)" in page
    summary = run.summary
    assert summary["sim_time_s"] > 400 and summary["realtime_factor"] > 1.0
    assert (folder / "mission.mcap").stat().st_size < 200e6


def test_the_report_page_shows_the_robot_in_its_3d_replay(run: Run, tmp_path: Path) -> None:
    """report.html in headless Chromium: below the figure and the tables, the embedded
    replay draws the robot (its orange arm) on Meshcat's blue background."""
    from tests.models.test_meshcat_framing import orange, screenshot

    pixels = screenshot(run.folder / "report.html", tmp_path / "report.png", height=5200)
    sky = (pixels[..., 2] > 0.35) & (pixels[..., 0] < 0.6)  # Meshcat's background
    rows = np.flatnonzero(sky.mean(axis=1) > 0.5)
    runs = np.split(rows, np.flatnonzero(np.diff(rows) > 1) + 1)  # contiguous row blocks
    frame = max(runs, key=len)
    assert frame.size > 300, "no replay frame on the page"
    assert orange(pixels[frame[0] : frame[-1] + 1]).sum() > 200


def test_the_log_opens_in_foxglove_without_ros(run: Run) -> None:
    """Foxglove's schemas: every link's transform at 50 Hz, the three trays and their
    footholds in the scene, every state change in the log panel."""
    from tests.player.logging.test_foxglove import foxglove_messages

    messages = foxglove_messages(run.folder / "mission.mcap")
    transforms = messages[topics.TRANSFORMS]
    assert {name for name, _ in transforms} == {"foxglove.FrameTransforms"}
    sim_time = run.summary["sim_time_s"]
    assert len(transforms) > 0.95 * 50 * sim_time  # 50 Hz over the whole mission
    children = {t.child_frame_id for t in transforms[-1][1].transforms}
    assert {"base", "FL_calf", "RR_foot", "arm_wheel"} <= children
    entities = {e.id for _, update in messages[topics.SCENE] for e in update.entities}
    assert {"tray0", "tray1", "tray2", "tray1 landed", "tray2 planned"} <= entities
    logs = [entry.message for _, entry in messages[topics.LOG]]
    assert sum(m.startswith("state:") for m in logs) == len(run.summary["states"])
