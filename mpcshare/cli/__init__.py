"""The ``mpcshare`` command line.

Subcommands: ``scenarios``, ``run``, ``figures``, ``sweep``, ``bench``, ``drive``, ``replay``,
``ros``, ``ros2``, ``generate``, ``map``, ``assess``, ``laser``.
Bad input of any kind is one line ``error: FILE: KEY: message`` on stderr and exit code 2;
a run that ends in a collision is an outcome, not an error (exit 0).

Each subcommand is one module of this package (``mpcshare/cli/<name>.py``) with two
functions: ``add_parser(subparsers)``, which adds its parser, and ``handle(args) -> int``,
which runs it (and imports what it needs when it runs, so ``--help`` stays quick).
Registering a new subcommand is one line in :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import functools
import importlib
import sys
from collections.abc import Callable, Sequence

from mpcshare.errors import InputError

#: The subcommands, in the order ``--help`` lists them: module names in this package.
COMMANDS: tuple[str, ...] = (
    "scenarios",
    "run",
    "figures",
    "bench",
    "sweep",
    "drive",
    "replay",
    "ros",
    "ros2",
    "generate",
    "map",
    "assess",
    "laser",
)


#: What ``mpcshare --help`` says first (plain text: the help does not render reST).
DESCRIPTION = ("mpcshare: collaborative shared control of a mobile platform (a joystick and "
               "a laser-based navigation module), the paper's three layers in simulation, on "
               "recordings and on ROS. `mpcshare COMMAND --help` gives each command's options "
               "and defaults.")


class _Parser(argparse.ArgumentParser):
    """argparse that reports a usage problem as one ``error:`` line, exit 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        prog = self.prog.split()[-1] if " " in self.prog else "mpcshare"
        raise InputError("argument", prog, message)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand (one per module in :data:`COMMANDS`)."""
    parser = _Parser(prog="mpcshare", description=DESCRIPTION)
    from mpcshare import __version__

    parser.add_argument("--version", action="version", version=f"mpcshare {__version__}")
    sub = parser.add_subparsers(dest="command", parser_class=_Parser, required=True)
    for name in COMMANDS:
        mod = importlib.import_module(f"{__name__}.{name}")
        sp = mod.add_parser(sub)
        sp.set_defaults(func=mod.handle)
    return parser


@functools.cache
def _parser() -> argparse.ArgumentParser:
    """:func:`build_parser`'s parser, built once per process, which :func:`main` parses with.

    Building every subcommand's parser costs about 7 ms of CPU (argparse looks up a
    translation for each help string), more than the whole of a call that fails on its
    first check; in-process callers (the hostile-input tests: thousands of calls) pay it
    once. Parsing leaves the parser as it was (each call gets a fresh namespace), and no
    parser reads anything at build time that a later call could see changed.
    """
    return build_parser()


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the console script; returns the exit code."""
    try:
        argv = list(argv) if argv is not None else sys.argv[1:]
        if argv[:1] == ["ros"]:  # rospy reads its own name:=value arguments from sys.argv
            from mpcshare.cli.ros import strip_ros_args

            argv = strip_ros_args(argv)
        ros_args: list[str] = []
        if argv[:1] == ["ros2"]:  # ROS 2's --ros-args ... [--] are read by mpcshare.ros2
            from mpcshare.cli.ros2 import split_ros_args

            argv, ros_args = split_ros_args(argv)
        args = _parser().parse_args(argv)
        args.ros_args = ros_args
        func: Callable[[argparse.Namespace], int] = args.func
        return int(func(args) or 0)
    except InputError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except ValueError as e:
        if "null byte" not in str(e):
            raise  # a bug, not bad input: its traceback is wanted
        print("error: argument: (path): a path cannot hold a NUL character", file=sys.stderr)
        return 2
    except OSError as e:  # the system refused a path or a write no check foresaw: one line
        where = e.filename if isinstance(e.filename, str) else "(system)"
        print(f"error: {InputError(where[:200], '(os)', e.strerror or str(e))}",
              file=sys.stderr)
        return 2
