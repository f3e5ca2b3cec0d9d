"""``PlaybackMeter``: what a playback of a library entry did, measured.

It watches one :class:`~player.behaviours.PlayTrajectory`: at the end, the contacts the
plan ends on against their plates (the kinematics of the state the player runs on), the
base's distance from the plan and its tilt, the torque demanded and the fault. In a MuJoCo
episode also every tick the robot's contacts with the world against the entry's schedule
(unplanned contacts per geom), and every 10 ms the support margin and the feet's slip. On
a robot (any other backend) those three are not measured: the outcome says so
(``contacts_sensed``), and :func:`~player.verification.criteria.judge` leaves them out.
Both the single transition harness (:func:`player.trials.play_transition`) and the chained
episode (:mod:`player.chain`) use it, so the same numbers are judged by the same criteria.
"""

from __future__ import annotations

import numpy as np

from models.column import ColumnGeometry
from models.contact_points import contact_points_in_world
from models.robot_model import RobotModel
from player.backends import Backend, MujocoBackend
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
        backend: the backend it plays on; contacts are read from it when it is the
            simulator (:class:`MujocoBackend`).
        start_time: [s] the episode time the playback starts at.
    """

    def __init__(
        self,
        robot: RobotModel,
        column: ColumnGeometry,
        playback: PlayTrajectory,
        backend: Backend,
        start_time: float,
    ) -> None:
        self.robot, self.column, self.playback = robot, column, playback
        self.plan = plan_contacts(robot, column, playback.trajectory)
        self.sim = backend if isinstance(backend, MujocoBackend) else None
        self.contacts: ContactMonitor | None = None
        self.support: SupportMonitor | None = None
        if self.sim is not None:
            geoms = self.sim.contact_geoms()
            self.contacts = ContactMonitor(
                playback.trajectory.schedule,
                self.plan,
                geoms,
                start_time=start_time,
                trajectory_start=playback.trajectory.start_time,
            )
            self.support = SupportMonitor(tuple(geoms), start_time=start_time)

    def restart(self, time: float) -> None:
        """Count contacts from episode time ``time`` [s] (the playback's real start)."""
        if self.contacts is not None and self.support is not None:
            self.contacts.start_time = self.support.start_time = time

    def on_tick(self, state: RobotState) -> None:
        """Record one tick (call it from the runner's ``on_tick``)."""
        sim = self.sim
        if sim is None or self.contacts is None or self.support is None:
            return
        self.contacts.add(state.time, sim.contacts_with_world(), sim.dt)
        if self.support.due(state.time):
            self.support.add(state.time, sim.support_contacts())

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
        ended = dict(
            final_q=final.q.copy(),
            planned_final_q=self.playback.trajectory.q[-1].copy(),
            feet_heights=np.array(feet),
            contact_errors=errors,
            max_torque_ratio=result.max_torque_ratio,
            time_over_torque_limit=result.time_over_torque_limit,
            max_joint_error=self.playback.max_joint_error,
            fault=fault,
        )
        contacts, support = self.contacts, self.support
        if contacts is None or support is None:  # a robot: not measured
            return TransitionOutcome(
                **ended, unscheduled_contacts={}, first_unscheduled={}, contacts_sensed=False
            )
        return TransitionOutcome(
            **ended,
            unscheduled_contacts=dict(contacts.unscheduled),
            first_unscheduled=dict(contacts.first_unscheduled),
            support_margin=support.margin,
            support_margin_time=support.margin_time,
            support_margin_contacts=support.margin_contacts,
            foot_slip=dict(support.slip),
            foot_slip_time=dict(support.slip_time),
        )
