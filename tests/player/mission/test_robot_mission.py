"""A mission on the robot's backend: ``A1Backend`` over loopback UDP to the MuJoCo emulator
(its arm bus, its depth camera over TCP), on the estimator, through the safety layer; the
emulator's simulator, in this process, only judges. One episode through one manway: tray
0's search, an inspection waypoint, the manway fix at the manway, the walk to the
transition-ready spot, ``pre_down``, ``down`` and ``post_down`` judged on what the robot
measures, tray 1's search, the safe location there. And the refusals of ``mission
--backend a1``.

The episode is also the state estimator's end-to-end evidence (it was
``test_estimator_mission.py``'s, on the simulator backend with ``--estimator``, until
session 13): the emulator's simulation is the same measured-only MuJoCo
(``MujocoBackendConfig.measured_only``), behind the A1's link."""

import math
import subprocess
import sys

import numpy as np
import pytest

from models import RobotModel, default_column
from models.contact_points import contact_points_in_world
from models.robot_model import base_roll_pitch
from player.backends.a1 import A1Backend, A1BackendConfig
from player.backends.a1_emulator import A1Emulator, EmulatorConfig
from player.backends.arm_bus import EmulatorArmBus
from player.backends.emulator_camera import EmulatorDepthCamera
from player.backends.mock import MockBackend
from player.logging import read_log, topics
from player.mission.mission_file import load_mission
from player.mission.run import play_mission
from tests.player.mission.mission_runs import write_mission

pytestmark = pytest.mark.longest  # a 5-minute episode through the link: scheduled first

ONE_CROSSING = """
direction = "down"
start_pose = ["-22 in", "0 in", "0 deg"]
safe_location = [0.75, 0.0]
[[inspect]]
tray = 0
waypoints = [[0.50, -0.25]]
[[inspect]]
tray = 1
"""


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    folder = tmp_path_factory.mktemp("robot")
    mission = load_mission(write_mission(folder / "one_crossing.toml", ONE_CROSSING))
    column, robot = default_column(), RobotModel()
    with A1Emulator(column, robot, EmulatorConfig(port=0)) as emulator:
        host, port = emulator.address
        config = A1BackendConfig(
            robot_address=host, robot_port=port, local_port=0, receive_timeout=0.5,
            reset_timeout=5.0,
        )  # fmt: skip
        backend = A1Backend(robot, EmulatorArmBus((host, port)), config)
        emulator.stream_to(backend.local_address)
        emulator.start(max_seconds=900.0)  # it serves the camera's greeting too
        backend.depth_camera = EmulatorDepthCamera(robot, emulator.camera.address, seed=0)
        outcome = play_mission(
            mission, column, folder / "run", "library/data", seed=0, estimator=True,
            robot_backend=backend, truth=emulator.sim.true_state,
        )  # fmt: skip
        truth = emulator.sim.true_state()  # where the robot really stands at the end
        emulator.stop()
        served = emulator.counters
        frames = emulator.camera.frames_served
        error = emulator.error
    return outcome, served, frames, error, backend, truth


@pytest.mark.slow
def test_the_mission_completes_on_the_robots_backend_safe_by_the_simulators_truth(episode):
    outcome, served, frames, error, backend, _ = episode
    summary = outcome.summary
    assert error is None
    assert summary["success"], summary["halted"]
    assert summary["safety_judged_on"] == "simulator"
    assert summary["min_h1"] >= 0.0 and summary["min_h2"] >= 0.0
    assert summary["unsafe_footholds"] == 0 and not summary["fell"]
    assert all(w["distance"] < 0.05 for w in summary["waypoints"])
    assert summary["safety_layer"]["faults"] == {}
    assert backend.link.arm_stale < 20  # the arm's replies kept coming
    # every period crossed the link, and the camera's frames came over TCP
    assert served.commands == backend.link.sent and backend.link.timeouts == 0
    assert frames > 100
    fixes = [e for e in summary["estimation"] if e["label"] == "after manway fix"]
    assert fixes and all(f["position_error"] < 0.01 for f in fixes)
    assert math.isfinite(summary["sim_time_s"]) and summary["sim_time_s"] > 30.0


def _errors(summary, prefix):
    return [e for e in summary["estimation"] if e["label"].startswith(prefix)]


@pytest.mark.slow
def test_the_waypoint_is_reached_with_the_estimate_within_2_cm_and_1_deg(episode):
    waypoints = _errors(episode[0].summary, "waypoint")
    assert len(waypoints) == 1
    for error in waypoints:
        assert error["position_error"] < 0.02, error
        assert error["yaw_error"] < math.radians(1.0), error


