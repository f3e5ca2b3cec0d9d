"""``TransitionGuess`` and ``TransitionSolution``: the numbers going into and out of the NLP.

Sign conventions: ``forces[j, c]`` [N] is the force of the plate on the robot at contact
``c`` (:data:`trajopt.knot_functions.CONTACTS` order), axes of the transition frame; zero
when the contact is inactive. At a phase boundary knot (shared by two phases) ``tau`` and
``forces`` are those of the phase that starts there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from library.metadata import SolverReport
from trajopt.knot_functions import CONTACTS
from trajopt.schedule import Phase


@dataclass(frozen=True, slots=True)
class TransitionGuess:
    """Values for every decision variable (an initial guess or a solution's knots).

    Attributes:
        q: (K+1, nq) configurations at the global knots.
        v: (K+1, nv) [m/s, rad/s] velocities.
        accelerations: per phase (N_p+1, nv) [m/s^2, rad/s^2].
        torques: per phase (N_p+1, na) [N m, N].
        forces: per phase (N_p+1, 5, 3) [N].
        durations: (P,) [s] phase durations.
    """

    q: np.ndarray
    v: np.ndarray
    accelerations: tuple[np.ndarray, ...]
    torques: tuple[np.ndarray, ...]
    forces: tuple[np.ndarray, ...]
    durations: np.ndarray


@dataclass(frozen=True, slots=True)
class TransitionSolution:
    """A solved transition on its global knots.

    Attributes:
        phases: the contact schedule.
        t: (K+1,) [s] knot times, strictly increasing.
        q: (K+1, nq), v: (K+1, nv), tau: (K+1, na) [N m, N], forces: (K+1, 5, 3) [N].
        phase_times: (P, 2) [s] start and end of each phase.
        knots: the per-phase values (a guess for a warm start).
        report: how IPOPT finished.
    """

    phases: tuple[Phase, ...]
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    forces: np.ndarray
    phase_times: np.ndarray
    knots: TransitionGuess
    report: SolverReport

    @property
    def converged(self) -> bool:
        """IPOPT reported success."""
        return self.report.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def global_knot_arrays(phases: tuple[Phase, ...], guess: TransitionGuess) -> tuple[np.ndarray, ...]:
    """``(t, tau, forces, phase_times)`` on the global knots from per-phase values."""
    n_knots = guess.q.shape[0]
    t = np.zeros(n_knots)
    tau = np.zeros((n_knots, guess.torques[0].shape[1]))
    forces = np.zeros((n_knots, len(CONTACTS), 3))
    phase_times = np.zeros((len(phases), 2))
    start, time = 0, 0.0
    for p, phase in enumerate(phases):
        n = phase.n_intervals
        h = guess.durations[p] / n
        for k in range(n + 1):
            j = start + k
            if k == n and p + 1 < len(phases):
                continue
            t[j] = time + k * h
            tau[j] = guess.torques[p][k]
            forces[j] = guess.forces[p][k]
        phase_times[p] = (time, time + guess.durations[p])
        start += n
        time += guess.durations[p]
    return t, tau, forces, phase_times
