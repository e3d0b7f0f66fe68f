"""``mpcshare figures``: regenerate the paper's figures from fresh runs.

Runs every ``experiments/fig*.py`` (each has ``main(out_dir, quick) -> section``) and writes
``figures/README.md`` from their sections (``experiments/report.py``).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path
from typing import Any

from mpcshare.errors import InputError


def add_parser(sub: Any) -> argparse.ArgumentParser:
    """Add ``figures`` to the subcommands."""
    sp = sub.add_parser("figures", help="regenerate the paper's figures from fresh runs")
    sp.add_argument("--out", default="figures", help="output folder (default: figures)")
    sp.add_argument("--quick", action="store_true", help="fewer trials (for tests)")
    sp.add_argument("--only", action="append", default=None, metavar="NAME",
                    help="run only this experiment, e.g. fig6 (repeatable; default: all)")
    return sp


def find_experiments_dir() -> Path:
    """The repository's ``experiments/`` folder (next to the package, or in the cwd)."""
    here = Path(__file__).resolve().parents[2] / "experiments"
    for cand in (Path.cwd() / "experiments", here):
        if cand.is_dir() and any(cand.glob("fig*.py")):
            return cand
    raise InputError("experiments", "(folder)", "no experiments/ folder with fig*.py found "
                     "(run from the repository, or install it editable)")


def load_experiment(path: Path) -> Any:
    """Import one experiment script by path (they are scripts, not a package)."""
    spec = importlib.util.spec_from_file_location(f"mpcshare_experiment_{path.stem}", path)
    if spec is None or spec.loader is None:
        raise InputError(str(path), "(file)", "cannot import")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def handle(args: argparse.Namespace) -> int:
    """Run every ``experiments/fig*.py`` and write figures/README.md."""
    from mpcshare.targets import check_folder, write_error

    exp_dir = find_experiments_dir()
    # in the figures' order (fig6 .. fig10), not the names' (fig10 before fig6)
    scripts = sorted(exp_dir.glob("fig*.py"),
                     key=lambda p: (int("".join(c for c in p.stem[3:].split("_")[0]
                                                if c.isdigit()) or 0), p.stem))
    if args.only is not None and not all(o.strip() for o in args.only):
        raise InputError("argument", "--only", "an empty name, which every experiment "
                         "matches: name one (fig6, fig9, ...)")
    if args.only:
        scripts = [p for p in scripts if any(o in p.stem for o in args.only)]
        if not scripts:
            raise InputError("argument", "--only", f"no experiment matches {args.only}")
    out = check_folder(args.out, "--out")  # before minutes of runs, and before creating it
    quick = bool(getattr(args, "quick", False))
    sections = []
    t0 = time.perf_counter()
    try:
        out.mkdir(parents=True, exist_ok=True)
        for p in scripts:
            t1 = time.perf_counter()
            section = load_experiment(p).main(out, quick=quick)
            print(f"{p.stem}: {time.perf_counter() - t1:.1f} s", file=sys.stderr)
            if section:
                sections.append(section)
        load_experiment(exp_dir / "report.py").write_readme(out, sections, quick=quick)
    except OSError as e:  # a full disk: each file is written whole or not at all
        raise write_error(out, "--out", e) from None
    print(f"figures written to {out}/ in {time.perf_counter() - t0:.1f} s")
    return 0
