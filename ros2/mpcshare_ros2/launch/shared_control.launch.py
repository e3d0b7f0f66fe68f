"""The shared-control node on a ROS 2 chair (or, with sim:=true, on the simulated robot).

    ros2 launch mpcshare_ros2 shared_control.launch.py                     # a real chair
    ros2 launch mpcshare_ros2 shared_control.launch.py scan:=/front/scan   # remap the laser
    ros2 launch mpcshare_ros2 shared_control.launch.py params_file:=/path/chair.yaml
    ros2 launch mpcshare_ros2 shared_control.launch.py sim:=true           # the simulator

The node is the `mpcshare` command line (a DDS peer, no rclpy), so it is started as a
process with ROS 2's arguments: --ros-args --params-file FILE -p use_sim_time:=... -r ....
Topics: scan, joy (or cmd_vel_human), odom, goal in; cmd_vel, shared_control/state out.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, Shutdown
from launch.conditions import IfCondition
from launch.substitutions import LaunchConfiguration, PythonExpression


def generate_launch_description():
    share = get_package_share_directory("mpcshare_ros2")
    sim = LaunchConfiguration("sim")
    args = [
        DeclareLaunchArgument("scenario", default_value="paper-doorway"),
        DeclareLaunchArgument("params_file",
                              default_value=os.path.join(share, "config", "shared_control.yaml")),
        DeclareLaunchArgument("sim", default_value="false"),
        DeclareLaunchArgument("sim_args", default_value=""),
        DeclareLaunchArgument("scan", default_value="scan"),
        DeclareLaunchArgument("mpcshare", default_value="mpcshare",
                              description="the mpcshare executable (of its venv)"),
    ]
    node = ExecuteProcess(
        cmd=[LaunchConfiguration("mpcshare"), "ros2", "node", LaunchConfiguration("scenario"),
             "--ros-args", "--params-file", LaunchConfiguration("params_file"),
             "-p", ["use_sim_time:=", sim],
             # The simulator writes stick, odometry and scan together: wait for all three.
             "-p", ["sync_wait:=", PythonExpression(["'1.0' if '", sim, "' == 'true' else '0.0'"])],
             "-r", ["scan:=", LaunchConfiguration("scan")]],
        name="shared_control", output="screen", on_exit=Shutdown())
    robot = ExecuteProcess(
        cmd=[LaunchConfiguration("mpcshare"), "ros2", "sim", LaunchConfiguration("scenario"),
             LaunchConfiguration("sim_args")],
        name="mpcshare_sim", output="screen", condition=IfCondition(sim), on_exit=Shutdown(),
        shell=True)
    return LaunchDescription([*args, node, robot])
