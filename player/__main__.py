"""``python -m player mission``: play a mission in simulation (the default) or on the robot."""

from __future__ import annotations

import argparse
import math
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen depth camera; must precede mujoco


from models.column import DEFAULT_COLUMN_FILE, load_column
from models.mujoco_scene import CAMERA_FOVY, CAMERA_HEIGHT, CAMERA_WIDTH
from models.robot_model import RobotModel, base_roll_pitch


def _walk_route(column_file: str, log_path: str, time_per_waypoint: float) -> int:
    from player.control import ControlError
    from player.locomotion import LocomotionStack, default_route
    from player.locomotion.walker import smoothstep
    from player.logging import McapLogger
    from player.mission import ManwaySearch
    from player.perception import CameraIntrinsics, ManwayEstimate

    column = load_column(column_file)
    robot = RobotModel()
    stack = LocomotionStack.create(column, robot)
    backend, walker, controller, state = stack.backend, stack.walker, stack.controller, stack.state
    safety = walker.filter
    route = default_route(column, 0)
    start = time.perf_counter()
    with McapLogger(log_path) as log:
        log.event(state.time, "start", column=column.source)
        print(
            "-> searching for the manway: body yaw sweep +-0.3 rad, depth camera, 100 measurements",
            flush=True,
        )
        intrinsics = CameraIntrinsics.from_fovy(
            CAMERA_WIDTH, CAMERA_HEIGHT, math.radians(CAMERA_FOVY)
        )
        search = ManwaySearch(robot, column, 0, intrinsics)
        here = walker.phi.copy()
        result = None
        while result is None:
            walker.look_yaw, walker.look_yaw_rate = search.sweep(state.time)
            reference = walker.update(state, here)  # stand, sweeping the body's yaw
            state = backend.step(controller.compute(state, reference))
            result = search.step(state, backend)
        if not isinstance(result, ManwayEstimate):
            log.event(state.time, "manway not found", reason=result.reason)
            print(f"FAULT: manway not found ({result.reason}); stopping", flush=True)
            return 1
        yaw_found, ramp = walker.look_yaw, 1.0  # [rad], [s]: face the heading again, smoothly
        for k in range(int(ramp / backend.dt)):
            blend, rate = smoothstep((k + 1) * backend.dt / ramp)
            walker.look_yaw = yaw_found * (1 - blend)
            walker.look_yaw_rate = -yaw_found * rate / ramp
            state = backend.step(controller.compute(state, walker.update(state, here)))
        walker.look_yaw = walker.look_yaw_rate = 0.0
        truth = column.manway_vertices_in_world(0)
        gaps = np.linalg.norm(truth[:, None, :] - result.vertices_in_world[None, :, :2], axis=2)
        worst = float(gaps.min(axis=1).max())  # [m] each true corner to its nearest estimate
        safety.set_manway_vertices(result.vertices_in_world[:, :2])
        log.event(
            state.time,
            "manway found",
            vertices=result.vertices_in_world.ravel(),
            images=search.images,
            corner_error=worst,
        )
        print(
            f"   found after {search.images} images ({state.time:.1f} s): size "
            f"{result.length:.3f} x {result.width:.3f} m; the safety filter now uses the "
            f"perceived corners (worst {1000 * worst:.1f} mm from the true ones)",
            flush=True,
        )
        plan = None
        for index, goal in enumerate(route):
            name = "transition-ready spot" if index == len(route) - 1 else f"waypoint {index + 1}"
            log.event(state.time, "goal", name=name, goal=goal)
            print(f"-> {name} at ({goal[0]:+.3f}, {goal[1]:+.3f}) m", flush=True)
            for _ in range(int(time_per_waypoint / backend.dt)):
                reference = walker.update(state, goal)
                try:
                    tau = controller.compute(state, reference)
                except ControlError as error:  # an infeasible QP, an unreachable foot
                    log.event(state.time, "fault", text_detail=str(error))
                    print(f"FAULT: {error}; damping the joints", flush=True)
                    for _ in range(int(1.0 / backend.dt)):
                        state = backend.damp()
                    return 1
                state = backend.step(tau)
                if walker.last_plan is not None and walker.last_plan is not plan:
                    plan = walker.last_plan
                    log.log("/foothold", state.time, leg=plan.leg, target=plan.target_foot_in_world)
                f = walker.last_filter
                assert f is not None  # set by update()
                log.log_sample(
                    "/state",
                    state.time,
                    q=state.q,
                    v=state.v,
                    tau=tau,
                    phi=walker.phi,
                    h1=f.h1,
                    h2=f.h2,
                )
                if walker.standing and np.linalg.norm(walker.phi - goal) < 0.01:
                    break
            distance = float(np.linalg.norm(state.q[:2] - goal))
            last = walker.last_filter
            barriers = "" if last is None else f", h1 = {last.h1:.3f}, h2 = {last.h2:.3f}"
            print(
                f"   reached in {state.time:6.1f} s sim: base {1000 * distance:.0f} mm from "
                f"the goal{barriers}",
                flush=True,
            )
        log.event(state.time, "done")
    wall = time.perf_counter() - start
    roll = base_roll_pitch(state.q)[0]
    print(
        f"walked {state.time:.1f} s simulated in {wall:.1f} s wall; final roll "
        f"{roll:+.3f} rad; log: {log_path} (picture: python -m player plot {log_path})"
    )
    return 0


