"""A relay for the tests: every LaserScan sample on topic FROM is written to topic TO.

``python relay.py FROM TO`` on the domain of ROS_DOMAIN_ID (loopback only): the samples
are passed on as raw CDR bytes. Killing it is killing the scan's publisher.
"""

import signal
import sys
import threading

from mpcshare.ros2 import msgs as M
from mpcshare.ros2.dds import QOS, Participant


def main(src: str, dst: str) -> int:
    dds = Participant()
    w = dds.writer(dst, M.LaserScan, QOS["reliable"])
    dds.read(src, M.LaserScan, QOS["reliable"], lambda b: dds.write_raw(w, b), raw=True)
    stop = threading.Event()
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.set())
    stop.wait()
    dds.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
