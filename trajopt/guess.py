"""Initial guesses: a constant pose, and resampling a (coarser or static) solution.

Resampling works phase by phase in normalised phase time ``s = k / N_p``: configurations
are interpolated on the manifold, ``q(s) = q_a \\oplus \\frac{s - s_a}{s_b - s_a}
(q_b \\ominus q_a)``, torques and forces linearly; velocities are interpolated when the
source has them, otherwise they are the finite differences of the interpolated q.
"""

from __future__ import annotations

import numpy as np

from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.schedule import Phase
from trajopt.solution import TransitionGuess


def constant_guess(
    knots: KnotFunctions, phases: tuple[Phase, ...], q: np.ndarray
) -> TransitionGuess:
    """Every knot at ``q``, at rest, the weight shared by the active contacts."""
    n_knots = sum(p.n_intervals for p in phases) + 1
    weight = knots.weight
    forces = []
    for phase in phases:
        f = np.zeros((phase.n_intervals + 1, len(CONTACTS), 3))
        for c in phase.active:
            f[:, CONTACTS.index(c), 2] = weight / len(phase.active)
        forces.append(f)
    return TransitionGuess(
        q=np.tile(q, (n_knots, 1)),
        v=np.zeros((n_knots, knots.nv)),
        accelerations=tuple(np.zeros((p.n_intervals + 1, knots.nv)) for p in phases),
        torques=tuple(np.zeros((p.n_intervals + 1, knots.na)) for p in phases),
        forces=tuple(forces),
        durations=np.array([np.mean(p.duration) for p in phases]),
    )


def _interp_linear(values: np.ndarray, s_src: np.ndarray, s_dst: np.ndarray) -> np.ndarray:
    flat = values.reshape(values.shape[0], -1)
    out = np.stack([np.interp(s_dst, s_src, flat[:, i]) for i in range(flat.shape[1])], axis=1)
    return out.reshape((len(s_dst), *values.shape[1:]))


def resample(
    knots: KnotFunctions,
    source_phases: tuple[Phase, ...],
    source: TransitionGuess,
    target_phases: tuple[Phase, ...],
    has_velocity: bool = True,
) -> TransitionGuess:
    """``source`` (on ``source_phases``) on the resolution of ``target_phases``."""
    q_out, v_out, acc, tau, forces = [], [], [], [], []
    start = 0
    for p, (src, dst) in enumerate(zip(source_phases, target_phases, strict=True)):
        n_src, n_dst = src.n_intervals, dst.n_intervals
        s_src = np.linspace(0.0, 1.0, n_src + 1)
        s_dst = np.linspace(0.0, 1.0, n_dst + 1)
        q_src = source.q[start : start + n_src + 1]
        q_phase = []
        for s in s_dst:
            i = min(int(np.searchsorted(s_src, s, side="right")) - 1, n_src - 1)
            alpha = (s - s_src[i]) / (s_src[i + 1] - s_src[i])
            dq = np.asarray(knots.difference(q_src[i], q_src[i + 1])).ravel()
            q_phase.append(np.asarray(knots.integrate(q_src[i], alpha * dq)).ravel())
        q_phase = np.array(q_phase)
        h = source.durations[p] / n_dst
        if has_velocity:
            v_phase = _interp_linear(source.v[start : start + n_src + 1], s_src, s_dst)
        else:
            dv = [
                np.asarray(knots.difference(q_phase[k], q_phase[k + 1])).ravel() / h
                for k in range(n_dst)
            ]
            v_phase = np.array(
                [dv[0], *[(dv[k] + dv[k + 1]) / 2 for k in range(n_dst - 1)], dv[-1]]
            )
            v_phase[0] = 0.0 if p == 0 else v_phase[0]
        acc.append(_interp_linear(source.accelerations[p], s_src, s_dst))
        tau.append(_interp_linear(source.torques[p], s_src, s_dst))
        forces.append(_interp_linear(source.forces[p], s_src, s_dst))
        q_out.append(q_phase if p == 0 else q_phase[1:])
        v_out.append(v_phase if p == 0 else v_phase[1:])
        start += n_src
    v_all = np.concatenate(v_out)
    if not has_velocity:
        v_all[-1] = 0.0
    return TransitionGuess(
        np.concatenate(q_out), v_all, tuple(acc), tuple(tau), tuple(forces), source.durations.copy()
    )


def extend(
    knots: KnotFunctions, phases: tuple[Phase, ...], guess: TransitionGuess, new_phase: Phase
) -> TransitionGuess:
    """``guess`` on ``phases`` followed by ``new_phase`` held at its last pose."""
    held = constant_guess(knots, (new_phase,), guess.q[-1])
    return TransitionGuess(
        q=np.concatenate([guess.q, held.q[1:]]),
        v=np.concatenate([guess.v, held.v[1:]]),
        accelerations=(*guess.accelerations, *held.accelerations),
        torques=(*guess.torques, *held.torques),
        forces=(*guess.forces, *held.forces),
        durations=np.concatenate([guess.durations, held.durations]),
    )
