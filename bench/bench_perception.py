"""Speed of perception: one depth render, one noise draw, one manway detection, the
paper's 100-sample average (100 noise draws of one render, each detected), and the
averaged corners' error against the column description."""

from __future__ import annotations

import os
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from models.column import default_column  # noqa: E402
from models.mujoco_scene import ROOT_JOINT, build_scene  # noqa: E402
from models.robot_model import RobotModel  # noqa: E402
from models.state_conversion import StateConversion  # noqa: E402
from player.backends.depth_noise import DepthNoiseModel  # noqa: E402
from player.backends.depth_renderer import DepthRenderer  # noqa: E402
from player.perception import (  # noqa: E402
    ManwayAccumulator,
    ManwayDetector,
    transform_camera_to_world,
)

STAND_OFF = -0.546  # [m] base x: 0.80 m in front of the default manway's centre, facing it


def _median_ms(samples: list[float]) -> float:
    return float(np.median(samples) * 1e3)


def run() -> dict[str, dict]:
    column = default_column()
    robot = RobotModel()
    model = build_scene(column)
    data = mujoco.MjData(model)
    conversion = StateConversion.from_mujoco(robot, model, ROOT_JOINT)
    q = robot.standing_configuration(STAND_OFF, 0.0, 0.0, ground_height=column.trays[0].height)
    data.qpos[:] = conversion.q_to_qpos(q)
    mujoco.mj_forward(model, data)
    renderer = DepthRenderer(model)
    pose = transform_camera_to_world(robot, q)
    renders = []
    for _ in range(10):
        start = time.perf_counter()
        clean = renderer.render(data)
        renders.append(time.perf_counter() - start)
    noise = DepthNoiseModel(renderer.intrinsics, seed=0)
    invalid = noise.invalid_mask(clean)
    draws = []
    for _ in range(10):
        start = time.perf_counter()
        noise.apply(clean, invalid)
        draws.append(time.perf_counter() - start)
    detector = ManwayDetector.from_column(renderer.intrinsics, column, 0)
    images = [noise.apply(clean, invalid) for _ in range(20)]
    detections = []
    for image in images:
        start = time.perf_counter()
        detector.detect(image, pose)
        detections.append(time.perf_counter() - start)
    accumulator = ManwayAccumulator.from_column(column, 0)
    start = time.perf_counter()
    result = None
    while result is None:
        result = accumulator.add(detector.detect(noise.apply(clean, invalid), pose))
    average = time.perf_counter() - start
    truth = column.manway_vertices_in_world(0)
    error = np.nan
    if result.found:
        error = min(
            float(
                np.linalg.norm(np.roll(result.vertices_in_world[:, :2], k, 0) - truth, axis=1).max()
            )
            for k in range(4)
        )
    renderer.close()
    return {
        "perception_render_median": {
            "value": _median_ms(renders),
            "unit": "ms",
            "note": "one 320x288 depth render, MuJoCo offscreen (EGL)",
        },
        "perception_noise_median": {
            "value": _median_ms(draws),
            "unit": "ms",
            "note": "one Kinect-like noise draw on a clean render",
        },
        "perception_detect_median": {
            "value": _median_ms(detections),
            "unit": "ms",
            "note": "one manway detection from a noisy depth image",
        },
        "perception_average_100": {
            "value": average,
            "unit": "s",
            "note": f"{accumulator.n_attempts} noise draws + detections "
            "of one render until the 100-sample average",
        },
        "perception_vertex_error": {
            "value": error * 1e3,
            "unit": "mm",
            "note": "largest corner error of that average (x-y)",
        },
    }
