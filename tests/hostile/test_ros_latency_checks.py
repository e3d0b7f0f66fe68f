"""``ros latency`` checks what it needs before it starts a roscore (issue 22, item 4).

The check was lost in a rebase: without rospy the command started a private roscore (and
spawned the node) before the probe's import failed. Both stand-ins below fail the test if
a master would be started.
"""

from __future__ import annotations

import pytest


def _no_master(monkeypatch):
    import mpcshare.ros.master as master

    monkeypatch.setattr(master.RosMaster, "start",
                        lambda self: pytest.fail("roscore started before the checks"))


def test_without_rospy_ros_latency_is_one_line_and_no_roscore(cli, monkeypatch):
    """(Break: move ``import_rospy()`` in ``main_latency`` after ``measure_latency``.)"""
    import mpcshare.ros.node as node
    from mpcshare.errors import InputError

    def no_rospy():
        raise InputError("rospy", "(import)", "ROS 1 is not installed")

    _no_master(monkeypatch)
    monkeypatch.setattr(node, "import_rospy", no_rospy)
    r = cli.call(["ros", "latency", "--count", "10"])
    assert r.rc == 2, r.err
    assert r.error_line() == "error: rospy: (import): ROS 1 is not installed", r.err


def test_without_roscore_on_path_ros_latency_is_one_line(cli, monkeypatch):
    """rospy importable but no ``roscore`` program: one line naming it, nothing started."""
    import types

    import mpcshare.ros.node as node

    _no_master(monkeypatch)
    monkeypatch.setattr(node, "import_rospy", lambda: types.SimpleNamespace())
    monkeypatch.setenv("PATH", "/nonexistent")
    r = cli.call(["ros", "latency", "--count", "10"])
    assert r.rc == 2, r.err
    assert r.error_line().startswith("error: roscore: (PATH): "), r.err
