"""The mission's state machine (paper sec. "State Machine", Fig. 4): its states and the
changes between them, each on a measured condition.

:data:`CHANGES` is the one table of allowed changes: the mission driver refuses any other
(:func:`check_change`), and :func:`mermaid` draws the same table for the README, so the
diagram cannot drift from the code.
"""

from __future__ import annotations

import enum


class MissionState(enum.Enum):
    """The states; the value is the name printed and logged."""

    START = "start"
    SEARCHING = "searching"
    INSPECTION = "locomotion (inspection)"
    GO_TO_MANWAY = "locomotion (go to the manway)"
    PRE_MOTION = "pre-motion"
    TRANSITION = "transition"
    POST_MOTION = "post-motion"
    GO_TO_SAFE = "locomotion (go to the safe location)"
    HALT = "halt"
    COMPLETE = "complete"


S = MissionState

# (from, to, the measured condition that makes the change)
CHANGES: tuple[tuple[MissionState, MissionState, str], ...] = (
    (S.START, S.SEARCHING, "mission loaded, entries cleared"),
    (S.SEARCHING, S.INSPECTION, "manway found on a new tray"),
    (S.SEARCHING, S.GO_TO_MANWAY, "manway found again at the manway"),
    (S.INSPECTION, S.GO_TO_MANWAY, "last waypoint reached, a tray follows"),
    (S.INSPECTION, S.GO_TO_SAFE, "last waypoint reached on the last tray"),
    (S.GO_TO_MANWAY, S.SEARCHING, "manway waypoint reached, aligned (down)"),
    (S.GO_TO_MANWAY, S.GO_TO_MANWAY, "start refused: re-approach (at most twice)"),
    (S.GO_TO_MANWAY, S.PRE_MOTION, "transition-ready spot reached within the start tolerance"),
    (S.PRE_MOTION, S.TRANSITION, "pre-motion met its criteria"),
    (S.TRANSITION, S.POST_MOTION, "transition met its criteria"),
    (S.POST_MOTION, S.SEARCHING, "post-motion met its criteria: a new tray"),
    (S.GO_TO_SAFE, S.COMPLETE, "safe location reached"),
    *(
        (state, S.HALT, "failed: budget, criteria, QP, foot, perception or fall")
        for state in (
            S.START,
            S.SEARCHING,
            S.INSPECTION,
            S.GO_TO_MANWAY,
            S.PRE_MOTION,
            S.TRANSITION,
            S.POST_MOTION,
            S.GO_TO_SAFE,
        )
    ),
)
_ALLOWED = {(a, b) for a, b, _ in CHANGES}


def check_change(before: MissionState, after: MissionState) -> None:
    """Raise RuntimeError if ``before -> after`` is not in :data:`CHANGES` (a driver bug)."""
    if (before, after) not in _ALLOWED:
        raise RuntimeError(f"mission state change {before.value} -> {after.value} not allowed")


def mermaid() -> str:
    """The state machine as a Mermaid ``stateDiagram-v2``, from :data:`CHANGES`."""

    def node(state: MissionState) -> str:
        if state in (S.START, S.COMPLETE):
            return "[*]" if state is S.START else "Complete"
        return state.name.title().replace("_", "")

    lines = ["stateDiagram-v2"]
    for state in MissionState:
        if state is not S.START:
            lines.append(f'    state "{state.value}" as {node(state)}')
    for a, b, why in CHANGES:
        lines.append(f"    {node(a)} --> {node(b)}: {'failed' if b is S.HALT else why}")
    lines.append("    Complete --> [*]")
    lines.append("    Halt --> [*]")
    return "\n".join(lines)
