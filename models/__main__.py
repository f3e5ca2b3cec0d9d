"""``python -m models show [--column FILE]``: the robot on the top tray, in Meshcat."""

from __future__ import annotations

import argparse
import sys
import time

from models.column import DEFAULT_COLUMN_FILE, load_column
from models.exceptions import ModelError
from models.robot_model import RobotModel


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m models", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    show = commands.add_parser("show", help="serve the robot and the column in Meshcat")
    show.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    show.add_argument(
        "--seconds",
        type=float,
        default=None,
        help="stop serving after this many seconds (default: until Ctrl-C)",
    )
    args = parser.parse_args(argv)

    from models.meshcat_view import ColumnViewer  # visualisation is loaded only when asked

    try:
        column = load_column(args.column)
    except ModelError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    robot = RobotModel()
    viewer = ColumnViewer(column, robot)
    x, y, yaw = column.robot_start
    q = robot.standing_configuration(
        column.center[0] + x, column.center[1] + y, yaw, column.trays[0].height
    )
    viewer.display(q)
    viewer.frame_robot(q)
    print(f"Meshcat: open {viewer.url} (column {column.source})", flush=True)
    try:
        if args.seconds is None:
            while True:
                time.sleep(1.0)
        else:
            time.sleep(args.seconds)
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
