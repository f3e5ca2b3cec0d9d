"""Build the four intermediate motions from the transitions and write them to the library."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import library
from models import ColumnGeometry, RobotModel
from trajopt.intermediate.clearance import motion_clearance
from trajopt.intermediate.entries import (
    INTERMEDIATE_NAMES,
    IntermediateConfig,
    IntermediateMotion,
    build_motion,
    intermediate_targets,
    to_library_trajectory,
)
from trajopt.scene import ManwayScene


def build_intermediates(
    column: ColumnGeometry,
    out_dir: Path,
    down: library.Trajectory,
    up: library.Trajectory,
    only: str | None = None,
    config: IntermediateConfig | None = None,
    write: bool = True,
    progress: Callable[[str], None] = print,
) -> dict[str, tuple[IntermediateMotion, Path | None, float]]:
    """Plan, build, check and (``write``) save ``pre_down``, ``post_down``, ``pre_up`` and
    ``post_up`` (or ``only`` one), joined to ``down`` and ``up`` (manway frame).

    Returns:
        name -> (the motion, the file written or None, wall time of its build [s]).

    Raises:
        SequenceError, TrajoptError: a motion has no contact sequence, a limb cannot reach,
            the CoM margin or the plate clearance fails; the message names the entry.
    """
    config = config or IntermediateConfig()
    robot = RobotModel()
    scene = ManwayScene.from_column(column)
    targets = intermediate_targets(robot, scene, down.q, up.q, config)
    built: dict[str, tuple[IntermediateMotion, Path | None, float]] = {}
    for name in INTERMEDIATE_NAMES:
        if only is not None and name != only:
            continue
        tic = time.perf_counter()
        motion = build_motion(name, robot, scene, *targets[name], config)
        clearance = motion_clearance(
            robot, scene, motion.q, motion.grounded, config.clearance_margin, name=name
        )
        path = (
            library.save(to_library_trajectory(motion, robot, column), out_dir) if write else None
        )
        elapsed = time.perf_counter() - tic
        progress(
            f"{name}: {' -> '.join('+'.join(m) for m in motion.sequence.moves())}, "
            f"{motion.t[-1]:.1f} s, CoM margin {motion.min_support_margin * 100:.1f} cm, "
            f"clearance {clearance * 100:.1f} cm beyond {config.clearance_margin * 100:.0f} cm, "
            f"MIQP {motion.sequence.solve_time:.2f} s ({motion.sequence.nodes} nodes), "
            f"built in {elapsed:.1f} s"
        )
        built[name] = (motion, path, elapsed)
    return built
