"""Foothold replanning: out of the grown manway box, inside r_p - epsilon, nearest.

The buffer beta and the foothold rim margin epsilon are read from the planner's config.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from models.column import default_column
from player.gait import FootholdRegion, FootstepPlannerConfig, GaitError

_COLUMN = default_column()
_CONFIG = FootstepPlannerConfig()


@pytest.fixture(scope="module")
def region() -> FootholdRegion:
    return FootholdRegion.from_column(
        default_column(),
        0,
        foothold_rim_margin=_CONFIG.foothold_rim_margin,
        manway_buffer=_CONFIG.manway_buffer,
    )


def _in_grown_box(region: FootholdRegion, p) -> bool:
    """Independent check from the column's manway (the buffer beta grows the hole)."""
    column, beta = _COLUMN, _CONFIG.manway_buffer
    manway = column.trays[0].manway
    d = np.asarray(p) - column.manway_center_in_world(0)[:2]
    c, s = math.cos(manway.yaw), math.sin(manway.yaw)
    return (
        abs(c * d[0] + s * d[1]) < manway.length / 2 + beta
        and abs(-s * d[0] + c * d[1]) < manway.width / 2 + beta
    )


def test_region_matches_the_column(region: FootholdRegion) -> None:
    column = default_column()
    assert region.radius == pytest.approx(column.tray_radius - _CONFIG.foothold_rim_margin)
    assert region.clearance == _CONFIG.clearance
    rng = np.random.default_rng(20)
    for p in rng.uniform(-1, 1, (2000, 2)):
        assert region.in_manway_box(p) == _in_grown_box(region, p)


def test_random_targets_never_end_unsafe(region: FootholdRegion) -> None:
    rng = np.random.default_rng(21)
    moved = pulled = 0
    for p in rng.uniform(-1.3, 1.3, (20000, 2)):
        x, y, was_moved, was_pulled = region.replan(*p)
        assert not _in_grown_box(region, (x, y))
        assert math.hypot(x, y) <= region.radius + 1e-12
        moved += was_moved
        pulled += was_pulled
        if region.contains(p):
            assert (x, y) == tuple(p) and not (was_moved or was_pulled)
    assert moved > 1000 and pulled > 5000


def test_pull_in_is_the_papers_scaling(region: FootholdRegion) -> None:
    rng = np.random.default_rng(22)
    center = np.array(region.tray_center_in_world)
    for angle in rng.uniform(-math.pi, math.pi, 200):
        goal = center + rng.uniform(1.0, 2.0) * region.radius * np.array(
            [math.cos(angle), math.sin(angle)]
        )
        expected = center + region.radius / np.linalg.norm(goal - center) * (goal - center)
        np.testing.assert_allclose(region.pull_into_tray(*goal), expected, atol=1e-15)


def test_push_out_crosses_the_face_of_least_penetration(region: FootholdRegion) -> None:
    c, s = math.cos(region.manway_yaw), math.sin(region.manway_yaw)
    center = np.array(region.manway_center_in_world)
    # 2 cm inside the long face, deep along the long axis: leaves across the short axis
    u, v = 0.05, region.half_width - 0.02
    p = center + u * np.array([c, s]) + v * np.array([-s, c])
    x, y = region.push_out_of_manway(*p)
    assert math.hypot(x - p[0], y - p[1]) == pytest.approx(0.02 + region.clearance)
    assert not region.in_manway_box((x, y))


def test_nearest_safe_is_nearest(region: FootholdRegion) -> None:
    rng = np.random.default_rng(23)
    grid = np.stack(np.meshgrid(*(np.linspace(-1, 1, 801),) * 2), axis=-1).reshape(-1, 2)
    safe = grid[[region.contains(p) for p in grid]]
    for p in rng.uniform(-1.1, 1.1, (200, 2)):
        x, y = region.nearest_safe(*p)
        assert region.contains((x, y))
        brute = np.min(np.linalg.norm(safe - p, axis=1))
        assert math.hypot(x - p[0], y - p[1]) <= brute + region.clearance + 1e-9


def test_bad_region_is_rejected() -> None:
    with pytest.raises(GaitError, match="radius"):
        FootholdRegion((0.0, 0.0), -1.0, (0.0, 0.0), 0.0, 0.3, 0.2)
    with pytest.raises(GaitError, match="foothold_rim_margin"):
        FootholdRegion.from_column(_COLUMN, 0, _COLUMN.tray_radius, _CONFIG.manway_buffer)
    with pytest.raises(GaitError, match="manway_buffer"):
        FootholdRegion.from_column(_COLUMN, 0, _CONFIG.foothold_rim_margin, -0.01)
