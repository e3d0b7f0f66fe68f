"""A private ROS master on loopback, and the processes around it, ended by their ids.

For tests and benchmarks: :func:`free_port` asks the kernel for a free TCP port on
127.0.0.1, :class:`RosMaster` runs ``roscore -p PORT`` there (its own log folder, its own
session, so that the master, rosout and their children are one process group) and
:func:`ros_env` is the environment a process needs to join it. Nothing here talks to
another host: ``ROS_MASTER_URI`` and ``ROS_IP`` are loopback.
"""

from __future__ import annotations

import os
import socket
import subprocess
import time
import xmlrpc.client
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from mpcshare.node.procs import Processes, stop_process

__all__ = ["MASTER_WAIT", "RosMaster", "free_port", "master_uri", "require_master", "ros_env",
           "stop_process"]

#: How long ``mpcshare ros node|sim`` wait for the master to answer before they say it does
#: not [s]: roslaunch starts the master first; a master started by hand gets this long.
MASTER_WAIT = 10.0
#: The master rospy reads when ``ROS_MASTER_URI`` is not set.
DEFAULT_MASTER_URI = "http://localhost:11311"


def master_uri() -> str:
    """The master a node joins: ``ROS_MASTER_URI``, else ROS's default."""
    return os.environ.get("ROS_MASTER_URI") or DEFAULT_MASTER_URI


class _Timeout(xmlrpc.client.Transport):
    """An XML-RPC transport whose connections give up after ``timeout`` seconds."""

    def __init__(self, timeout: float) -> None:
        super().__init__()
        self.timeout = timeout

    def make_connection(self, host: Any) -> Any:
        conn = super().make_connection(host)
        conn.timeout = self.timeout
        return conn


def master_answers(uri: str, timeout: float = 1.0) -> bool:
    """Whether a ROS master answers ``getPid`` at ``uri`` within ``timeout`` seconds."""
    try:
        proxy = xmlrpc.client.ServerProxy(uri, transport=_Timeout(timeout))
        code, _, _ = proxy.getPid("/mpcshare_probe")
        return code == 1
    except (OSError, xmlrpc.client.Error, ValueError):
        return False


def require_master(wait: float = MASTER_WAIT) -> str:
    """The master's URI once it answers; an :class:`InputError` if none does within ``wait``.

    Asked every 0.2 s; ``wait`` 0 asks once, ``inf`` asks until one answers (rospy's own
    behaviour, which otherwise retries for ever and says so only in a log line).
    """
    from mpcshare.errors import InputError

    uri = master_uri()
    t_end = time.monotonic() + wait
    while not master_answers(uri):
        if time.monotonic() >= t_end:
            waited = "at once" if wait == 0 else f"for {wait:g} s"
            raise InputError("ROS_MASTER_URI", "(master)", f"no ROS master answers at {uri} "
                             f"(asked {waited}; start roscore, set ROS_MASTER_URI, or wait "
                             "longer with --master-wait)")
        time.sleep(0.2)
    return uri


def free_port() -> int:
    """A TCP port on 127.0.0.1 that was free a moment ago (the kernel's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def ros_env(port: int, home: str | Path, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a process on the master at ``127.0.0.1:port``.

    ``home`` receives ROS's logs (``ROS_HOME``, ``ROS_LOG_DIR``).
    """
    env = dict(os.environ if base is None else base)
    env.update(
        ROS_MASTER_URI=f"http://127.0.0.1:{port}",
        ROS_IP="127.0.0.1",
        ROS_HOME=str(home),
        ROS_LOG_DIR=str(Path(home) / "log"),
        PYTHONUNBUFFERED="1",
    )
    env.pop("ROS_HOSTNAME", None)
    return env


class RosMaster(Processes):
    """``roscore`` on a free loopback port, for the duration of a ``with`` block.

    The master and every process started on it (:meth:`spawn`) are ended by their ids at
    the block's end, the master last.

    Parameters
    ----------
    home : str or Path
        Folder for ROS's logs and the processes' output files.
    timeout : float
        How long to wait for the master to answer [s] (it takes ~1 s on a quiet machine).
    """

    def __init__(self, home: str | Path, timeout: float = 30.0) -> None:
        super().__init__(home)
        self.timeout = float(timeout)
        self.port = 0

    @property
    def uri(self) -> str:
        """The master's XML-RPC address."""
        return f"http://127.0.0.1:{self.port}"

    def env(self) -> dict[str, str]:
        """The environment of a process on this master."""
        return ros_env(self.port, self.home)

    def set_param(self, name: str, value: object) -> None:
        """Set a parameter on the master (e.g. ``/use_sim_time``) before nodes start."""
        code, msg, _ = xmlrpc.client.ServerProxy(self.uri).setParam("/mpcshare_test", name,
                                                                     value)
        if code != 1:
            raise RuntimeError(f"setParam {name}: {msg}")

    def _online(self) -> bool:
        try:
            code, _, _ = xmlrpc.client.ServerProxy(self.uri).getPid("/probe")
            return code == 1
        except OSError:
            return False

    def start(self) -> RosMaster:
        """Start roscore; retry on another port if the chosen one was taken meanwhile."""
        self.home.mkdir(parents=True, exist_ok=True)
        for _ in range(3):
            self.port = free_port()
            proc = self.spawn(["roscore", "-p", str(self.port)], "roscore")
            t_end = time.monotonic() + self.timeout
            while time.monotonic() < t_end and proc.poll() is None:
                if self._online():
                    return self
                time.sleep(0.1)
            self.stop(proc)
        raise RuntimeError(f"roscore did not come up (see {self.home}/roscore.log)")

    def spawn(self, argv: Sequence[str], name: str,
              env: Mapping[str, str] | None = None) -> subprocess.Popen:
        """Start a process on this master (own session; output to HOME/NAME.log)."""
        return super().spawn(argv, name, env if env else self.env())

    def __enter__(self) -> RosMaster:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()
