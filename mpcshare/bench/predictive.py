"""Benchmark of the predictive sequencer (issue 14): one MPC step, the solvers, a whole run.

Rows (``{"name", "backend", "M", "constrained", "median_us", "p99_us"}``, M = N):

``predictive step ...``
    :meth:`PredictiveSequencer.step` end to end (references, points, problem, solve from
    the safe start, exact check, fallback), replaying in order the inputs of a
    paper-obstacles collaborative run of the predictive scheme (so that warm starts see
    what they see in the loop). One row per horizon N and per CasADi path.
``predictive step on random fields ...``
    The same, replaying the inputs of collaborative runs on a few seeded random obstacle
    fields (:data:`FIELDS`), where many more laser points are within reach.
The solver rows (every 8th step) include FATROP (``casadi.nlpsol("fatrop")``, the same
problem in stage-wise form, built once) beside IPOPT and sqpmethod, the open NLP solvers:
``python -m mpcshare.bench.predictive`` prints its ratio to the faster of the two.
``predictive naive ...``
    The same steps' problems through ``casadi.Opti`` + IPOPT declared anew per call, as a
    new user would write it (a few calls: it takes about a second each).
``predictive layer step ...`` and ``collaborative layer step ...``
    One step of the whole layer behind the deliberative one (:class:`PredictiveLayer`:
    the mediator along the predicted paths, the way out, the sequencer; and the
    collaborative scheme's :class:`~mpcshare.collaborative.CollaborativeLayer`: the same
    plus the person's side and the fan of directions swept for the ANM's way), timed in
    the loop of a paper-obstacles collaborative run of each scheme (N = 25, the
    default), every step.
    ``python -m mpcshare.bench.predictive`` prints their ratio.
``predictive whole run ...``
    A whole paper-obstacles collaborative run of the predictive scheme against real time.

The machine is shared: compare ratios from one run (``python -m mpcshare.bench.predictive``
prints them).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from typing import Any

import numpy as np

from mpcshare.bench import format_table, row

HORIZONS = (15, 25, 40)


#: The random fields whose inputs the ``predictive step on random fields`` row replays:
#: (seed, scenes) of :func:`mpcshare.generate.generate_scenes`, route-following driver.
FIELDS = (14, 4)


def recorded_inputs(n_max: int = 400, sc=None) -> tuple[Any, list[dict[str, Any]]]:
    """(scenario, the predictive sequencer's inputs at each step of a collaborative run).

    Of paper-obstacles, or of the scenario ``sc`` (its scheme set to predictive).
    """
    from mpcshare.loop import Loop
    from mpcshare.scenario import load_scenario

    if sc is None:
        sc = load_scenario("paper-obstacles", ["scheme=predictive"])
    loop = Loop(sc, "collaborative", 0, predictive=True)
    seq = loop.predictive.sequencer
    calls: list[dict[str, Any]] = []
    orig = seq.step

    def spy(pose, vel, human, anm=None, alpha=0.0, *, scan=None, points=None, fail=None):
        out = orig(pose, vel, human, anm, alpha, scan=scan, points=points, fail=fail)
        calls.append({"pose": np.array(pose, dtype=float), "vel": np.array(vel, dtype=float),
                      "human": tuple(human), "anm": anm, "alpha": float(alpha),
                      "points": seq.memory.points.copy()})
        return out

    seq.step = spy
    loop.run(stop=lambda done: len(calls) >= n_max)
    return sc, calls


def field_inputs(n_max: int = 300) -> tuple[Any, list[list[dict[str, Any]]], float]:
    """(a field's scenario, each field's recorded inputs, mean points within reach a step).

    The seeded random fields of :data:`FIELDS` (boxes and discs round the person's route,
    :mod:`mpcshare.generate`): many laser points near the platform at once.
    """
    from mpcshare.generate import FieldParams, generate_scenes
    from mpcshare.sequencer.predictive.sequencer import PredictiveSequencer

    seed, n = FIELDS
    runs = []
    near = []
    sc0 = None
    for sc in generate_scenes("field", n, seed, FieldParams(driver="route")):
        sc0 = sc0 or sc
        _, calls = recorded_inputs(n_max, sc)
        runs.append(calls)
        seq = PredictiveSequencer(sc.predictive, sc.platform, sc.sim.T)
        for c in calls[::10]:
            near.append(seq.problem(c["pose"], c["vel"], c["human"], c["anm"], c["alpha"],
                                    c["points"]).near.shape[0])
    return sc0, runs, float(np.mean(near)) if near else 0.0


def _sequencer(sc, **changes):
    from mpcshare.sequencer.predictive.sequencer import PredictiveSequencer

    params = dataclasses.replace(sc.predictive, deadline=0.0, **changes)
    return PredictiveSequencer(params, sc.platform, sc.sim.T)


def _replay_times(seq, calls, repeat: int = 1) -> tuple[np.ndarray, int]:
    ts = []
    fallbacks = 0
    for _ in range(repeat):
        seq.reset()
        for c in calls:
            t0 = time.perf_counter_ns()
            out = seq.step(c["pose"], c["vel"], c["human"], c["anm"], c["alpha"],
                           points=c["points"])
            ts.append(time.perf_counter_ns() - t0)
            fallbacks += out.fallback
    return np.asarray(ts, dtype=float) / 1000.0, fallbacks


def layer_step_times(scheme: str, n_max: int = 400) -> tuple[np.ndarray, int]:
    """(wall times in [us] of every layer step of a paper-obstacles run of ``scheme``, N)."""
    from mpcshare.runspec import RunSpec

    loop = RunSpec("paper-obstacles", "collaborative", 0, scheme=scheme).make_loop()
    layer = loop.predictive
    orig = layer.step
    ts: list[int] = []

    def timed(*args):
        t0 = time.perf_counter_ns()
        out = orig(*args)
        ts.append(time.perf_counter_ns() - t0)
        return out

    layer.step = timed
    loop.run(stop=lambda done: len(ts) >= n_max)
    return np.asarray(ts, dtype=float) / 1000.0, loop.scenario.predictive.horizon


def layer_rows(quick: bool) -> list[dict[str, Any]]:
    """The rows ``predictive layer step`` and ``collaborative layer step`` (docstring)."""
    rows = []
    for scheme, what in (("predictive", "mediator + way out + sequencer"),
                         ("collaborative", "person's side + direction fan + mediator + "
                                           "way out + sequencer")):
        ts, N = layer_step_times(scheme, 120 if quick else 400)
        rows.append(row(f"{scheme} layer step: N={N}, {what}, paper-obstacles run, "
                        f"{len(ts)} steps", float(np.median(ts)),
                        float(np.percentile(ts, 99)), backend="sqp+daqp", M=N,
                        constrained=True))
    return rows


def run(quick: bool) -> list[dict[str, Any]]:
    """The rows of the module docstring."""
    sc, calls = recorded_inputs(120 if quick else 400)
    K = sc.predictive.points_per_stage
    N0 = sc.predictive.horizon
    rows = []
    horizons = (N0,) if quick else HORIZONS
    for N in horizons:
        seq = _sequencer(sc, horizon=N)
        _replay_times(seq, calls[:20])  # warm-up
        ts, fb = _replay_times(seq, calls, 1 if quick else 3)
        rows.append(row(f"predictive step: N={N} ({N * sc.sim.T:.1f} s), K={K} points/stage, "
                        f"sqp+daqp, {fb} fallbacks", float(np.median(ts)),
                        float(np.percentile(ts, 99)), backend="sqp+daqp", M=N, constrained=True))
    # the same step on inputs with many points near: a few seeded random fields
    fsc, runs, near = field_inputs(120 if quick else 300)
    seq = _sequencer(fsc)
    ts_all, fb_all = [], 0
    for calls_f in runs:
        _replay_times(seq, calls_f[:10])  # warm-up
        ts, fb = _replay_times(seq, calls_f, 1 if quick else 3)
        ts_all.append(ts)
        fb_all += fb
    ts = np.concatenate(ts_all)
    rows.append(row(f"predictive step on random fields: N={N0}, K={K}, sqp+daqp, "
                    f"{len(runs)} fields (seed {FIELDS[0]}), {sum(map(len, runs))} steps, "
                    f"{near:.0f} points within reach on average, {fb_all} fallbacks",
                    float(np.median(ts)), float(np.percentile(ts, 99)), backend="sqp+daqp",
                    M=N0, constrained=True))
    sub = calls[::8] if not quick else calls[::30]
    for label, changes in (("sqp+osqp", {"qp": "osqp"}), ("ipopt (nlpsol, built once)",
                                                          {"solver": "ipopt"}),
                           ("sqpmethod+qrqp (nlpsol, built once)", {"solver": "sqpmethod"}),
                           ("fatrop (nlpsol, built once)", {"solver": "fatrop"})):
        seq = _sequencer(sc, **changes)
        ts, fb = _replay_times(seq, sub)
        rows.append(row(f"predictive step: N={N0}, K={K}, {label}, every 8th step, {fb} "
                        "fallbacks", float(np.median(ts)), float(np.percentile(ts, 99)),
                        backend=label.split(" ")[0], M=N0, constrained=True))
    rows.extend(layer_rows(quick))
    # the naive baseline: the same problems, Opti + IPOPT rebuilt per call
    from mpcshare.sequencer.predictive.backends import make_solver

    seq = _sequencer(sc)
    naive = make_solver("naive", N0, sc.sim.T, K)
    picks = calls[40:40 + (3 if quick else 8)]
    ts = []
    for c in picks:
        seq.step(c["pose"], c["vel"], c["human"], c["anm"], c["alpha"], points=c["points"])
        pr = seq.last_problem
        t0 = time.perf_counter_ns()
        naive.solve(pr, pr.braking_plan())
        ts.append((time.perf_counter_ns() - t0) / 1000.0)
    rows.append(row(f"predictive naive: N={N0}, K={K}, casadi.Opti + IPOPT rebuilt per call",
                    float(np.median(ts)), float(np.percentile(ts, 99)), backend="naive",
                    M=N0, constrained=True))
    # a whole run against real time
    from mpcshare.loop import Loop

    ratios = []
    for _ in range(1 if quick else 3):
        loop = Loop(sc, "collaborative", 0)
        res = loop.run()
        ratios.append(res.records[-1].t / res.wall_time_s)
    ratios.sort()
    med = ratios[len(ratios) // 2]
    rows.append(row(f"predictive whole run paper-obstacles: {med:.0f}x faster than real time "
                    "(us of wall time per simulated s)", 1e6 / med, 1e6 / ratios[0]))
    return rows


def main(argv: list[str]) -> int:
    """Print the table and the issue's ratios."""
    import os

    rows = run("--quick" in argv)
    print(f"# predictive bench ({os.cpu_count()} cores, load {os.getloadavg()[0]:.1f})")
    print(format_table(rows))
    step = next(r for r in rows if r["name"].startswith("predictive step: N=25 (")
                or r["name"].startswith("predictive step: N=25,"))
    naive = next(r for r in rows if r["name"].startswith("predictive naive"))
    print(f"naive / step median: {naive['median_us'] / step['median_us']:.0f}x")
    layers = {r["name"].split(" ")[0]: r for r in rows if " layer step:" in r["name"]}
    print("collaborative / predictive layer step: median "
          f"{layers['collaborative']['median_us'] / layers['predictive']['median_us']:.2f}x, "
          f"p99 {layers['collaborative']['p99_us'] / layers['predictive']['p99_us']:.2f}x")
    nlp = {r["backend"]: r for r in rows if "(nlpsol, built once)" in r["name"]}
    best = min(("ipopt", "sqpmethod+qrqp"), key=lambda b: nlp[b]["median_us"])
    print(f"fatrop / best open NLP solver ({best}) median: "
          f"{nlp['fatrop']['median_us'] / nlp[best]['median_us']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
