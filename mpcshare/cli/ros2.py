"""``mpcshare ros2 node|sim|latency``: the shared-control node on ROS 2 (DDS), a simulated robot.

The commands live in :mod:`mpcshare.ros2`; the ``cyclonedds`` extra (``pip install
mpcshare[ros2]``) is imported only when one runs, so ``--help`` needs no DDS. ROS's own
arguments (``--ros-args -p NAME:=VALUE --params-file FILE -r FROM:=TO``) are taken out of
the command line before it is parsed (:func:`split_ros_args`) and read by
:mod:`mpcshare.ros2.args`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from mpcshare.cli.ros import add_sim_arguments

_ROS_ARGS = ("ROS 2 arguments after --ros-args: -p NAME:=VALUE (any node or scenario "
             "parameter, use_sim_time), --params-file FILE.yaml, -r FROM:=TO (also __ns:=/NS, "
             "__node:=NAME)")


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(the command's own arguments, ROS's) of a command line (rcl's ``--ros-args ... --``)."""
    from mpcshare.ros2.args import split_ros_args as split

    return split(argv)


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``ros2 node|sim|latency`` to the subcommands."""
    sp = sub.add_parser("ros2", help="ROS 2 (DDS): the shared-control node, a simulated robot")
    rs = sp.add_subparsers(dest="ros2_command", parser_class=type(sp), required=True)

    p = rs.add_parser("node", help="the shared-control node (scan, joy, odom in; cmd_vel out)",
                      epilog=_ROS_ARGS)
    p.add_argument("scenario", nargs="?", default=None,
                   help="platform and parameters (default: the scenario parameter, else "
                        "paper-doorway)")
    p.add_argument("--mode", choices=["collaborative", "human", "anm"], default=None,
                   help="who drives (default: the mode parameter, else collaborative)")
    p.add_argument("--scheme", default=None,
                   help="shared-control scheme (default: the scheme parameter, else the "
                        "scenario's)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="KEY=VALUE",
                   help="override a scenario value, after parameters (default: none)")
    p.set_defaults(ros2_func=_cmd_node)

    p = rs.add_parser("sim", help="a simulated robot: /clock, scan, odom, joy; drives cmd_vel",
                      epilog=_ROS_ARGS)
    add_sim_arguments(p)
    p.set_defaults(ros2_func=_cmd_sim)

    p = rs.add_parser("latency", help="scan -> cmd_vel latency of the node through DDS")
    p.add_argument("--count", type=int, default=300, help="scans measured (default 300)")
    p.add_argument("--scheme", default="paper", help="the node's scheme (default paper)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="also write the result here (default: none)")
    p.set_defaults(ros2_func=_cmd_latency)
    return sp


def handle(args: argparse.Namespace) -> int:
    """Run the chosen ``ros2`` subcommand."""
    return int(args.ros2_func(args) or 0)


def _ros(args: argparse.Namespace) -> Any:
    from mpcshare.ros2.args import parse_ros_args

    return parse_ros_args(getattr(args, "ros_args", []))


def _import() -> None:
    from mpcshare.errors import InputError

    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise InputError("cyclonedds", "(import)", "ROS 2 needs the cyclonedds extra: "
                         "pip install 'mpcshare[ros2]'") from None


def _cmd_node(args: argparse.Namespace) -> int:
    _import()
    from mpcshare.ros2.node import main_node

    return main_node(_ros(args), args.scenario, args.mode, tuple(args.overrides), args.scheme)


def _cmd_sim(args: argparse.Namespace) -> int:
    from mpcshare.errors import InputError

    if not args.wait > 0:
        raise InputError("argument", "--wait", "must be > 0 s")
    if args.rate is not None and not args.rate > 0:
        raise InputError("argument", "--rate", "must be > 0")
    if args.out is not None:  # before the run, not after it
        from mpcshare.targets import check_folder

        check_folder(args.out, "--out")
    _import()
    from mpcshare.ros2.sim import main_sim

    ros = _ros(args)
    if ros.node_name == "shared_control":
        ros.node_name = "mpcshare_sim"
    return main_sim(ros, args.scenario, tuple(args.overrides), seed=args.seed,
                    wait=args.wait, rate=args.rate, out=args.out, scan_topic=args.scan_topic)


def _cmd_latency(args: argparse.Namespace) -> int:
    if args.json is not None:  # before the measurement, not after it
        from mpcshare.targets import check_file

        check_file(args.json, "--json")
    _import()
    from mpcshare.ros2.latency import main_latency

    return main_latency(args.count, args.json, args.scheme)
