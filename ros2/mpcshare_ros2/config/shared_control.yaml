# The shared-control node's parameters in ROS 2's format (--params-file). Every scenario key
# is a parameter too, nested as here or dotted (safety.joystick_timeout); unknown keys and
# bad values stop the node with one error line (exit 2).
shared_control:
  ros__parameters:
    scenario: paper-doorway     # platform and layers (a built-in name or a TOML file)
    mode: collaborative         # or human / anm
    human_input: joy            # joy: sensor_msgs/Joy on joy; twist: Twist on cmd_vel_human
    tick: scan                  # a scan triggers the tick; timer: every period T
    joy:                        # the usual gamepad: left stick up = forward, left = turn left
      linear_axis: 1
      angular_axis: 0
      linear_scale: 1.0
      angular_scale: 1.0
      deadzone: 0.0             # on top of joy_node's own deadzone
    laser_offset:               # the laser in the base frame [m, m, rad] (x: laser.mount_x)
      y: 0.0
      yaw: 0.0
    odom_timeout: 0.5           # [s] older odometry: zero command
    safety:
      joystick_timeout: 0.2     # [s] a stick older than this brakes
