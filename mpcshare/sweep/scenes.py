"""Sweeps over generated scenes: scene files on disk, one spec per scene, one pool for all.

A sweep spec has one base scenario; a study over random scenes (:mod:`mpcshare.world.
generate`) has many. :func:`write_scenes` writes each scene (and the world as its person
perceives it, :func:`~mpcshare.generate.human_world`) as a scenario file, so that any
trial can be run again by hand (``mpcshare run FILE``) and the store's trial keys hash the
scene's own bytes; :func:`scene_sweep` makes the spec of one scene file; and
:func:`run_sweeps` runs many specs into one store on one process pool.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import inspect
import sys
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from mpcshare.atomic import atomic_write_text
from mpcshare.generate import generate, human_world
from mpcshare.scenario import scenario_to_toml
from mpcshare.sweep.executor import SweepReport, process_pool, run_sweep
from mpcshare.sweep.read import spec_from_dict
from mpcshare.sweep.spec import Sweep
from mpcshare.sweep.store import Store
from mpcshare.sweep.trialfn import trial_fn_name

__all__ = ["SceneFile", "run_sweeps", "scene_sweep", "write_scenes"]


@dataclass(frozen=True)
class SceneFile:
    """A generated scene written to disk.

    Attributes
    ----------
    name : str
        The scenario's name (``{prefix}-{i}``).
    group : str
        The set it belongs to (the ``prefix`` it was drawn with).
    path : Path
        The scene's scenario file.
    human_path : Path
        The same scene without the laser-only obstacles (the person's world).
    """

    name: str
    group: str
    path: Path
    human_path: Path


def _write_if_changed(path: Path, text: str) -> None:
    """Write whole, and only if the content differs (the file's time then tells its age)."""
    if not path.is_file() or path.read_text() != text:
        atomic_write_text(path, text)


#: The folder of the generator's sources (what :func:`_draw_key` hashes).
_GENERATOR = Path(inspect.getfile(generate)).parent


def _draw_key(kind: str, n: int, seed: int, params: Any, prefix: str) -> str:
    """A hash of what decides a folder of drawn scenes: the arguments and the generator's code.

    The generator's code is every ``.py`` file of the package that draws the scenes (its
    folder's sources, in name order), so an edit to it draws them again.
    """
    h = hashlib.sha256(repr((kind, n, seed, repr(params), prefix)).encode())
    for f in sorted(_GENERATOR.glob("*.py")):
        h.update(f.name.encode() + f.read_bytes())
    return h.hexdigest()


def write_scenes(folder: str | Path, kind: str, n: int, seed: int, params: Any = None,
                 prefix: str | None = None,
                 on_file: Callable[[SceneFile], None] | None = None) -> list[SceneFile]:
    """Draw ``n`` scenes of one kind and write them as scenario files under ``folder``.

    Scene ``i`` is drawn from ``numpy.random.default_rng(seed).spawn(n)[i]`` (as
    :func:`~mpcshare.generate.generate_scenes` does), named ``{prefix}-{i}``
    (``prefix`` defaults to ``{kind}-{seed}``) and written to ``{name}.toml``, its person's
    world to ``{name}-human-world.toml``. The same arguments write the same bytes.

    A folder remembers what it was drawn from (``.{prefix}.drawn``: :func:`_draw_key`):
    when that and every file are unchanged, the scenes are not drawn again (a kind whose
    check runs the person alone takes minutes for a few hundred). ``on_file`` is called with
    each scene as soon as its files are written (or found unchanged).
    """
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    prefix = prefix or f"{kind}-{seed}"
    stamp = out / f".{prefix}.drawn"
    key = _draw_key(kind, n, seed, params, prefix)
    names = [f"{prefix}-{i}" for i in range(n)]
    if stamp.is_file() and stamp.read_text() == key and all(
            (out / f"{m}.toml").is_file() and (out / f"{m}-human-world.toml").is_file()
            for m in names):
        kept = [SceneFile(m, prefix, out / f"{m}.toml", out / f"{m}-human-world.toml")
                for m in names]
        for f in kept if on_file is not None else ():
            on_file(f)
        return kept
    files = []
    for i, rng in enumerate(np.random.default_rng(seed).spawn(n)):
        sc = generate(kind, rng, params, name=f"{prefix}-{i}")
        path, human_path = out / f"{sc.name}.toml", out / f"{sc.name}-human-world.toml"
        _write_if_changed(path, scenario_to_toml(sc))
        _write_if_changed(human_path, scenario_to_toml(human_world(sc)))
        files.append(SceneFile(sc.name, prefix, path, human_path))
        if on_file is not None:
            on_file(files[-1])
    atomic_write_text(stamp, key)
    return files


def scene_sweep(path: str | Path, modes: Sequence[str], seeds: Sequence[int],
                fixed: Mapping[str, Any] | None = None,
                grid: Mapping[str, Sequence[Any]] | None = None) -> Sweep:
    """The validated spec of one scene file: ``grid x modes x seeds``, ``fixed`` on all."""
    doc = {"scenario": str(Path(path).resolve()), "modes": list(modes), "seeds": list(seeds),
           "set": dict(fixed or {}), "grid": {k: list(v) for k, v in (grid or {}).items()}}
    return spec_from_dict(doc, source=f"<scene {Path(path).name}>")


def run_sweeps(sweeps: Sequence[Sweep], store_path: str | Path, workers: int,
               trial_fn: Any = None, run: bool = True) -> tuple[list[dict[str, Any]], SweepReport]:
    """Run every sweep into one store; return (every ok row of these sweeps, the totals).

    ``run=False``: run nothing, return the rows the store holds (a partial report; the
    totals count what is missing as neither run nor skipped).

    ``workers > 1``: one local process pool for all the sweeps, kept busy by ``workers``
    threads that each run one sweep at a time on it (a sweep of one scene has few trials:
    run one after the other, they would leave workers idle), each thread with its own
    connection to the store (SQLite in WAL mode serialises the writes); otherwise serially
    here. Trials the store holds already are skipped, so a killed study resumes. A progress
    bar (one tick a sweep) shows on a terminal.
    """
    path = Path(store_path)
    path.parent.mkdir(parents=True, exist_ok=True)
    total = SweepReport(total=0, skipped=0)
    t0 = time.perf_counter()
    lock = threading.Lock()
    bar = tqdm(total=len(sweeps), unit="scene", dynamic_ncols=True,
               disable=not (sys.stdout.isatty() and sys.stderr.isatty()))

    def one(sweep: Sweep, store: Store, pool: Any) -> None:
        rep = run_sweep(sweep, store, pool, trial_fn=trial_fn, progress=False)
        with lock:
            total.total += rep.total
            total.skipped += rep.skipped
            total.run += rep.run
            total.failed += rep.failed
            total.failures.extend(rep.failures)
            bar.update(1)

    with Store(path):  # creates the store's tables before any thread opens it
        pass

    def in_thread(sweep: Sweep, pool: Any) -> None:
        with Store(path) as store:  # a connection belongs to the thread that opened it
            one(sweep, store, pool)

    with bar:
        if not run:  # register the specs (so their rows are found), run nothing
            with Store(path) as store:
                for sweep in sweeps:
                    named = sweep if trial_fn is None else sweep.with_trial(
                        trial_fn_name(trial_fn))
                    trials = named.trials()
                    store.add_spec(named, trials)
                    total.total += len(trials)
        elif workers > 1:
            with process_pool(workers, ["mpcshare.runner"]) as (pool, _slots), \
                    cf.ThreadPoolExecutor(workers) as threads:
                for fut in [threads.submit(in_thread, sw, pool) for sw in sweeps]:
                    fut.result()
        else:
            with Store(path) as store:
                for sweep in sweeps:
                    one(sweep, store, None)
    rows: list[dict[str, Any]] = []
    with Store(path) as store:  # opened after the runs: it knows every column they added
        for sweep in sweeps:
            named = sweep if trial_fn is None else sweep.with_trial(trial_fn_name(trial_fn))
            rows.extend(r for r in store.rows(named.spec_hash) if r["status"] == "ok")
    if not run:
        total.skipped = len(rows)
    total.wall_time_s = time.perf_counter() - t0
    return rows, total
