"""Support margin and foot slip: booked by ``SupportMonitor`` from synthetic samples, judged
for pre- and post-motions only, shown by ``python -m player verify``."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

import library
from library import verdicts
from player.__main__ import main
from player.behaviours.support_monitor import SupportMonitor
from player.messages import SupportContacts
from player.verification import verify
from player.verification.criteria import SUPPORT_KINDS, judge
from tests.player.verification.outcomes import outcome

SUPPORTS = ("FL_foot", "FR_foot", "RL_foot", "RR_foot", "wheel_contact")
STANCE = np.array(  # [m] feet of a 40 x 26 cm stance about the origin, the wheel ahead
    [[0.2, 0.13, 0.0], [0.2, -0.13, 0.0], [-0.2, 0.13, 0.0], [-0.2, -0.13, 0.0], [0.5, 0.0, 0.0]]
)
DT = 0.001  # [s] control tick


def _sample(
    com=(0.0, 0.0, 0.3), loaded=(0, 1, 2, 3), positions=STANCE, light=(), other=()
) -> SupportContacts:
    """Each loaded support's contact at its position with 30 N, each ``light`` one with
    0.5 N; ``other`` (x, y) contacts of a geom that is no support (the boom), 30 N each."""
    supports = list(loaded) + list(light)
    points = [positions[s] for s in supports] + [np.array([*xy, 0.0]) for xy in other]
    forces = [30.0] * len(loaded) + [0.5] * len(light) + [30.0] * len(other)
    return SupportContacts(
        com_in_world=np.array(com, dtype=float),
        points_in_world=np.array(points, dtype=float).reshape(-1, 3),
        normal_forces=np.array(forces),
        support_of_contact=np.array(supports + [-1] * len(other), dtype=int),
        support_positions_in_world=np.array(positions, dtype=float),
    )


def _play(monitor: SupportMonitor, seconds: float, sample_at) -> int:  # noqa: ANN001
    """Feed the monitor as a harness does every tick for ``seconds``; returns the samples."""
    count = 0
    for k in range(1, int(round(seconds / DT)) + 1):
        time = monitor.start_time + k * DT
        if monitor.due(time):
            monitor.add(time, sample_at(time - monitor.start_time))
            count += 1
    return count


def test_standing_still_the_margin_is_the_nearest_side_and_nothing_slips():
    monitor = SupportMonitor(SUPPORTS, start_time=2.0)
    assert monitor.margin == -math.inf  # unmeasured
    samples = _play(monitor, 1.0, lambda t: _sample())
    assert samples == monitor.samples == 99  # every 10 ms from 20 ms after the start
    assert monitor.margin == pytest.approx(0.13) and monitor.margin_contacts == 4
    assert monitor.margin_time == pytest.approx(0.02)
    assert monitor.slip == {name: 0.0 for name in SUPPORTS[:4]}  # the wheel never touched


def test_the_smallest_margin_is_kept_with_its_time_and_light_contacts_do_not_support():
    outward = np.array([0.26, 0.4]) / math.hypot(0.26, 0.4)  # normal to FR-RL, towards FL

    def sample_at(t: float) -> SupportContacts:
        if 0.5 <= t < 0.6:  # FL unloaded to 0.5 N: the CoM 3 cm beyond the FR-RL diagonal
            return _sample(com=(*(0.03 * outward), 0.3), loaded=(1, 2, 3), light=(0,))
        return _sample()

    monitor = SupportMonitor(SUPPORTS, start_time=0.0)
    _play(monitor, 1.0, sample_at)
    assert monitor.margin == pytest.approx(-0.03)
    assert monitor.margin_time == pytest.approx(0.5) and monitor.margin_contacts == 3
    assert "FL_foot" in monitor.slip  # its first stance, before it was unloaded


def test_two_loaded_contacts_support_nothing_and_another_geom_counts_in_the_hull():
    monitor = SupportMonitor(SUPPORTS, start_time=0.0)
    _play(monitor, 0.1, lambda t: _sample(loaded=(1, 2), other=[(0.3, 0.3)]))
    assert monitor.margin == pytest.approx(0.0, abs=1e-12)  # CoM on the FR-RL side
    monitor = SupportMonitor(SUPPORTS, start_time=0.0)
    _play(monitor, 0.1, lambda t: _sample(loaded=(1, 2)))
    assert monitor.margin == -math.inf and monitor.margin_contacts == 2
    assert set(monitor.slip) == {"FR_foot", "RL_foot"}  # the boom is no support


def test_a_foot_sliding_in_stance_is_named_with_the_time_of_its_largest_slip():
    def sample_at(t: float) -> SupportContacts:
        positions = STANCE.copy()
        positions[1, 0] += 0.02 * min(max(t - 0.3, 0.0) / 0.2, 1.0)  # FR: 2 cm by t = 0.5 s
        positions[4, 1] += 0.004 * t  # the wheel rolls 4 mm over the second
        return _sample(loaded=(0, 1, 2, 3, 4), positions=positions)

    monitor = SupportMonitor(SUPPORTS, start_time=0.0)
    _play(monitor, 1.0, sample_at)
    assert monitor.slip["FR_foot"] == pytest.approx(0.02)
    assert monitor.slip_time["FR_foot"] == pytest.approx(0.5)
    # The wheel's anchor is taken 20 ms after its first sample (t = 0.04 s).
    assert monitor.slip["wheel_contact"] == pytest.approx(0.004 * (1.0 - 0.04))
    assert monitor.slip["FL_foot"] == 0.0


def test_settling_after_touch_down_and_a_new_stance_elsewhere_are_no_slip():
    def sample_at(t: float) -> SupportContacts:
        positions = STANCE.copy()
        if t < 0.3:
            return _sample(positions=positions)
        if t < 0.5:  # RL in swing
            return _sample(loaded=(0, 1, 3), positions=positions)
        positions[2, 0] += 0.1  # landed 10 cm ahead, settling 5 mm in its first 10 ms
        positions[2, 1] += 0.005 if t < 0.51 else 0.0
        return _sample(positions=positions)

    monitor = SupportMonitor(SUPPORTS, start_time=0.0)
    _play(monitor, 1.0, sample_at)
    assert monitor.slip["RL_foot"] == 0.0


def _pre_motion_case(name: str, value: float) -> dict:
    if name == "support_margin":
        return dict(support_margin=value, support_margin_time=1.23, support_margin_contacts=3)
    return dict(foot_slip={"RR_foot": value, "FL_foot": 0.001}, foot_slip_time={"RR_foot": 2.5})


@pytest.mark.parametrize("kind", SUPPORT_KINDS)
def test_pre_and_post_motions_fail_on_margin_and_slip_naming_time_and_foot(kind):
    assert judge(outcome(), kind=kind)[1] == []
    failed = judge(outcome(**_pre_motion_case("support_margin", 0.004)), kind=kind)[1]
    assert failed == [
        "support_margin: 0.004 < 0.01 (CoM at t = 1.23 s over 3 loaded contacts)"
    ]  # fmt: skip
    failed = judge(outcome(**_pre_motion_case("support_margin", -math.inf)), kind=kind)[1]
    assert failed[0].startswith("support_margin: -inf < 0.01")
    failed = judge(outcome(**_pre_motion_case("foot_slip", 0.015)), kind=kind)[1]
    assert failed == ["foot_slip: 0.015 > 0.01 (RR_foot at t = 2.50 s)"]
    # Unmeasured (an outcome built without a monitor) is no pass.
    unmeasured = outcome(support_margin=-math.inf, support_margin_time=math.nan)
    assert judge(unmeasured, kind=kind)[1] == ["support_margin: -inf < 0.01 (not measured)"]


@pytest.mark.parametrize("kind", ["transition_down", "transition_up", ""])
def test_transitions_record_margin_and_slip_but_pass_without_them(kind):
    played = outcome(**_pre_motion_case("support_margin", -math.inf))
    played = dataclasses.replace(played, **_pre_motion_case("foot_slip", 0.05))
    measured, failed = judge(played, kind=kind)
    assert failed == []
    assert measured["support_margin"] == -math.inf and measured["foot_slip"] == 0.05


def test_verify_plays_a_pre_motion_at_every_tray_and_records_its_support_verdict(
    tmp_path, monkeypatch, capsys
):
    """The wiring, with the physics replaced by a scripted outcome: a pre-motion is played
    where its transition is, judged on support, and the table shows both columns."""
    down = library.load("down")
    metadata = dataclasses.replace(down.metadata, name="pre_down", kind="pre_motion")
    library.save(dataclasses.replace(down, metadata=metadata), tmp_path)
    shutil.copy(library.DATA_DIR / "down.npz", tmp_path / "down.npz")
    scripted = outcome(
        support_margin=0.004,
        support_margin_time=1.23,
        support_margin_contacts=3,
        foot_slip={"RR_foot": 0.0123},
        foot_slip_time={"RR_foot": 2.5},
    )
    monkeypatch.setattr(verify, "play_transition", lambda *args, **kwargs: scripted)
    code = main(["verify", "--library", str(tmp_path)])
    assert code == 1
    recorded = {(v.entry, v.tray): v for v in verdicts.read(tmp_path)}
    assert sorted(recorded) == [("down", 0), ("down", 1), ("pre_down", 0), ("pre_down", 1)]
    for tray in (0, 1):
        assert recorded[("down", tray)].passed  # the same outcome binds no transition
        pre = recorded[("pre_down", tray)]
        assert not pre.passed
        assert pre.measured["support_margin"] == 0.004 and pre.measured["foot_slip"] == 0.0123
        assert pre.failed == [
            "foot_slip: 0.0123 > 0.01 (RR_foot at t = 2.50 s)",
            "support_margin: 0.004 < 0.01 (CoM at t = 1.23 s over 3 loaded contacts)",
        ]
    out = capsys.readouterr().out
    assert "margin   slip  verdict" in out
    rows = [line for line in out.splitlines() if line.startswith("pre_down")]
    assert len(rows) == 2 and all("  0.4cm 12.3mm  FAIL: foot_slip" in row for row in rows)


@pytest.mark.parametrize("kind", ["transition_down", "pre_motion"])
def test_on_a_robot_the_contact_criteria_are_not_measured_and_the_rest_still_judged(kind):
    """Without a simulator's contact list (``contacts_sensed`` False): unscheduled contacts,
    support margin and slip are NaN, none of them fails the verdict (not measured, not
    passed); the end contacts, base, tilt, torque and faults still do."""
    blind = dict(
        contacts_sensed=False,
        unscheduled_contacts={},
        support_margin=-math.inf,
        foot_slip={},
    )
    measured, failed = judge(outcome(**blind), kind=kind)
    assert failed == []
    for name in ("unscheduled_contact", "support_margin", "foot_slip"):
        assert math.isnan(measured[name]), name
    tilted = outcome(**blind)
    tilted.final_q[3:7] = [np.sin(0.15), 0.0, 0.0, np.cos(0.15)]  # 0.3 rad of roll
    _, failed = judge(tilted, kind=kind)
    assert [f.split(":")[0] for f in failed] == ["tilt"]
    _, failed = judge(outcome(**blind, time_over_torque_limit=0.01, fault="x"), kind=kind)
    assert [f.split(":")[0] for f in failed] == ["time_over_torque_limit", "fault"]
    # the same outcome with its contacts sensed fails on them
    _, failed = judge(outcome(support_margin=-math.inf, foot_slip={"FL_foot": 0.05}), kind=kind)
    assert any(f.startswith("support_margin") for f in failed) == (kind == "pre_motion")
