"""ROS 1 transport of the shared-control node (rospy, from Debian's python3-rospy).

``mpcshare ros node`` (:mod:`mpcshare.ros.node`), ``mpcshare ros sim``
(:mod:`mpcshare.ros.sim`) and ``mpcshare ros latency`` (:mod:`mpcshare.ros.latency`); the
command line is :mod:`mpcshare.cli.ros`. Only these modules import rospy, and only when
run; :mod:`mpcshare.ros.master` (a private roscore on loopback, for tests and benchmarks)
needs no ROS. They are thin: message conversion, parameters, ticks, the watchdog, the
lock-step simulated robot and the latency probe are :mod:`mpcshare.node`'s
(:mod:`~mpcshare.node.adapter`, :mod:`~mpcshare.node.config`,
:mod:`~mpcshare.node.lockstep`, :mod:`~mpcshare.node.probe`), shared with ROS 2's
:mod:`mpcshare.ros2`.
"""
