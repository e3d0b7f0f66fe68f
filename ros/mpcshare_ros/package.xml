<?xml version="1.0"?>
<!-- A ROS 1 package around the mpcshare command line, so that roslaunch can find its nodes.
     Put this folder's parent on ROS_PACKAGE_PATH; mpcshare itself is a Python package
     (a venv made with /usr/bin/python3 -m venv -\-system-site-packages, activated). -->
<package format="2">
  <name>mpcshare_ros</name>
  <version>0.1.0</version>
  <description>Collaborative shared control of a wheelchair (mpcshare) as a ROS 1 node</description>
  <maintainer email="mpcshare@example.org">mpcshare</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
</package>
