<!-- The shared-control node on a robot (or, with sim:=true, on the simulated robot).

     roslaunch mpcshare_ros shared_control.launch                      # a real chair
     roslaunch mpcshare_ros shared_control.launch sim:=true            # the simulator
     roslaunch mpcshare_ros shared_control.launch params:=/path/chair.yaml

  Topics (relative: remap them here or push the node into a namespace): scan, joy (or
  cmd_vel_human with human_input:=twist), odom, goal in; cmd_vel, shared_control/state out.
  Every scenario key is a private parameter with the dotted key's sections as namespaces:
  `safety.joystick_timeout` is <param name="safety/joystick_timeout" .../>, or in a YAML file
  loaded with params:= as `safety: {joystick_timeout: 0.2}`. -->
<launch>
  <arg name="scenario" default="paper-doorway"/>
  <arg name="mode" default="collaborative"/>
  <arg name="human_input" default="joy"/>
  <arg name="sim" default="false"/>
  <arg name="sim_args" default=""/>
  <arg name="params" default=""/>

  <param name="/use_sim_time" value="$(arg sim)"/>

  <node pkg="mpcshare_ros" type="shared_control" name="shared_control" output="screen"
        required="true">
    <param name="scenario" value="$(arg scenario)"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="human_input" value="$(arg human_input)"/>
    <!-- The usual gamepad: left stick, up = forward (axes[1]), left = turn left (axes[0]). -->
    <param name="joy/linear_axis" value="1"/>
    <param name="joy/angular_axis" value="0"/>
    <param name="joy/linear_scale" value="1.0"/>
    <param name="joy/angular_scale" value="1.0"/>
    <!-- joy_node applies its own deadzone (0.05 by default); this one is on top of it. -->
    <param name="joy/deadzone" value="0.0"/>
    <!-- The laser in the base frame [m, m, rad]; without laser_offset/x: the scenario's
         laser.mount_x (0.2 m ahead, as the simulated LMS200). -->
    <param name="laser_offset/y" value="0.0"/>
    <param name="laser_offset/yaw" value="0.0"/>
    <param name="odom_timeout" value="0.5"/>
    <!-- The simulator publishes stick, odometry and scan together: wait for all three. -->
    <param name="sync_wait" value="1.0" if="$(arg sim)"/>
    <rosparam command="load" file="$(arg params)" if="$(eval arg('params') != '')"/>
  </node>

  <node if="$(arg sim)" pkg="mpcshare_ros" type="sim" name="mpcshare_sim" output="screen"
        args="$(arg scenario) $(arg sim_args)" required="true"/>
</launch>
