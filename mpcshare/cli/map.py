"""``mpcshare map RECORDING --out MAP.yaml``: an occupancy grid built from a recording."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``map`` to the subcommands."""
    sp = sub.add_parser("map", help="an occupancy grid (map_server YAML + PGM) from a recording")
    sp.add_argument("recording", help="ROS 1 .bag, ROS 2 bag folder, or CARMEN log (.gz)")
    sp.add_argument("--out", required=True, metavar="MAP.yaml",
                    help="the map's YAML file (the PGM is written beside it)")
    sp.add_argument("--resolution", type=float, default=0.05, help="cell size [m] (default: 0.05)")
    sp.add_argument("--scan", default=None,
                    help="scan topic, or CARMEN message (default: the LaserScan topic with "
                         "the most messages)")
    sp.add_argument("--odom", default=None,
                    help="odometry topic, or /tf (default: the Odometry topic, else /tf)")
    sp.add_argument("--max-clear", type=float, default=None, metavar="M",
                    help="longest beam a no-return clears [m] (default: its range_max)")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Build the map and write it whole (PGM first, then the YAML naming it)."""
    from tqdm import tqdm

    from mpcshare.errors import InputError
    from mpcshare.targets import check_file, write_error
    from mpcshare.world.mapping import MapParams, build_map
    from mpcshare.world.maps import resolution_problem, save_map
    from mpcshare.world.recordings import read_recording

    res = args.resolution
    why = resolution_problem(res)  # the limits the map's readers apply
    if why is not None:
        raise InputError("argument", "--resolution", why)
    mc = args.max_clear
    if mc is not None and not (math.isfinite(mc) and mc > 0):
        raise InputError("argument", "--max-clear", f"must be > 0 [m], got {mc}")
    out = Path(args.out)
    if out.suffix not in (".yaml", ".yml"):
        raise InputError(str(out), "--out", "the map's YAML file must end in .yaml or .yml")
    check_file(out, "--out")  # before the mapping, not after it
    check_file(out.with_suffix(".pgm"), "--out")  # the image beside it
    t0 = time.perf_counter()
    rec = read_recording(args.recording, scan=args.scan, odom=args.odom)
    params = MapParams(resolution=float(res), max_clear=mc)
    with tqdm(total=len(rec), unit="scan", desc="map", disable=not sys.stderr.isatty(),
              leave=False) as bar:
        try:
            built = build_map(rec.scans, params, progress=bar.update)
        except ValueError as e:
            what, _, why = str(e).partition(": ")
            raise InputError(str(args.recording),
                             "--resolution" if what == "resolution" else f"({what})",
                             why) from None
    grid = built.grid()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)  # as `run --out` makes its folder
        save_map(grid, out)
    except InputError as e:
        raise InputError(str(out), "--out", e.message) from None
    except OSError as e:
        raise write_error(out, "--out", e) from None
    dt = time.perf_counter() - t0
    print(f"{out}: {grid.width} x {grid.height} cells of {res:g} m from {len(rec)} scans "
          f"({rec.topics.get('scan')}, poses: {rec.pose_source}); "
          f"{int(grid.occupied.sum())} occupied, {int(grid.free.sum())} free; {dt:.1f} s")
    return 0
