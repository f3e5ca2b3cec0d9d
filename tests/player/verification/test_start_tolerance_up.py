"""*up* started from every corner of the start tolerance's box passes every verify
criterion (one physics episode per corner, through tray 0's manway; see
test_start_tolerance.py for *down*)."""

from __future__ import annotations

import pytest

from tests.player.verification.start_offsets import CORNERS, corner_id, play_corners

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def outcomes():
    return play_corners("up")


@pytest.mark.parametrize("offset", CORNERS, ids=corner_id)
def test_an_offset_start_passes_every_criterion(outcomes, offset):
    measured, failed = outcomes[offset]
    assert not failed, (offset, failed)
    assert measured["base_from_plan"] <= 0.05
