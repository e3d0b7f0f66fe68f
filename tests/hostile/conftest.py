"""Helpers of the hostile-input tests: the CLI in-process and in a bounded subprocess."""

from __future__ import annotations

import contextlib
import io
import os
import resource
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from mpcshare.cli import main

#: Address-space limit of a bounded subprocess in [bytes]: far above a run's needs (~0.6 GB
#: with numpy, scipy, casadi loaded), far below what an unbounded allocation asks for.
SUBPROCESS_MEMORY = 3 << 30
#: Time limit of a bounded subprocess in [s] (CPU seconds, and 4x that of wall time).
SUBPROCESS_CPU_S = 60


@dataclass
class Outcome:
    """What one CLI call did: exit code, standard output and standard error."""

    rc: int
    out: str
    err: str

    def error_line(self) -> str:
        """The one ``error:`` line of a failed call (asserting there is exactly one)."""
        lines = self.err.splitlines()
        assert len(lines) == 1, self.err
        assert lines[0].startswith("error: "), self.err
        assert "Traceback" not in self.err, self.err
        return lines[0]


def call(argv: list[str]) -> Outcome:
    """``mpcshare ARGV`` in this process (``mpcshare.cli.main``), output captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main([str(a) for a in argv])
    return Outcome(rc, out.getvalue(), err.getvalue())


def _limits() -> None:  # pragma: no cover - runs in the child
    resource.setrlimit(resource.RLIMIT_AS, (SUBPROCESS_MEMORY, SUBPROCESS_MEMORY))
    resource.setrlimit(resource.RLIMIT_CPU, (SUBPROCESS_CPU_S, SUBPROCESS_CPU_S))


def bounded(argv: list[str], cwd: Path | None = None, **env: str) -> Outcome:
    """``python -m mpcshare ARGV`` in a subprocess with memory and time limits."""
    e = {**os.environ, "MPLBACKEND": "Agg", **env}
    p = subprocess.run([sys.executable, "-m", "mpcshare", *map(str, argv)], cwd=cwd,
                       capture_output=True, text=True, timeout=4 * SUBPROCESS_CPU_S,
                       preexec_fn=_limits, env=e)
    return Outcome(p.returncode, p.stdout, p.stderr)


class CLI:
    """The CLI as the tests call it: in-process, or in a bounded subprocess."""

    call = staticmethod(call)
    bounded = staticmethod(bounded)

    @staticmethod
    def run(*argv: str | Path) -> Outcome:
        """``mpcshare run ARGV`` in-process."""
        return call(["run", *map(str, argv)])


@pytest.fixture(scope="session")
def cli() -> type[CLI]:
    """The CLI (:class:`CLI`)."""
    return CLI
