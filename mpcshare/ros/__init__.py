"""ROS 1 transport of the shared-control node (rospy, from Debian's python3-rospy).

``mpcshare ros node`` (:mod:`mpcshare.ros.node`), ``mpcshare ros sim``
(:mod:`mpcshare.ros.sim`) and ``mpcshare ros latency`` (:mod:`mpcshare.ros.latency`); the
command line is :mod:`mpcshare.cli.ros`. Only these modules import rospy, and only when
run; :mod:`mpcshare.ros.master` (a private roscore on loopback, for tests and benchmarks)
and :mod:`mpcshare.ros.params` need no ROS. ROS 2 would be one more transport of the same
:mod:`mpcshare.node` core.
"""
