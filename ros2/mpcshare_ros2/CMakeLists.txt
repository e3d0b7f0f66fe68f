cmake_minimum_required(VERSION 3.8)
project(mpcshare_ros2 NONE)
find_package(ament_cmake REQUIRED)
# Nothing to build: the node is the mpcshare command line; install the launch file and the
# parameters so that `ros2 launch mpcshare_ros2 shared_control.launch.py` finds them.
install(DIRECTORY launch config DESTINATION share/${PROJECT_NAME})
ament_package()
