"""Test-wide set-up: MuJoCo renders offscreen on the CPU through EGL (Mesa)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_collection_modifyitems(items):  # noqa: ANN001, D103 - pytest's hook
    """Modules marked ``longest`` first: under ``--dist loadfile`` each worker takes whole
    modules in this order, so the from-scratch library builds (15-20 min of one core) start
    at once, beside the rest, instead of last and alone."""
    items.sort(key=lambda item: item.get_closest_marker("longest") is None)
