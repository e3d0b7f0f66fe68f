"""Runs as a user sees them: ``mpcshare run``, ``mpcshare figures`` and :func:`run_trial`.

``mpcshare run SCENARIO --out DIR`` writes ``DIR/trace.csv`` (one row per step, the columns
of :class:`~mpcshare.loop.StepRecord`) and ``DIR/summary.json`` (:func:`summarize`). Both are
written to a temporary file in DIR and renamed, so an interrupted run leaves either no
output or a complete one.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import io
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.loop import MODES, TRACE_COLUMNS, Loop, RunResult, make_loop
from mpcshare.scenario import load_scenario
from mpcshare.sequencer import BackendNotFound

#: The keys of summary.json, in order (a contract: other tools read them).
SUMMARY_KEYS = (
    "scenario", "mode", "seed", "termination", "reached_goal", "collided", "fell", "steps",
    "sim_time_s", "wall_time_s", "min_clearance_m", "path_length_m", "mean_alpha",
    "max_alpha", "correction_fraction", "final_pose", "sequencer",
)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def summarize(res: RunResult, final_pose: Sequence[float]) -> dict[str, Any]:
    """The summary of a run (``summary.json``).

    ``min_clearance_m`` is the least distance from the footprint to a positive obstacle over
    the run (0 on contact); ``correction_fraction`` the fraction of steps in the correction
    phase; ``mean_alpha`` / ``max_alpha`` over all steps.
    """
    recs = res.records
    n = len(recs)
    alpha = np.array([r.alpha for r in recs]) if n else np.zeros(0)
    xy = np.array([[r.x, r.y] for r in recs] + [list(final_pose[:2])])
    path = float(np.sum(np.hypot(*np.diff(xy, axis=0).T))) if len(xy) > 1 else 0.0
    clear = [r.clearance for r in recs]
    if res.termination == "collision":
        clear.append(0.0)
    solve = np.array([r.solve_us for r in recs]) if n else np.zeros(1)
    sim_time = n * res.scenario.sim.T
    out: dict[str, Any] = {
        "scenario": res.scenario.name,
        "mode": res.mode,
        "seed": res.seed,
        "termination": res.termination,
        "reached_goal": res.termination == "goal",
        "collided": res.termination == "collision",
        "fell": res.termination == "fall",
        "steps": n,
        "sim_time_s": sim_time,
        "wall_time_s": res.wall_time_s,
        "min_clearance_m": _finite(min(clear)) if clear else None,
        "path_length_m": path,
        "mean_alpha": float(alpha.mean()) if n else 0.0,
        "max_alpha": float(alpha.max()) if n else 0.0,
        "correction_fraction": (
            float(np.mean([r.phase == "correction" for r in recs])) if n else 0.0
        ),
        "final_pose": [float(v) for v in final_pose],
        "sequencer": {
            "backend": res.backend,
            "horizon": res.horizon,
            "fallbacks": res.fallbacks,
            "solve_us_median": float(np.median(solve)),
            "solve_us_p99": float(np.percentile(solve, 99)),
        },
    }
    if res.hit is not None:
        out["hit"] = res.hit
    if res.fault is not None:
        out["fault"] = res.fault
    if res.protective_stops is not None:  # the protective stop is on
        out["protective_stops"] = res.protective_stops
    return out


def simulate(
    scenario: str,
    mode: str = "collaborative",
    seed: int = 0,
    overrides: Sequence[str] = (),
    backend: str | None = None,
    horizon: int | None = None,
) -> tuple[Loop, RunResult, dict[str, Any]]:
    """Load, run and summarise one scenario; bad input raises :class:`InputError`."""
    if mode not in MODES:
        raise InputError("argument", "--mode", f"must be one of {', '.join(MODES)}")
    sc = load_scenario(scenario, list(overrides))
    try:
        loop = make_loop(sc, mode=mode, seed=seed, backend=backend, horizon=horizon)
    except BackendNotFound as e:  # names the pip requirement
        raise InputError("argument", "--sequencer", str(e)) from None
    except (ImportError, KeyError, ValueError) as e:
        raise InputError(sc.source, "(scenario)", str(e)) from None
    res = loop.run()
    return loop, res, summarize(res, loop.pose.tolist())


def run_trial(
    scenario: str,
    mode: str = "collaborative",
    seed: int = 0,
    overrides: Sequence[str] = (),
    backend: str | None = None,
    horizon: int | None = None,
) -> dict[str, Any]:
    """Run one trial and return its summary (exactly ``summary.json``): the sweep's unit."""
    return simulate(scenario, mode, seed, overrides, backend, horizon)[2]


