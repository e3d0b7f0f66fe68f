"""The two-perception study's statistics: what a scheme did where each agent misses something.

A two-perception scene (:mod:`mpcshare.generate.two_perception`) has obstacles the laser sees
(a laser-only box, walls, doorways) and a hazard only the person sees (ids ``human_*``: a
hole, a drop-off, a stairwell or a kerb). Per trial the outcome is one of:

- ``goal``;
- ``hazard``: a fall into the person's hazard, or a collision with a ``human_*`` obstacle
  (a kerb): the assistance took the chair where only the person saw danger;
- ``laser``: a collision with anything else (the laser sees it);
- ``freeze``: a timeout in a *passable* scene (the person alone reaches the goal in their
  own world); a timeout elsewhere is ``timeout``;
- ``stopped`` (a safe stop).

:func:`scene_trials` sorts a study's store rows by scene and series; :func:`outcome_cell`
counts one group with 95 % Wilson intervals (:func:`mpcshare.analysis.outcome_rate`) and
averages the person's experience (``direction_reversals``, ``time_stalled_s``,
``mean_intervention_m``, ``alpha_total_variation``); :func:`failed_scenes` names every
scene a series did not bring to the goal.
"""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from mpcshare.analysis import outcome_rate

__all__ = ["HUMAN", "OUTCOMES", "failed_scenes", "outcome_cell", "outcome_of", "paired_falls",
           "scene_trials"]

#: The series of the person alone in the whole world.
HUMAN = "human alone"
#: (key, label) of the outcomes a cell counts.
OUTCOMES = (("goal", "goal (of passable)"), ("hazard", "hazard (fall or kerb)"),
            ("laser", "collision, laser-seen"), ("freeze", "freeze (of passable)"))
#: Summary keys averaged per cell.
MEANS = ("direction_reversals", "time_stalled_s", "mean_intervention_m",
         "alpha_total_variation")


def outcome_of(row: dict[str, Any], passable: bool) -> str:
    """A trial's outcome (see the module docstring) from its summary row."""
    term = row["termination"]
    hit = str(row.get("hit") or "")
    if term == "fall" or (term == "collision" and hit.startswith("human_")):
        return "hazard"
    if term == "collision":
        return "laser"
    if term == "timeout":
        return "freeze" if passable else "timeout"
    return str(term)


def scene_trials(rows: Iterable[dict[str, Any]], scenes: Sequence[Any],
                 group_of: Any = None) -> tuple[dict[str, bool], dict[str, list[dict]]]:
    """Sort store rows by scene: (passable per scene, trials per series).

    Parameters
    ----------
    rows : iterable of dict
        The store's ok rows of every scene's sweeps (collaborative runs carry ``scheme``).
    scenes : sequence of SceneFile
        The scenes (:func:`mpcshare.sweep.scenes.write_scenes`); a row is matched by its
        ``scenario`` path, the human-world file's rows give ``passable``.
    group_of : callable, optional
        ``group_of(scene) -> str`` stored as each trial's ``group`` (default: the scene's).

    Returns
    -------
    (dict, dict)
        ``{scene name: the person alone reached the goal in their own world}`` and
        ``{series: [row + scene, group, passable, outcome]}``, series a scheme's name or
        :data:`HUMAN`.
    """
    where = {}
    for s in scenes:
        where[str(s.path.resolve())] = (s, False)
        where[str(s.human_path.resolve())] = (s, True)
    rows = list(rows)
    passable = {where[r["scenario"]][0].name: bool(r["reached_goal"]) for r in rows
                if r["scenario"] in where and where[r["scenario"]][1]}
    trials: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in rows:
        if r["scenario"] not in where or where[r["scenario"]][1]:
            continue
        scene = where[r["scenario"]][0]
        series = HUMAN if r["mode"] == "human" else str(r.get("scheme") or "paper")
        ok = passable.get(scene.name, False)
        trials[series].append({**r, "scene": scene.name, "passable": ok,
                               "group": group_of(scene) if group_of else scene.group,
                               "outcome": outcome_of(r, ok)})
    return passable, dict(trials)


