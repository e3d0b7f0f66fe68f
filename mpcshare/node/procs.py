"""Processes a node's tests and benchmarks start, each in its own session, ended by its id.

:func:`spawn` starts one (its output to a log file, its own process group);
:func:`stop_process` ends it and its group: SIGINT, then SIGTERM, then SIGKILL. ROS 1's
private master (:mod:`mpcshare.ros.master`) and ROS 2's latency bench and tests use both;
:class:`Processes` keeps the ones started for one purpose, to end them all at its close.
"""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

__all__ = ["Processes", "spawn", "stop_process"]


def spawn(argv: Sequence[str], log: str | Path,
          env: Mapping[str, str] | None = None) -> subprocess.Popen:
    """Start ``argv`` in a session of its own, stdout and stderr to the file ``log``."""
    f = open(log, "wb")  # noqa: SIM115 (the child holds it; closed here after the start)
    try:
        return subprocess.Popen(list(argv), env=dict(env) if env is not None else None,
                                stdout=f, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    finally:
        f.close()


def stop_process(proc: subprocess.Popen, timeout: float = 10.0) -> int | None:
    """End ``proc`` and its process group by their id: SIGINT, then SIGTERM, then SIGKILL.

    The process must have been started with ``start_new_session=True`` (its group id is
    its pid). Returns its exit code (None if it could not be reaped).
    """
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            continue
    # Whatever the group still holds (rosout, a child that ignored SIGINT) ends with it.
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        return None


class Processes:
    """The processes started for one purpose (a ROS master's, a test's DDS domain).

    Each has its output in ``HOME/NAME.log``; :meth:`close` ends every one still listed, the
    last started first (a master after its nodes), each by its id.
    """

    def __init__(self, home: str | Path) -> None:
        self.home = Path(home)
        self.procs: list[subprocess.Popen] = []

    def spawn(self, argv: Sequence[str], name: str,
              env: Mapping[str, str] | None = None) -> subprocess.Popen:
        """Start ``argv`` (own session; output to HOME/NAME.log) and keep it."""
        proc = spawn(argv, self.home / f"{name}.log", env)
        self.procs.append(proc)
        return proc

    def stop(self, proc: subprocess.Popen) -> int | None:
        """End one process started here (by its id); its exit code (None if not reaped)."""
        code = stop_process(proc)
        if proc in self.procs:
            self.procs.remove(proc)
        return code

    def close(self) -> None:
        """End every process started here, the last started first."""
        for proc in reversed(list(self.procs)):
            self.stop(proc)