class OutputError(OSError):
    """Writing an output file failed; ``filename`` is the file that was being written."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _write_temp(path: Path, text: str) -> str:
    """Write ``text`` to a new temporary file beside ``path``; return its name."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # the mode open() would give, not mkstemp's 0600
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a file whole or not at all (a temporary file in the same folder, renamed)."""
    path = Path(path)
    tmp = _write_temp(path, text)
    try:
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def trace_csv(res: RunResult) -> str:
    """The run's records as CSV text with a header of :data:`TRACE_COLUMNS`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(TRACE_COLUMNS)
    for r in res.records:
        row = []
        for name in TRACE_COLUMNS:
            v = getattr(r, name)
            if isinstance(v, bool):
                row.append(int(v))
            elif isinstance(v, float):
                v = float(v)  # numpy floats repr as np.float64(...)
                row.append(repr(v) if math.isfinite(v) else str(v))
            else:
                row.append(v)
        w.writerow(row)
    return buf.getvalue()


def write_outputs(out_dir: str | Path, res: RunResult, summary: dict[str, Any]) -> None:
    """Write ``trace.csv`` and ``summary.json`` into ``out_dir``, whole or not at all.

    Both are written to temporary files first; then the old summary is removed, the trace
    renamed into place and the summary last: ``summary.json`` is the commit marker, so a
    folder never holds a summary that does not belong to its trace. A failing write
    (disk full, read-only folder) raises :class:`OutputError` (an OSError naming the file).
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(str(out_dir), "--out", f"cannot create folder: {e.strerror}") from None
    trace_path, summary_path = out / "trace.csv", out / "summary.json"
    tmps: list[str] = []
    current = trace_path
    try:
        tmps.append(_write_temp(trace_path, trace_csv(res)))
        current = summary_path
        tmps.append(_write_temp(summary_path, json.dumps(summary, indent=2) + "\n"))
        summary_path.unlink(missing_ok=True)
        current = trace_path
        os.replace(tmps[0], trace_path)
        current = summary_path
        os.replace(tmps[1], summary_path)
    except OSError as e:
        raise OutputError(e.errno, e.strerror or str(e), str(current)) from None
    finally:
        for t in tmps:
            Path(t).unlink(missing_ok=True)


def cli_run(args: argparse.Namespace) -> int:
    """``mpcshare run``: one run, its trace and summary; a collision is an outcome (exit 0)."""
    if args.horizon is not None and args.horizon < 1:
        raise InputError("argument", "--horizon", "must be >= 1")
    loop, res, summary = simulate(
        args.scenario, args.mode, args.seed, args.overrides, args.backend, args.horizon
    )
    try:
        write_outputs(args.out, res, summary)
    except OutputError as e:
        raise InputError(str(e.filename), "--out", e.strerror or "cannot write") from None
    if getattr(args, "animate", False):
        from mpcshare import plotting

        plotting.animate_run(res, Path(args.out) / "run.gif")
    s = summary
    print(
        f"{s['scenario']} [{s['mode']}, seed {s['seed']}]: {s['termination']}"
        f"{' (' + s['hit'] + ')' if 'hit' in s else ''} after {s['steps']} steps"
        f" ({s['sim_time_s']:.1f} s simulated in {s['wall_time_s']:.2f} s);"
        f" max alpha {s['max_alpha']:.2f}; outputs in {args.out}"
    )
    return 0


def find_experiments_dir() -> Path:
    """The repository's ``experiments/`` folder (next to the package, or in the cwd)."""
    here = Path(__file__).resolve().parent.parent / "experiments"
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


def cli_figures(args: argparse.Namespace) -> int:
    """``mpcshare figures``: run every ``experiments/fig*.py`` and write figures/README.md."""
    exp_dir = find_experiments_dir()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    scripts = sorted(exp_dir.glob("fig*.py"))
    if args.only:
        scripts = [p for p in scripts if any(o in p.stem for o in args.only)]
        if not scripts:
            raise InputError("argument", "--only", f"no experiment matches {args.only}")
    sections = []
    t0 = time.perf_counter()
    for p in scripts:
        t1 = time.perf_counter()
        mod = load_experiment(p)
        section = mod.main(out, quick=bool(getattr(args, "quick", False)))
        dt = time.perf_counter() - t1
        print(f"{p.stem}: {dt:.1f} s", file=sys.stderr)
        if section:
            sections.append(section)
    report = load_experiment(exp_dir / "report.py")
    report.write_readme(out, sections, quick=bool(getattr(args, "quick", False)))
    print(f"figures written to {out}/ in {time.perf_counter() - t0:.1f} s")
    return 0


def run_scenario(
    scenario: str, mode: str = "collaborative", seed: int = 0, overrides: Sequence[str] = ()
) -> tuple[RunResult, dict[str, Any]]:
    """Run one scenario; return its records and its summary (for experiment scripts)."""
    _, res, summary = simulate(scenario, mode, seed, overrides)
    return res, summary


def summary_row(s: dict[str, Any]) -> dict[str, Any]:
    """The columns of a summary shown in figures/README.md tables."""
    hit = f" ({s['hit']})" if "hit" in s else ""
    return {
        "mode": s["mode"], "seed": s["seed"], "termination": s["termination"] + hit,
        "steps": s["steps"], "sim time [s]": s["sim_time_s"], "path [m]": s["path_length_m"],
        "min clearance [m]": s["min_clearance_m"], "mean alpha": s["mean_alpha"],
        "max alpha": s["max_alpha"], "correction fraction": s["correction_fraction"],
    }
