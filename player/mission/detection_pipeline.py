"""``DetectionPipeline``: the manway detector run one camera period behind the control loop.

The search hands each raw depth frame to a pipeline (:meth:`submit`) and takes that
frame's detection at the next camera period (:meth:`collect`), so the image's sensor model
(a simulator's noise, :meth:`player.backends.DepthCamera.image_model`) and the detector
(about 35 ms of numpy and scipy per image) need not run inside one 1 kHz control tick.
Two implementations with the same results, frame for frame:

- :class:`InlineDetection` develops and detects in the caller's process, at ``submit``.
- :class:`WorkerDetection` does it in a worker process on the other core. It holds copies
  of the image model and the detector (their random generators included) and handles
  frames strictly in order, so a seeded run gives the same detections as inline; the
  control loop waits at ``collect`` only if the worker is more than one period behind.

Either way the result is used one camera period (0.1 s of robot time) after its image
was taken, as a robot whose camera and detector run beside the control loop would use it.
"""

from __future__ import annotations

import abc
import contextlib
import os
import signal
import subprocess
import sys
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any, Self

import numpy as np

from player.backends.camera import ImageModel
from player.exceptions import BackendError
from player.perception import ManwayDetector, ManwayResult

_PATH = os.pathsep.join(
    [str(Path(__file__).resolve().parents[2]), *filter(None, [os.environ.get("PYTHONPATH")])]
)  # the project's root first, so the worker imports this very player package
_WORKER = "player.mission.detection_worker"  # the module the worker runs
WORKER_TIMEOUT = 30.0  # [s] wall time a frame may take in the worker before it is called dead


class DetectionPipeline(abc.ABC):
    """Detections of frames submitted one at a time, collected in the same order."""

    @abc.abstractmethod
    def configure(self, detector: ManwayDetector, image_model: ImageModel | None) -> None:
        """Detect with ``detector`` from now on (a new tray); develop frames with
        ``image_model`` (None: the frames are the images). Drops a frame not collected."""

    @abc.abstractmethod
    def submit(self, raw: np.ndarray, transform_camera_to_world: np.ndarray, time: float) -> None:
        """Start the detection of one frame.

        Args:
            raw: (height, width) the camera's frame (:meth:`DepthCamera.capture`).
            transform_camera_to_world: (4, 4) the optical frame's pose when it was taken.
            time: [s] robot time of the frame.
        """

    @abc.abstractmethod
    def collect(self) -> ManwayResult:
        """The detection of the oldest frame submitted and not yet collected.

        Raises:
            SensorError: the frame was unusable (raised where the detector raised it).
            BackendError: nothing was submitted, or the worker died or hung.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the worker; safe to call more than once."""

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InlineDetection(DetectionPipeline):
    """Develops and detects each frame at :meth:`submit`, in this process."""

    def __init__(self) -> None:
        self._detector: ManwayDetector | None = None
        self._image_model: ImageModel | None = None
        self._pending: ManwayResult | Exception | None = None

    def configure(self, detector: ManwayDetector, image_model: ImageModel | None) -> None:
        self._detector, self._image_model, self._pending = detector, image_model, None

    def submit(self, raw: np.ndarray, transform_camera_to_world: np.ndarray, time: float) -> None:
        if self._detector is None:
            raise BackendError("DetectionPipeline.submit before configure")
        self._pending = _develop_and_detect(
            self._detector, self._image_model, raw, transform_camera_to_world, time
        )

    def collect(self) -> ManwayResult:
        pending, self._pending = self._pending, None
        if pending is None:
            raise BackendError("DetectionPipeline.collect: no frame was submitted")
        if isinstance(pending, Exception):
            raise pending
        return pending


