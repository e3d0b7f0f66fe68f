"""Fixtures of the ROS 2 tests: each test on a DDS domain of its own, loopback only.

Every process a test starts (the node, the simulated robot, a relay) gets the environment
of :func:`mpcshare.ros2.dds.loopback_env` (its ``ROS_DOMAIN_ID``, ``ROS_LOCALHOST_ONLY=1``,
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, no ``CYCLONEDDS_URI``) and is ended by its id;
the test process itself joins the same domain as a probe participant.
"""

from __future__ import annotations

import os
import random
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from mpcshare.node.procs import Processes
from mpcshare.ros2.dds import Participant, free_domain, loopback_env


class Domain:
    """One test's DDS domain: its id, the processes' environment, a probe participant."""

    def __init__(self, domain: int, home: Path) -> None:
        self.id = domain
        self.home = home
        self.env = loopback_env(domain)
        self.processes = Processes(home)
        self.dds = Participant(domain, env=self.env)

    def spawn(self, name: str, *args: str, env: dict[str, str] | None = None
              ) -> subprocess.Popen:
        """``mpcshare ARGS`` in this interpreter, on this domain (log: HOME/NAME.log)."""
        return self.spawn_argv(name, [sys.executable, "-m", "mpcshare", *args], env)

    def spawn_argv(self, name: str, argv: list[str], env: dict[str, str] | None = None
                   ) -> subprocess.Popen:
        return self.processes.spawn(argv, name, env or self.env)

    def stop(self, proc: subprocess.Popen) -> int | None:
        return self.processes.stop(proc)

    def log(self, name: str) -> str:
        p = self.home / f"{name}.log"
        return p.read_text(errors="replace") if p.exists() else ""

    def close(self) -> None:
        self.processes.close()
        self.dds.close()


@pytest.fixture
def domain(request, tmp_path) -> Iterator[Domain]:
    rng = random.Random(f"{os.getpid()} {request.node.nodeid}")
    d = Domain(free_domain(rng), tmp_path)
    try:
        yield d
    finally:
        d.close()
