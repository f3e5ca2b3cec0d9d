"""``McapLogger``: state, command and event records of a mission, in one MCAP file.

Every record is a JSON message on a topic (``/state``, ``/command``, ``/cbf``, ``/event``,
...) whose schema is a JSON Schema registered once per topic. States are decimated to
``state_rate`` [Hz] so logging stays off the 1 kHz budget; events are always written.
The file is finished (summary and index written) on :meth:`close`, which also runs at
interpreter exit and from ``with`` blocks, so an exception in the loop loses no data.
"""

from __future__ import annotations

import atexit
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader
from mcap.writer import Writer

from player.logging import topics

_NUMBER_ARRAY = {"type": "array", "items": {"type": "number"}}


@dataclass(frozen=True, slots=True)
class McapLoggerConfig:
    """Logger settings."""

    state_rate: float = 100.0  # [Hz] rate of the decimated ``log_sample`` records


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
        self._writer = Writer(self._stream)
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
            message[key] = value.tolist() if isinstance(value, np.ndarray) else value
        channel = self._channel(topic, message)
        stamp = int(round(time * 1e9))
        self._sequence += 1
        self._writer.add_message(
            channel,
            log_time=stamp,
            publish_time=stamp,
            data=json.dumps(message).encode(),
            sequence=self._sequence,
        )

    def log_sample(self, topic: str, time: float, **fields: Any) -> None:
        """Like :meth:`log`, but at most ``config.state_rate`` records per second per topic."""
        if time + 1e-12 >= self._next_sample_time.get(topic, -np.inf):
            self._next_sample_time[topic] = time + 1.0 / self.config.state_rate
            self.log(topic, time, **fields)

    def event(self, time: float, text: str, **fields: Any) -> None:
        """Write a mission event (a state change, a relaxed constraint, a fault)."""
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
    """Read a log back: topic -> list of decoded records, in time order."""
    records: dict[str, list[dict[str, Any]]] = {}
    with Path(path).open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(log_time_order=True):
            records.setdefault(channel.topic, []).append(json.loads(message.data))
    return records
