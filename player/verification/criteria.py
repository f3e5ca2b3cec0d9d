"""``VerifyCriteria``: when a played transition counts as having worked."""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.behaviours.transition_outcome import TransitionOutcome


@dataclass(frozen=True, slots=True)
class VerifyCriteria:
    """The bounds a transition played in physics must meet."""

    contact_on_plate: float = 0.01  # [m] each planned end contact this close to its plate
    base_from_plan: float = 0.05  # [m] final base from the plan's last knot
    tilt: float = 0.2  # [rad] final |roll| and |pitch|
    unscheduled_contact: float = 0.0  # [s] per robot geom touching the world unplanned
    time_over_torque_limit: float = 0.005  # [s] demanded torque over a limit, in total


def judge(
    outcome: TransitionOutcome, criteria: VerifyCriteria = VerifyCriteria()
) -> tuple[dict[str, float], list[str]]:
    """(measured value per criterion, the failed ones as ``name: value (bound)``)."""
    roll, pitch = outcome.roll_pitch
    worst_contact = max(outcome.contact_errors.values(), default=math.inf)
    worst_geom = max(outcome.unscheduled_contacts.items(), key=lambda kv: kv[1], default=("", 0.0))
    measured = {
        "contact_on_plate": worst_contact,
        "base_from_plan": outcome.base_error,
        "tilt": max(abs(roll), abs(pitch)),
        "unscheduled_contact": worst_geom[1],
        "time_over_torque_limit": outcome.time_over_torque_limit,
        "max_torque_ratio": outcome.max_torque_ratio,
        "fault": 0.0 if not outcome.fault else 1.0,
    }
    failed = []
    for name, bound in (
        ("contact_on_plate", criteria.contact_on_plate),
        ("base_from_plan", criteria.base_from_plan),
        ("tilt", criteria.tilt),
        ("unscheduled_contact", criteria.unscheduled_contact),
        ("time_over_torque_limit", criteria.time_over_torque_limit),
    ):
        if not measured[name] <= bound:
            detail = ""
            if name == "unscheduled_contact":
                t, world = outcome.first_unscheduled[worst_geom[0]]
                detail = f" ({worst_geom[0]} on {world} from t = {t:.2f} s)"
            elif name == "contact_on_plate":
                errors = outcome.contact_errors
                which = max(errors, key=lambda name: errors[name], default="")
                detail = f" ({which})"
            failed.append(f"{name}: {measured[name]:.4g} > {bound:g}{detail}")
    if outcome.fault:
        failed.append(f"fault: {outcome.fault}")
    return measured, failed