@pytest.mark.slow
def test_the_manway_fix_leaves_the_ready_spot_within_1_cm_and_1_deg(episode):
    summary = episode[0].summary
    fixes = _errors(summary, "after manway fix")
    assert len(fixes) == 3  # tray 0 twice (the start, at the manway), tray 1 once
    before = _errors(summary, "before manway fix")
    assert all(f["position_error"] < 0.01 and f["yaw_error"] < math.radians(0.5) for f in fixes)
    assert sum(f["position_error"] for f in fixes) < sum(b["position_error"] for b in before)
    ready = _errors(summary, "ready spot")
    assert ready, summary["estimation"]
    for error in ready:
        assert error["position_error"] < 0.01 and error["yaw_error"] < math.radians(1.0), error


@pytest.mark.slow
def test_the_crossing_drifts_by_centimetres_and_the_new_trays_fix_resets_it(episode):
    """The chain runs on the estimate; it drifts there (measured on the simulator backend:
    3.3, 4.5, 4.9 mm after each), and tray 1's manway fix takes it back under 1 cm."""
    summary = episode[0].summary
    chain = [_errors(summary, f"after {name}")[0] for name in ("pre_down", "down", "post_down")]
    assert all(e["position_error"] < 0.02 and e["yaw_error"] < math.radians(1.0) for e in chain)
    fixed = [e for e in _errors(summary, "after manway fix") if e["tray"] == 1]
    assert fixed and fixed[0]["position_error"] < 0.01, summary["estimation"]


@pytest.mark.slow
def test_the_log_holds_the_truth_beside_the_estimate_and_the_fixes(episode):
    records = read_log(episode[0].out / "mission.mcap")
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
    # (the robot's clock and the emulator's simulation time meet on fewer ticks than the
    # simulator backend's: 785 in session 13)
    assert len(gaps) > 500 and 0.0 < max(gaps) < 0.05


@pytest.mark.slow
def test_the_crossing_is_judged_on_what_the_robot_measures(episode):
    """Each library motion passed the criteria the robot can measure (end contacts, base
    and tilt from the estimate; the torque demanded; no fault); the three that need a
    simulator's contact list are named as not measured, not passed."""
    summary = episode[0].summary
    names = [t["name"] for t in summary["transitions"]]
    assert names == ["pre_down", "down", "post_down"]
    for record in summary["transitions"]:
        assert record["success"], record
        assert record["contacts_sensed"] is False
        assert record["not_measured"] == ["foot_slip", "support_margin", "unscheduled_contact"]
        assert all(record["measured"][k] is None for k in record["not_measured"])
        measured = record["measured"]
        assert measured["contact_on_plate"] <= 0.01 and measured["base_from_plan"] <= 0.05
        assert measured["tilt"] <= 0.2 and measured["time_over_torque_limit"] <= 0.005


@pytest.mark.slow
def test_the_robot_really_stands_on_the_lower_tray_at_the_end(episode):
    """Judged on the emulator's simulator, which the player never saw: all four feet on
    tray 1's plate, the base upright, and the estimate where the robot is."""
    outcome, *_, truth = episode
    column, robot = default_column(), RobotModel()
    feet = contact_points_in_world(robot, truth.q, robot.foot_frames)
    assert np.all(np.abs(feet[:, 2] - column.trays[1].height) < 0.01), feet[:, 2]
    assert all(column.is_on_plate(1, foot[:2]) for foot in feet)
    roll, pitch = base_roll_pitch(truth.q)
    assert max(abs(roll), abs(pitch)) < 0.1
    assert outcome.summary["states"][-1]["tray"] == 1
    assert outcome.summary["trays_inspected"] == [0, 1]


def _mission(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "player", "mission", "--backend", "a1", *args],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip


@pytest.mark.parametrize(
    "args, message",
    [
        (("--robot-address", "10.0.0.5:8007", "--estimator"), "only loopback"),
        (("--robot-address", "127.0.0.1:18107"), "add --estimator"),
        (("--robot-address", "192.168.123.10:8007", "--estimator"), "--arm-ports"),
        (
            (
                "--robot-address",
                "192.168.123.10:8007",
                "--estimator",
                "--arm-ports",
                "/dev/null-arm-a,/dev/null-arm-b",
            ),
            "cannot open /dev/null-arm-a",
        ),  # fmt: skip
        (("--robot-address", "127.0.0.1:18107", "--estimator"), "no emulator camera"),
    ],
)
def test_a_robot_mission_that_cannot_be_played_is_refused_before_anything_moves(args, message):
    done = _mission(*args)
    assert done.returncode == 2, done.stdout + done.stderr
    assert message in done.stderr and "Traceback" not in done.stderr


def test_a_robot_mission_without_the_estimator_or_its_camera_is_refused(tmp_path):
    robot = RobotModel()
    backend = MockBackend(robot, robot.standing_configuration(), truth=False)
    mission = load_mission("missions/default.toml")
    with pytest.raises(ValueError, match="needs its depth camera"):
        play_mission(mission, default_column(), tmp_path, "library/data", estimator=True,
                     robot_backend=backend)  # fmt: skip
    with pytest.raises(ValueError, match="runs on the estimator"):
        play_mission(mission, default_column(), tmp_path, "library/data", robot_backend=backend)
    assert not backend.commands  # refused before anything was sent
