"""Seeded random scenes: obstacle fields and corridors, each a validated :class:`Scenario`.

The built-in scenarios are examples; a scheme is judged on scenes it was not tuned on. This
module draws them, from a :class:`numpy.random.Generator` passed in (the same generator
state gives the same scene), and returns each one through the scenario model
(:func:`~mpcshare.scenario.scenario_from_dict`: nothing skips validation).

A tool above the world and the scenario format, as the sweeps are: it writes scenarios.
One module per kind of scene (:mod:`.field`, :mod:`.corridor`, :mod:`.two_perception`);
what every kind shares (the draft, the obstacles' perception, the route checks, the draw
loop) in :mod:`.scene`.

Three kinds of scene:

* **field** (:class:`FieldParams`): a start at the origin, a goal ``length`` ahead, and a
  few boxes and cylinders scattered between them;
* **corridor** (:class:`CorridorParams`): a straight or L-shaped corridor of walls, with
  doorways across it and a few obstacles inside;
* **two-perception** (:class:`TwoPerceptionParams`, :mod:`.two_perception`): a box only the
  laser sees on the person's way and a hazard only the person sees beside or across the
  laser's nearer detour (its own module docstring says the rest; the perceptions and drivers
  below are the other two kinds').

Every obstacle gets one of three perceptions, as the world's flags allow:

* ``laser`` (ids ``laser_*``): tall (it crosses the laser's scan plane), not perceived by
  the human: what the ANM must keep the platform off;
* ``human`` (ids ``human_*``): a hole or a low box under the scan plane, perceived by the
  human, invisible to the laser: what the human must keep the platform off;
* ``both`` (ids ``both_*``, and the walls and doorways): tall and perceived by the human.

The human's ``route`` is their own plan, in the world as they perceive it (laser-only
obstacles are not in it). Two drivers (``driver``):

* ``"route"``: the route is planned round every obstacle the human perceives
  (:func:`~mpcshare.world.route.plan_route` on ``World.human_view()``);
* ``"straight"``: the person heads for the goal (in a corridor: along its centre line);
  the obstacles the human perceives are placed off that line.

Either way the generator checks, exactly (:func:`~mpcshare.world.route.route_clearance`),
that the footprint driven along the route keeps ``clearance`` from every obstacle the
human perceives, and that *some* route with that clearance exists through the whole world
(laser-only obstacles included): a run that times out in a generated scene did not have to.
A draw that fails either check is drawn again (up to ``max_tries``).

Measured (``generate_scenes(kind, 100, seed=1)`` for each kind and driver, the human alone
in :func:`human_world`): the goal is reached in 400 of 400 scenes, with the person's tremor
off and at 0.08 RMS (4-8 Hz) alike. Drawing a scene takes 0.06-0.15 s.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mpcshare.generate.corridor import CorridorParams, generate_corridor
from mpcshare.generate.field import FieldParams, generate_field
from mpcshare.generate.scene import (
    GenerationError,
    SceneParams,
    human_world,
    laser_only_ids,
)
from mpcshare.generate.two_perception import TwoPerceptionParams, generate_two_perception
from mpcshare.scenario import Scenario

__all__ = [
    "CorridorParams", "FieldParams", "GenerationError", "SceneParams", "TwoPerceptionParams",
    "generate", "generate_corridor", "generate_field", "generate_scenes",
    "generate_two_perception", "human_world", "laser_only_ids",
]


def generate(kind: str, rng: np.random.Generator, params: Any = None,
             name: str | None = None) -> Scenario:
    """A scene of one kind by name: ``"field"``, ``"corridor"`` or ``"two-perception"``."""
    if kind == "field":
        return generate_field(rng, params or FieldParams(), name or "field")
    if kind == "corridor":
        return generate_corridor(rng, params or CorridorParams(), name or "corridor")
    if kind == "two-perception":
        return generate_two_perception(rng, params or TwoPerceptionParams(), name or kind)
    raise ValueError(f"kind: expected 'field', 'corridor' or 'two-perception', got {kind!r}")


def generate_scenes(kind: str, n: int, seed: int, params: Any = None) -> list[Scenario]:
    """``n`` scenes of one kind, scene ``i`` from ``default_rng(seed).spawn(n)[i]``.

    Scene ``i`` is named ``{kind}-{seed}-{i}`` and does not depend on ``n`` (the children of
    a SeedSequence are the same whatever their count).
    """
    children = np.random.default_rng(seed).spawn(n)
    return [generate(kind, rng, params, f"{kind}-{seed}-{i}") for i, rng in enumerate(children)]
