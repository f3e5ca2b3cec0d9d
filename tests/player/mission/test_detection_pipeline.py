"""The manway detector one camera period behind the loop: in a worker process it gives the
same detections, frame for frame, as inline; its failures reach the caller by name."""

import copy

import numpy as np
import pytest

from models.column import default_column
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.exceptions import BackendError, SensorError
from player.mission.detection_pipeline import InlineDetection, WorkerDetection
from player.perception import ManwayDetector, ManwayDetectorConfig, ManwayEstimate

N_FRAMES = 6


@pytest.fixture(scope="module")
def frames():
    """Six clean renders from the start pose, the camera's pose, and a fresh noise model."""
    column = default_column()
    robot = RobotModel()
    with MujocoBackend(column, robot) as backend:
        state = backend.reset().true_state
        camera = backend.depth_camera
        pose = camera.transform_camera_to_world(state.q)
        raw = [camera.capture() for _ in range(N_FRAMES)]
        yield column, camera, raw, pose


def _detections(pipeline, column, camera, raw, pose):
    detector = ManwayDetector.from_column(
        camera.intrinsics, column, 0, ManwayDetectorConfig(seed=3)
    )
    model = copy.deepcopy(camera.image_model())  # each pipeline starts from the same draws
    results = []
    with pipeline:
        pipeline.configure(detector, model)
        for k, frame in enumerate(raw):
            pipeline.submit(frame, pose, 0.1 * k)
            results.append(pipeline.collect())
    return results


def test_the_worker_detects_exactly_what_inline_detection_does(frames):
    column, camera, raw, pose = frames
    inline = _detections(InlineDetection(), column, camera, raw, pose)
    worker = _detections(WorkerDetection(), column, camera, raw, pose)
    assert all(isinstance(r, ManwayEstimate) for r in inline), inline
    for a, b in zip(inline, worker, strict=True):
        assert a.timestamp == b.timestamp
        np.testing.assert_array_equal(a.vertices_in_world, b.vertices_in_world)
    # and the noise really differed from frame to frame (the draws went on)
    assert not np.array_equal(inline[0].vertices_in_world, inline[1].vertices_in_world)


def test_a_bad_frame_raises_its_sensor_error_at_collect_and_the_worker_goes_on(frames):
    column, camera, raw, pose = frames
    detector = ManwayDetector.from_column(camera.intrinsics, column, 0)
    for pipeline in (InlineDetection(), WorkerDetection()):
        with pipeline:
            pipeline.configure(detector, camera.image_model())
            pipeline.submit(np.zeros((3, 3), dtype=np.float32), pose, 0.0)
            with pytest.raises(SensorError, match="shape"):
                pipeline.collect()
            pipeline.submit(raw[0], pose, 0.1)
            assert isinstance(pipeline.collect(), ManwayEstimate)


def test_a_dead_worker_and_a_collect_without_a_frame_are_named(frames):
    column, camera, raw, pose = frames
    detector = ManwayDetector.from_column(camera.intrinsics, column, 0)
    with WorkerDetection(timeout=5.0) as pipeline:
        with pytest.raises(BackendError, match="no frame was submitted"):
            pipeline.collect()
        pipeline._process.kill()  # the worker dies (e.g. out of memory)
        pipeline._process.wait()
        with pytest.raises(BackendError, match="detector's worker"):
            pipeline.configure(detector, None)
            pipeline.submit(raw[0], pose, 0.0)
            pipeline.collect()
