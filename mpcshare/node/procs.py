"""Processes a node's tests and benchmarks start, each in its own session, ended by its id.

:func:`spawn` starts one (its output to a log file, its own process group);
:func:`stop_process` ends it and its group: SIGINT, then SIGTERM, then SIGKILL. ROS 1's
private master (:mod:`mpcshare.ros.master`) and ROS 2's latency bench and tests use both.
"""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path

__all__ = ["spawn", "stop_process"]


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
