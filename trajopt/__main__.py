"""``python -m trajopt build|view``: regenerate the transition library, or animate one.

python -m trajopt build [--only NAME] [--column FILE] [--out DIR] [--coarse]
python -m trajopt view NAME [--chain] [--column FILE] [--dir DIR] [--loops N]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from models.column import DEFAULT_COLUMN_FILE, load_column

# [-] factor on each phase's intervals with --coarse: cheaper for the tests, fine enough for
# the fine-cover NLP to converge (docs/trajopt-tuning.md)
COARSE_RESOLUTION = 0.75


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m trajopt", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    build = commands.add_parser("build", help="solve the transitions and write the library")
    build.add_argument(
        "--only",
        default=None,
        help="build only this entry (down, up; pre_down, post_down, pre_up, post_up from the"
        " transitions already in --out)",
    )
    build.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    build.add_argument(
        "--out",
        default=None,
        help="output directory (default: the column's library: library/data for the default "
        "geometry, library/built/<geometry>/ for another)",
    )
    build.add_argument(
        "--coarse", action="store_true", help="3/4 of the collocation intervals (for tests)"
    )
    view = commands.add_parser("view", help="animate a library trajectory in Meshcat")
    view.add_argument("name")
    view.add_argument("--column", default=str(DEFAULT_COLUMN_FILE), help="column TOML file")
    view.add_argument("--dir", default=None, help="library directory (default: the library)")
    view.add_argument("--loops", type=int, default=1000, help="times to play it")
    view.add_argument(
        "--chain",
        action="store_true",
        help="NAME down or up: play pre_NAME, NAME and post_NAME one after the other",
    )
    args = parser.parse_args(argv)
    from library.exceptions import LibraryError
    from models.exceptions import ModelError

    try:
        column = load_column(args.column)
        if args.command == "view":
            from trajopt.viewer import play  # Meshcat is loaded only when asked

            names = (
                [f"pre_{args.name}", args.name, f"post_{args.name}"] if args.chain else args.name
            )
            play(names, column, loops=args.loops, directory=args.dir)
            return 0
    except (LibraryError, ModelError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2

    import library
    from trajopt.build import build_library, format_table
    from trajopt.exceptions import TrajoptError
    from trajopt.pipeline import PipelineConfig
    from trajopt.scene import ManwayScene

    try:  # a column the library cannot serve is bad input: refused before any solve
        ManwayScene.from_column(column).check_column(column, 0)
    except TrajoptError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2

    out = Path(args.out) if args.out else library.directory_for(column)
    out.mkdir(parents=True, exist_ok=True)
    print(f"writing to {out}", flush=True)
    config = PipelineConfig(resolution=COARSE_RESOLUTION if args.coarse else 1.0)
    tic = time.perf_counter()
    try:
        rows, _ = build_library(column, out, only=args.only, config=config)
    except KeyboardInterrupt:  # stage children left by the signal end with their stages
        print("interrupted: no library file written", file=sys.stderr)
        return 130
    print(format_table(rows))
    print(f"total {time.perf_counter() - tic:.1f} s")
    return 0 if all(r.written for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
