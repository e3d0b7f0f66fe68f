"""Benchmark of the node core's tick against the loop's step, on the same scenario.

The tick is fed the messages of a recorded run (scan, stick, odometry) and does what a
robot needs per period: take them, check them, run the layers and the execution layer's
prediction. The loop's step also casts the laser's rays and runs the human model, which a
robot does not ask of the node; the ratio in each row's name is tick / step, measured in the
same run.
"""

from __future__ import annotations

from typing import Any

from mpcshare.bench import measure, row

#: (label, scenario overrides, predictive): the paper's scheme with its sequencer, a QP one
#: and the protective stop, and issue 14's predictive scheme.
CASES: tuple[tuple[str, tuple[str, ...], bool], ...] = (
    ("paper scheme, riccati M=1", (), False),
    ("paper scheme, osqp M=10", ("sequencer.backend=osqp", "sequencer.horizon=10"), False),
    ("paper scheme, riccati M=1, protective stop on", ("safety.protective_stop=true",), False),
    ("predictive scheme", (), True),
)


def _recorded(sc: Any, predictive: bool = False) -> list[Any]:
    """The messages of one run of the node on an ideal base (replayable exactly)."""
    from mpcshare.node import SharedControlNode, SimulatedRobot, feed

    robot, node = SimulatedRobot(sc), SharedControlNode(sc, predictive=predictive)
    out = []
    while robot.outcome() is None:
        s = robot.sense()
        out.append(s)
        feed(node, s)
        node.tick(s.t)
        robot.follow(node.output.state)
    return out


def run(quick: bool, cases: tuple[tuple[str, tuple[str, ...], bool], ...] = CASES
        ) -> list[dict[str, Any]]:
    """One collaborative tick and one loop step of paper-doorway, per case of ``cases``."""
    from mpcshare.loop import Loop
    from mpcshare.node import SharedControlNode, feed
    from mpcshare.scenario import load_scenario

    n = 200 if quick else 1500
    rows = []
    for label, overrides, predictive in cases:
        sc = load_scenario("paper-doorway", list(overrides))
        loop = Loop(sc, mode="collaborative", seed=0, predictive=predictive)

        def step(loop=loop) -> None:
            if loop.outcome() is not None:
                loop.reset()
            loop.step()

        msgs = _recorded(sc, predictive)
        node = SharedControlNode(sc, predictive=predictive)
        at = [0]

        def tick(node=node, msgs=msgs, at=at) -> None:
            i = at[0]
            if i == 0:
                node.reset()
            s = msgs[i]
            feed(node, s)
            node.tick(s.t)
            at[0] = (i + 1) % len(msgs)

        s_med, s_p99 = measure(step, n)
        t_med, t_p99 = measure(tick, n)
        be, M = ("predictive", None) if predictive else (sc.sequencer.backend,
                                                          sc.sequencer.horizon)
        rows.append(row(f"loop step: paper-doorway collaborative, {label}", s_med, s_p99,
                        backend=be, M=M))
        rows.append(row(f"node tick: paper-doorway collaborative, {label} "
                        f"(messages in, command out; {t_med / s_med:.2f}x the step)",
                        t_med, t_p99, backend=be, M=M))
    return rows
