"""Regenerate the library: solve, write with :func:`library.save`, report.

Each row of the final table: entry name, solver status, iterations (IPOPT's; for an
intermediate motion SCIP's branch-and-bound nodes), solve time [s]
(:class:`trajopt.pipeline.Transitions` says what it covers for a transition; the MIQP's
SCIP time for an intermediate motion) and the largest constraint violation at the
solution. An entry whose solve did not converge is reported and **not** written.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import library
from models import ColumnGeometry, RobotModel
from trajopt.continuation import library_seed
from trajopt.exceptions import TrajoptError
from trajopt.export import to_trajectory
from trajopt.intermediate import INTERMEDIATE_NAMES, build_intermediates
from trajopt.knot_functions import KnotFunctions
from trajopt.pipeline import PipelineConfig, pose_summary, solve_transitions
from trajopt.scene import ManwayScene
from trajopt.solution import TransitionSolution
from trajopt.transitions import ARM_PRE_MOTION, coarse, transition_specs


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
    """Solve *down* (and *up*, which needs *down*) and write the converged ones; then, when
    both are built (or ``only`` names an intermediate motion: from ``out_dir``'s), plan and
    write the four intermediate motions joined to them.

    For a column that differs from the default one only in its tray spacing, *down* is
    solved by continuation from the committed library's (:mod:`trajopt.continuation`);
    for the default column, or when that file cannot serve, from scratch."""
    cfg = config or PipelineConfig()
    robot = RobotModel()
    scene = ManwayScene.from_column(column)
    scene.check_column(column, 0)
    specs = transition_specs()
    known = sorted([*specs, *INTERMEDIATE_NAMES])
    if only is not None and only not in known:
        raise KeyError(f"no library entry named {only!r}; known: {known}")
    if only in INTERMEDIATE_NAMES:
        loaded = {
            n: library.load(n, robot_hash=robot.content_hash, column=column, directory=out_dir)
            for n in ("down", "up")
        }
        return _intermediate_rows(column, out_dir, loaded["down"], loaded["up"], only, write), {}
    knots = KnotFunctions(robot)
    rows: list[BuildRow] = []
    solutions: dict[str, TransitionSolution] = {}
    seed = library_seed(robot, scene, coarse(specs["down"].phases, cfg.resolution))
    with_up = only in (None, "up")
    found = solve_transitions(robot, knots, scene, specs, cfg, with_up=with_up, seed=seed)
    entries: dict[str, library.Trajectory] = {}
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
        if solution.converged:
            entries[name] = to_trajectory(solution, specs[name], robot, column, _notes(solution))
    if only is None and {"down", "up"} <= set(entries):
        rows += _intermediate_rows(column, out_dir, entries["down"], entries["up"], None, write)
    return rows, solutions


def _intermediate_rows(
    column: ColumnGeometry,
    out_dir: Path,
    down: library.Trajectory,
    up: library.Trajectory,
    only: str | None,
    write: bool,
) -> list[BuildRow]:
    """Build rows of the intermediate motions: MIQP status, branch-and-bound nodes, the
    SCIP time of the winning horizon; a failed one is reported and not written."""
    rows = []
    names = [only] if only is not None else list(INTERMEDIATE_NAMES)
    for name in names:
        try:
            built = build_intermediates(column, out_dir, down, up, only=name, write=write)
        except TrajoptError as error:
            print(f"{name}: not built: {error}", flush=True)
            rows.append(BuildRow(name, "failed", 0, 0.0, float("nan"), None))
            continue
        motion, path, _ = built[name]
        sequence = motion.sequence
        rows.append(
            BuildRow(name, "MIQP optimal (SCIP)", sequence.nodes, sequence.solve_time, 0.0, path)
        )
    return rows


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
