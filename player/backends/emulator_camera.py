"""The emulator's depth camera on loopback TCP: the robot's camera when the robot is the
:class:`~player.backends.a1_emulator.A1Emulator`.

On the robot the depth camera is a device of its own (:mod:`player.backends.kinect_camera`);
the emulator's is MuJoCo's, rendered in the emulator's process from the state its lockstep
physics has reached. It is served on a TCP port of 127.0.0.1 (the emulator's UDP port + 1
by default) with a minimal protocol, little-endian:

- on connecting, the server sends ``b"DCAM"``, width and height (u32), fx, fy, cx, cy
  (f64): the pinhole intrinsics;
- the client sends ``b"F"`` for a frame; the server answers ``b"DFRM"``, the simulation
  time [s] (f64), then ``height * width`` float32 depths [m], the clean render (0: no
  reading).

The client, :class:`EmulatorDepthCamera`, adds the sensor's noise
(:class:`~player.backends.depth_noise.DepthNoiseModel`) as its image model, so the noise
runs where the mission runs its detection, as with the simulator's own camera.
"""

from __future__ import annotations

import socket
import struct
from collections.abc import Callable

import numpy as np

from models.robot_model import RobotModel
from player.backends.arm_bus import check_loopback
from player.backends.camera import DepthCamera
from player.backends.depth_noise import DepthNoiseModel
from player.exceptions import BackendError, SensorError
from player.perception.camera_intrinsics import CameraIntrinsics

_HELLO = struct.Struct("<4sII4d")
_FRAME = struct.Struct("<4sd")
_HELLO_TAG, _FRAME_TAG, _REQUEST = b"DCAM", b"DFRM", b"F"


class CameraServer:
    """The server side, polled by the emulator's serve loop (so the render happens in the
    thread that owns the simulator's GL context, between two physics periods).

    Args:
        camera: the simulator's depth camera (its :meth:`capture` is the clean render).
        port: TCP port on 127.0.0.1 (0: any free port).
        clock: the simulation time [s] sent with each frame.
    """

    def __init__(self, camera: DepthCamera, port: int, clock: Callable[[], float]) -> None:
        self.camera, self._clock = camera, clock
        self._listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listener.bind(("127.0.0.1", port))
        except OSError:
            self._listener.close()
            raise
        self._listener.listen(2)
        self._listener.setblocking(False)
        self._clients: list[socket.socket] = []
        self.frames_served = 0

    @property
    def address(self) -> tuple[str, int]:
        """(host, port) the camera is served on."""
        host, port = self._listener.getsockname()
        return str(host), int(port)

    def sockets(self) -> list[socket.socket]:
        """What the serve loop selects on."""
        return [self._listener, *self._clients]

    def handle(self, ready: list[socket.socket]) -> None:
        """Accept new clients and answer their frame requests."""
        for sock in ready:
            if sock is self._listener:
                try:
                    client, _ = self._listener.accept()
                except BlockingIOError:
                    continue
                intrinsics = self.camera.intrinsics
                client.setblocking(True)
                client.sendall(
                    _HELLO.pack(
                        _HELLO_TAG, intrinsics.width, intrinsics.height,
                        intrinsics.fx, intrinsics.fy, intrinsics.cx, intrinsics.cy,
                    )
                )  # fmt: skip
                self._clients.append(client)
            elif sock in self._clients:
                request = sock.recv(1)
                if request != _REQUEST:  # closed (b"") or a stray byte: drop the client
                    self._clients.remove(sock)
                    sock.close()
                    continue
                image = np.ascontiguousarray(self.camera.capture(), dtype="<f4")
                sock.sendall(_FRAME.pack(_FRAME_TAG, float(self._clock())) + image.tobytes())
                self.frames_served += 1

    def close(self) -> None:
        for sock in self._clients:
            sock.close()
        self._clients.clear()
        self._listener.close()


class EmulatorDepthCamera(DepthCamera):
    """The emulator's camera, as the player's :class:`DepthCamera`.

    Args:
        robot: the robot model (its ``camera_frame`` is the optical frame).
        address: (host, port) of the emulator's camera (loopback only).
        seed: seed of the sensor's noise.
        timeout: [s] for connecting and for each frame.

    Raises:
        BackendError: nothing serves a camera there, or it speaks another protocol.
    """

    def __init__(
        self, robot: RobotModel, address: tuple[str, int], seed: int = 0, timeout: float = 5.0
    ) -> None:
        self.robot = robot
        host, port = check_loopback(address[0]), int(address[1])
        try:
            self._socket = socket.create_connection((host, port), timeout=timeout)
            hello = _receive(self._socket, _HELLO.size)
        except (OSError, SensorError) as error:
            raise BackendError(
                f"no emulator camera on {host}:{port} ({error}): start `python -m player "
                "emulate` first"
            ) from None
        tag, width, height, fx, fy, cx, cy = _HELLO.unpack(hello)
        if tag != _HELLO_TAG:
            self._socket.close()
            raise BackendError(f"{host}:{port} is not an emulator camera (greeting {tag!r})")
        self.intrinsics = CameraIntrinsics(width, height, fx, fy, cx, cy)
        self._noise = DepthNoiseModel(self.intrinsics, seed=seed)
        self._size = width * height * 4
        self.time = 0.0  # [s] simulation time of the last frame

    def capture(self) -> np.ndarray:
        """The clean render (height, width) [m] at the emulator's current state.

        Raises:
            SensorError: the emulator did not answer in time, or closed the camera.
        """
        try:
            self._socket.sendall(_REQUEST)
            header = _receive(self._socket, _FRAME.size)
            payload = _receive(self._socket, self._size)
        except OSError as error:
            raise SensorError(f"emulator camera: {error}") from None
        tag, self.time = _FRAME.unpack(header)
        if tag != _FRAME_TAG:
            raise SensorError(f"emulator camera: a frame tagged {tag!r}")
        return np.frombuffer(payload, dtype="<f4").reshape(self.intrinsics.shape).astype(float)

    def image_model(self) -> DepthNoiseModel:
        """The sensor's noise, as the simulator's own camera has it."""
        return self._noise

    def latest_image(self) -> np.ndarray:
        return self._noise.apply(self.capture())

    def close(self) -> None:
        sock = getattr(self, "_socket", None)
        if sock is not None:
            sock.close()


def _receive(sock: socket.socket, size: int) -> bytes:
    """Exactly ``size`` bytes from ``sock``.

    Raises:
        SensorError: the peer closed the connection first (``OSError`` on a timeout).
    """
    chunks, left = [], size
    while left:
        chunk = sock.recv(min(left, 1 << 20))
        if not chunk:
            raise SensorError("the emulator closed the camera connection")
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)
