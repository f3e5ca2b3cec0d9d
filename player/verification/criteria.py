"""``VerifyCriteria``: when a played library entry counts as having worked."""

from __future__ import annotations

import math
from dataclasses import dataclass

from player.behaviours.transition_outcome import TransitionOutcome

# Measured only with a simulator's contact list (TransitionOutcome.contacts_sensed): on a
# robot they are NaN in the measured values and left out of the verdict.
CONTACT_SENSED = ("unscheduled_contact", "support_margin", "foot_slip")
# Quasi-static contact sequences (legs stepping one at a time, the wheel as a fifth
# support): judged on their support margin and foot slip too. A transition legitimately
# leaves the support polygon while the wheel and boom hold it, so for transitions both are
# measured and recorded but bind nothing.
SUPPORT_KINDS = ("pre_motion", "post_motion")


@dataclass(frozen=True, slots=True)
class VerifyCriteria:
    """The bounds a library entry played in physics must meet."""

    contact_on_plate: float = 0.01  # [m] each planned end contact this close to its plate
    base_from_plan: float = 0.05  # [m] final base from the plan's last knot
    tilt: float = 0.2  # [rad] final |roll| and |pitch|
    unscheduled_contact: float = 0.0  # [s] per robot geom touching the world unplanned
    time_over_torque_limit: float = 0.005  # [s] demanded torque over a limit, in total
    support_margin: float = 0.01  # [m] least CoM depth inside the loaded contacts' hull
    foot_slip: float = 0.01  # [m] most a foot or the wheel travels in one stance


def judge(
    outcome: TransitionOutcome, criteria: VerifyCriteria = VerifyCriteria(), kind: str = ""
) -> tuple[dict[str, float], list[str]]:
    """(measured value per criterion, the failed ones as ``name: value > bound (detail)``).

    Args:
        outcome: what the play did.
        criteria: the bounds.
        kind: the entry's ``metadata.kind``; support margin and foot slip bind only
            entries of :data:`SUPPORT_KINDS` (they are measured for every entry; ``""``
            is judged as a transition).

    An outcome whose contacts were not sensed (a robot: ``contacts_sensed`` False) has the
    criteria of :data:`CONTACT_SENSED` NaN ("not measured") and judged on the rest.
    """
    roll, pitch = outcome.roll_pitch
    worst_contact = max(outcome.contact_errors.values(), default=math.inf)
    worst_geom = max(outcome.unscheduled_contacts.items(), key=lambda kv: kv[1], default=("", 0.0))
    slip = outcome.foot_slip
    worst_foot = max(slip, key=lambda name: slip[name], default="")
    measured = {
        "contact_on_plate": worst_contact,
        "base_from_plan": outcome.base_error,
        "tilt": max(abs(roll), abs(pitch)),
        "unscheduled_contact": worst_geom[1],
        "time_over_torque_limit": outcome.time_over_torque_limit,
        "max_torque_ratio": outcome.max_torque_ratio,
        "fault": 0.0 if not outcome.fault else 1.0,
        "support_margin": outcome.support_margin,
        "foot_slip": slip.get(worst_foot, 0.0),
    }
    upper = [
        ("contact_on_plate", criteria.contact_on_plate),
        ("base_from_plan", criteria.base_from_plan),
        ("tilt", criteria.tilt),
        ("unscheduled_contact", criteria.unscheduled_contact),
        ("time_over_torque_limit", criteria.time_over_torque_limit),
    ]
    support = kind in SUPPORT_KINDS
    if support:
        upper.append(("foot_slip", criteria.foot_slip))
    if not outcome.contacts_sensed:
        for name in CONTACT_SENSED:
            measured[name] = math.nan
        upper = [(name, bound) for name, bound in upper if name not in CONTACT_SENSED]
        support = False
    failed = []
    for name, bound in upper:
        if not measured[name] <= bound:
            detail = ""
            if name == "unscheduled_contact":
                t, world = outcome.first_unscheduled[worst_geom[0]]
                detail = f" ({worst_geom[0]} on {world} from t = {t:.2f} s)"
            elif name == "contact_on_plate":
                errors = outcome.contact_errors
                which = max(errors, key=lambda name: errors[name], default="")
                detail = f" ({which})"
            elif name == "foot_slip":
                t = outcome.foot_slip_time.get(worst_foot, math.nan)
                detail = f" ({worst_foot} at t = {t:.2f} s)"
            failed.append(f"{name}: {measured[name]:.4g} > {bound:g}{detail}")
    if support and not measured["support_margin"] >= criteria.support_margin:
        t = outcome.support_margin_time
        detail = (
            "not measured"
            if math.isnan(t)
            else f"CoM at t = {t:.2f} s over {outcome.support_margin_contacts} loaded contacts"
        )
        failed.append(
            f"support_margin: {measured['support_margin']:.4g} < {criteria.support_margin:g} "
            f"({detail})"
        )
    if outcome.fault:
        failed.append(f"fault: {outcome.fault}")
    return measured, failed
