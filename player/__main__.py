"""``python -m player``: play a mission or a library transition in simulation, or plot a log.

The commands parse their arguments, build the parts, run them and report; the work is
done by the runner and the behaviours. Bad input (a missing or invalid column file, an
unknown trajectory, a bad option) prints one line ``error: ...`` and exits 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen depth camera; must precede mujoco

from library import directory_for  # noqa: E402
from models.column import DEFAULT_COLUMN_FILE, ColumnGeometry, load_column  # noqa: E402
from models.exceptions import ModelError  # noqa: E402
from models.robot_model import RobotModel, base_roll_pitch  # noqa: E402

SEARCH_LINE = (
    "-> searching for the manway: body yaw sweep +-0.3 rad, depth camera, 100 measurements"
)


class InputError(Exception):
    """Bad input from the user: the message is the one line printed after ``error:``."""


def _print_event(event) -> None:  # noqa: ANN001 - a player.behaviours.Event
    """The mission's progress lines."""
    fields = event.fields
    if event.text == "search start":
        print(SEARCH_LINE, flush=True)
    elif event.text == "manway found":
        print(
            f"   found after {fields['images']} images ({event.time:.1f} s): size "
            f"{fields['length']:.3f} x {fields['width']:.3f} m; the safety filter now uses the "
            f"perceived corners (worst {1000 * fields['corner_error']:.1f} mm from the true ones)",
            flush=True,
        )
    elif event.text == "goal":
        x, y = fields["goal"]
        print(f"-> {fields['name']} at ({x:+.3f}, {y:+.3f}) m", flush=True)
    elif event.text == "reached":
        print(
            f"   reached in {event.time:6.1f} s sim: base {1000 * fields['distance']:.0f} mm "
            f"from the goal, h1 = {fields['h1']:.3f}, h2 = {fields['h2']:.3f}",
            flush=True,
        )
    elif event.text in ("fault", "behaviour failed"):
        action = fields.get("action", "hold")
        what = "damping the joints" if action == "damp" else "holding the posture"
        print(f"FAULT: {fields['text_detail']}; {what}", flush=True)


def _mission(column: ColumnGeometry, log_path: str, time_per_waypoint: float) -> int:
    from player.backends import MujocoBackend
    from player.locomotion import LocomotionStack, default_route
    from player.logging import McapLogger
    from player.mission import TrayWalkConfig, walk_tray
    from player.runner import Runner

    print(
        "PLACEHOLDER: the mission state machine that takes the robot through the trays has "
        "not landed yet (one manway's walk, pre-motion, transition, post-motion and walk "
        "play chained in `python -m player transition down --chain`). This plays the "
        "mission's perception and locomotion parts in MuJoCo: the robot finds the manway "
        "with its depth camera (sweeping its body yaw +-0.3 rad), then walks the top tray's "
        "inspection route around it under the CBF safety filter (built from the perceived "
        "corners), footstep replanning and the whole-body controller, to the approach point "
        "in front of the manway.",
        flush=True,
    )
    robot = RobotModel()
    start = time.perf_counter()
    with MujocoBackend(column, robot) as backend, McapLogger(log_path) as log:
        assert backend.depth_camera is not None
        runner = Runner(backend, robot, log=log, on_event=_print_event)
        state = runner.reset()
        runner.event(state.time, "start", column=column.source)
        stack = LocomotionStack.create(column, robot, 0, backend.dt)
        outcome = walk_tray(
            runner,
            stack,
            robot,
            column,
            0,
            backend.depth_camera,
            default_route(column, 0),
            TrayWalkConfig(time_per_waypoint=time_per_waypoint),
        )
        assert runner.state is not None
        final = runner.state
        runner.event(final.time, "done" if outcome.ok else "stopped", reason=outcome.reason)
    if not outcome.ok:
        print(f"stopped: {outcome.reason}; log: {log_path}", flush=True)
        return 1
    wall = time.perf_counter() - start
    roll = base_roll_pitch(final.q)[0]
    print(
        f"walked {final.time:.1f} s simulated in {wall:.1f} s wall; final roll "
        f"{roll:+.3f} rad; log: {log_path} (picture: python -m player plot {log_path})"
    )
    return 0


