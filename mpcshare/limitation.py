"""Fig. 9's settings (sec. 2.4's limitation), as data: the figure, its tests and studies read them.

The case is the built-in scenario ``paper-limitation``; the paper's scheme is its own
settings, ours the scheme ``paper-stick`` (:mod:`mpcshare.schemes`). Fig. 9's Monte Carlo
(the ditch's offset and the person's steering) is the sweep spec
``experiments/sweeps/fig9_montecarlo.toml``, whose derived keys place the ditch as
:func:`ditch` does.
"""

from __future__ import annotations

__all__ = ["CLEARANCE", "DITCH_WIDTH", "DITCH_X", "ditch"]

#: The sequencer's clearance constraints: a QP backend, the centre kept 0.3 m from laser
#: points (at most the 0.325 m half-width of the paper's doorway, or the doorway cannot be
#: passed). Fig. 9's ablation adds them to either scheme.
CLEARANCE: tuple[str, ...] = ("sequencer.backend=osqp", "sequencer.clearance=0.3")

#: The ditch H of the scenario file: from x = 0.8 to 4.0 m [m], 0.75 m wide [m].
DITCH_X = (0.8, 4.0)
DITCH_WIDTH = 0.75


def ditch(edge: float) -> tuple[str, ...]:
    """The overrides that put H's near edge ``edge`` [m] left of the path.

    The person's perception of H (``human.dangers``, H's outline in the built-in scenario)
    moves with it.
    """
    x0, x1 = DITCH_X
    y0, y1 = edge, edge + DITCH_WIDTH
    v = f"[[{x0}, {y0:.4f}], [{x1}, {y0:.4f}], [{x1}, {y1:.4f}], [{x0}, {y1:.4f}]]"
    return (f"obstacles.H.vertices={v}", f"human.dangers=[{v}]")
