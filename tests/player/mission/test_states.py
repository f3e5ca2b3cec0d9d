"""The state machine's one table: every state reachable, bad changes refused, and the
README's diagram is the one the code draws."""

from __future__ import annotations

from pathlib import Path

import pytest

from player.mission.states import CHANGES, MissionState, check_change, mermaid

README = Path(__file__).resolve().parents[3] / "README.md"


def test_every_state_is_reached_and_every_state_but_the_ends_can_halt() -> None:
    targets = {b for _, b, _ in CHANGES}
    assert targets == set(MissionState) - {MissionState.START}
    halting = {a for a, b, _ in CHANGES if b is MissionState.HALT}
    assert halting == set(MissionState) - {MissionState.HALT, MissionState.COMPLETE}


def test_a_change_outside_the_table_is_refused() -> None:
    check_change(MissionState.TRANSITION, MissionState.POST_MOTION)
    with pytest.raises(RuntimeError, match="transition -> locomotion"):
        check_change(MissionState.TRANSITION, MissionState.INSPECTION)
    with pytest.raises(RuntimeError):
        check_change(MissionState.HALT, MissionState.SEARCHING)  # Halt is final


def test_the_readme_shows_the_generated_diagram() -> None:
    text = README.read_text()
    assert f"```mermaid\n{mermaid()}\n```" in text, "run: python -m player states"