def outcome_cell(trials: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Counts with 95 % Wilson intervals and the experience's means over some trials.

    ``goal`` and ``freeze`` are out of the passable trials, ``hazard`` and ``laser`` out of
    all of them; ``mean_*`` are the means of :data:`MEANS` (NaN without trials).
    """
    trials = list(trials)
    ok = [t for t in trials if t["passable"]]
    rates = {"goal": outcome_rate(ok, outcome=lambda t: t["outcome"] == "goal"),
             "hazard": outcome_rate(trials, outcome=lambda t: t["outcome"] == "hazard"),
             "laser": outcome_rate(trials, outcome=lambda t: t["outcome"] == "laser"),
             "freeze": outcome_rate(ok, outcome=lambda t: t["outcome"] == "freeze")}
    out: dict[str, Any] = {"n": len(trials), "passable": len(ok)}
    out.update({k: dataclasses.asdict(r) for k, r in rates.items()})
    for key in MEANS:
        v = [float(t[key]) for t in trials if t.get(key) is not None]
        out[f"mean_{key}"] = float(np.mean(v)) if v else float("nan")
    out["other"] = sorted({t["outcome"] for t in trials} - {k for k, _ in OUTCOMES})
    return out


def failed_scenes(trials: Sequence[dict[str, Any]], passable_only: bool = False
                  ) -> list[tuple[str, str]]:
    """(scene, how it ended) of every trial that did not reach the goal, by scene name.

    ``how`` is the termination and, for a collision or a fall, what was hit; with
    ``passable_only`` only the scenes the person alone passes.
    """
    out = []
    for t in trials:
        if t["termination"] == "goal" or (passable_only and not t["passable"]):
            continue
        out.append((t["scene"], t["termination"] + (f" ({t['hit']})" if t.get("hit") else "")))
    return sorted(out, key=lambda p: _natural(p[0]))


def _natural(name: str) -> tuple:
    """Sort key: ``x-2`` before ``x-10``."""
    head, _, tail = name.rpartition("-")
    return (head, int(tail)) if tail.isdigit() else (name, 0)


def paired_falls(trials: Sequence[dict[str, Any]], alone: dict[Any, dict[str, Any]],
                 key: str = "seed") -> dict[str, Any]:
    """Falls of a scheme against the person alone in their own world, draw by draw.

    Parameters
    ----------
    trials : sequence of dict
        One scheme's rows, each with ``key`` naming its draw.
    alone : dict
        ``{draw: row}`` of the person alone in their own world (without what only the
        laser sees) on the same draws.

    Returns
    -------
    dict
        ``goal``, ``collision``, ``fall`` (Rates as dicts over all the trials); ``falls``
        the draws where the scheme fell, ``falls_paired`` those of them the person alone ran;
        ``falls_alone_passes`` those of them where the person alone did not fall (the
        assistance took them in); ``hits`` {id: count} of collisions.
    """
    trials = list(trials)
    falls = sorted(t[key] for t in trials if t["termination"] == "fall")
    hits: dict[str, int] = defaultdict(int)
    for t in trials:
        if t["termination"] == "collision":
            hits[str(t.get("hit"))] += 1
    return {
        "n": len(trials),
        "goal": dataclasses.asdict(outcome_rate(trials, outcome="reached_goal")),
        "collision": dataclasses.asdict(outcome_rate(trials, outcome="collided")),
        "fall": dataclasses.asdict(outcome_rate(trials, outcome="fell")),
        "falls": falls,
        "falls_paired": [d for d in falls if d in alone],
        "falls_alone_passes": [d for d in falls
                               if d in alone and alone[d]["termination"] != "fall"],
        "hits": dict(sorted(hits.items())),
        "other": sorted({t["termination"] for t in trials} - {"goal", "collision", "fall"}),
    }
