"""``mpcshare laser fit RECORDING --out FILE.toml`` and ``mpcshare laser presets``.

``fit`` estimates the laser model's keys from a recording (:mod:`mpcshare.world.laser_fit`)
and writes them as a preset: a ``[laser]`` table that ``laser.preset = "FILE.toml"`` in a
scenario uses; ``presets`` lists the built-in ones.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``laser`` (``fit``, ``presets``) to the subcommands."""
    sp = sub.add_parser("laser", help="fit the laser model to a recording; list presets")
    verbs = sp.add_subparsers(dest="laser_command", required=True, parser_class=type(sp))
    fit = verbs.add_parser("fit", help="estimate [laser] from a recording, write a preset")
    fit.add_argument("recording", help="ROS 1 .bag, ROS 2 bag folder, or CARMEN log (.gz)")
    fit.add_argument("--out", required=True, metavar="FILE.toml",
                     help="the preset file to write (a [laser] table)")
    fit.add_argument("--scan", default=None, help="scan topic (or CARMEN message); "
                     "default: found by type")
    fit.add_argument("--max-scans", type=int, default=2000, metavar="N",
                     help="use at most N scans, evenly spaced (default 2000)")
    fit.add_argument("--seed", type=int, default=0,
                     help="seed of the replays that check the fit (default 0)")
    verbs.add_parser("presets", help="the built-in laser presets")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Run ``laser fit`` or ``laser presets``."""
    if args.laser_command == "presets":
        return _presets()
    return _fit(args)


def _presets() -> int:
    from mpcshare.laser_preset import preset_names, read_preset

    for name in preset_names():
        t = read_preset(name)
        print(f"{name}: {t.get('beams', '?')} beams, range {t.get('range_max', '?')} m, "
              f"no return {t.get('no_return', 'inf')}")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from mpcshare.atomic import atomic_write_text
    from mpcshare.errors import InputError
    from mpcshare.laser_preset import preset_to_toml
    from mpcshare.world.laser_fit import CALIBRATION_ROUNDS, MATCHED, fit_laser
    from mpcshare.world.recordings import read_recording

    out = Path(args.out)
    if out.suffix != ".toml":
        raise InputError(str(out), "--out", "a laser preset is a .toml file")
    if out.is_dir():
        raise InputError(str(out), "--out", "is a directory")
    if not out.parent.exists() and str(out.parent) not in ("", "."):
        raise InputError(str(out), "--out", f"no such folder: {out.parent}")
    if not 2 <= args.max_scans <= 1_000_000:
        raise InputError("argument", "--max-scans", f"must be in [2, 10^6], got {args.max_scans}")
    t0 = time.perf_counter()
    rec = read_recording(args.recording, scan=args.scan)
    if len(rec) < 2 or max(len(sc.ranges) for sc in rec.scans) < 3:
        raise InputError(str(args.recording), "(scans)", "a fit needs at least 2 scans of at "
                         "least 3 beams")
    try:  # 5-40 s: a bar of the fit's stages on a terminal
        with tqdm(total=CALIBRATION_ROUNDS + 2, unit="stage", desc="laser fit", leave=False,
                  disable=not sys.stderr.isatty(), dynamic_ncols=True) as bar:
            fit = fit_laser(rec, max_scans=args.max_scans, seed=args.seed,
                            progress=bar.update)
    except (ValueError, ArithmeticError) as e:  # a layout or limits no laser model takes
        msg = str(e).splitlines()
        raise InputError(str(args.recording), "(scans)", "cannot fit the laser model: "
                         + (msg[-2].strip() if len(msg) > 2 else str(e))) from None
    text = preset_to_toml(fit.values, fit_comments(args.recording, rec, fit, MATCHED))
    atomic_write_text(out, text)
    print(f"{out}: [laser] of {len(rec)} scans of {args.recording} "
          f"({rec.topics.get('scan')}); {time.perf_counter() - t0:.1f} s")
    for line in comparison_lines(fit, MATCHED):
        print("  " + line)
    return 0


def comparison_lines(fit: Any, matched: tuple[tuple[str, str], ...]) -> list[str]:
    """One line per matched statistic: the recording's, the fitted model's, their ratio."""
    out = []
    ratios = fit.ratios()
    for _, stat in matched:
        m, s = fit.measured.get(stat), fit.simulated.get(stat)
        r = ratios[stat]
        out.append(f"{stat}: recording {_g(m)}, fitted model {_g(s)}, ratio "
                   f"{'-' if not math.isfinite(r) else f'{r:.2f}'}")
    return out


def _g(v: Any) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v:.4g}"


def fit_comments(source: str, rec: Any, fit: Any, matched: tuple[tuple[str, str], ...]
                 ) -> list[str]:
    """The preset file's header: where it came from and how well it reproduces it."""
    lines = [f"Laser preset fitted by `mpcshare laser fit` from {Path(source).name}",
             f"({rec.format}, {len(rec)} scans, scan topic {rec.topics.get('scan')}).",
             "The recording's statistics against the fitted model replayed on its "
             "geometry (mpcshare.world.laser_fit):"]
    lines += ["  " + s for s in comparison_lines(fit, matched)]
    for key, why in fit.notes.items():
        lines.append(f"{key}: {why}")
    lines.append("Not fitted (no recording labels surfaces): dark_dropout, glass_dropout.")
    return lines
