"""The manway detector's worker process: ``python -m player.mission.detection_worker IN OUT``.

Started by :class:`~player.mission.detection_pipeline.WorkerDetection` with the two pipe
file descriptors it reads from and writes to; not a command for users.
"""

import sys
from multiprocessing.connection import Connection

from player.mission.detection_pipeline import Duplex, serve

if __name__ == "__main__":
    serve(
        Duplex(
            Connection(int(sys.argv[1]), writable=False),
            Connection(int(sys.argv[2]), readable=False),
        )
    )
