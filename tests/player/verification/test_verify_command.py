"""``python -m player verify``: each entry played at each tray, judged, the verdict recorded.

One physics episode per (entry, tray), run once for the module: *down* and *up* through
tray 0's manway and, turned, through tray 1's (*down* fell there before the heading was
chosen per tray).
"""

from __future__ import annotations

import shutil

import pytest

import library
from library import verdicts
from player.__main__ import main
from player.verification.criteria import VerifyCriteria, judge
from tests.player.verification.outcomes import outcome


@pytest.fixture(scope="module")
def verified(tmp_path_factory):
    directory = tmp_path_factory.mktemp("library")
    for name in ("down", "up"):
        shutil.copy(library.DATA_DIR / f"{name}.npz", directory / f"{name}.npz")
    code = main(["verify", "--library", str(directory)])
    return code, verdicts.read(directory), directory


@pytest.mark.slow
def test_down_lands_standing_on_the_next_tray_through_both_manways(verified):
    _, recorded, _ = verified
    by_tray = {v.tray: v for v in recorded if v.entry == "down"}
    assert sorted(by_tray) == [0, 1]
    assert by_tray[0].turned is False and by_tray[1].turned is True
    for verdict in by_tray.values():
        m = verdict.measured
        assert m["contact_on_plate"] <= 0.01  # four feet and the wheel on the lower plate
        assert m["base_from_plan"] <= 0.05
        assert m["tilt"] <= 0.2  # (tray 1 ended at 0.95 rad with the tray-0 heading)
        assert m["fault"] == 0.0


@pytest.mark.slow
def test_the_verdicts_are_the_criteria_applied_and_the_exit_code_follows(verified):
    code, recorded, directory = verified
    criteria = VerifyCriteria()
    for verdict in recorded:
        m = verdict.measured
        expected = (
            m["contact_on_plate"] <= criteria.contact_on_plate
            and m["base_from_plan"] <= criteria.base_from_plan
            and m["tilt"] <= criteria.tilt
            and m["unscheduled_contact"] <= criteria.unscheduled_contact
            and m["time_over_torque_limit"] <= criteria.time_over_torque_limit
            and m["fault"] == 0.0
        )
        assert verdict.passed == expected and verdict.passed == (not verdict.failed)
        assert {"support_margin", "foot_slip"} <= set(m)  # measured, binding no transition
        assert verdict.file_hash == verdicts.file_hash(directory / f"{verdict.entry}.npz")
    assert code == (0 if all(v.passed for v in recorded) else 1)


@pytest.mark.slow
def test_the_committed_library_passes_at_every_tray(verified):
    """down from tray 0 and tray 1, up back to tray 1 and tray 0: the three-tray mission's
    transitions all pass every criterion, and the command says so with exit 0."""
    code, recorded, _ = verified
    assert sorted((v.entry, v.tray) for v in recorded) == [
        ("down", 0), ("down", 1), ("up", 0), ("up", 1)
    ]  # fmt: skip
    assert [v.failed for v in recorded if not v.passed] == []
    assert code == 0


def test_each_criterion_fails_on_its_own_and_names_itself():
    assert judge(outcome())[1] == []
    cases = {
        "contact_on_plate": outcome(contact_errors={"RR_foot": 0.02}),
        "unscheduled_contact": outcome(
            unscheduled_contacts={"arm_boom_geom22": 0.9},
            first_unscheduled={"arm_boom_geom22": (7.3, "tray0_plate0")},
        ),
        "time_over_torque_limit": outcome(time_over_torque_limit=0.006),
        "fault": outcome(fault="scripted: sensor value q[9] is nan"),
    }
    for name, played in cases.items():
        failed = judge(played)[1]
        assert len(failed) == 1 and failed[0].startswith(name), (name, failed)
    far = outcome()
    far.final_q[0] = 0.06
    assert judge(far)[1][0].startswith("base_from_plan: 0.06 > 0.05")
    assert "RR_foot" in judge(cases["contact_on_plate"])[1][0]
    assert (
        "arm_boom_geom22 on tray0_plate0 from t = 7.30 s"
        in judge(cases["unscheduled_contact"])[1][0]
    )
