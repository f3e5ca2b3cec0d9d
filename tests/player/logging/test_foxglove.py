"""The Foxglove topics: registered under Foxglove's well-known schema names, protobuf that
Foxglove (here: mcap-protobuf-support's decoder) reads back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from player.logging import McapLogger, topics
from player.logging.foxglove import footholds_entity, frame_transforms, scene_update, tray_entity


def foxglove_messages(path: Path) -> dict[str, list]:
    """topic -> decoded protobuf messages, for the protobuf channels of a log."""
    out: dict[str, list] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        protobuf = [c.topic for c in reader.get_summary().channels.values()
                    if c.message_encoding == "protobuf"]  # fmt: skip
        for schema, channel, _message, decoded in reader.iter_decoded_messages(topics=protobuf):
            out.setdefault(channel.topic, []).append((schema.name, decoded))
    return out


def test_events_transforms_and_scene_are_foxglove_messages(tmp_path: Path) -> None:
    path = tmp_path / "log.mcap"
    q = np.zeros(24)
    q[:3], q[6] = (0.1, 0.2, 1.4), 1.0
    with McapLogger(path) as log:
        log.event(1.5, "fault", text_detail="QP infeasible", action="hold")
        log.log_protobuf(
            topics.TRANSFORMS,
            1.5,
            frame_transforms(
                1.5, q, [("FL_calf", np.array([0.2, 0.1, -0.2]), np.array([0, 0, 0, 1.0]))]
            ),
        )
        ellipse = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
        hole = (np.array([0.254, 0.0]), 1.57, 0.7, 0.38)
        tray = tray_entity(1.5, 0, (0.0, 0.0), 0.889, 1.1, 0.006, hole, 0.05, ellipse, ellipse)
        feet = footholds_entity(1.5, "tray0 landed", np.array([[0.1, 0.2, 1.1]]), (1, 0, 0, 1))
        log.log_protobuf(topics.SCENE, 1.5, scene_update([tray, feet]))
    messages = foxglove_messages(path)
    ((name, entry),) = messages[topics.LOG]
    assert (
        name == "foxglove.Log" and entry.level == entry.ERROR and "QP infeasible" in entry.message
    )
    ((name, tf),) = messages[topics.TRANSFORMS]
    assert name == "foxglove.FrameTransforms"
    assert [(t.parent_frame_id, t.child_frame_id) for t in tf.transforms] == [
        ("world", "base"), ("base", "FL_calf")
    ]  # fmt: skip
    assert tf.transforms[0].translation.z == 1.4 and tf.transforms[0].timestamp.nanos == 5e8
    ((name, scene),) = messages[topics.SCENE]
    assert name == "foxglove.SceneUpdate"
    assert [e.id for e in scene.entities] == ["tray0", "tray0 landed"]
    plate = scene.entities[0].cylinders[0]
    assert plate.pose.position.x == 0.0 and plate.size.x == 2 * 0.889  # the tray, not the hole
    assert len(scene.entities[0].lines) == 3 and len(scene.entities[1].spheres) == 1


def test_the_missions_link_transforms_match_pinocchio(tmp_path: Path) -> None:
    """The recorder's batched base -> link poses against pinocchio's SE3 algebra."""
    import pinocchio as pin

    from models import default_column
    from models.robot_model import RobotModel
    from player.messages import RobotState
    from player.mission.recorder import MissionRecorder

    class Idle:  # a driver between states: no stack, no walk
        stack = walking = current_walk = None
        tray = 0

    robot = RobotModel()
    q = robot.standing_configuration(0.3, -0.2, 0.7, 1.1)
    q[7:] += 0.1 * np.sin(np.arange(q.size - 7))
    path = tmp_path / "tf.mcap"
    with McapLogger(path) as log:
        recorder = MissionRecorder(log, robot, default_column(), Idle())  # type: ignore[arg-type]
        recorder._transforms(RobotState(time=1.25, q=q, v=np.zeros(robot.nv)))
    ((_, message),) = foxglove_messages(path)[topics.TRANSFORMS]
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    base = data.oMf[model.getFrameId("trunk")]
    assert message.transforms[0].translation.x == pytest.approx(0.3)
    assert len(message.transforms) == 1 + 28
    for item in message.transforms[1:]:
        expected = base.inverse() * data.oMf[model.getFrameId(item.child_frame_id)]
        t, r = item.translation, item.rotation
        got = pin.XYZQUATToSE3(np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w]))
        assert np.abs(pin.log6(expected.inverse() * got).vector).max() < 1e-9, item.child_frame_id
