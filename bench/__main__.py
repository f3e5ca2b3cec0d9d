"""Run all benchmarks, print a table, write ``bench/results.json``."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # offscreen depth rendering; must precede mujoco

HERE = Path(__file__).parent


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__)
    parser.add_argument("--only", nargs="*", help="module names (e.g. bench_control) to run")
    parser.add_argument("--out", default=str(HERE / "results.json"))
    args = parser.parse_args(argv)
    modules = sorted(p.stem for p in HERE.glob("bench_*.py"))
    if args.only:
        modules = [m for m in modules if m in args.only]
    results: dict[str, dict] = {}
    failures = 0
    for name in modules:
        print(f"[bench] {name} ...", flush=True)
        start = time.perf_counter()
        try:
            figures = importlib.import_module(f"bench.{name}").run()
        except Exception as error:  # one broken benchmark must not hide the others
            print(f"[bench] {name} FAILED: {error!r}", file=sys.stderr, flush=True)
            failures += 1
            continue
        clash = set(figures) & set(results)
        if clash:
            raise RuntimeError(f"{name} reuses figure names {sorted(clash)}")
        results.update(figures)
        print(f"[bench] {name} done in {time.perf_counter() - start:.1f} s", flush=True)
    if "trajopt_library_total" in results and "library_verify_time" in results:
        results["make_library_total"] = {
            "value": results["trajopt_library_total"]["value"]
            + results["library_verify_time"]["value"],
            "unit": "s",
            "note": "make library: the build plus verify, both measured in this run",
        }
    width = max((len(k) for k in results), default=10)
    print(f"\n{'figure':<{width}}  {'value':>12}  unit      note")
    for key, figure in results.items():
        print(f"{key:<{width}}  {figure['value']:>12.4g}  {figure['unit']:<8}  {figure['note']}")
    Path(args.out).write_text(json.dumps(results, indent=2, sort_keys=True) + "\n")
    print(f"\nwrote {args.out}")
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
