"""``PlaybackMeter``: what a simulated playback of a library entry did, measured.

It watches one :class:`~player.behaviours.PlayTrajectory` in a MuJoCo episode: every tick
the robot's contacts with the world against the entry's schedule (unplanned contacts per
geom), every 10 ms the support margin and the feet's slip; at the end, the contacts the
plan ends on against their plates, the tilt, the torque and the fault. Both the single
transition harness (:func:`player.trials.play_transition`) and the chained episode
(:mod:`player.chain`) use it, so the same numbers are judged by the same criteria.
"""

from __future__ import annotations

import numpy as np

from models.column import ColumnGeometry
from models.contact_points import contact_points_in_world
from models.robot_model import RobotModel
from player.backends import MujocoBackend
from player.behaviours import PlayTrajectory
from player.behaviours.support_monitor import SupportMonitor
from player.behaviours.transition_outcome import ContactMonitor, TransitionOutcome
from player.messages import RobotState
from player.runner import RunResult
from player.verification.plan_contacts import plan_contacts


class PlaybackMeter:
    """Measures one playback in ``backend``'s episode, from ``start_time`` [s] on.

    Args:
        robot: the model.
        column: the column.
        playback: the behaviour being played (its trajectory is in the world frame).
        backend: the simulator (contacts are read from it).
        start_time: [s] the episode time the playback starts at.
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        playback: PlayTrajectory,
        backend: MujocoBackend,
        start_time: float,
    ) -> None:
        self.robot, self.column, self.playback, self.backend = robot, column, playback, backend
        self.plan = plan_contacts(robot, column, playback.trajectory)
        self.contacts = ContactMonitor(
            playback.trajectory.schedule,
            self.plan,
            backend.contact_geoms(),
            start_time=start_time,
            trajectory_start=playback.trajectory.start_time,
        )
        self.support = SupportMonitor(tuple(backend.contact_geoms()), start_time=start_time)

    def on_tick(self, state: RobotState) -> None:
        """Record one tick (call it from the runner's ``on_tick``)."""
        self.contacts.add(state.time, self.backend.contacts_with_world(), self.backend.dt)
        if self.support.due(state.time):
            self.support.add(state.time, self.backend.support_contacts())

    def outcome(self, final: RobotState, result: RunResult) -> TransitionOutcome:
        """The measured outcome once the playback has ended in ``final``."""
        fault = "" if result.ok else result.reason
        names = self.plan.names
        points = contact_points_in_world(self.robot, final.q, names)
        errors = {}
        for c, contact in enumerate(names):
            tray = int(self.plan.trays[-1, c])
            if self.plan.active[-1, c] and tray >= 0:
                on_plate = self.column.is_on_plate(tray, points[c, :2])
                gap = abs(points[c, 2] - self.column.trays[tray].height)
                errors[contact] = gap if on_plate else float("inf")
        feet = points[[names.index(f) for f in self.robot.foot_frames], 2]
        support = self.support
        return TransitionOutcome(
            final_q=final.q.copy(),
            planned_final_q=self.playback.trajectory.q[-1].copy(),
            feet_heights=np.array(feet),
            contact_errors=errors,
            max_torque_ratio=result.max_torque_ratio,
            time_over_torque_limit=result.time_over_torque_limit,
            max_joint_error=self.playback.max_joint_error,
            unscheduled_contacts=dict(self.contacts.unscheduled),
            first_unscheduled=dict(self.contacts.first_unscheduled),
            fault=fault,
            support_margin=support.margin,
            support_margin_time=support.margin_time,
            support_margin_contacts=support.margin_contacts,
            foot_slip=dict(support.slip),
            foot_slip_time=dict(support.slip_time),
        )
