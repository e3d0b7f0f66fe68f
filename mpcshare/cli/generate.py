"""``mpcshare generate``: write seeded random scenes as scenario files."""

from __future__ import annotations

import argparse
import dataclasses
from typing import Any

#: Most scenes one call writes (each is two files and a validated route): far more than a
#: study draws, far fewer than would fill a disk or hold every generator in memory.
MAX_COUNT = 10_000


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``generate`` to the subcommands."""
    sp = sub.add_parser(
        "generate", help="write seeded random scenes (fields, corridors, two-perception) as "
                         "scenario files",
        description="Draw COUNT random scenes of KIND (scene i from "
                    "numpy.random.default_rng(SEED).spawn(COUNT)[i]) and write each as "
                    "OUT/KIND-SEED-i.toml, with OUT/KIND-SEED-i-human-world.toml (the scene "
                    "without the obstacles only the laser sees).")
    sp.add_argument("kind", choices=["field", "corridor", "two-perception"],
                    help="two-perception: a laser-only box on the person's way and a hazard "
                         "only the person sees beside or across the laser's detour")
    sp.add_argument("--seed", type=int, default=0,
                    help="seed of the scenes' generator (default: 0)")
    sp.add_argument("--count", type=int, default=1,
                    help=f"how many scenes, at most {MAX_COUNT} (default: 1)")
    sp.add_argument("--driver", choices=["route", "straight"], default=None,
                    help="fields and corridors: the person follows a route round what they "
                         "see, or heads straight (default route)")
    sp.add_argument("--shape", choices=["straight", "L", "any"], default=None,
                    help="corridors only: straight, L-shaped or either (default any)")
    sp.add_argument("--tremor", type=float, default=0.0,
                    help="the person's tremor RMS, a fraction of full deflection (default 0)")
    for flag, values in (("layout", ("open", "corridor", "doorway", "L")),
                         ("hazard", ("hole", "drop-off", "stairwell", "kerb")),
                         ("placement", ("beside", "across")), ("side", ("left", "right"))):
        sp.add_argument(f"--{flag}", choices=[*values, "any"], default="any",
                        help=f"two-perception only: the {flag} (default any: drawn per scene)")
    sp.add_argument("--out", required=True, help="folder to write the scenario files into")
    return sp


def handle(args: argparse.Namespace) -> int:
    """Write the scenes; print one line per scene (its file and what is in it)."""
    import os

    from mpcshare.errors import InputError
    from mpcshare.generate import GenerationError, SceneParams
    from mpcshare.sweep.scenes import write_scenes
    from mpcshare.targets import check_folder

    if not 1 <= args.count <= MAX_COUNT:  # before any work: spawn(n) alone holds n generators
        raise InputError("argument", "--count", f"must be in [1, {MAX_COUNT}], got {args.count}")
    if args.seed < 0:
        raise InputError("argument", "--seed", "must be >= 0")
    if not 0.0 <= args.tremor <= 1.0:
        raise InputError("argument", "--tremor", "must be in [0, 1]")
    scene = SceneParams(tremor_amplitude=args.tremor)
    params = _params(args, scene)
    if os.path.isfile(args.out):  # (never raises: a bad path is check_folder's to say)
        raise InputError(args.out, "--out", "not a folder")
    out = check_folder(args.out, "--out")  # before the first scene, not after it
    from mpcshare.scenario import load_scenario

    def said(f: Any) -> None:  # each scene as it is written, not all at the end
        print(f"{f.path}: {load_scenario(f.path).description}", flush=True)

    try:
        write_scenes(out, args.kind, args.count, args.seed, params, on_file=said)
    except GenerationError as e:
        raise InputError("argument", args.kind, str(e)) from None
    except OSError as e:
        raise InputError(str(out), "--out", e.strerror or "cannot write") from None
    return 0


def _params(args: argparse.Namespace, scene: Any) -> Any:
    """The generator's parameters of ``args.kind``; a flag of another kind is an error."""
    from mpcshare.errors import InputError
    from mpcshare.generate import CorridorParams, FieldParams
    from mpcshare.generate.two_perception import TwoPerceptionParams

    two = ("layout", "hazard", "placement", "side")
    if args.kind == "field" and args.shape is not None:
        raise InputError("argument", "--shape", "applies to corridors only")
    if args.kind == "two-perception":
        for flag in ("driver", "shape"):
            if getattr(args, flag) is not None:
                raise InputError("argument", f"--{flag}", "applies to fields and corridors only")
        return TwoPerceptionParams(scene=dataclasses.replace(
            TwoPerceptionParams().scene, tremor_amplitude=scene.tremor_amplitude),
            **{k: getattr(args, k) for k in two})
    for flag in two:
        if getattr(args, flag) != "any":
            raise InputError("argument", f"--{flag}", "applies to two-perception scenes only")
    driver = args.driver or "route"
    if args.kind == "field":
        return FieldParams(driver=driver, scene=scene)
    return CorridorParams(driver=driver, shape=args.shape or "any", scene=scene)