class WorkerDetection(DetectionPipeline):
    """Develops and detects frames in a worker process (started here, spawned clean).

    At most one frame is in flight: the search collects a frame before it submits the
    next one.

    Args:
        timeout: [s] wall time to wait for one frame's result before the worker is dead.
    """

    def __init__(self, timeout: float = WORKER_TIMEOUT) -> None:
        self.timeout = timeout
        # A fresh interpreter running this module (not multiprocessing's spawn, which
        # re-runs the caller's main script): no MuJoCo or GL state inherited.
        child_reads, parent_writes = os.pipe()
        parent_reads, child_writes = os.pipe()
        self._process = subprocess.Popen(
            [sys.executable, "-m", _WORKER, str(child_reads), str(child_writes)],
            pass_fds=(child_reads, child_writes),
            env={**os.environ, "PYTHONPATH": _PATH},
        )
        os.close(child_reads)
        os.close(child_writes)
        self._connection = Duplex(
            Connection(parent_reads, writable=False), Connection(parent_writes, readable=False)
        )
        self._in_flight = 0
        self._configured = False
        self._ready = False
        self._image_model: ImageModel | None = None

    def wait_ready(self) -> None:
        """Block until the worker has started (its imports take about a second), so that
        the first frame does not stall a control tick.

        Raises:
            BackendError: the worker did not start within the timeout.
        """
        if not self._ready:
            self._in_flight += 1  # the worker's hello counts as one result
            if self._receive() != "ready":
                raise BackendError("the manway detector's worker did not say it was ready")
            self._ready = True

    def configure(self, detector: ManwayDetector, image_model: ImageModel | None) -> None:
        """As :meth:`DetectionPipeline.configure`; the worker keeps its copy of an image
        model configured before (so its random draws go on as they would inline)."""
        self.wait_ready()
        while self._in_flight:  # results of the previous configuration: dropped
            self._receive()
        same = self._configured and image_model is self._image_model
        self._send(("configure", detector, None if same else image_model, same))
        self._configured, self._image_model = True, image_model

    def submit(self, raw: np.ndarray, transform_camera_to_world: np.ndarray, time: float) -> None:
        if not self._configured:
            raise BackendError("DetectionPipeline.submit before configure")
        self._send(("frame", raw, transform_camera_to_world, time))
        self._in_flight += 1

    def collect(self) -> ManwayResult:
        if not self._in_flight:
            raise BackendError("DetectionPipeline.collect: no frame was submitted")
        result = self._receive()
        if isinstance(result, Exception):
            raise result
        return result

    def close(self) -> None:
        if self._process.poll() is None:
            with contextlib.suppress(OSError, ValueError):
                self._connection.send(("stop",))
            try:
                self._process.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        self._connection.close()

    def _send(self, message: tuple[Any, ...]) -> None:
        try:
            self._connection.send(message)
        except (OSError, ValueError) as error:
            raise BackendError(f"the manway detector's worker is gone ({error})") from None

    def _receive(self) -> Any:
        if not self._connection.poll(self.timeout):
            state = "died" if self._process.poll() is not None else "hung"
            raise BackendError(
                f"the manway detector's worker {state}: no result in {self.timeout:g} s"
            )
        try:
            result = self._connection.recv()
        except EOFError:
            raise BackendError("the manway detector's worker died") from None
        self._in_flight -= 1
        return result


def _develop_and_detect(
    detector: ManwayDetector,
    image_model: ImageModel | None,
    raw: np.ndarray,
    transform_camera_to_world: np.ndarray,
    time: float,
) -> ManwayResult | Exception:
    """One frame's detection, or the exception that the frame raised."""
    try:
        depth = raw if image_model is None else image_model.apply(raw)
        return detector.detect(depth, transform_camera_to_world, timestamp=time)
    except Exception as error:  # noqa: BLE001 - handed to the caller, who raises it
        return error


class Duplex:
    """One connection made of a pipe from the other process and a pipe to it."""

    def __init__(self, incoming: Connection, outgoing: Connection) -> None:
        self._in, self._out = incoming, outgoing

    def send(self, message: Any) -> None:
        self._out.send(message)

    def recv(self) -> Any:
        return self._in.recv()

    def poll(self, timeout: float) -> bool:
        return self._in.poll(timeout)

    def close(self) -> None:
        self._in.close()
        self._out.close()


def serve(connection: Duplex) -> None:
    """The worker's loop: configure, then one result per frame, in order, until stop.

    It ignores Ctrl-C: the player handles the operator's stop and closes the worker (or,
    if the player dies, the pipe's end stops it).
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    connection.send("ready")
    detector: ManwayDetector | None = None
    image_model: ImageModel | None = None
    while True:
        try:
            message = connection.recv()
        except EOFError:
            return  # the player is gone
        kind = message[0]
        if kind == "stop":
            return
        if kind == "configure":
            detector = message[1]
            if not message[3]:  # a new image model, else the worker's copy goes on
                image_model = message[2]
            continue
        assert detector is not None
        connection.send(_develop_and_detect(detector, image_model, *message[1:]))
