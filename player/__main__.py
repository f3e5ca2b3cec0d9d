"""``python -m player mission``: play a mission in simulation (the default) or on the robot."""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from models.column import DEFAULT_COLUMN_FILE, load_column
from models.robot_model import RobotModel


def _stand_demo(column_file: str, seconds: float) -> int:
    from player.mujoco_backend import MujocoBackend
    from player.stand_controller import StandController

    column = load_column(column_file)
    robot = RobotModel()
    backend = MujocoBackend(column, robot)
    state = backend.reset()
    controller = StandController(robot, state.q.copy())
    z0 = state.q[2]
    start = time.perf_counter()
    steps = int(round(seconds / backend.dt))
    for k in range(steps):
        state = backend.step(controller.torques(state.q, state.v))
        if (k + 1) % int(round(1.0 / backend.dt)) == 0:
            print(f"  t = {state.time:4.1f} s  base height {state.q[2]:.4f} m", flush=True)
    wall = time.perf_counter() - start
    x, y, z, w = state.q[3:7]
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(float(np.clip(2 * (w * y - z * x), -1.0, 1.0)))
    print(
        f"stood {seconds:.1f} s simulated in {wall:.2f} s wall: height drift "
        f"{1000 * (state.q[2] - z0):+.1f} mm, roll {roll:+.4f} rad, pitch {pitch:+.4f} rad"
    )
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m player", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    mission = commands.add_parser("mission", help="play the default inspection mission")
    mission.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    mission.add_argument("--seconds", type=float, default=5.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    print(
        "PLACEHOLDER: the mission state machine has not landed yet; this runs the standing "
        "demo: the robot stands on the top tray in MuJoCo under the joint PD stand "
        "controller.",
        flush=True,
    )
    return _stand_demo(args.column, args.seconds)


if __name__ == "__main__":
    raise SystemExit(main())
