"""The shared-control node: the loop's layers fed by messages, with no transport.

:class:`SharedControlNode` takes scans, joystick samples (or a twist) and odometry and gives
one ``(v, omega)`` per period; :class:`SimulatedRobot` gives it the simulator's sensors and
plant. :mod:`mpcshare.ros` is the ROS 1 transport of both.
"""

from mpcshare.node.core import SCHEMES, NodeStatus, SharedControlNode
from mpcshare.node.params import NodeParams
from mpcshare.node.robot import NodeRun, Sensed, SimulatedRobot, feed, run_node

__all__ = [
    "SCHEMES", "NodeParams", "NodeRun", "NodeStatus", "Sensed", "SharedControlNode",
    "SimulatedRobot", "feed", "run_node",
]
