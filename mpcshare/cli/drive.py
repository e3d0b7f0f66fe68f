"""``mpcshare drive``: drive a scenario yourself, joystick or keyboard (:mod:`mpcshare.drive`)."""

from __future__ import annotations

import argparse
from typing import Any

from mpcshare.cli._common import add_run_args, run_spec
from mpcshare.errors import InputError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``drive`` to the subcommands."""
    sp = sub.add_parser("drive", help="drive a scenario yourself (joystick or keyboard)")
    add_run_args(sp)
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--joystick", type=int, default=None, metavar="N",
                   help="drive with joystick N (default: the first joystick, else the keys)")
    g.add_argument("--keyboard", action="store_true", help="drive with the arrow keys")
    sp.add_argument("--record", default=None, metavar="FILE",
                    help="write the session as JSON Lines to FILE (default: none)")
    sp.add_argument("--steps", type=int, default=None, help=argparse.SUPPRESS)  # unpaced
    return sp


def _pick_source(args: argparse.Namespace, deadzone: float) -> Any:
    from mpcshare.drive.joystick import JoystickSource, KeyboardSource, import_pygame

    if getattr(args, "joystick", None) is not None:
        return JoystickSource.open(int(args.joystick), deadzone=deadzone)
    if getattr(args, "keyboard", False):
        return KeyboardSource()
    pg = import_pygame()
    try:
        pg.joystick.init()
        n = pg.joystick.get_count()
    except pg.error:
        n = 0
    if n > 0:
        return JoystickSource.open(0, deadzone=deadzone)
    return KeyboardSource()


def handle(args: argparse.Namespace) -> int:
    """Drive a scenario with a joystick or the keyboard."""
    from mpcshare.drive import drive_session
    from mpcshare.drive.record import check_writable
    from mpcshare.runner import describe, run_label

    spec = run_spec(args)
    steps = getattr(args, "steps", None)
    if steps is not None and steps < 0:
        raise InputError("argument", "--steps", "must be >= 0")
    if args.record is not None:
        check_writable(args.record)
    sc = spec.load()  # bad scenario or arguments: an error before any device is opened
    source = _pick_source(args, deadzone=sc.human.deadzone)
    # --steps (hidden: the tests' N steps and done) runs unpaced, as fast as it computes: the
    # pace (one step per T) is for a person at the stick, and is tested on drive_session.
    out = drive_session(spec, source, steps=steps, record=args.record, window=True,
                        realtime=steps is None, hold=steps is None)
    s = out.summary
    rt = out.realtime()
    pace = (f"; real time: mean period {1e3 * rt['mean_period_s']:.1f} ms for T = "
            f"{1e3 * sc.sim.T:.0f} ms, {rt['late_steps']} late steps"
            if rt["mean_period_s"] is not None else "")
    rec = f"; recording in {args.record}" if args.record else ""
    print(f"{run_label(s, out.header['source'])}: "
          f"{describe(s)} after {s['steps']} steps ({s['sim_time_s']:.1f} s){pace}{rec}")
    return 0
