"""Helpers of the hostile-input tests: the CLI in-process, as it is or bounded in memory and
time.

(The real entry point in a process of its own, exit status and traceback included, is
``tests/foundation/test_cli.py``'s and ``tests/safety/test_bad_input.py``'s; the tests here
that need processes, two sweeps at once or a signal, start them.)"""

from __future__ import annotations

import contextlib
import io
import resource
import signal
from dataclasses import dataclass
from pathlib import Path

import pytest
from _memory import MEMORY_HEADROOM, address_space  # tests/_memory.py

from mpcshare.cli import main

#: Time limit of a bounded call in [s] (wall time: 10x and more a quiet machine's).
TIME_LIMIT_S = 60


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


def capped(argv: list[str], seconds: float = TIME_LIMIT_S) -> Outcome:
    """``mpcshare ARGV`` in this process, bounded in memory and time.

    An address-space limit of :data:`MEMORY_HEADROOM` above what this process holds (an
    unbounded read or allocation fails with a MemoryError, which escapes ``main``: the test
    fails) and an alarm after ``seconds`` (a hang raises TimeoutError). For the cases whose
    contract is ``main``'s exit code and stderr: a subprocess would add only its second of
    start-up.
    """
    def alarm(signum, frame):
        raise TimeoutError(f"mpcshare {argv[:1]} still running after {seconds} s")

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = address_space() + MEMORY_HEADROOM
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    old = signal.signal(signal.SIGALRM, alarm)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return call(argv)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


class CLI:
    """The CLI as the tests call it: in-process, as it is (:func:`call`) or bounded
    (:func:`capped`)."""

    call = staticmethod(call)
    capped = staticmethod(capped)

    @staticmethod
    def run(*argv: str | Path) -> Outcome:
        """``mpcshare run ARGV`` in-process."""
        return call(["run", *map(str, argv)])


@pytest.fixture(scope="session")
def cli() -> type[CLI]:
    """The CLI (:class:`CLI`)."""
    return CLI
