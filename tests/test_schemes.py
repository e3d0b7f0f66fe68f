"""Schemes by name (issue 14): the registry, the scenario key, the order of settings, the CLI."""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import subprocess
import tomllib

import pytest

from mpcshare.cli import main
from mpcshare.errors import InputError
from mpcshare.loop import Loop
from mpcshare.predictive import PredictiveLayer
from mpcshare.scenario import builtin_scenarios, load_scenario, scenario_from_dict
from mpcshare.schemes import DEFAULT, SCHEMES, scheme_names


def test_the_paper_scenarios_declare_the_paper_scheme():
    for name in builtin_scenarios():
        if name.startswith("paper-"):
            assert load_scenario(name).scheme == "paper"


def test_a_scenario_that_names_none_runs_the_default_collaborative_scheme():
    sc = scenario_from_dict({"name": "x", "goal": [1.0, 0.0, 0.0]})
    assert sc.scheme == DEFAULT == "collaborative"
    assert {"paper", "predictive", "paper-stick", "collaborative"} <= set(scheme_names())


def test_a_scene_in_memory_has_its_schemes_keys_and_switching_scheme_undoes_them():
    """A document validated in memory (a generated scene) gets its scheme's keys, as a file.

    Fails if scenario_from_dict does not apply the scheme's settings (the scene would say
    ``collaborative`` and run the predictive layers without yielding, and would not equal
    its own file loaded back), or if switching scheme keeps the old one's keys (a scene
    written under the collaborative scheme would run it under the name ``predictive``).
    """
    from mpcshare.collaborative import CollaborativeLayer
    from mpcshare.runspec import RunSpec
    from mpcshare.scenario import scenario_to_toml

    sc = scenario_from_dict({"name": "x", "goal": [1.0, 0.0, 0.0]})
    assert sc.scheme == "collaborative" and sc.predictive.yield_person
    assert sc.predictive.anm_search == 0.0
    assert isinstance(RunSpec(sc).make_loop().predictive, CollaborativeLayer)
    old = RunSpec(sc, scheme="predictive").load()
    assert old.scheme == "predictive" and not old.predictive.yield_person
    assert old.predictive.anm_search == type(old.predictive)().anm_search
    assert type(RunSpec(sc, scheme="predictive").make_loop().predictive) is PredictiveLayer
    again = RunSpec(old, scheme="collaborative").load()
    assert again.model_dump() == sc.model_dump()
    # the same through a file written from the scene
    doc = tomllib.loads(scenario_to_toml(sc))
    assert scenario_from_dict(doc).model_dump() == sc.model_dump()



def test_a_scheme_sets_its_keys_over_the_file_and_under_set():
    # paper-limitation's file says VFH with mu_human = 0: the scheme's keys win over it ...
    base = load_scenario("paper-limitation")
    assert base.anm.vfh.method == "vfh" and base.anm.vfh.mu_human == 0.0
    fix = load_scenario("paper-limitation", ["scheme=paper-stick"])
    assert fix.scheme == "paper-stick"
    assert (fix.anm.vfh.method, fix.anm.vfh.mu_human, fix.anm.human_direction) == (
        "vfh+", 5.0, "stick")
    # ... and --set wins over the scheme's
    mine = load_scenario("paper-limitation", ["scheme=paper-stick", "anm.vfh.mu_human=2"])
    assert mine.anm.vfh.mu_human == 2.0
    # the last scheme= item names the scheme
    assert load_scenario("paper-limitation", ["scheme=paper-stick",
                                              "scheme=paper"]).anm.vfh.method == "vfh"


def test_an_unknown_scheme_is_an_error_naming_the_key():
    with pytest.raises(InputError) as e:
        load_scenario("paper-obstacles", ["scheme=bogus"])
    assert e.value.key == "scheme" and "paper" in e.value.message
    with pytest.raises(InputError) as e:
        scenario_from_dict({"name": "x", "goal": [1, 0, 0], "scheme": "nope"}, "f.toml")
    assert (e.value.file, e.value.key) == ("f.toml", "scheme")


def test_collaborative_mode_steps_the_schemes_layers_and_the_agents_alone_do_not():
    pred = load_scenario("paper-obstacles", ["scheme=predictive"])
    assert isinstance(Loop(pred, "collaborative").predictive, PredictiveLayer)
    for mode in ("human", "anm"):
        assert Loop(pred, mode).predictive is None
    assert Loop(load_scenario("paper-obstacles"), "collaborative").predictive is None
    assert SCHEMES["paper-stick"].layers == "paper"


def cli(*args: str) -> subprocess.CompletedProcess:
    """``mpcshare ARGS`` in this process (``main``), as a finished process: exit code and
    output. (An exception escaping ``main``, a traceback at the command line, fails the
    test; the entry point as a process is tests/foundation/test_cli.py's.)"""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(args))
    return subprocess.CompletedProcess(list(args), rc, out.getvalue(), err.getvalue())


def test_cli_lists_schemes_and_rejects_an_unknown_one():
    out = cli("scenarios", "--schemes")
    assert out.returncode == 0
    for name in SCHEMES:
        assert name in out.stdout
    assert "anm.human_direction=stick" in out.stdout
    bad = cli("run", "paper-obstacles", "--scheme", "bogus", "--out", "/tmp/never-written")
    assert bad.returncode == 2 and bad.stderr.startswith("error: ")
    assert len(bad.stderr.strip().splitlines()) == 1 and "--scheme" in bad.stderr


def test_run_with_scheme_writes_the_new_summary_keys(tmp_path):
    """``--scheme predictive`` in collaborative mode runs the predictive layers.

    Its summary counts the plan's fallbacks (None when no predictive sequencer ran), and
    every U in the trace is the arc of one (v, omega) command held over T, the chord
    along theta + U_theta / 2. Break tried: the loop's predictive layers forced off
    (``predictive = False`` in ``Loop.__init__``): this fails (it ran ``--mode human``,
    where no predictive code runs, and passed).
    """
    out = cli("run", "paper-obstacles", "--scheme", "predictive", "--mode", "collaborative",
              "--set", "sim.t_max=4.0", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["scheme"] == "predictive"
    for key in ("alpha_total_variation", "mean_intervention_m", "plan_fallbacks"):
        assert key in s
    assert isinstance(s["plan_fallbacks"], int)
    with open(tmp_path / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == s["steps"] > 0
    for r in rows:
        ux, uy, ut, th = (float(r[k]) for k in ("u_x", "u_y", "u_theta", "theta"))
        if math.hypot(ux, uy) > 1e-6:
            assert abs(math.remainder(math.atan2(uy, ux) - th - 0.5 * ut, math.pi)) < 1e-9


def test_runspec_scheme_sits_between_the_file_and_the_overrides():
    from mpcshare.runspec import RunSpec

    sc = RunSpec("paper-limitation", scheme="paper-stick").load()
    assert (sc.scheme, sc.anm.vfh.method) == ("paper-stick", "vfh+")
    sc = RunSpec("paper-limitation", scheme="paper-stick",
                 overrides=("anm.vfh.method=vfh",)).load()
    assert sc.anm.vfh.method == "vfh"
    loaded = RunSpec("paper-limitation").load()  # a loaded scenario takes it the same way
    assert RunSpec(loaded, scheme="paper-stick").load().anm.human_direction == "stick"
    with pytest.raises(InputError) as e:
        RunSpec("paper-obstacles", scheme="nope").load()
    assert (e.value.file, e.value.key) == ("argument", "--scheme")
