"""The committed transitions' contact schedule read as plates, for the tests that check them.

A library file records, phase by phase, which contacts touch, not what they touch. For a
transition that follows from its kind: *down* starts on the upper plate (the tray whose
manway it passes) and ends on the lower one, *up* the reverse, so a foot's first stance is
on the start plate and its second on the other one; the wheel only ever rolls on the
lower plate. The tests that use this also check it: each scheduled contact point lies on
the surface of the plate read here (tests/library/test_committed_library.py), and the
plates agree with the schedules trajopt optimises (tests/trajopt/test_committed_nlp.py).
"""

from __future__ import annotations

import library

NAMES = ("down", "up")  # the committed transitions, library/data/<name>.npz
TRAY = 0  # the tray whose manway they are played through (its plate is the upper one)
UPPER, LOWER = "upper", "lower"
START_PLATE = {"transition_down": UPPER, "transition_up": LOWER}
WHEEL = "wheel_contact"
FEET = tuple(c for c in library.CONTACT_NAMES if c != WHEEL)
# [s] a time within this of a phase's closed interval is in the phase (the file's knot
# times and phase times are sums of the same durations, equal to rounding)
TIME_TOLERANCE = 1e-9
# [SI, per constraint row] IPOPT's constr_viol_tol (trajopt.SolverConfig): the optimiser
# stops with every constraint row of its NLP within this, in that row's units
CONSTR_VIOL_TOL = 1e-7
SOLVER_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")  # written by the build


def phase_plates(trajectory: library.Trajectory) -> tuple[dict[str, str], ...]:
    """Per phase, ``{contact: plate}`` (:data:`UPPER` or :data:`LOWER`) of its active contacts.

    Raises:
        ValueError: not a transition, or a foot with more than two stances.
    """
    start = START_PLATE.get(trajectory.metadata.kind)
    if start is None:
        raise ValueError(f"{trajectory.name}: kind {trajectory.metadata.kind!r} is no transition")
    other = LOWER if start == UPPER else UPPER
    stances = dict.fromkeys(FEET, 0)
    before: frozenset[str] = frozenset()
    plates = []
    for phase in trajectory.schedule.phases:
        here = {}
        for contact in phase.active:
            if contact == WHEEL:
                here[contact] = LOWER
                continue
            if contact not in before:
                stances[contact] += 1
            if stances[contact] > 2:
                raise ValueError(f"{trajectory.name}: {contact} lands a third time")
            here[contact] = start if stances[contact] == 1 else other
        plates.append(here)
        before = phase.active
    return tuple(plates)


def phases_at(trajectory: library.Trajectory, time: float) -> tuple[int, ...]:
    """Indices of the phases whose closed interval holds ``time`` [s] (two at a boundary)."""
    return tuple(
        p
        for p, phase in enumerate(trajectory.schedule.phases)
        if phase.start - TIME_TOLERANCE <= time <= phase.end + TIME_TOLERANCE
    )


def contacts_at(
    trajectory: library.Trajectory, plates: tuple[dict[str, str], ...], time: float
) -> dict[str, str]:
    """``{contact: plate}`` of the contacts scheduled at ``time`` [s], in any phase holding it
    (at a boundary: those of the phase ending and of the phase starting there)."""
    out: dict[str, str] = {}
    for p in phases_at(trajectory, time):
        out.update(plates[p])
    return out


def tray_of(plate: str, tray: int = TRAY) -> int:
    """The tray index of ``plate`` for a transition through tray ``tray``'s manway."""
    return tray if plate == UPPER else tray + 1
