"""The mission's failure paths, in physics: a shove during *down* ends in Halt (exit 1,
the joints damped after the detected fall, a readable log); a mission killed with SIGKILL
leaves a log readable up to its last second; the same seed gives the same summary; bad
input is one line and exit 2 before the robot moves."""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path

import pytest

from player.logging import read_log, topics
from player.mission.states import MissionState
from player.mission.summary import TIMING_FIELDS
from tests.player.mission.mission_runs import (
    ONE_TRAY_DOWN,
    ROOT,
    SHORT,
    Run,
    run_mission,
    start_mission_and_wait_for,
    write_mission,
)

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def pushed(tmp_path_factory: pytest.TempPathFactory) -> Run:
    folder = tmp_path_factory.mktemp("pushed")
    mission = write_mission(folder / "one_tray.toml", ONE_TRAY_DOWN)
    return run_mission(folder / "run", "--mission", str(mission), "--push", "down:4:600")


def test_a_shove_during_down_halts_the_mission(pushed: Run) -> None:
    assert pushed.code == 1, pushed.out[-3000:] + pushed.err[-3000:]
    summary = pushed.summary
    assert not summary["success"]
    assert summary["halted"]["state"] == MissionState.TRANSITION.value
    assert "fall detected" in summary["halted"]["reason"]
    assert summary["fell"] and summary["damped"]
    assert "HALTED in transition" in pushed.out and "damping the joints" in pushed.out
    assert summary["states"][-1]["state"] == MissionState.HALT.value


def test_the_halted_log_is_readable_to_the_end(pushed: Run) -> None:
    records = pushed.log()
    changes = [e for e in records[topics.EVENT] if e["text"] == "state"]
    assert changes[-1]["state"] == MissionState.HALT.value
    # the damping after the halt was logged too: states after the halt event
    assert records[topics.STATE][-1]["t"] > changes[-1]["t"]
    assert (pushed.folder / "report.png").is_file()


def test_the_same_seed_gives_the_same_summary(tmp_path: Path) -> None:
    mission = write_mission(tmp_path / "short.toml", SHORT)
    runs = [run_mission(tmp_path / f"run{k}", "--mission", str(mission), "--seed", "7")
            for k in range(2)]  # fmt: skip
    for run in runs:
        assert run.code == 0, run.out[-2000:] + run.err[-2000:]
    first, second = ({k: v for k, v in r.summary.items() if k not in TIMING_FIELDS} for r in runs)
    assert first == second
    assert first["seed"] == 7 and first["trays_inspected"] == [0]


def test_a_mission_killed_with_sigkill_leaves_a_readable_log(tmp_path: Path) -> None:
    mission = write_mission(tmp_path / "short.toml", SHORT)
    folder = tmp_path / "killed"
    # once the search has found the manway
    child = start_mission_and_wait_for(folder, "searching -> ", "--mission", str(mission))
    try:
        time.sleep(3.0)
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        child.kill()
    records = read_log(folder / "mission.mcap")
    changes = [e for e in records[topics.EVENT] if e["text"] == "state"]
    assert [c["state"] for c in changes][:2] == [
        MissionState.SEARCHING.value, MissionState.INSPECTION.value
    ]  # fmt: skip
    states = records[topics.STATE]
    # 100 Hz states up to within a second (wall) of the kill, at least 2 s (sim) past the
    # last line printed; the simulation runs at about real time
    assert states[-1]["t"] > changes[-1]["t"] + 1.0
    gaps = [b["t"] - a["t"] for a, b in zip(states, states[1:], strict=False)]
    assert max(gaps) < 0.02


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ('direction = "sideways"\n', "direction"),
        (ONE_TRAY_DOWN.replace("tray = 1", "tray = 2"), "inspect[1].tray"),
        (ONE_TRAY_DOWN.replace("[0.75, 0.1]", "[3.0, 0.0]"), "safe_location"),
    ],
)
def test_a_bad_mission_file_is_one_line_and_exit_2(tmp_path: Path, body: str, message: str) -> None:
    mission = write_mission(tmp_path / "bad.toml", body)
    run = run_mission(tmp_path / "run", "--mission", str(mission), timeout=120)
    assert run.code == 2
    assert run.err.startswith(f"error: {mission}: {message}") and run.err.count("\n") == 1
    assert not (tmp_path / "run" / "mission.mcap").exists()  # refused before the robot moved


