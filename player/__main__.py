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

import numpy as np  # noqa: E402

from library import directory_for  # noqa: E402
from models.column import DEFAULT_COLUMN_FILE, ColumnGeometry, load_column  # noqa: E402
from models.exceptions import ModelError  # noqa: E402
from models.robot_model import RobotModel  # noqa: E402
from player.mission.mission_file import DEFAULT_MISSION_FILE  # noqa: E402


class InputError(Exception):
    """Bad input from the user: the message is the one line printed after ``error:``."""


def _mission(args: argparse.Namespace) -> int:
    import signal

    import library

    # The operator's Ctrl-C must stop the robot (damped, the record kept) even when the
    # mission was started from a shell or a process that ignores SIGINT (a background job
    # inherits SIG_IGN, and Python then keeps it).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from player.mission.mission_file import (
        MissionConfigError,
        check_mission_in_column,
        check_route,
        load_mission,
    )
    from player.mission.run import Push, play_mission
    from player.verification.heading import HeadingError

    robot_backend = None
    if args.backend == "a1":
        robot_backend = _a1_backend(args.robot_address, args.seed, args.estimator, args.arm_ports)
    elif args.backend != "sim":
        raise InputError(f"--backend {args.backend}: 'sim' (MuJoCo) or 'a1' (the robot, UDP)")
    try:
        push = Push.parse(args.push) if args.push else None
        mission = load_mission(args.mission)
        column = load_column(args.column or mission.column_file)
        check_mission_in_column(mission, column)
        check_route(mission, column)
    except (MissionConfigError, ValueError) as error:
        raise InputError(str(error)) from None
    directory = args.library or str(directory_for(column))
    out = Path(args.out or Path("runs") / time.strftime("%Y%m%d-%H%M%S"))
    print(
        f"-> mission {mission.source}: trays {mission.trays} ({mission.direction}), column "
        f"{column.source}, seed {args.seed}; writing {out}/",
        flush=True,
    )
    try:
        outcome = play_mission(
            mission,
            column,
            out,
            directory,
            seed=args.seed,
            allow_unverified=args.allow_unverified,
            view=args.view,
            push=push,
            on_progress=lambda line: print(line, flush=True),
            estimator=args.estimator,
            robot_backend=robot_backend,
        )
    except (library.LibraryError, HeadingError, ValueError) as error:
        if robot_backend is not None:
            robot_backend.close()
        raise InputError(str(error)) from None
    result, data = outcome.result, outcome.summary
    if result.success:
        print(
            f"mission complete: trays {result.trays_inspected} inspected, {result.sim_time:.1f} s "
            f"simulated in {result.wall_time:.1f} s wall (x{data['realtime_factor']:.2f}); "
            f"min h1 {data['min_h1']:.3f}, min h2 {data['min_h2']:.3f} at the "
            f"{'true' if data['safety_judged_on'] == 'simulator' else 'estimated'} base; "
            f"{result.unsafe_footholds} unsafe footholds; report: {out / 'report.html'}",
            flush=True,
        )
        return 0
    halted = result.halted or {}
    print(
        f"HALTED in {halted.get('state')} at {halted.get('time', 0.0):.1f} s: "
        f"{halted.get('reason')}; log and report in {out}/",
        flush=True,
    )
    return 1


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


def _report(run_dir: str, column_file: str | None) -> int:
    import json

    from player.mission.report import write_report

    folder = Path(run_dir)
    if not (folder / "mission.mcap").is_file():
        raise InputError(f"{folder}: no mission.mcap (a run folder written by `mission`)")
    summary = folder / "summary.json"
    if column_file is None and summary.is_file():
        column_file = json.loads(summary.read_text()).get("column")
    column = load_column(column_file or DEFAULT_COLUMN_FILE)
    try:
        written = write_report(folder, column)
    except ValueError as error:
        raise InputError(str(error)) from None
    print(f"wrote {folder / 'report.png'} and {written}")
    return 0


