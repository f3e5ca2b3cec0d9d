"""Intermediate motions: the paper's contact-sequence MIQP and the quasi-static motions it
orders, between the walker's stance and the transitions' end knots.

Public API::

    built = build_intermediates(column, out_dir, down, up)  # pre_down ... post_up
    sequence = solve_contact_sequence(problem, joints_start, joints_target, limits)
"""

from trajopt.intermediate.build import build_intermediates
from trajopt.intermediate.contact_sequence import (
    ContactSequence,
    SequenceConfig,
    build_sequence_plan,
    polygon_margin,
    solve_contact_sequence,
)
from trajopt.intermediate.entries import (
    INTERMEDIATE_NAMES,
    IntermediateConfig,
    IntermediateMotion,
    build_motion,
    intermediate_targets,
    to_library_trajectory,
)
from trajopt.intermediate.sequence_problem import LIMB_WEIGHTS, LIMBS, SequenceProblem

__all__ = [
    "INTERMEDIATE_NAMES",
    "LIMBS",
    "LIMB_WEIGHTS",
    "ContactSequence",
    "IntermediateConfig",
    "IntermediateMotion",
    "SequenceConfig",
    "SequenceProblem",
    "build_intermediates",
    "build_motion",
    "build_sequence_plan",
    "intermediate_targets",
    "polygon_margin",
    "solve_contact_sequence",
    "to_library_trajectory",
]