def _play_transition(name: str, tray: int, column_file: str, log_path: str) -> int:
    import library
    from player.transition_run import play_transition

    column = load_column(column_file)
    Path(log_path).parent.mkdir(parents=True, exist_ok=True)
    print(f"-> playing {name!r} through the manway of tray {tray} in MuJoCo", flush=True)
    try:
        outcome = play_transition(RobotModel(), column, name, tray, log_path)
    except (library.LibraryError, ValueError) as error:
        print(f"error: {error}")
        return 2
    roll, pitch = outcome.roll_pitch
    heights = ", ".join(f"{h:.3f}" for h in outcome.feet_heights)
    trays = ", ".join(f"{t.height:.3f}" for t in column.trays)
    print(
        f"   feet at z = {heights} m (trays at {trays} m); base {100 * outcome.base_error:.1f} "
        f"cm from the plan, roll {roll:+.3f}, pitch {pitch:+.3f} rad; torque <= "
        f"{outcome.max_torque_ratio:.2f} of the limits; trunk touched a plate: "
        f"{'yes' if outcome.trunk_touched_plate else 'no'}; log: {log_path}"
    )
    if outcome.fault:
        print(f"FAULT: {outcome.fault}; the joints were damped")
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m player", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    mission = commands.add_parser("mission", help="play the default inspection mission")
    mission.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    mission.add_argument(
        "--log", default=str(Path("logs") / "mission.mcap"), help="MCAP log file to write"
    )
    mission.add_argument(
        "--time-per-waypoint",
        type=float,
        default=90.0,
        help="simulated time allowed per waypoint [s]",
    )
    transition = commands.add_parser(
        "transition", help="play a library transition (down, up) in MuJoCo"
    )
    transition.add_argument("name", help="library trajectory, e.g. down or up")
    transition.add_argument("--tray", type=int, default=0, help="upper tray of the transition")
    transition.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    transition.add_argument(
        "--log", default=str(Path("logs") / "transition.mcap"), help="MCAP log file to write"
    )
    plot = commands.add_parser("plot", help="draw a mission log as a PNG")
    plot.add_argument("log", help="MCAP log written by `mission`")
    plot.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    plot.add_argument("--out", default=None, help="PNG to write (default: beside the log)")
    args = parser.parse_args(argv)
    if args.command == "transition":
        return _play_transition(args.name, args.tray, args.column, args.log)
    if args.command == "plot":
        from player.mission_plot import plot_mission

        out = args.out or str(Path(args.log).with_suffix(".png"))
        print(f"wrote {plot_mission(args.log, load_column(args.column), out)}")
        return 0
    print(
        "PLACEHOLDER: the full mission state machine (pre-motion, transitions between "
        "trays, post-motion) has not landed yet. This plays its perception and locomotion "
        "parts in MuJoCo: the robot finds the manway with its depth camera (sweeping its body "
        "yaw +-0.3 rad), then walks the "
        "top tray's inspection route around it under the CBF safety filter (built from the "
        "perceived corners), footstep replanning and the whole-body controller, to the "
        "transition-ready spot.",
        flush=True,
    )
    return _walk_route(args.column, args.log, args.time_per_waypoint)


if __name__ == "__main__":
    raise SystemExit(main())
