<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- A ROS 2 package around the mpcshare command line: a launch file and its parameters.
     mpcshare itself is a Python package (pip install 'mpcshare[ros2]'); its node is a DDS
     peer of ROS 2's nodes (Cyclone DDS), so it needs no rclpy at run time. -->
<package format="3">
  <name>mpcshare_ros2</name>
  <version>0.1.0</version>
  <description>Collaborative shared control of a wheelchair (mpcshare) as a ROS 2 node</description>
  <maintainer email="mpcshare@example.org">mpcshare</maintainer>
  <license>BSD-3-Clause</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rmw_cyclonedds_cpp</exec_depend>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
