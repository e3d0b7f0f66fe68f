"""Benchmark of the closed loop: one collaborative step, and whole runs against real time."""

from __future__ import annotations

from typing import Any

from mpcshare.bench import measure, row


def run(quick: bool) -> list[dict[str, Any]]:
    """One collaborative step of paper-obstacles and the whole scenario's speed."""
    from mpcshare.runner import simulate
    from mpcshare.runspec import RunSpec

    rows = []
    n = 200 if quick else 1500
    for label, overrides in (("", []),
                             (", protective stop on", ["safety.protective_stop=true"])):
        loop = RunSpec("paper-obstacles", overrides=tuple(overrides)).make_loop()

        def one_step(loop=loop) -> None:
            if loop.outcome() is not None:
                loop.reset()
            loop.step()

        med, p99 = measure(one_step, n)
        rows.append(row("loop step: paper-obstacles collaborative (scan, VFH+, mediator, "
                        f"riccati M=1, controller){label}", med, p99, backend="riccati", M=1,
                        constrained=False))
    for name in ("paper-obstacles", "paper-doorway"):
        reps = 2 if quick else 5
        ratios = []
        for _ in range(reps):
            _, s = simulate(name, "collaborative", 0)
            ratios.append(s["sim_time_s"] / s["wall_time_s"])
        ratios.sort()
        med_ratio = ratios[len(ratios) // 2]
        # Reported in the row's units: wall microseconds per simulated second.
        rows.append(row(f"whole run {name}: {med_ratio:.0f}x faster than real time "
                        "(us of wall time per simulated s)", 1e6 / med_ratio, 1e6 / ratios[0]))
    return rows
