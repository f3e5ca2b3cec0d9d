"""TrajectorySampler: exact at knots, analytic between them, unit quaternions, clamped ends."""

from __future__ import annotations

import dataclasses
import math
import tracemalloc

import numpy as np
import pytest

from library import CONTACT_NAMES, TrajectorySampler

from .conftest import BASE_VELOCITY, YAW_RATE, synthetic_trajectory


def linear_through_ends(array: np.ndarray, t: np.ndarray, time: float) -> np.ndarray:
    """The straight line through the first and last knots (the synthetic data is linear)."""
    s = (time - t[0]) / (t[-1] - t[0])
    return array[0] + s * (array[-1] - array[0])


def test_exact_at_every_knot(trajectory):
    sampler = TrajectorySampler(trajectory)
    q, v, tau = sampler.buffers()
    for k, time in enumerate(trajectory.t):
        sampler.sample(float(time), q, v, tau)
        assert q.tobytes() == trajectory.q[k].tobytes()
        assert v.tobytes() == trajectory.v[k].tobytes()
        assert tau.tobytes() == trajectory.tau[k].tobytes()


def test_between_knots_matches_the_analytic_motion(trajectory):
    sampler = TrajectorySampler(trajectory)
    q, v, tau = sampler.buffers()
    forces = np.zeros((len(CONTACT_NAMES), 3))
    t = trajectory.t
    times = np.concatenate(
        [(t[:-1] + t[1:]) / 2, np.random.default_rng(1).uniform(t[0], t[-1], 50)]
    )
    for time in times:
        sampler.sample(float(time), q, v, tau)
        elapsed = time - t[0]
        np.testing.assert_allclose(
            q[:3], trajectory.q[0, :3] + BASE_VELOCITY * elapsed, rtol=0, atol=1e-12
        )
        yaw = YAW_RATE * elapsed
        np.testing.assert_allclose(
            q[3:7], [0, 0, math.sin(yaw / 2), math.cos(yaw / 2)], rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            q[7:], linear_through_ends(trajectory.q[:, 7:], t, time), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            v, linear_through_ends(trajectory.v, t, time), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            tau, linear_through_ends(trajectory.tau, t, time), rtol=0, atol=1e-11
        )
        sampler.sample_contact_forces(float(time), forces)
        np.testing.assert_allclose(
            forces, linear_through_ends(trajectory.contact_forces, t, time), rtol=0, atol=1e-11
        )


def random_unit_quaternions(rng, n):
    quat = rng.normal(size=(n, 4))
    return quat / np.linalg.norm(quat, axis=1, keepdims=True)


def test_slerp_stays_unit_and_takes_the_short_way(robot, column):
    base = synthetic_trajectory(robot, column, n=6)
    rng = np.random.default_rng(3)
    q = base.q.copy()
    q[:, 3:7] = random_unit_quaternions(rng, 6)  # big rotations between knots
    q[2, 3:7] *= -1.0  # same rotation, opposite sign: must not spin the long way
    sampler = TrajectorySampler(dataclasses.replace(base, q=q))
    q_d, v_d, tau = sampler.buffers()
    for k in range(5):
        a, b = q[k, 3:7], q[k + 1, 3:7]
        b = b if a @ b >= 0 else -b
        angle = 2 * math.acos(min(1.0, abs(a @ b)))  # rotation between the knots [rad]
        previous = a
        for s in np.linspace(0.0, 1.0, 11)[1:-1]:
            time = base.t[k] + s * (base.t[k + 1] - base.t[k])
            sampler.sample(float(time), q_d, v_d, tau)
            quat = q_d[3:7]
            assert np.linalg.norm(quat) == pytest.approx(1.0, abs=1e-14)
            # constant rate along the geodesic: angle from a is s times the full angle
            assert 2 * math.acos(min(1.0, abs(quat @ a))) == pytest.approx(s * angle, abs=1e-9)
            assert 2 * math.acos(min(1.0, abs(quat @ previous))) == pytest.approx(
                angle / 10, abs=1e-9
            )
            previous = quat.copy()


def test_identical_quaternions_do_not_divide_by_zero(robot, column):
    base = synthetic_trajectory(robot, column, n=5)
    q = base.q.copy()
    q[:, 3:7] = [0.0, 0.0, 0.0, 1.0]
    sampler = TrajectorySampler(dataclasses.replace(base, q=q))
    q_d, v_d, tau = sampler.buffers()
    sampler.sample(float(base.t[1] * 0.5), q_d, v_d, tau)
    assert q_d[3:7].tolist() == [0.0, 0.0, 0.0, 1.0]


def test_clamped_at_both_ends(trajectory):
    sampler = TrajectorySampler(trajectory)
    q, v, tau = sampler.buffers()
    for time, k in (
        (trajectory.start_time - 5.0, 0),
        (trajectory.end_time + 5.0, -1),
        (trajectory.end_time, -1),
    ):
        sampler.sample(time, q, v, tau)
        assert q.tobytes() == trajectory.q[k].tobytes()
        assert v.tobytes() == trajectory.v[k].tobytes()
        assert tau.tobytes() == trajectory.tau[k].tobytes()


def test_contact_state_follows_the_schedule(trajectory):
    sampler = TrajectorySampler(trajectory)
    active = np.zeros(len(CONTACT_NAMES), dtype=bool)
    phases = trajectory.schedule.phases
    for index, phase in enumerate(phases):
        for time in (phase.start + 1e-6, (phase.start + phase.end) / 2, phase.end - 1e-6):
            assert sampler.contact_state(time, active) == index
            assert {n for n, on in zip(CONTACT_NAMES, active, strict=True) if on} == phase.active
    assert sampler.contact_state(phases[1].start, active) == 1  # boundary: the later phase
    assert sampler.contact_state(trajectory.start_time - 1.0, active) == 0
    assert sampler.contact_state(trajectory.end_time + 1.0, active) == len(phases) - 1
    assert not active[CONTACT_NAMES.index("wheel_contact")]


def test_sampling_allocates_no_arrays(robot, column):
    """A per-call temporary of even tau's size shows as > 400 B of traced peak memory."""
    sampler = TrajectorySampler(synthetic_trajectory(robot, column, n=200))
    q, v, tau = sampler.buffers()
    forces = np.zeros((len(CONTACT_NAMES), 3))
    active = np.zeros(len(CONTACT_NAMES), dtype=bool)
    times = [float(x) for x in np.linspace(-0.1, 2.1, 2000)]

    def run():
        for time in times:
            sampler.sample(time, q, v, tau)
            sampler.sample_contact_forces(time, forces)
            sampler.contact_state(time, active)

    run()  # warm up
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        run()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak - base < 400
