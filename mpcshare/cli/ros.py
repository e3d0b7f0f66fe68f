"""``mpcshare ros node|sim|latency``: the shared-control node on ROS 1, a simulated robot.

The commands live in :mod:`mpcshare.ros`; rospy (Debian's ``python3-rospy``) is imported only
when one runs, so ``--help`` and the rest of the command line need no ROS.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any


def strip_ros_args(argv: Sequence[str]) -> list[str]:
    """The command line without ROS's own arguments (``name:=value`` remaps, ``__name:=``).

    rospy reads those from ``sys.argv`` itself (roslaunch appends ``__name`` and ``__log``).
    """
    return [a for a in argv if ":=" not in a]


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``ros node|sim|latency`` to the subcommands."""
    sp = sub.add_parser("ros", help="ROS 1: the shared-control node, a simulated robot")
    rs = sp.add_subparsers(dest="ros_command", parser_class=type(sp), required=True)

    p = rs.add_parser("node", help="the shared-control node (scan, joy, odom in; cmd_vel out)")
    p.add_argument("scenario", nargs="?", default=None,
                   help="platform and parameters (default: ~scenario, else paper-doorway)")
    p.add_argument("--mode", choices=["collaborative", "human", "anm"], default=None,
                   help="who drives (default: ~mode, else collaborative)")
    p.add_argument("--scheme", default=None,
                   help="shared-control scheme (default: ~scheme, else the scenario's)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="override a scenario value, after ~ params (default: none)")
    _add_master_wait(p)
    p.set_defaults(ros_func=_cmd_node)

    p = rs.add_parser("sim", help="a simulated robot: /clock, scan, odom, joy; drives cmd_vel")
    add_sim_arguments(p)
    _add_master_wait(p)
    p.set_defaults(ros_func=_cmd_sim)

    p = rs.add_parser("latency", help="scan -> cmd_vel latency of a running node")
    p.add_argument("--count", type=int, default=300, help="scans to time (default: 300)")
    p.add_argument("--scheme", default="paper",
                   help="the node's scheme: paper, predictive (default: paper)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="also write the timings as JSON (default: none)")
    p.set_defaults(ros_func=_cmd_latency)
    return sp


def add_sim_arguments(p: argparse.ArgumentParser) -> None:
    """The simulated robot's arguments, alike on ROS 1 and ROS 2 (``ros sim``, ``ros2 sim``)."""
    p.add_argument("scenario", help="built-in name or a TOML file")
    p.add_argument("--seed", type=int, default=0, help="the human model's seed (default: 0)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE", help="override a scenario value (default: none)")
    p.add_argument("--wait", type=float, default=1.0,
                   help="lock-step: wall seconds to wait for each cmd_vel (default 1)")
    p.add_argument("--rate", type=float, default=None,
                   help="run F times faster than real time, not in lock-step "
                        "(default: lock-step)")
    p.add_argument("--out", default=None,
                   help="write trajectory.csv and summary.json here (default: none)")
    p.add_argument("--scan-topic", default="scan", help="topic of the scans (default: scan)")


def _add_master_wait(p: argparse.ArgumentParser) -> None:
    from mpcshare.ros.master import MASTER_WAIT

    p.add_argument("--master-wait", type=float, default=MASTER_WAIT, metavar="S",
                   help="seconds to wait for the ROS master to answer at ROS_MASTER_URI "
                        f"(default: {MASTER_WAIT:g}; 0: at once; inf: as long as it takes)")


def handle(args: argparse.Namespace) -> int:
    """Run the chosen ``ros`` subcommand."""
    return int(args.ros_func(args) or 0)


def _cmd_node(args: argparse.Namespace) -> int:
    from mpcshare.errors import InputError
    from mpcshare.ros.node import main_node

    if not args.master_wait >= 0:
        raise InputError("argument", "--master-wait", "must be >= 0 s (inf: wait for ever)")
    return main_node(args.scenario, args.mode, tuple(args.overrides), args.scheme,
                     master_wait=args.master_wait)


def _cmd_sim(args: argparse.Namespace) -> int:
    from mpcshare.errors import InputError
    from mpcshare.ros.sim import main_sim

    if not args.wait > 0:
        raise InputError("argument", "--wait", "must be > 0 s")
    if args.rate is not None and not args.rate > 0:
        raise InputError("argument", "--rate", "must be > 0")
    if not args.master_wait >= 0:
        raise InputError("argument", "--master-wait", "must be >= 0 s (inf: wait for ever)")
    if args.out is not None:  # before the run, not after it
        from mpcshare.targets import check_folder

        check_folder(args.out, "--out")
    return main_sim(args.scenario, tuple(args.overrides), seed=args.seed, wait=args.wait,
                    rate=args.rate, out=args.out, scan_topic=args.scan_topic,
                    master_wait=args.master_wait)


def _cmd_latency(args: argparse.Namespace) -> int:
    from mpcshare.ros.latency import main_latency

    if args.json is not None:  # before the measurement, not after it
        from mpcshare.targets import check_file

        check_file(args.json, "--json")

    return main_latency(args.count, args.json, args.scheme)