def _transition(
    column: ColumnGeometry,
    name: str,
    tray: int,
    log_path: str,
    directory: str,
    allow_unverified: bool,
) -> int:
    import library
    from player.trials import play_transition
    from player.verification.gate import verified_entry
    from player.verification.heading import HeadingError

    if not 0 <= tray < column.n_trays - 1:
        raise InputError(
            f"{column.source}: tray: {tray}: a transition needs a tray below it (the column "
            f"has trays 0..{column.n_trays - 1})"
        )
    robot = RobotModel()
    try:
        entry = verified_entry(robot, column, name, tray, directory, allow_unverified)
    except (library.LibraryError, HeadingError) as error:
        raise InputError(str(error)) from None
    heading = "turned by pi" if entry.turned else "in the manway frame"
    print(f"-> playing {name!r} through the manway of tray {tray} ({heading}) in MuJoCo")
    if not entry.verified:
        print(f"   UNVERIFIED (allowed by --allow-unverified): {entry.reason}", flush=True)
    outcome = play_transition(
        robot,
        column,
        entry.trajectory,
        tray,
        log_path,
        turned=entry.turned,
        unverified=entry.reason,
    )
    roll, pitch = outcome.roll_pitch
    heights = ", ".join(f"{h:.3f}" for h in outcome.feet_heights)
    trays = ", ".join(f"{t.height:.3f}" for t in column.trays)
    unplanned = ", ".join(f"{g} {1000 * s:.0f} ms" for g, s in outcome.unscheduled_contacts.items())
    print(
        f"   feet at z = {heights} m (trays at {trays} m); base {100 * outcome.base_error:.1f} "
        f"cm from the plan, roll {roll:+.3f}, pitch {pitch:+.3f} rad; torque <= "
        f"{outcome.max_torque_ratio:.2f} of the limits; trunk touched a plate: "
        f"{'yes' if outcome.trunk_touched_plate else 'no'}; unplanned contacts: "
        f"{unplanned or 'none'}; log: {log_path}"
    )
    if outcome.fault:
        print(f"FAULT: {outcome.fault}")
        return 1
    return 0


def _chain(
    column: ColumnGeometry,
    direction: str,
    tray: int,
    log_path: str,
    directory: str,
    allow_unverified: bool,
) -> int:
    import library
    from player.chain import check_chain, play_chain
    from player.verification.heading import HeadingError

    try:
        check_chain(column, direction, tray)
    except ValueError as error:
        raise InputError(f"transition --chain: {error}") from None
    robot = RobotModel()
    print(
        f"-> one episode through the manway of tray {tray}: walk in, pre_{direction}, "
        f"{direction}, post_{direction}, walk out (MuJoCo)",
        flush=True,
    )
    start = time.perf_counter()
    try:
        stages = play_chain(
            robot, column, direction, tray, log_path, directory, allow_unverified=allow_unverified
        )
    except (library.LibraryError, HeadingError) as error:
        raise InputError(str(error)) from None
    for stage in stages:
        figures = ", ".join(f"{k} {v:.4g}" for k, v in stage.measured.items())
        verdict = "PASS" if stage.ok else "FAIL: " + "; ".join(stage.failures)
        print(
            f"   {stage.name:<10} {stage.start_time:6.1f}-{stage.end_time:6.1f} s  {figures}  "
            f"{verdict}",
            flush=True,
        )
    ok = len(stages) == 5 and all(s.ok for s in stages)
    print(
        f"{'every stage passed' if ok else 'stopped'}; {time.perf_counter() - start:.0f} s wall;"
        f" log: {log_path}"
    )
    return 0 if ok else 1


