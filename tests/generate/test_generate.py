"""Random scenes: deterministic under a seed, valid, and passable where they say they are."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpcshare.execution.plant import Unicycle
from mpcshare.generate import (
    CorridorParams,
    FieldParams,
    GenerationError,
    SceneParams,
    generate,
    generate_scenes,
    human_world,
    laser_only_ids,
)
from mpcshare.runspec import RunSpec
from mpcshare.scenario import Scenario
from mpcshare.world import Hole
from mpcshare.world.route import RouteParams, plan_route, route_clearance, solid_world

KINDS = [("field", "route"), ("field", "straight"), ("corridor", "route"),
         ("corridor", "straight")]


def params(kind: str, driver: str, **kw):
    return FieldParams(driver=driver, **kw) if kind == "field" else \
        CorridorParams(driver=driver, **kw)


@pytest.mark.parametrize(("kind", "driver"), KINDS)
def test_same_generator_state_gives_the_same_scene(kind, driver):
    p = params(kind, driver)
    a = generate(kind, np.random.default_rng(7), p)
    b = generate(kind, np.random.default_rng(7), p)
    c = generate(kind, np.random.default_rng(8), p)
    assert a.model_dump() == b.model_dump()
    assert a.model_dump() != c.model_dump()


def test_scene_i_does_not_depend_on_how_many_are_drawn():
    few = generate_scenes("field", 2, seed=3)
    many = generate_scenes("field", 5, seed=3)
    assert [s.model_dump() for s in few] == [s.model_dump() for s in many[:2]]
    assert [s.name for s in many] == [f"field-3-{i}" for i in range(5)]


def _check_scene(sc: Scenario, driver: str) -> None:
    """What every generated scene promises."""
    # It is a scenario as a file would give it: dumping and validating gives it back.
    assert Scenario.model_validate(sc.model_dump()).model_dump() == sc.model_dump()
    sp = SceneParams()
    world = sc.build_world()
    plane = sc.laser.height
    for ob in sc.obstacles:
        perception = ob.id.split("_")[0]
        if perception == "laser":
            assert not ob.perceived_by_human and ob.height > plane, ob
        elif perception == "human":
            assert ob.perceived_by_human
            assert isinstance(ob, Hole) or ob.height < plane, ob
        else:
            assert ob.perceived_by_human and ob.height > plane, ob
    assert set(laser_only_ids(sc)) == {o.id for o in sc.obstacles if o.id.startswith("laser_")}
    # The start and the goal are clear; the person's route is passable in their world.
    solid = solid_world(world)
    plant = Unicycle(sc.platform)
    assert solid.clearance(plant.footprint(sc.start)) >= sp.clearance
    assert solid.clearance(plant.footprint(sc.goal)) >= sp.clearance
    rp = RouteParams(clearance=sp.clearance)
    assert route_clearance(world.human_view(), sc.platform, sc.start, sc.human.route, rp) \
        >= sp.clearance
    assert sc.human.route[-1] == pytest.approx(sc.goal[:2])
    # Some way exists through the whole world (laser-only obstacles included).
    assert plan_route(world, sc.platform, sc.start, sc.goal, rp) is not None
    if driver == "straight" and sc.name.startswith("field"):
        assert len(sc.human.route) == 1


@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), kind_driver=st.sampled_from(KINDS),
       n=st.integers(0, 6), shape=st.sampled_from(["straight", "L", "any"]))
def test_generated_scenes_are_valid(seed, kind_driver, n, shape):
    kind, driver = kind_driver
    if kind == "field":
        p = FieldParams(driver=driver, n_obstacles=(n, n + 2))
    else:
        p = CorridorParams(driver=driver, n_obstacles=(0, n // 2), shape=shape)
    sc = generate(kind, np.random.default_rng(seed), p, name=f"{kind}-{seed}")
    _check_scene(sc, driver)


@pytest.mark.parametrize(("kind", "driver"), KINDS)
def test_the_human_alone_drives_every_route_in_their_own_world(kind, driver):
    # Measured over 100 scenes of each kind and driver (generate_scenes(kind, 100, 1)): the
    # human alone reaches the goal in all 400 worlds without laser-only obstacles, tremor
    # off and at 0.08 RMS (4-8 Hz) alike. Here 4 other scenes of each, tremor off.
    for sc in generate_scenes(kind, 4, seed=11, params=params(kind, driver)):
        hw = human_world(sc)
        assert not laser_only_ids(hw)
        res = RunSpec(hw, mode="human", seed=0).make_loop().run()
        assert res.termination == "goal", (sc.name, sc.description, res.termination, res.hit)


def test_a_straight_driver_heads_for_the_goal_past_what_they_perceive():
    for sc in generate_scenes("field", 5, seed=2, params=FieldParams(driver="straight")):
        assert [tuple(p) for p in sc.human.route] == [tuple(sc.goal[:2])]


def test_corridor_shapes():
    straight = generate("corridor", np.random.default_rng(0), CorridorParams(shape="straight"))
    assert straight.goal[1] == 0.0 and straight.goal[2] == 0.0
    ell = generate("corridor", np.random.default_rng(0), CorridorParams(shape="L"))
    assert abs(ell.goal[1]) >= 3.0 and abs(abs(ell.goal[2]) - math.pi / 2) < 1e-12


def test_no_room_is_an_error_not_a_bad_scene():
    narrow = CorridorParams(width=(0.5, 0.5), scene=SceneParams(max_tries=3))
    with pytest.raises(GenerationError, match="no valid corridor in 3 draws"):
        generate("corridor", np.random.default_rng(0), narrow)


@pytest.mark.parametrize("bad", [{"size": (0.6, 0.2)}, {"p_laser": 0.8, "p_human": 0.4},
                                 {"n_obstacles": (3, 1)}])
def test_bad_parameters_are_refused(bad):
    with pytest.raises(ValueError):
        FieldParams(**bad)


def test_unknown_kind():
    with pytest.raises(ValueError, match="kind"):
        generate("maze", np.random.default_rng(0))


def test_human_world_keeps_what_the_human_perceives():
    sc = next(s for s in generate_scenes("field", 3, seed=5) if laser_only_ids(s))
    hw = human_world(sc)
    assert [o.id for o in hw.obstacles] == [o.id for o in sc.obstacles if o.perceived_by_human]
    assert hw.human == sc.human and hw.start == sc.start and hw.goal == sc.goal
