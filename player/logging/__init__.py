"""Mission logs in MCAP (readable by Foxglove Studio and the ``mcap`` Python reader)."""

from player.logging import topics
from player.logging.mcap_logger import McapLogger, McapLoggerConfig, read_log

__all__ = ["McapLogger", "McapLoggerConfig", "read_log", "topics"]
