"""Speed of the simulator itself: one MuJoCo step of the column scene."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from models.column import default_column
from models.mujoco_scene import build_scene


def run() -> dict[str, dict]:
    model = build_scene(default_column())
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    samples = np.empty(2000)
    for k in range(samples.size):
        start = time.perf_counter()
        mujoco.mj_step(model, data)
        samples[k] = time.perf_counter() - start
    return {
        "mujoco_step_median": {
            "value": float(np.median(samples) * 1e6),
            "unit": "us",
            "note": "one 1 ms physics step of the column scene, robot standing",
        },
        "mujoco_step_p99": {
            "value": float(np.percentile(samples, 99) * 1e6),
            "unit": "us",
            "note": "99th percentile of the same",
        },
    }
