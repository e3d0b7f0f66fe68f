"""``mpcshare ros node``: the shared-control node on ROS 1 (rospy).

Subscribes the laser (``sensor_msgs/LaserScan``), the human (``sensor_msgs/Joy``, or a
``geometry_msgs/Twist`` with ``~human_input: twist``), the odometry (``nav_msgs/Odometry``)
and a goal (``geometry_msgs/PoseStamped``); publishes ``geometry_msgs/Twist`` on
``cmd_vel`` and a ``std_msgs/String`` of JSON on ``shared_control/state`` (alpha, phase,
p_h, p_c, fault, protective, rejected, the scan's stamp) at every tick.

This module is only the transport: rospy's publishers, subscribers, timer and clock.
Everything else (message conversion, parameters, ticks on scans, the watchdog, ``sync_wait``,
the state message, the zero twist on shutdown and on a failed tick) is the
:class:`mpcshare.node.adapter.NodeAdapter` that ``mpcshare ros2 node`` shares, over the
:class:`mpcshare.node.SharedControlNode` core. Time is the ROS clock (wall time, or
``/clock`` when ``use_sim_time`` is set).
"""

from __future__ import annotations

import json
import sys
from typing import Any

from mpcshare.errors import InputError
from mpcshare.node.adapter import NodeAdapter
from mpcshare.node.config import NodeConfig, config_from_params
from mpcshare.node.messages import twist_msg
from mpcshare.runspec import RunSpec

__all__ = ["RosSharedControl", "import_rospy", "main_node"]


class RosSharedControl:
    """The rospy wiring of one :class:`NodeAdapter` (see the module docstring)."""

    def __init__(self, cfg: NodeConfig, rospy: Any) -> None:
        import geometry_msgs.msg as geo
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import Joy
        from sensor_msgs.msg import LaserScan as LaserScanMsg
        from std_msgs.msg import String

        self.rospy = rospy
        self.cfg = cfg
        self._geo, self.String = geo, String
        self.adapter = a = NodeAdapter(cfg, rospy.get_time, self.publish,
                                       lambda text: self.pub_state.publish(String(text)),
                                       self._fatal)
        self.core, self.T = a.core, a.T
        tp = cfg.topics
        self.pub_cmd = rospy.Publisher(tp["cmd_vel"], Twist, queue_size=1, tcp_nodelay=True)
        self.pub_state = rospy.Publisher(tp["state"], String, queue_size=10)

        def stamped(handler: Any) -> Any:
            return lambda msg: handler(msg, msg.header.stamp.to_sec())

        opts = {"queue_size": 1, "tcp_nodelay": True}
        self.subs = [
            rospy.Subscriber(tp["scan"], LaserScanMsg, stamped(a.scan), **opts),
            rospy.Subscriber(tp["odom"], Odometry, stamped(a.odom), queue_size=10,
                             tcp_nodelay=True),
            rospy.Subscriber(tp["goal"], PoseStamped, a.goal, queue_size=1),
        ]
        if cfg.human_input == "joy":
            self.subs.append(rospy.Subscriber(tp["joy"], Joy, stamped(a.joy), **opts))
        else:
            self.subs.append(rospy.Subscriber(tp["cmd_vel_human"], Twist, a.cmd, **opts))
        self.timer = rospy.Timer(rospy.Duration.from_sec(a.watchdog_period),
                                 lambda _event: a.watchdog())
        rospy.on_shutdown(self.stop)

    def _fatal(self, e: BaseException) -> None:
        self.rospy.logfatal(f"shared_control: tick failed, stopping: {e!r}")
        self.rospy.signal_shutdown(f"tick failed: {e!r}")

    def publish(self, v: float, w: float) -> None:
        """Send (v, omega) [m/s, rad/s] on cmd_vel."""
        self.pub_cmd.publish(twist_msg(self._geo, v, w))

    def stop(self) -> None:
        """Shutdown: the timer off, then the adapter's zero twists and trace."""
        try:
            self.timer.shutdown()
        except Exception:  # noqa: BLE001 (shutting down anyway)
            pass
        self.adapter.stop()


def import_rospy() -> Any:
    """rospy, or an :class:`InputError` that says what to install."""
    try:
        import rospy
    except ImportError:
        raise InputError("rospy", "(import)",
                         "ROS 1 is not installed: apt-get install python3-rospy ros-core "
                         "python3-sensor-msgs python3-geometry-msgs python3-nav-msgs "
                         "python3-std-msgs python3-rosgraph-msgs (and use a venv made with "
                         "/usr/bin/python3 -m venv --system-site-packages)") from None
    return rospy


def check_arguments(scenario: str | None, mode: str | None, overrides: tuple[str, ...],
                    scheme: str | None = None) -> None:
    """The command line's own arguments, checked before ROS is asked anything.

    The scenario (a missing file), ``--set`` and ``--scheme`` as ``mpcshare run`` checks
    them. Without a SCENARIO argument the ``~scenario`` parameter may name another one, so
    overrides of obstacles (whose ids are the scenario's) wait for the master's parameters.
    """
    cfg = config_from_params({}, scenario, mode, overrides, scheme)
    own = cfg.overrides if scenario is not None else tuple(
        o for o in cfg.overrides if not o.strip().startswith("obstacles."))
    RunSpec(cfg.scenario, mode=cfg.mode, overrides=own, scheme=cfg.scheme).load()


def main_node(scenario: str | None, mode: str | None, overrides: tuple[str, ...],
              scheme: str | None = None, name: str = "shared_control",
              master_wait: float | None = None) -> int:
    """Run the node until shutdown; returns the exit code.

    The arguments are checked first, then the master asked (:func:`require_master`, for
    ``master_wait`` seconds), so that neither a typo nor a missing master leaves rospy
    retrying for ever.
    """
    from mpcshare.ros.master import MASTER_WAIT, require_master

    check_arguments(scenario, mode, overrides, scheme)
    rospy = import_rospy()
    require_master(MASTER_WAIT if master_wait is None else master_wait)
    try:
        rospy.init_node(name, anonymous=False)
    except rospy.ROSInitException as e:  # the master went away since it answered
        raise InputError("ROS_MASTER_URI", "(master)", f"cannot register: {e}") from None
    cfg = config_from_params(rospy.get_param("~", {}), scenario, mode, overrides, scheme)
    node = RosSharedControl(cfg, rospy)
    rospy.loginfo(node.adapter.describe())
    rospy.spin()
    print(json.dumps(node.adapter.summary()), file=sys.stderr)
    return 0
