"""``mpcshare ros node|sim`` with no ROS master: one line naming it, never rospy's endless wait.

Issue 23 defect 1: with nothing at ``ROS_MASTER_URI`` the node printed rospy's "Unable to
register with master node ... will keep trying" and waited for ever, without checking its
arguments; Ctrl-C then gave an 18-line ``ROSInitException`` traceback, and a private
parameter (``_safety/joystick_timeout:=abc``) gave ``error: (system): (os): Connection
refused``. No master is started here: ``ROS_MASTER_URI`` points at a free loopback port.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from mpcshare.ros.master import free_port

#: Generous bound for a command that should end at once [s] (a quiet machine: about 2 s).
PATIENCE = 60.0


def _no_master_env(tmp_path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_MASTER_URI=f"http://127.0.0.1:{free_port()}", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path), ROS_LOG_DIR=str(tmp_path / "log"))
    env.pop("ROS_HOSTNAME", None)
    return env


def _run(env, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mpcshare", *args], env=env,
                          capture_output=True, text=True, timeout=PATIENCE,
                          stdin=subprocess.DEVNULL)


@pytest.mark.parametrize("command", [["ros", "node"], ["ros", "sim", "paper-doorway"]])
@pytest.mark.parametrize("extra", [[], ["_safety/joystick_timeout:=abc"]])
def test_defect_01_no_master_is_one_line_naming_it(tmp_path, command, extra):
    """On main: rospy's retry loop for ever (the test's timeout), or the '(os)' line."""
    env = _no_master_env(tmp_path)
    proc = _run(env, *command, "--master-wait", "0", *extra)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.splitlines() == [
        f"error: ROS_MASTER_URI: (master): no ROS master answers at {env['ROS_MASTER_URI']} "
        "(asked at once; start roscore, set ROS_MASTER_URI, or wait longer with "
        "--master-wait)"], proc.stderr


def test_defect_01_the_default_wait_ends_and_says_how_long(tmp_path):
    """Without the flag the node waits the stated time (MASTER_WAIT), then says so."""
    from mpcshare.ros.master import MASTER_WAIT

    proc = _run(_no_master_env(tmp_path), "ros", "node")
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert f"(asked for {MASTER_WAIT:g} s;" in line


@pytest.mark.parametrize("args, start", [
    (["ros", "node", "nope.toml"], "error: nope.toml: (file): no such file"),
    (["ros", "node", "--set", "sim.tmax=1"], "error: --set: sim.tmax: unknown key"),
    (["ros", "node", "--scheme", "nope"], "error: argument: --scheme: unknown scheme"),
    (["ros", "sim", "paper-doorway", "--set", "sim.tmax=1"], "error: --set: sim.tmax:"),
])
def test_defect_01_arguments_are_checked_before_the_master(tmp_path, args, start):
    """On main these waited for the master for ever before looking at the arguments."""
    proc = _run(_no_master_env(tmp_path), *args)
    assert proc.returncode == 2, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith(start), line
