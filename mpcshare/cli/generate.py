"""``mpcshare generate``: write seeded random scenes as scenario files."""

from __future__ import annotations

import argparse
from typing import Any


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``generate`` to the subcommands."""
    sp = sub.add_parser(
        "generate", help="write seeded random scenes (fields, corridors) as scenario files",
        description="Draw COUNT random scenes of KIND (scene i from "
                    "numpy.random.default_rng(SEED).spawn(COUNT)[i]) and write each as "
                    "OUT/KIND-SEED-i.toml, with OUT/KIND-SEED-i-human-world.toml (the scene "
                    "without the obstacles only the laser sees).")
    sp.add_argument("kind", choices=["field", "corridor"])
    sp.add_argument("--seed", type=int, default=0)
    sp.add_argument("--count", type=int, default=1, help="how many scenes (default 1)")
    sp.add_argument("--driver", choices=["route", "straight"], default="route",
                    help="the person follows a route round what they see, or heads straight")
    sp.add_argument("--shape", choices=["straight", "L", "any"], default="any",
                    help="corridors only: straight, L-shaped or either")
    sp.add_argument("--tremor", type=float, default=0.0,
                    help="the person's tremor RMS, a fraction of full deflection")
    sp.add_argument("--out", required=True, help="folder to write the scenario files into")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Write the scenes; print one line per scene (its file and what is in it)."""
    from pathlib import Path

    from mpcshare.errors import InputError
    from mpcshare.generate import CorridorParams, FieldParams, GenerationError, SceneParams
    from mpcshare.sweep.scenes import write_scenes

    if args.count < 1:
        raise InputError("argument", "--count", "must be >= 1")
    if args.seed < 0:
        raise InputError("argument", "--seed", "must be >= 0")
    if not 0.0 <= args.tremor <= 1.0:
        raise InputError("argument", "--tremor", "must be in [0, 1]")
    if args.kind == "field" and args.shape != "any":
        raise InputError("argument", "--shape", "applies to corridors only")
    scene = SceneParams(tremor_amplitude=args.tremor)
    params = (FieldParams(driver=args.driver, scene=scene) if args.kind == "field" else
              CorridorParams(driver=args.driver, shape=args.shape, scene=scene))
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "--out", "not a folder")
    try:
        files = write_scenes(out, args.kind, args.count, args.seed, params)
    except GenerationError as e:
        raise InputError("argument", args.kind, str(e)) from None
    except OSError as e:
        raise InputError(str(out), "--out", e.strerror or "cannot write") from None
    from mpcshare.scenario import load_scenario

    for f in files:
        print(f"{f.path}: {load_scenario(f.path).description}")
    return 0
