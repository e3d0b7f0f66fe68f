"""Fixtures of the ROS tests: one private roscore on a free loopback port per session.

The test process itself joins it as a probe node (rospy allows one node per process);
every node, simulator and relay a test starts is its own process, in its own namespace,
ended by its id when the test ends (:class:`mpcshare.ros.master.RosMaster`).
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest

from mpcshare.ros.master import RosMaster


@pytest.fixture(scope="session")
def master(tmp_path_factory) -> Iterator[RosMaster]:
    with RosMaster(tmp_path_factory.mktemp("ros")) as m:
        os.environ.update(m.env())
        import rospy

        rospy.init_node("mpcshare_test_probe", anonymous=True, disable_signals=True)
        yield m


@pytest.fixture
def ns(request) -> str:
    """A namespace of the test's own (its processes' topics do not meet other tests')."""
    return "/" + "".join(c if c.isalnum() else "_" for c in request.node.name)[:60]
