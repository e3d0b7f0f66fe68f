"""The shared-control node: the loop's layers fed by messages, with no transport.

:class:`SharedControlNode` takes scans, joystick samples (or a twist) and odometry and gives
one ``(v, omega)`` per period; :class:`SimulatedRobot` gives it the simulator's sensors and
plant. What a middleware node needs besides its transport is here too: the adapter
(:mod:`~mpcshare.node.adapter`: message conversion, ticks, the watchdog), its parameters
(:mod:`~mpcshare.node.config`), the messages (:mod:`~mpcshare.node.messages`), the
lock-step simulated robot (:mod:`~mpcshare.node.lockstep`) and the latency probe
(:mod:`~mpcshare.node.probe`). :mod:`mpcshare.ros` (ROS 1) and :mod:`mpcshare.ros2` (ROS 2
over DDS) are the two thin transports.
"""

from mpcshare.node.core import SCHEMES, NodeStatus, SharedControlNode
from mpcshare.node.params import NodeParams
from mpcshare.node.robot import NodeRun, Sensed, SimulatedRobot, feed, run_node

__all__ = [
    "SCHEMES", "NodeParams", "NodeRun", "NodeStatus", "Sensed", "SharedControlNode",
    "SimulatedRobot", "feed", "run_node",
]
