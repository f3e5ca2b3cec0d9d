"""Initial guesses: a constant pose, and resampling a (coarser or static) solution.

Resampling works phase by phase in normalised phase time ``s = k / N_p``: configurations
are interpolated on the manifold, ``q(s) = q_a \\oplus \\frac{s - s_a}{s_b - s_a}
(q_b \\ominus q_a)``, torques and forces linearly; velocities are interpolated when the
source has them, otherwise they are the finite differences of the interpolated q.

The source may lack the target's approach phases (:class:`trajopt.schedule.Phase`, as the
keyframes do): each is inserted, held at the pose where it ends or starts, with the
torques and forces of the phase before it, before resampling.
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
    """``source`` (on ``source_phases``) on the resolution of ``target_phases``; the
    target's approach phases that ``source_phases`` lacks are held (module docstring)."""
    source_phases, source = with_held_approaches(source_phases, source, target_phases)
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


def with_held_approaches(
    source_phases: tuple[Phase, ...], source: TransitionGuess, target_phases: tuple[Phase, ...]
) -> tuple[tuple[Phase, ...], TransitionGuess]:
    """``source`` with each approach phase of ``target_phases`` that ``source_phases``
    lacks inserted where the target has it: one interval at rest at the pose of the knot
    it is inserted at, torques and forces those of the end of the phase before it (or of
    the start of the phase after it, for a first phase), duration the middle of its bounds.

    Raises:
        ValueError: the schedules differ otherwise (by more than approach phases).
    """
    phases: list[Phase] = []
    q, v = [source.q[:1]], [source.v[:1]]
    acc, tau, forces, durations = [], [], [], []
    i, start = 0, 0  # source phase, its first knot
    for dst in target_phases:
        src = source_phases[i] if i < len(source_phases) else None
        if src is not None and (src.active, src.approach) == (dst.active, dst.approach):
            n = source_phases[i].n_intervals
            phases.append(source_phases[i])
            q.append(source.q[start + 1 : start + n + 1])
            v.append(source.v[start + 1 : start + n + 1])
            acc.append(source.accelerations[i])
            tau.append(source.torques[i])
            forces.append(source.forces[i])
            durations.append(source.durations[i])
            i, start = i + 1, start + n
        elif dst.approach:
            near = (i - 1, -1) if i > 0 else (i, 0)  # (source phase, knot) to copy
            phases.append(dst.with_intervals(1))
            q.append(source.q[start : start + 1])
            v.append(np.zeros((1, source.v.shape[1])))
            acc.append(np.zeros((2, source.v.shape[1])))
            tau.append(np.repeat(source.torques[near[0]][near[1]][None], 2, axis=0))
            held = np.repeat(source.forces[near[0]][near[1]][None], 2, axis=0)
            held[:, [c not in dst.active for c in CONTACTS]] = 0.0
            forces.append(held)
            durations.append(float(np.mean(dst.duration)))
        else:
            raise ValueError(f"phase {dst.name!r} is neither in the source nor an approach")
    if i != len(source_phases):
        raise ValueError("the source has phases the target lacks")
    if len(phases) == len(source_phases):
        return source_phases, source
    guess = TransitionGuess(
        np.concatenate(q),
        np.concatenate(v),
        tuple(acc),
        tuple(tau),
        tuple(forces),
        np.array(durations),
    )
    return tuple(phases), guess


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
