"""Regenerate the transition library: solve, write with :func:`library.save`, report.

Each row of the final table: trajectory name, IPOPT status, iterations, solve time [s]
(:class:`trajopt.pipeline.Transitions` says what it covers) and the largest constraint
violation at the solution.
A transition whose NLP did not converge is reported and **not** written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import library
from models import ColumnGeometry, RobotModel
from trajopt.export import to_trajectory
from trajopt.knot_functions import KnotFunctions
from trajopt.pipeline import PipelineConfig, pose_summary, solve_transitions
from trajopt.scene import ManwayScene
from trajopt.solution import TransitionSolution
from trajopt.transitions import ARM_PRE_MOTION, transition_specs


@dataclass(frozen=True, slots=True)
class BuildRow:
    """One line of the build table.

    Attributes:
        name: trajectory name.
        status: IPOPT's return status.
        iterations: [-] IPOPT iterations of the collocation NLP.
        solve_time: [s] *down*: wall time of its whole pipeline; *up*: its NLP's build
            plus its IPOPT run.
        max_violation: [SI] largest constraint violation.
        written: the file written, or None if the solve did not converge.
    """

    name: str
    status: str
    iterations: int
    solve_time: float
    max_violation: float
    written: Path | None


def _notes(solution: TransitionSolution) -> str:
    return (
        f"frame: manway (robot heading along its -y axis); start: {pose_summary(solution.q[0])}"
        f" in the transition frame; end: {pose_summary(solution.q[-1])}; arm pre-motion pose "
        f"{ARM_PRE_MOTION}; phases: "
        + ", ".join(
            f"{p.name} [{a:.2f}, {b:.2f}] s"
            for p, (a, b) in zip(solution.phases, solution.phase_times, strict=True)
        )
    )


def build_library(
    column: ColumnGeometry,
    out_dir: Path,
    only: str | None = None,
    config: PipelineConfig | None = None,
    write: bool = True,
) -> tuple[list[BuildRow], dict[str, TransitionSolution]]:
    """Solve *down* (and *up*, which needs *down*) and write the converged ones."""
    cfg = config or PipelineConfig()
    robot = RobotModel()
    knots = KnotFunctions(robot)
    scene = ManwayScene.from_column(column)
    scene.check_column(column, 0)
    specs = transition_specs()
    if only is not None and only not in specs:
        raise KeyError(f"no transition named {only!r}; known: {sorted(specs)}")
    rows: list[BuildRow] = []
    solutions: dict[str, TransitionSolution] = {}
    found = solve_transitions(robot, knots, scene, specs, cfg, with_up=only in (None, "up"))
    solutions["down"] = found.down
    if found.up is not None:
        solutions["up"] = found.up
    for name, solution in solutions.items():
        if only is not None and name != only:
            continue
        path = None
        if solution.converged and write:
            trajectory = to_trajectory(solution, specs[name], robot, column, _notes(solution))
            path = library.save(trajectory, out_dir)
        report = solution.report
        rows.append(
            BuildRow(
                name,
                report.status,
                report.iterations,
                report.solve_time,
                report.max_constraint_violation,
                path,
            )
        )
    return rows, solutions


def format_table(rows: list[BuildRow]) -> str:
    """The build table as text."""
    lines = [
        f"{'trajectory':<12}{'status':<30}{'iterations':>11}{'solve time [s]':>16}"
        f"{'max violation':>15}  file"
    ]
    for r in rows:
        lines.append(
            f"{r.name:<12}{r.status:<30}{r.iterations:>11d}{r.solve_time:>16.1f}"
            f"{r.max_violation:>15.2e}  {r.written or 'not written'}"
        )
    return "\n".join(lines)