def test_an_entry_without_a_verdict_is_refused_before_the_robot_moves(tmp_path: Path) -> None:
    library = tmp_path / "library"
    library.mkdir()
    for path in (ROOT / "library" / "data").iterdir():
        if path.name != "verdicts.json":
            (library / path.name).write_bytes(path.read_bytes())
    verdicts = json.loads((ROOT / "library" / "data" / "verdicts.json").read_text())
    kept = [v for v in verdicts if v["entry"] != "post_down"] if isinstance(verdicts, list) else []
    (library / "verdicts.json").write_text(json.dumps(kept))
    mission = write_mission(tmp_path / "m.toml", ONE_TRAY_DOWN)
    run = run_mission(tmp_path / "run", "--mission", str(mission), "--library", str(library),
                      timeout=300)  # fmt: skip
    assert run.code == 2, run.out + run.err
    assert "post_down" in run.err and "never verified" in run.err
    assert "python -m player verify" in run.err


def test_the_pushed_transition_is_reported_with_its_failed_criteria(pushed: Run) -> None:
    down = pushed.summary["transitions"][-1]
    assert down["name"] == "down" and not down["success"]
    assert any(f.startswith("contact_on_plate") for f in down["failures"]), down


def test_a_column_the_library_was_not_made_for_is_refused_by_field(tmp_path: Path) -> None:
    """Tray spacing matters to the transitions: another one is refused before the robot
    moves, naming the field (a column differing only in tray radius or manway placement
    would keep its verdicts)."""
    from models.column import DEFAULT_COLUMN_FILE

    column = tmp_path / "taller.toml"
    text = DEFAULT_COLUMN_FILE.read_text()
    assert 'tray_spacing = "22 in"' in text
    column.write_text(text.replace('tray_spacing = "22 in"', 'tray_spacing = "24 in"'))
    mission = write_mission(tmp_path / "m.toml", ONE_TRAY_DOWN, column=column)
    run = run_mission(tmp_path / "run", "--mission", str(mission), "--library",
                      str(ROOT / "library" / "data"), timeout=300)  # fmt: skip
    assert run.code == 2, run.out + run.err
    assert "tray_spacing" in run.err and run.err.count("\n") == 1


def test_an_operator_interrupt_damps_the_robot_and_keeps_the_record(tmp_path: Path) -> None:
    mission = write_mission(tmp_path / "short.toml", SHORT)
    folder = tmp_path / "stopped"
    # started as a background job is (SIGINT ignored): Ctrl-C must work all the same
    child = start_mission_and_wait_for(
        folder, "searching -> ", "--mission", str(mission), sigint_ignored=True
    )
    try:
        time.sleep(2.0)
        child.send_signal(signal.SIGINT)
        out = child.communicate(timeout=120)[0]
    finally:
        child.kill()
    assert child.returncode == 1, out
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["halted"]["reason"] == "operator stop (interrupt)" and summary["damped"]
    assert "HALTED" in out
    records = read_log(folder / "mission.mcap")
    assert records[topics.EVENT][-1]["text"] == "state"


def test_a_refused_start_re_approaches_twice_then_halts(tmp_path: Path) -> None:
    """A ready tolerance no walk can meet (0.5 mm): the mission goes back to the manway
    waypoint and tries again, twice, then halts holding the robot (no fall, no damping)."""
    body = ONE_TRAY_DOWN + "[parameters]\nready_tolerance = 0.0005\n"
    mission = write_mission(tmp_path / "strict.toml", body)
    run = run_mission(tmp_path / "run", "--mission", str(mission))
    assert run.code == 1, run.out[-3000:] + run.err[-3000:]
    summary = run.summary
    assert summary["halted"]["state"] == MissionState.GO_TO_MANWAY.value
    assert (
        "re-approach" in summary["halted"]["reason"]
        and "(2 re-approaches)" in summary["halted"]["reason"]
    )
    assert not summary["damped"] and not summary["fell"]
    ready = [w for w in summary["waypoints"] if w["name"] == "transition-ready spot"]
    assert len(ready) == 3  # the first try and two re-approaches
    states = [s["state"] for s in summary["states"]]
    assert states.count(MissionState.SEARCHING.value) == 2  # the manway searched once there
    assert summary["transitions"] == []  # nothing played
