"""Contact schedules: which feet and whether the wheel touch, phase by phase.

A foot in contact touches the ``"upper"`` plate (top surface z = 0 of the transition
frame, behind the hole's near edge) or the ``"lower"`` plate (z = -s); the wheel only ever
touches the lower plate. A contact that stays on the same plate in consecutive phases
keeps one stance point.

An *approach* phase (``Phase.approach``) is a short phase just before a contact touches
down (the next phase has it, this one does not) or, in a reversed schedule, just after
it lifts off (the previous phase has it): its knots bring the contact from
``CollocationConfig.approach_height`` above its plate to the plate over a few tens of
milliseconds, so that the player's linear interpolation between knots does not make it
touch early (:func:`approached_contacts`). Which contact it approaches is read from the
neighbouring phases, so the same phase serves *down* and *up*.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from models.robot_description import FOOT_FRAMES
from trajopt.exceptions import ScheduleError
from trajopt.knot_functions import CONTACTS

SURFACES = ("upper", "lower")
# Counter-clockwise order (seen from above, heading +x) of the contacts around the
# support polygon when the wheel is ahead of the feet, as it is in every transition.
POLYGON_ORDER = ("FR_foot", "wheel", "FL_foot", "RL_foot", "RR_foot")


@dataclass(frozen=True, slots=True)
class Phase:
    """One phase of a fixed contact schedule.

    Attributes:
        name: label shown in the progress output.
        feet: ``{foot frame: surface}`` of the feet in contact.
        wheel: whether the wheel rolls on the lower plate.
        n_intervals: collocation intervals in the phase.
        duration: [s] (min, max) of the free phase duration.
        approach: an approach (or, reversed, departure) phase: see the module docstring
            and :func:`approached_contacts`; kept at its resolution by
            :func:`trajopt.transitions.coarse`, left out of the keyframes.
    """

    name: str
    feet: dict[str, str] = field(default_factory=dict)
    wheel: bool = False
    n_intervals: int = 8
    duration: tuple[float, float] = (0.5, 4.0)
    approach: bool = False

    def __post_init__(self) -> None:
        for foot, surface in self.feet.items():
            if foot not in FOOT_FRAMES:
                raise ScheduleError(f"phase {self.name!r}: unknown foot {foot!r}")
            if surface not in SURFACES:
                raise ScheduleError(f"phase {self.name!r}: {foot} on unknown plate {surface!r}")
        if self.n_intervals < 1:
            raise ScheduleError(f"phase {self.name!r}: n_intervals must be >= 1")
        low, high = self.duration
        if not 0.0 < low <= high:
            raise ScheduleError(f"phase {self.name!r}: bad duration bounds {self.duration}")
        if len(self.active) < 3:
            raise ScheduleError(f"phase {self.name!r}: needs >= 3 contacts for a support polygon")

    @property
    def active(self) -> tuple[str, ...]:
        """Active contacts, in :data:`trajopt.knot_functions.CONTACTS` order."""
        return tuple(c for c in CONTACTS if c in self.feet or (c == "wheel" and self.wheel))

    @property
    def polygon(self) -> tuple[str, ...]:
        """Active contacts in counter-clockwise order around the support polygon."""
        return tuple(c for c in POLYGON_ORDER if c in self.active)

    def surface_of(self, contact: str) -> str:
        """The plate that ``contact`` touches in this phase."""
        return "lower" if contact == "wheel" else self.feet[contact]

    def with_intervals(self, n_intervals: int) -> Phase:
        """The same phase with another resolution."""
        return Phase(
            self.name, dict(self.feet), self.wheel, n_intervals, self.duration, self.approach
        )


def reversed_schedule(phases: tuple[Phase, ...]) -> tuple[Phase, ...]:
    """The schedule of the time-reversed motion (the same phases, last first)."""
    return tuple(reversed(phases))


def approached_contacts(phases: tuple[Phase, ...], p: int) -> list[tuple[str, str, int]]:
    """(contact, plate, far knot) of the contacts that approach phase ``p`` brings to or
    takes from their plate (none unless ``phases[p].approach``).

    A contact touches down at the phase's end when the next phase has it and this one does
    not; its far knot (``approach_height`` above the plate) is then the phase's first,
    ``k = 0``. A contact lifts off at the phase's start when the previous phase has it;
    its far knot is the phase's last, ``k = n_intervals``. Derived from the neighbours
    only, so a reversed schedule's departure is found as its approach was.
    """
    phase = phases[p]
    if not phase.approach:
        return []
    out = []
    if p + 1 < len(phases):
        after = phases[p + 1]
        out += [(c, after.surface_of(c), 0) for c in after.active if c not in phase.active]
    if p > 0:
        before = phases[p - 1]
        out += [
            (c, before.surface_of(c), phase.n_intervals)
            for c in before.active
            if c not in phase.active
        ]
    return out
