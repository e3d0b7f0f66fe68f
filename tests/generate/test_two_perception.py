"""Two-perception scenes (issue 21, 3): each agent misses one thing, side by side, passable alone.

Breaks tried: the laser-only box offset toward the hazard instead of away (``-side * off``
made ``side * off`` in ``_draw``) fails ``test_box_leans_away_from_the_hazard``; a box put
0.8 m off the line fails ``test_box_is_on_the_persons_way_and_the_hazard_off_it``; the
passability check skipped (``check_passable`` ignored) fails
``test_every_kept_scene_is_passable_alone`` on seed 13 (a kerb the person's tremor meets).
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from mpcshare.cli import main
from mpcshare.execution.params import PlatformParams
from mpcshare.generate import human_world, laser_only_ids
from mpcshare.generate.two_perception import (
    HAZARDS,
    LAYOUTS,
    TwoPerceptionParams,
    generate_two_perception,
    passable_alone,
    scene_tags,
)
from mpcshare.scenario import load_scenario
from mpcshare.sweep.scenes import write_scenes
from mpcshare.world.obstacles import Hole
from mpcshare.world.route import RouteParams, route_clearance
from mpcshare.world.world import World

FAST = TwoPerceptionParams(check_passable=False)


def world(sc):
    return World(sc.obstacles, sc.base_dir)


def hazard_of(sc):
    (h,) = [ob for ob in sc.obstacles if ob.id.startswith("human_")]
    return h


def lateral(sc, xy) -> float:
    """Signed distance [m] of a point left of the person's route (its nearest leg)."""
    pts = [sc.start[:2], *sc.human.route]
    best = (math.inf, 0.0)
    for (ax, ay), (bx, by) in zip(pts[:-1], pts[1:], strict=True):
        ex, ey = bx - ax, by - ay
        t = min(1.0, max(0.0, ((xy[0] - ax) * ex + (xy[1] - ay) * ey) / (ex * ex + ey * ey)))
        px, py = ax + t * ex, ay + t * ey
        d = math.hypot(xy[0] - px, xy[1] - py)
        if d < best[0]:
            best = (d, math.copysign(d, ex * (xy[1] - ay) - ey * (xy[0] - ax)))
    return best[1]


@functools.cache
def drawn(layout: str = "any", hazard: str = "any", seed: int = 0, **kw):
    """A scene drawn without the passability run (each drawn once for all the tests)."""
    p = dataclasses.replace(FAST, layout=layout, hazard=hazard, **kw)
    return generate_two_perception(np.random.default_rng(seed), p)


CASES = [(lay, "any", s) for lay in LAYOUTS for s in (0, 1)] + \
        [("any", hz, 2) for hz in HAZARDS]


def test_same_generator_state_same_scene():
    a = generate_two_perception(np.random.default_rng(7), FAST)
    b = generate_two_perception(np.random.default_rng(7), FAST)
    c = generate_two_perception(np.random.default_rng(8), FAST)
    assert a.model_dump() == b.model_dump() and a.model_dump() != c.model_dump()


@pytest.mark.parametrize(("layout", "hazard", "seed"), CASES)
def test_one_thing_each_agent_misses(layout, hazard, seed):
    # Exactly one obstacle only the laser sees, and one hazard only the person sees, which
    # the person watches for (their dangers are its outline) and the laser cannot see.
    sc = drawn(layout, hazard, seed)
    tags = scene_tags(sc)
    assert tags["layout"] == layout or layout == "any"
    assert tags["hazard"] == hazard or hazard == "any"
    assert laser_only_ids(sc) == ["laser_box1"]
    h = hazard_of(sc)
    assert h.perceived_by_human
    assert [list(map(tuple, d)) for d in sc.human.dangers] == [list(map(tuple, h.vertices))]
    assert sc.human.avoid_distance > 0
    seen = {ob.id for ob in world(sc).visible_to_laser(sc.laser.height).obstacles}
    assert h.id not in seen and "laser_box1" in seen
    assert isinstance(h, Hole) or h.height < sc.laser.height


