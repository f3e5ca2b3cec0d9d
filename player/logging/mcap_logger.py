"""``McapLogger``: state, command and event records of a mission, in one MCAP file.

Every record is a JSON message on a topic (``/state``, ``/command``, ``/cbf``, ``/event``,
...) whose schema is a JSON Schema registered once per topic. States are decimated to
``state_rate`` [Hz] so logging stays off the 1 kHz budget; events are always written.

Nothing is lost when the process dies. Records go into zstd-compressed chunks, and the
chunk in progress is closed and flushed to the operating system at least every
``flush_period`` seconds of wall time and on every event; so after a SIGKILL the file holds
every record up to at most that long before it, and :func:`read_log` reads a file
without its summary (cut off mid-record, too). The file is finished (summary and index
written) on :meth:`close`, which also runs at interpreter exit and from ``with`` blocks.
"""

from __future__ import annotations

import atexit
import json
import struct
from dataclasses import dataclass
from pathlib import Path
from time import monotonic
from typing import Any

import numpy as np
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader
from mcap.writer import Writer
from mcap_protobuf.schema import build_file_descriptor_set

from player.logging import topics
from player.logging.foxglove import foxglove_log

_NUMBER_ARRAY = {"type": "array", "items": {"type": "number"}}
DECIMALS = 6  # arrays are written rounded to this many decimals (SI units)


@dataclass(frozen=True, slots=True)
class McapLoggerConfig:
    """Logger settings."""

    state_rate: float = 100.0  # [Hz] rate of the decimated ``log_sample`` records
    flush_period: float = 0.5  # [s] wall time between two flushes to the operating system


class McapLogger:
    """Writes a mission log.

    Args:
        path: the ``.mcap`` file to create (its folder is created too).
        config: settings.
    """

    def __init__(self, path: str | Path, config: McapLoggerConfig = McapLoggerConfig()) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.config = config
        self._stream = self.path.open("wb")
        # zstd chunks, each closed and flushed by the timer below: a chunk still in memory
        # would be lost with the process
        self._writer = Writer(self._stream)
        self._next_flush = monotonic() + config.flush_period
        self._writer.start(profile="", library="column-inspect")
        self._channels: dict[str, int] = {}
        self._sequence = 0
        self._next_sample_time: dict[str, float] = {}
        self._closed = False
        atexit.register(self.close)

    def _channel(self, topic: str, fields: dict[str, Any]) -> int:
        channel = self._channels.get(topic)
        if channel is None:
            schema = {
                "type": "object",
                "properties": {
                    key: _NUMBER_ARRAY
                    if isinstance(value, list | np.ndarray)
                    else {"type": "string" if isinstance(value, str) else "number"}
                    for key, value in fields.items()
                },
            }
            schema_id = self._writer.register_schema(
                name=topic.strip("/"), encoding="jsonschema", data=json.dumps(schema).encode()
            )
            channel = self._writer.register_channel(
                topic=topic, message_encoding="json", schema_id=schema_id
            )
            self._channels[topic] = channel
        return channel

    def log(self, topic: str, time: float, **fields: Any) -> None:
        """Write one record at ``time`` [s] (arrays become lists)."""
        if self._closed:
            return
        message = {"t": time}
        for key, value in fields.items():
            if isinstance(value, np.ndarray):  # 1 um, 1 urad: the file half as big as repr's
                value = np.round(value, DECIMALS).tolist()
            message[key] = value
        self._write(topic, self._channel(topic, message), time, json.dumps(message).encode())

    def log_protobuf(
        self, topic: str, time: float, message: Any, serialized: bytes | None = None
    ) -> None:
        """Write one protobuf ``message`` (e.g. a Foxglove schema) at ``time`` [s]; its
        schema is registered under the message's full name (``foxglove.SceneUpdate``), so
        Foxglove's panels recognise it. ``serialized``: ``message.SerializeToString()``
        already made (a message re-sent unchanged is not encoded again)."""
        if self._closed:
            return
        channel = self._channels.get(topic)
        if channel is None:
            descriptor = build_file_descriptor_set(type(message)).SerializeToString()
            schema_id = self._writer.register_schema(
                name=message.DESCRIPTOR.full_name, encoding="protobuf", data=descriptor
            )
            channel = self._writer.register_channel(
                topic=topic, message_encoding="protobuf", schema_id=schema_id
            )
            self._channels[topic] = channel
        data = message.SerializeToString() if serialized is None else serialized
        self._write(topic, channel, time, data)

    def _write(self, topic: str, channel: int, time: float, data: bytes) -> None:
        """Add one message at ``time`` [s]; close and flush the chunk when the flush period
        has passed or the message is an event, so a killed process loses at most that."""
        stamp = int(round(time * 1e9))
        self._sequence += 1
        self._writer.add_message(
            channel, log_time=stamp, publish_time=stamp, data=data, sequence=self._sequence
        )
        now = monotonic()
        if now >= self._next_flush or topic == topics.EVENT:
            self._writer.flush()  # finishes the chunk in progress and flushes the file
            self._next_flush = now + self.config.flush_period

    def log_sample(self, topic: str, time: float, **fields: Any) -> None:
        """Like :meth:`log`, but at most ``config.state_rate`` records per second per topic."""
        if time + 1e-12 >= self._next_sample_time.get(topic, -np.inf):
            self._next_sample_time[topic] = time + 1.0 / self.config.state_rate
            self.log(topic, time, **fields)

    def event(self, time: float, text: str, **fields: Any) -> None:
        """Write a mission event (a state change, a relaxed constraint, a fault): as JSON
        on ``/event`` and as a ``foxglove.Log`` on ``/log`` (Foxglove's log panel)."""
        self.log_protobuf(topics.LOG, time, foxglove_log(time, text, fields))
        self.log(topics.EVENT, time, text=text, **fields)

    def close(self) -> None:
        """Finish the file; safe to call more than once."""
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._stream.close()
        atexit.unregister(self.close)

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_log(path: str | Path) -> dict[str, list[dict[str, Any]]]:
    """Read a log back: topic -> list of decoded records, in time order.

    A log whose writer died (no summary, a record cut off at the end) is read up to its
    last whole record. The Foxglove (protobuf) topics are for Foxglove and are skipped:
    every figure they show is also on a JSON topic.
    """
    records: dict[str, list[dict[str, Any]]] = {}
    topics_by_channel: dict[int, str] = {}
    protobuf: set[int] = set()
    with Path(path).open("rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Channel):
                    topics_by_channel[record.id] = record.topic
                    if record.message_encoding == "protobuf":
                        protobuf.add(record.id)
                elif isinstance(record, Message) and record.channel_id not in protobuf:
                    topic = topics_by_channel[record.channel_id]
                    records.setdefault(topic, []).append(json.loads(record.data))
        except (EndOfFile, struct.error, ValueError, McapError):
            pass  # the writer died mid-record: everything before it is read
    for items in records.values():
        items.sort(key=lambda item: item["t"])
    return records
