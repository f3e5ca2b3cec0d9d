"""Benchmarks: ``python -m bench`` runs every ``bench/bench_*.py`` module's ``run()``.

Each ``run()`` returns a flat dict ``{name: {"value": float, "unit": str, "note": str}}``;
``python -m bench`` merges them, prints a table and writes ``bench/results.json``.
"""