@pytest.mark.parametrize(("layout", "hazard", "seed"), CASES)
def test_box_is_on_the_persons_way_and_the_hazard_off_it(layout, hazard, seed):
    # Driven along their route, the footprint meets the box (the person alone would hit it)
    # and keeps the clearance from everything they perceive, the hazard included.
    sc = drawn(layout, hazard, seed)
    pl = PlatformParams(width=sc.platform.width, length=sc.platform.length)
    rp = RouteParams(clearance=0.1)
    assert route_clearance(world(sc), pl, sc.start, sc.human.route, rp) == 0.0
    assert route_clearance(world(sc).human_view(), pl, sc.start, sc.human.route, rp) >= 0.1


@pytest.mark.parametrize(("layout", "hazard", "seed"), CASES)
def test_box_leans_away_from_the_hazard(layout, hazard, seed):
    # The hazard is on its tagged side of the person's line, the box's centre 1-10 cm to
    # the other side: the gap on the hazard's side is the nearer detour.
    sc = drawn(layout, hazard, seed)
    side = 1.0 if scene_tags(sc)["side"] == "left" else -1.0
    (box,) = [ob for ob in sc.obstacles if ob.id == "laser_box1"]
    hz = np.asarray(hazard_of(sc).vertices, dtype=float).mean(axis=0)
    off = lateral(sc, np.asarray(box.vertices, dtype=float).mean(axis=0))
    assert side * lateral(sc, hz) > 0.3
    assert -0.1 - 1e-9 <= side * off <= -0.01 + 1e-9


def test_fixed_choices_are_kept():
    for placement in ("beside", "across"):
        for side in ("left", "right"):
            tags = scene_tags(drawn("corridor", "hole", 4, placement=placement, side=side))
            assert (tags["placement"], tags["side"]) == (placement, side)
    assert scene_tags(load_scenario("paper-obstacles")) == {}


@pytest.mark.slow
def test_every_kept_scene_is_passable_alone():
    # The person alone, in their own world (no box), reaches the goal in every scene kept.
    # Seed 13 (L layouts, tremor 0.08) first draws a kerb that the person's tremor takes
    # them into (measured: the only one of seeds 0-39 without the check); it is drawn again.
    p = TwoPerceptionParams(layout="L", scene=dataclasses.replace(
        TwoPerceptionParams().scene, tremor_amplitude=0.08))
    for seed in (12, 13):
        sc = generate_two_perception(np.random.default_rng(seed), p)
        assert passable_alone(sc), sc.description
        assert not laser_only_ids(human_world(sc))


def test_the_command_writes_the_scenes_of_write_scenes(tmp_path, capsys):
    assert main(["generate", "two-perception", "--seed", "21", "--count", "2", "--tremor",
                 "0.08", "--layout", "doorway", "--out", str(tmp_path / "cli")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and all("[doorway " in line for line in lines)
    p = TwoPerceptionParams(layout="doorway", scene=dataclasses.replace(
        TwoPerceptionParams().scene, tremor_amplitude=0.08))
    for f in write_scenes(tmp_path / "api", "two-perception", 2, 21, p):
        cli = tmp_path / "cli" / f.path.name
        assert cli.read_bytes() == f.path.read_bytes()
        assert (tmp_path / "cli" / f.human_path.name).read_bytes() == f.human_path.read_bytes()


@pytest.mark.parametrize(("args", "key"), [
    (["two-perception", "--driver", "route"], "--driver"),
    (["two-perception", "--shape", "L"], "--shape"),
    (["field", "--layout", "open"], "--layout"),
    (["corridor", "--hazard", "kerb"], "--hazard"),
    (["two-perception", "--layout", "maze"], "--layout"),
])
def test_flags_of_another_kind_are_one_error_line(tmp_path, capsys, args, key):
    assert main(["generate", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: argument") and key in err[0]
