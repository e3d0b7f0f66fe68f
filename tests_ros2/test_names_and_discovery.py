"""ROS 2's conventions without a network: names, remaps, discovery settings, parameters."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from mpcshare.errors import InputError
from mpcshare.ros2.args import parse_ros_args, split_ros_args
from mpcshare.ros2.dds import dds_topic, discovery, domain_id, loopback_config, resolve


def test_topic_names_resolve_as_rcl_does():
    assert dds_topic(resolve("scan")) == "rt/scan"
    assert resolve("shared_control/state") == "/shared_control/state"
    assert resolve("scan", "/chair") == "/chair/scan"
    assert resolve("/clock", "/chair") == "/clock"
    assert resolve("~/debug", "/chair") == "/chair/shared_control/debug"
    assert resolve("scan", "/chair", remaps={"scan": "/front/scan"}) == "/front/scan"
    assert resolve("scan", "/chair", remaps={"/chair/scan": "laser"}) == "/chair/laser"
    assert resolve("odom", remaps={"scan": "/front/scan"}) == "/odom"


def test_ros_args_are_split_and_read_in_order():
    own, ros = split_ros_args(["node", "x", "--ros-args", "-p", "a:=1", "--", "--mode", "human"])
    assert own == ["node", "x", "--mode", "human"] and ros == ["-p", "a:=1"]
    ra = parse_ros_args(["-p", "a:=1", "-p", "b:=[1, 2]", "-p", "a:=x", "-r", "__ns:=/chair",
                         "-r", "__node:=sc", "-r", "sc:scan:=/s", "-r", "other:odom:=/o"])
    assert ra.params == {"a": "x", "b": [1, 2]}
    assert (ra.node_name, ra.namespace, ra.remaps) == ("sc", "/chair", {"scan": "/s"})
    with pytest.raises(InputError):
        parse_ros_args(["-p", "novalue"])
    with pytest.raises(InputError):
        parse_ros_args(["-r", "__ns:=relative"])


def test_loopback_unless_told_otherwise_and_the_users_uri_wins():
    lo = loopback_config()
    assert discovery({}) == lo
    assert discovery({"ROS_LOCALHOST_ONLY": "1"}) == lo
    assert discovery({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}) == lo
    assert discovery({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_LOCALHOST_ONLY": "1"}) == lo
    assert discovery({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}) is None
    assert discovery({"CYCLONEDDS_URI": "file:///etc/cyclone.xml"}) is None
    for bad in ({"ROS_LOCALHOST_ONLY": "yes"}, {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"}):
        with pytest.raises(InputError):
            discovery(bad)
    root = ET.fromstring(lo)
    ns = {"c": "https://cdds.io/config"}
    assert root.find(".//c:AllowMulticast", ns).text == "false"
    assert [e.get("address") for e in root.findall(".//c:NetworkInterface", ns)] == ["127.0.0.1"]
    assert [e.get("Address") for e in root.findall(".//c:Peer", ns)] == ["127.0.0.1"]


def test_the_domain_is_ros_domain_id():
    assert domain_id({}) == 0 and domain_id({"ROS_DOMAIN_ID": "42"}) == 42
    for bad in ("233", "-1", "x"):
        with pytest.raises(InputError):
            domain_id({"ROS_DOMAIN_ID": bad})
