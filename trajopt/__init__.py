"""Transition trajectory optimisation (CasADi + IPOPT) and the library build.

Trapezoidal direct collocation of multi-phase tray-to-tray transitions through a manway
(:mod:`trajopt.collocation`), on the CasADi dynamics of :mod:`trajopt.dynamics`. Entry
point: ``python -m trajopt build|view``. This package never imports ``player``.

Public API::

    rows, solutions = build_library(column, out_dir, only="down", config=PipelineConfig(0.5))
    found = solve_transitions(robot, KnotFunctions(robot), ManwayScene(), specs, config)
"""

from trajopt.build import BuildRow, build_library, format_table
from trajopt.collocation import TransitionProblem, build_transition_problem
from trajopt.collocation_config import CollocationConfig
from trajopt.exceptions import ScheduleError, SolveError, TrajoptError
from trajopt.knot_functions import CONTACTS, KnotFunctions
from trajopt.pipeline import PipelineConfig, Transitions, solve_transitions
from trajopt.scene import ManwayScene
from trajopt.schedule import Phase
from trajopt.solution import TransitionGuess, TransitionSolution
from trajopt.solve import SolverConfig, solve_problem
from trajopt.transitions import TransitionSpec, down_phases, ready_configuration, transition_specs

__all__ = [
    "CONTACTS",
    "BuildRow",
    "CollocationConfig",
    "KnotFunctions",
    "ManwayScene",
    "Phase",
    "PipelineConfig",
    "ScheduleError",
    "SolveError",
    "SolverConfig",
    "TrajoptError",
    "TransitionGuess",
    "TransitionProblem",
    "Transitions",
    "TransitionSolution",
    "TransitionSpec",
    "build_library",
    "build_transition_problem",
    "down_phases",
    "format_table",
    "ready_configuration",
    "solve_problem",
    "solve_transitions",
    "transition_specs",
]
