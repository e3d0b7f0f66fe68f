"""Real recordings in: ROS 1 and ROS 2 bags (through ``rosbags``) and CARMEN logs.

:func:`read_recording` turns a recording into a :class:`Recording`: the laser scans as the
project's :class:`~mpcshare.world.scan.LaserScan` (each with the scanner's world pose at its
time stamp), the platform's poses at the same instants, and the driver's command where one
was recorded.

ROS bags (``rosbags``, pure Python: no ROS install). ROS 1 is one ``.bag`` file; ROS 2 a
folder with ``metadata.yaml`` (or its ``.db3`` / ``.mcap`` file). Topics are found by type
when not named:

- scans: ``sensor_msgs/LaserScan``; ranges follow REP 117 and are kept as they mean:
  ``+inf`` no return within ``range_max``, ``-inf`` too close (below ``range_min``), NaN an
  invalid reading.
- poses: ``nav_msgs/Odometry`` (the base frame's pose in the odometry frame), else ``tf``
  (``tf2_msgs/TFMessage`` on ``/tf`` and ``/tf_static``: the chain from the tree's root to
  the scan's frame). The scanner's mount on the base comes from the static transforms when
  the bag has them. Poses are interpolated at each scan's stamp (linearly; the heading
  along the shorter arc) and held at the ends. A bag with neither holds the scanner still at
  the origin.
- the driver's command: ``geometry_msgs/Twist`` or ``TwistStamped`` (v, omega), or
  ``sensor_msgs/Joy`` (axes ``JOY_AXES``: forward deflection, turn deflection); the last
  sample at or before each scan.

CARMEN logs (text, or gzip): ``FLASER`` / ``RLASER`` (old format: ``n r_1 .. r_n x y theta
odom_x odom_y odom_theta timestamp host logger_timestamp``; 180 deg in front, or behind for
``RLASER``, with CARMEN's beam-spacing rule of :func:`carmen_beam_geometry`),
``ROBOTLASER1`` (which states its own angles, resolution and maximum range), ``RAWLASER1-4``
(no pose: it comes from ``ODOM``) and ``ODOM`` (``x y theta tv rv accel timestamp host
logger_timestamp``). Other messages (``PARAM``, ``SYNC``, ``NEFF``, ``TRUEPOS``, ...) are
skipped, except ``PARAM robot_frontlaser_offset`` (the scanner's forward mount). ``NaN``
readings stay NaN; a reading at or above ``range_max`` (ROBOTLASER1's maximum range, or for
FLASER the log's largest reading when it recurs: the scanner's no-return code, e.g. a SICK
LMS's 81.83 m) is a no-return, ``+inf``; without such a code, ``range_max`` is the log's
largest reading. Zero or missing time stamps: the logger's stamp, else scan k at
``k * period``.

Bad input raises :class:`~mpcshare.errors.InputError` naming the file and what is there.

One module per format, as ``rosbags`` keeps them, and the writers apart from the readers:
:mod:`.recording` (the :class:`Recording` every reader returns, the pose arithmetic),
:mod:`.bag` (ROS 1 and ROS 2 bags: one reader, since ``rosbags`` reads both alike),
:mod:`.carmen` (CARMEN logs), :mod:`.read` (the format of a path, and reading it),
:mod:`.writers` (bags and CARMEN text written, for the tests and for other tools).
"""

from mpcshare.world.recordings.bag import CMD_TYPES, ODOM_TYPES, SCAN_TYPES, TF_TYPES, read_bag
from mpcshare.world.recordings.carmen import carmen_beam_geometry, read_carmen
from mpcshare.world.recordings.read import detect_format, read_recording
from mpcshare.world.recordings.recording import (
    DEFAULT_PERIOD,
    JOY_AXES,
    Recording,
    interpolate_poses,
)
from mpcshare.world.recordings.writers import carmen_text, write_bag

__all__ = [
    "CMD_TYPES",
    "DEFAULT_PERIOD",
    "JOY_AXES",
    "ODOM_TYPES",
    "SCAN_TYPES",
    "TF_TYPES",
    "Recording",
    "carmen_beam_geometry",
    "carmen_text",
    "detect_format",
    "interpolate_poses",
    "read_bag",
    "read_carmen",
    "read_recording",
    "write_bag",
]
