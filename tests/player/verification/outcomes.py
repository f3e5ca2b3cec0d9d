"""A ``TransitionOutcome`` that passes every criterion, to edit one field at a time."""

from __future__ import annotations

import numpy as np

from player.behaviours.transition_outcome import TransitionOutcome


def outcome(**changes) -> TransitionOutcome:
    """A passing outcome (standing on its plan, 5 cm of support margin, 1 mm of slip)
    with ``changes`` applied."""
    fields = dict(
        final_q=np.zeros(24),
        planned_final_q=np.zeros(24),
        feet_heights=np.zeros(4),
        contact_errors={"FL_foot": 0.001, "wheel_contact": 0.002},
        max_torque_ratio=0.5,
        time_over_torque_limit=0.0,
        max_joint_error=0.01,
        unscheduled_contacts={},
        first_unscheduled={},
        fault="",
        support_margin=0.05,
        support_margin_time=0.5,
        support_margin_contacts=4,
        foot_slip={"FL_foot": 0.001, "wheel_contact": 0.0005},
        foot_slip_time={"FL_foot": 1.0, "wheel_contact": 2.0},
    )
    fields["final_q"][6] = fields["planned_final_q"][6] = 1.0  # identity quaternion
    fields.update(changes)
    return TransitionOutcome(**fields)