def _a1_backend(  # noqa: ANN202 - lazy imports
    address: str | None, seed: int, estimator: bool, arm_ports: str | None
):
    """The A1 backend of ``mission --backend a1``: on loopback, an emulator's (`python -m
    player emulate`: its UDP port, its depth camera on the next TCP port, its arm bus);
    at the A1's address, the robot's: the arm on its two RS-485 buses (``arm_ports``:
    ``YAW_PITCH,EXTENSION_WRIST`` serial ports) and the Azure Kinect."""
    from player.backends.a1 import (
        A1_ADDRESS,
        UDP_LOCAL_PORT,
        UDP_ROBOT_PORT,
        A1Backend,
        A1BackendConfig,
        check_robot_address,
    )
    from player.backends.arm_bus import ArmBus, EmulatorArmBus
    from player.backends.camera import DepthCamera
    from player.backends.emulator_camera import EmulatorDepthCamera
    from player.exceptions import BackendError

    host, _, port_text = (address or f"{A1_ADDRESS}:{UDP_ROBOT_PORT}").partition(":")
    try:
        check_robot_address(host)
        port = int(port_text or UDP_ROBOT_PORT)
    except ValueError as error:
        raise InputError(f"--robot-address {address}: {error}") from None
    if not estimator:
        raise InputError("--backend a1: the robot measures no base pose; add --estimator")
    robot = RobotModel()
    on_robot = host == A1_ADDRESS
    if on_robot and not arm_ports:
        raise InputError(
            "--backend a1 at the A1: name the arm's two RS-485 serial ports, --arm-ports "
            "YAW_PITCH,EXTENSION_WRIST (e.g. /dev/ttyUSB0,/dev/ttyUSB1)"
        )
    if on_robot:
        config = A1BackendConfig(robot_address=host, robot_port=port)  # paced, watchdog on
    else:
        config = A1BackendConfig(
            robot_address=host,
            robot_port=port,
            local_port=UDP_LOCAL_PORT,  # where the emulator streams before the first command
            receive_timeout=0.5,  # lockstep: the emulator also renders the camera's frames
            reset_timeout=5.0,
        )
    arm: ArmBus | None = None
    camera: DepthCamera | None = None
    try:
        if on_robot:
            from player.backends.kinect_camera import KinectDepthCamera
            from player.backends.unitree_motor_bus import UnitreeArmBus, default_drives

            ports = (arm_ports or "").split(",")
            if len(ports) != 2:
                raise InputError(f"--arm-ports {arm_ports}: two serial ports, comma-separated")
            arm = UnitreeArmBus(default_drives(*ports))
            camera = KinectDepthCamera(robot)
        else:
            arm = EmulatorArmBus((host, port))
            camera = EmulatorDepthCamera(robot, (host, port + 1), seed=seed)
        assert arm is not None
        backend = A1Backend(robot, arm, config)
        backend.depth_camera = camera
    except (BackendError, OSError) as error:
        for part in (camera, arm):
            if part is not None:
                part.close()
        raise InputError(f"--backend a1: {error}") from None
    return backend


