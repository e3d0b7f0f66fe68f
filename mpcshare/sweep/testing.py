"""Stand-in trial functions, for tests and benchmarks of the sweep machinery only.

They take the :class:`~mpcshare.runspec.RunSpec` ``mpcshare.runner.run_trial`` takes and
return a dict with every key of ``summary.json``, drawn from a Generator seeded by a hash of
the spec: the same trial gives the same numbers in any process. None of them runs the loop:
a spec selects one with the hidden key ``trial = "mpcshare.sweep.testing:sleepy_trial"``;
the default is the real closed loop.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from typing import Any

import numpy as np

from mpcshare.runspec import RunSpec

#: Sleep of :func:`sleepy_trial` in [s].
SLEEP_S = 0.2

#: CPU work of :func:`busy_trial`, in iterations of a pure-Python loop (about 50 ms here).
BUSY_ITERATIONS = 600_000


def _rng(spec: RunSpec) -> np.random.Generator:
    text = json.dumps([str(spec.scenario), spec.mode, spec.seed, list(spec.overrides),
                       spec.backend, spec.horizon])
    digest = int.from_bytes(hashlib.sha256(text.encode()).digest()[:16], "little")
    return np.random.default_rng(digest)


def fake_trial(spec: RunSpec) -> dict[str, Any]:
    """A summary-shaped dict, a deterministic function of the spec.

    ``wall_time_s`` is the call's own time, like the real one's.
    """
    t0 = time.perf_counter()
    rng = _rng(spec)
    termination = str(rng.choice(["goal", "collision", "fall", "timeout"], p=[.6, .2, .1, .1]))
    steps = int(rng.integers(50, 900))
    alpha = rng.uniform(0.0, 1.0, size=steps)
    return {
        "scenario": str(spec.scenario),
        "mode": spec.mode,
        "seed": spec.seed,
        "termination": termination,
        "reached_goal": termination == "goal",
        "collided": termination == "collision",
        "fell": termination == "fall",
        "steps": steps,
        "sim_time_s": steps * 0.1,
        "wall_time_s": time.perf_counter() - t0,
        "min_clearance_m": float(rng.uniform(0.0, 0.5)),
        "path_length_m": float(rng.uniform(1.0, 9.0)),
        "mean_alpha": float(alpha.mean()),
        "max_alpha": float(alpha.max()),
        "correction_fraction": float((alpha > 0.5).mean()),
        "final_pose": [float(x) for x in rng.normal(size=3)],
        "sequencer": {
            "backend": spec.backend or "riccati",
            "horizon": spec.horizon or 1,
            "fallbacks": int(rng.integers(0, 3)),
            "solve_us_median": float(rng.uniform(5, 50)),
            "solve_us_p99": float(rng.uniform(50, 500)),
        },
    }


def sleepy_trial(spec: RunSpec) -> dict[str, Any]:
    """:func:`fake_trial` after sleeping :data:`SLEEP_S` (a trial that takes time)."""
    time.sleep(SLEEP_S)
    return fake_trial(spec)


def busy_trial(spec: RunSpec) -> dict[str, Any]:
    """:func:`fake_trial` after burning CPU (to measure parallel speed-up honestly)."""
    total = 0
    for i in range(BUSY_ITERATIONS):  # pure Python: one core, no BLAS threads
        total += i * i % 7
    return fake_trial(spec)


def failing_trial(spec: RunSpec) -> dict[str, Any]:
    """:func:`fake_trial`, but raises ``RuntimeError`` on every odd seed (a bug in a trial)."""
    if spec.seed % 2 == 1:
        raise RuntimeError(f"injected failure for seed {spec.seed}")
    return fake_trial(spec)


def crashing_trial(spec: RunSpec) -> dict[str, Any]:
    """:func:`sleepy_trial`, but the process dies on seed 1 (a crash in native code).

    Only for worker processes: called in the sweep's own process, it ends the sweep.
    """
    if spec.seed == 1:
        os._exit(70)
    return sleepy_trial(spec)