def _verify(column: ColumnGeometry, directory: str, only: list[str] | None) -> int:
    import library
    from player.verification.verify import verify_library

    if not Path(directory).is_dir():
        raise InputError(f"{directory}: no such library directory")
    print(f"verifying {directory} on {column.source} in MuJoCo (about 20 s per row)")
    print("margin (CoM inside the loaded contacts) and slip bind pre/post motions only")
    header = (
        f"{'entry':<9} {'tray':>4} {'heading':<8} {'on plate':>9} {'base':>7} {'tilt':>6} "
        f"{'unplanned':>9} {'over tau':>8} {'margin':>7} {'slip':>6}  verdict"
    )
    print(header, flush=True)

    def row(result) -> None:  # noqa: ANN001 - a VerifyResult
        v, m = result.verdict, result.verdict.measured
        nan = float("nan")
        cells = (
            f"{m.get('contact_on_plate', nan) * 1000:7.1f}mm "
            f"{m.get('base_from_plan', nan) * 100:5.1f}cm "
            f"{m.get('tilt', nan):6.3f} "
            f"{m.get('unscheduled_contact', nan):8.3f}s "
            f"{m.get('time_over_torque_limit', nan) * 1000:6.0f}ms "
            f"{m.get('support_margin', nan) * 100:5.1f}cm "
            f"{m.get('foot_slip', nan) * 1000:4.1f}mm"
        )
        heading = "turned" if v.turned else "manway"
        verdict = "PASS" if v.passed else "FAIL: " + "; ".join(v.failed)
        print(f"{v.entry:<9} {v.tray:>4} {heading:<8} {cells}  {verdict}", flush=True)

    try:
        results = verify_library(RobotModel(), column, directory, only, on_result=row)
    except library.LibraryError as error:
        raise InputError(str(error)) from None
    passed = sum(r.verdict.passed for r in results)
    print(f"{passed} of {len(results)} passed; verdicts in {Path(directory) / 'verdicts.json'}")
    return 0 if results and passed == len(results) else 1


def _plot(column: ColumnGeometry, log: str, out: str | None) -> int:
    from player.mission_plot import plot_mission

    if not Path(log).is_file():
        raise InputError(f"{log}: no such log file")
    try:
        written = plot_mission(log, column, out or str(Path(log).with_suffix(".png")))
    except ValueError as error:
        raise InputError(str(error)) from None
    print(f"wrote {written}")
    return 0


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m player", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def column_option(command: argparse.ArgumentParser) -> None:
        command.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")

    mission = commands.add_parser("mission", help="play the default inspection mission")
    column_option(mission)
    mission.add_argument(
        "--log", default=str(Path("logs") / "mission.mcap"), help="MCAP log file to write"
    )
    mission.add_argument(
        "--time-per-waypoint", type=float, default=90.0, help="robot time per waypoint [s]"
    )

    def library_options(command: argparse.ArgumentParser) -> None:
        command.add_argument(
            "--library", default=None, help="trajectory library (default: the column's)"
        )
        command.add_argument(
            "--allow-unverified",
            action="store_true",
            help="play entries without a passing verdict (experiments; logged)",
        )

    transition = commands.add_parser("transition", help="play a library transition in MuJoCo")
    transition.add_argument("name", help="library trajectory, e.g. down or up")
    transition.add_argument("--tray", type=int, default=0, help="upper tray of the transition")
    column_option(transition)
    library_options(transition)
    transition.add_argument(
        "--log", default=str(Path("logs") / "transition.mcap"), help="MCAP log file to write"
    )
    transition.add_argument(
        "--chain",
        action="store_true",
        help="one episode: walk to the transition-ready spot, pre-motion, the transition, "
        "post-motion, walk 0.3 m on the far tray (name: down or up)",
    )
    verify = commands.add_parser(
        "verify", help="play every library entry at every tray in MuJoCo and record verdicts"
    )
    column_option(verify)
    verify.add_argument(
        "--library", default=None, help="trajectory library (default: the column's)"
    )
    verify.add_argument("--only", nargs="*", default=None, help="entry names to verify")
    plot = commands.add_parser("plot", help="draw a mission log as a PNG")
    plot.add_argument("log", help="MCAP log written by `mission`")
    column_option(plot)
    plot.add_argument("--out", default=None, help="PNG to write (default: beside the log)")
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        column = load_column(args.column)
        if getattr(args, "library", "") is None:
            args.library = str(directory_for(column))
        commands: dict[str, Callable[[], int]] = {
            "mission": lambda: _mission(column, args.log, args.time_per_waypoint),
            "transition": lambda: (
                _chain(column, args.name, args.tray, args.log, args.library, args.allow_unverified)
                if args.chain
                else _transition(
                    column, args.name, args.tray, args.log, args.library, args.allow_unverified
                )
            ),
            "verify": lambda: _verify(column, args.library, args.only),
            "plot": lambda: _plot(column, args.log, args.out),
        }
        return commands[args.command]()
    except (InputError, ModelError) as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
