"""Test-wide set-up: MuJoCo renders offscreen on the CPU through EGL (Mesa)."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