def _check_camera(column: ColumnGeometry, images: int, backend: str) -> int:
    """Stand at the column's start pose on tray 0, facing its manway, take ``images`` depth
    images and judge the camera (:mod:`player.perception.camera_check`): exit 0 if it
    passes, 1 if not."""
    if backend != "sim":
        raise InputError(
            f"check-camera: --backend {backend}: no depth-camera device backend is written yet "
            "(only the simulated camera, --backend sim)"
        )
    if images < 1:
        raise InputError(f"check-camera: --images must be >= 1, got {images}")
    from player.backends import MujocoBackend
    from player.perception.camera_check import CameraCheckConfig, check_camera

    robot = RobotModel()
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(x, y, yaw, column.trays[0].height)
    with MujocoBackend(column, robot) as backend_:
        backend_.set_state(q, np.zeros(robot.nv))
        camera = backend_.depth_camera
        if camera is None:
            raise InputError("check-camera: the simulated robot has no depth camera")
        taken = [camera.latest_image() for _ in range(images)]
        believed = camera.transform_camera_to_world(q)
        config = CameraCheckConfig(min_detections=min(images, CameraCheckConfig().min_detections))
        check = check_camera(
            taken, believed, camera.intrinsics, column, 0, known_pose=True, config=config
        )
    print("camera check (simulated camera, robot at the column's start pose on tray 0):")
    for name, value, unit in check.rows():
        print(f"  {name:<26} {value:>18} {unit}")
    for failure in check.failures:
        print(f"  FAIL: {failure}")
    print("PASS" if check.ok else "FAIL")
    return 0 if check.ok else 1


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise InputError(f"{self.prog}: {message}")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="python -m player", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def column_option(command: argparse.ArgumentParser) -> None:
        command.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")

    def library_options(command: argparse.ArgumentParser) -> None:
        command.add_argument(
            "--library", default=None, help="trajectory library (default: the column's)"
        )
        command.add_argument(
            "--allow-unverified",
            action="store_true",
            help="play entries without a passing verdict (experiments; logged)",
        )

    mission = commands.add_parser(
        "mission", help="play an inspection mission (default: three trays)"
    )
    mission.add_argument("--mission", default=str(DEFAULT_MISSION_FILE), help="mission TOML file")
    mission.add_argument("--column", default=None, help="column TOML file (default: the mission's)")
    mission.add_argument("--backend", default="sim", help="sim (MuJoCo) or a1 (UDP)")
    mission.add_argument(
        "--robot-address", default=None, help="the A1's address (--backend a1; loopback: emulate)"
    )
    mission.add_argument(
        "--arm-ports",
        default=None,
        metavar="YAW_PITCH,EXTENSION_WRIST",
        help="the arm's two RS-485 serial ports (--backend a1 at the A1)",
    )
    mission.add_argument("--out", default=None, help="run folder (default: runs/<timestamp>)")
    mission.add_argument("--seed", type=int, default=0, help="seed of every random draw")
    mission.add_argument("--view", action="store_true", help="stream the mission to Meshcat")
    mission.add_argument(
        "--estimator",
        action="store_true",
        help="withhold the simulator's truth: run on the state estimator (noisy IMU, encoders, "
        "foot forces), the truth only judging safety",
    )
    mission.add_argument(
        "--push",
        default=None,
        metavar="NAME:TIME:NEWTONS",
        help="shove the trunk TIME s into entry NAME (testing the halt path)",
    )

    library_options(mission)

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
    commands.add_parser("states", help="print the mission state machine (Mermaid, for the README)")
    report = commands.add_parser("report", help="draw a run's report (report.png, report.html)")
    report.add_argument("dir", help="run folder written by `mission`")
    report.add_argument("--column", default=None, help="column TOML file (default: the run's)")
    check = commands.add_parser(
        "check-camera",
        help="judge the depth camera against the manway of known size (size, plate plane, "
        "placement)",
    )
    column_option(check)
    check.add_argument("--images", type=int, default=10, help="depth images to take")
    check.add_argument("--backend", default="sim", help="sim (MuJoCo's camera)")
    from player.backends.a1_emulator import add_arguments

    add_arguments(commands.add_parser("emulate", help="the A1 on loopback UDP, MuJoCo behind"))
    return parser


def main(argv: list[str] | None = None) -> int:
    try:
        args = _parser().parse_args(argv)
        if args.command == "mission":
            return _mission(args)
        if args.command == "states":
            from player.mission.states import mermaid

            print(f"```mermaid\n{mermaid()}\n```")
            return 0
        if args.command == "report":
            return _report(args.dir, args.column)
        if args.command == "emulate":
            from player.backends.a1_emulator import run_from_cli

            try:
                return run_from_cli(args, lambda line: print(line, flush=True))
            except (ValueError, OSError) as error:
                raise InputError(f"emulate: {error}") from None
        column = load_column(args.column)
        if getattr(args, "library", "") is None:
            args.library = str(directory_for(column))
        commands: dict[str, Callable[[], int]] = {
            "transition": lambda: (
                _chain(column, args.name, args.tray, args.log, args.library, args.allow_unverified)
                if args.chain
                else _transition(
                    column, args.name, args.tray, args.log, args.library, args.allow_unverified
                )
            ),
            "verify": lambda: _verify(column, args.library, args.only),
            "check-camera": lambda: _check_camera(column, args.images, args.backend),
        }
        return commands[args.command]()
    except (InputError, ModelError) as error:
        print(f"error: {error}", file=sys.stderr, flush=True)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
