"""The mission on the state estimator (``--estimator``): the backend withholds the truth and
adds the IMU's noise, the player runs on the estimate, the truth only judges. One episode:
tray 0's inspection route, its manway fix at the manway, *down* and the search on tray 1."""

import math

import pytest

from player.logging import topics
from tests.player.mission.mission_runs import run_mission, write_mission

pytestmark = [pytest.mark.slow, pytest.mark.longest]  # a 5-minute episode: scheduled first

ROUTE = """
direction = "down"
start_pose = ["-22 in", "0 in", "0 deg"]
safe_location = [0.70, 0.2]
[[inspect]]
tray = 0
waypoints = [[0.50, -0.25], [0.40, -0.38], [0.52, -0.10], [0.55, 0.22]]
[[inspect]]
tray = 1
waypoints = []
"""


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("estimator")
    mission = write_mission(folder / "route.toml", ROUTE)
    return run_mission(folder / "run", "--mission", str(mission), "--estimator")


def _errors(run, prefix):
    return [e for e in run.summary["estimation"] if e["label"].startswith(prefix)]


def test_the_mission_completes_on_the_estimator_and_is_safe_by_the_truth(run):
    assert run.code == 0, run.out[-3000:] + run.err[-3000:]
    summary = run.summary
    assert summary["success"] and summary["trays_inspected"] == [0, 1]
    assert summary["min_h1"] >= 0.0 and summary["min_h2"] >= 0.0  # at the true base
    assert summary["unsafe_footholds"] == 0
    assert all(t["success"] for t in summary["transitions"])


def test_every_waypoint_is_reached_with_the_estimate_within_2_cm_and_1_deg(run):
    waypoints = _errors(run, "waypoint")
    assert len(waypoints) == 4
    for error in waypoints:
        assert error["position_error"] < 0.02, error
        assert error["yaw_error"] < math.radians(1.0), error


def test_the_manway_fix_leaves_the_ready_spot_within_1_cm_and_1_deg(run):
    fixes = _errors(run, "after manway fix")
    assert len(fixes) == 3  # tray 0 twice (the route's start, at the manway), tray 1 once
    before = _errors(run, "before manway fix")
    assert all(f["position_error"] < 0.01 and f["yaw_error"] < math.radians(0.5) for f in fixes)
    assert sum(f["position_error"] for f in fixes) < sum(b["position_error"] for b in before)
    ready = _errors(run, "ready spot")
    assert ready, run.summary["estimation"]
    for error in ready:
        assert error["position_error"] < 0.01 and error["yaw_error"] < math.radians(1.0), error


def test_the_transition_drifts_by_centimetres_and_the_new_trays_fix_resets_it(run):
    """The chain (pre-motion, *down*, post-motion) runs on the estimate; it drifts there
    (measured: 3.3, 4.5, 4.9 mm after each; 1.4, 2.0, 2.6 cm before the gyro's bias was
    learnt from the feet), and tray 1's manway fix takes the estimate back under 1 cm."""
    chain = [_errors(run, f"after {name}")[0] for name in ("pre_down", "down", "post_down")]
    assert all(e["position_error"] < 0.02 and e["yaw_error"] < math.radians(1.0) for e in chain)
    fixed = [e for e in _errors(run, "after manway fix") if e["tray"] == 1]
    assert fixed and fixed[0]["position_error"] < 0.01, run.summary["estimation"]


def test_the_log_holds_the_truth_beside_the_estimate_and_the_fixes(run):
    records = run.log()
    events = [e for e in records[topics.EVENT] if e["text"] == "estimate anchored"]
    assert len(events) == 3
    truth, states = records[topics.TRUTH], records[topics.STATE]
    assert len(truth) > 100 * 100  # 100 Hz over more than 100 s
    # the estimate the player ran on differs from the truth beside it, by millimetres
    belief = {round(r["t"], 3): r["q"] for r in states}
    gaps = [
        math.dist(belief[round(r["t"], 3)][:2], r["q"][:2])
        for r in truth
        if round(r["t"], 3) in belief
    ]
    assert len(gaps) > 1000 and 0.0 < max(gaps) < 0.05
