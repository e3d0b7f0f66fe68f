"""The ROS 2 package (ros2/mpcshare_ros2): what can be checked without a ROS 2 install.

No ``ros2 launch`` here (no rclpy, no launch): the launch file is compiled, the package
manifest parsed, and the params file loaded the way ``mpcshare ros2 node --params-file``
loads it, every value reaching the node's configuration.
"""

from __future__ import annotations

import ast
import xml.etree.ElementTree as ET
from pathlib import Path

from mpcshare.ros2.args import parse_ros_args
from mpcshare.ros2.node import node_config

PKG = Path(__file__).resolve().parents[1] / "ros2" / "mpcshare_ros2"


def test_the_manifest_names_the_package_and_the_launch_file_compiles():
    root = ET.parse(PKG / "package.xml").getroot()
    assert root.get("format") == "3" and root.findtext("name") == "mpcshare_ros2"
    assert "mpcshare_ros2" in (PKG / "CMakeLists.txt").read_text()
    src = (PKG / "launch" / "shared_control.launch.py").read_text()
    tree = ast.parse(src)
    assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description"
               for n in tree.body)


def test_the_params_file_reaches_the_node_configuration():
    """Each of the file's values is in the configuration (break: a key misspelt in the
    file is an error; a value changed in the file changes the assertion's operand)."""
    ros = parse_ros_args(["--params-file", str(PKG / "config" / "shared_control.yaml"),
                          "-p", "joy.deadzone:=0.05"])
    cfg, sim = node_config(ros, None, None, (), None)
    assert sim is False
    assert (cfg.scenario, cfg.mode, cfg.human_input, cfg.tick) == (
        "paper-doorway", "collaborative", "joy", "scan")
    n = cfg.node
    assert (n.joy_linear_axis, n.joy_angular_axis, n.odom_timeout) == (1, 0, 0.5)
    assert n.joy_deadzone == 0.05  # -p after the file wins
    assert "safety.joystick_timeout=0.2" in cfg.overrides
