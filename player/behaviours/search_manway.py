"""``SearchManway``: stand, sweep the body yaw and collect the manway measurements.

The paper's search motion (sec. III-F): the standing robot yaws its body +-0.3 rad over 2 s
while :class:`~player.mission.ManwaySearch` takes depth images at the camera's rate and
averages the detections. Once the estimate is in, the body turns back to its heading
smoothly (``return_time``) and the behaviour is done with ``result`` set; if the
accumulator gives up (``ManwayNotFound``) or the time budget runs out, it fails.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from player.backends.camera import DepthCamera
from player.behaviours.base import Behaviour, Status
from player.locomotion import LocomotionStack
from player.locomotion.walker import smoothstep
from player.messages import MotorCommand, RobotState
from player.perception import ManwayEstimate

if TYPE_CHECKING:  # the mission package imports the behaviours
    from player.mission.manway_search import ManwaySearch


class SearchManway(Behaviour):
    """Finds the manway while standing where the walker is.

    Args:
        stack: the tray's locomotion stack.
        search: the measurement collector of that tray.
        camera: the robot's depth camera.
        time_budget: [s] robot time allowed for the whole search.
        return_time: [s] to turn the body back to its heading once found.

    Attributes:
        result: the averaged manway estimate once done.
    """

    name = "search"

    def __init__(
        self,
        stack: LocomotionStack,
        search: ManwaySearch,
        camera: DepthCamera,
        time_budget: float = 120.0,
        return_time: float = 1.0,
    ) -> None:
        super().__init__()
        self.stack, self.search, self.camera = stack, search, camera
        self.time_budget, self.return_time = time_budget, return_time
        self.result: ManwayEstimate | None = None
        self._here = stack.walker.phi.copy()
        self._looked = False
        self._found_yaw = 0.0
        self._return_tick = -1
        self._return_ticks = 0

    def start(self, state: RobotState, dt: float) -> None:
        super().start(state, dt)
        if not self.stack.started:
            self.stack.start(state)
        self._here = self.stack.walker.phi.copy()
        self._return_ticks = int(self.return_time / dt)
        self._looked = False

    def tick(self, state: RobotState) -> MotorCommand | None:
        walker = self.stack.walker
        if self._return_tick < 0:  # searching
            if self._looked:
                found = self.search.step(state, self.camera)
                if found is not None:
                    if not isinstance(found, ManwayEstimate):
                        self.finish(Status.FAILED, f"manway not found ({found.reason})")
                        return None
                    self.result = found
                    self._found_yaw, self._return_tick = walker.look_yaw, 0
            if self._return_tick < 0:
                if state.time - self.start_time > self.time_budget:
                    self.finish(
                        Status.FAILED,
                        f"manway not found within {self.time_budget:.0f} s "
                        f"({self.search.images} images)",
                    )
                    return None
                walker.look(*self.search.sweep(state.time))
                self._looked = True
                return self.stack.command(state, self._here)
        if self._return_tick >= self._return_ticks:  # facing the heading again
            walker.look(0.0, 0.0)
            self.finish(Status.DONE, "manway found")
            return None
        self._return_tick += 1
        blend, rate = smoothstep(self._return_tick * self.dt / self.return_time)
        walker.look(self._found_yaw * (1 - blend), -self._found_yaw * rate / self.return_time)
        return self.stack.command(state, self._here)
