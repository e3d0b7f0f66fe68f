"""Scenario files written by mpcshare read back as the same scenario."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from mpcshare.generate import generate
from mpcshare.runspec import RunSpec
from mpcshare.scenario import builtin_scenarios, load_scenario, scenario_to_toml

SCENES = [*builtin_scenarios(), "field", "corridor"]


def _scene(name: str):
    if name in ("field", "corridor"):
        return generate(name, np.random.default_rng(4))
    return load_scenario(name)


@pytest.mark.parametrize("defaults", [False, True])
@pytest.mark.parametrize("name", SCENES)
def test_written_scenario_loads_back_equal(tmp_path, name, defaults):
    sc = _scene(name)
    path = tmp_path / "scene.toml"
    path.write_text(scenario_to_toml(sc, defaults=defaults))
    back = load_scenario(path)
    assert back.model_dump() == sc.model_dump()


def test_only_what_differs_from_the_defaults_is_written():
    text = scenario_to_toml(load_scenario("paper-obstacles"))
    doc = tomllib.loads(text)
    assert "platform" not in doc  # the paper's platform is the default one
    assert doc["sim"] == {"t_max": 90.0}
    assert [o["id"] for o in doc["obstacles"]] == ["B", "C", "D"]
    assert "platform" in tomllib.loads(scenario_to_toml(load_scenario("paper-obstacles"), True))


def test_a_written_scene_runs_as_the_original(tmp_path):
    sc = generate("field", np.random.default_rng(9))
    path = tmp_path / "field.toml"
    path.write_text(scenario_to_toml(sc))
    a = RunSpec(sc, mode="human", seed=3).make_loop().run()
    b = RunSpec(load_scenario(path), mode="human", seed=3).make_loop().run()
    assert [r.x for r in a.records] == [r.x for r in b.records]
    assert a.termination == b.termination
