"""Sweep specs' per-trial draw order, draw variables, derived keys and seeds per sample.

The reference is fig. 9's Monte Carlo as the script drew it before it was a spec
(``for i in range(n): for key in keys: rng.uniform(lo, hi)``, the overrides formatted with
4 decimals): the spec experiments/sweeps/fig9_montecarlo.toml must give the same draws,
overrides and seeds, to the bit.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mpcshare.cli import main
from mpcshare.errors import InputError
from mpcshare.scenario import load_scenario, parse_value, read_toml
from mpcshare.sweep import Store, load_spec, run_sweep, spec_from_dict
from mpcshare.sweep.derived import compile_expression

FIG9_SPEC = Path(__file__).resolve().parents[2] / "experiments" / "sweeps" / "fig9_montecarlo.toml"

# The legacy draws, as experiments/fig9_limitation.py made them before the spec.
LEGACY_RANGES = {"edge": (0.35, 0.80), "avoid_turn": (0.3, 1.0),
                 "avoid_distance": (0.5, 1.5), "lookahead": (0.8, 1.5)}


def legacy_draws(n: int, seed: int = 9) -> list[dict[str, float]]:
    rng = np.random.default_rng(seed)
    return [{k: float(rng.uniform(lo, hi)) for k, (lo, hi) in LEGACY_RANGES.items()}
            for _ in range(n)]


def legacy_overrides(d: dict[str, float]) -> list[str]:
    y0, y1 = d["edge"], d["edge"] + 0.75
    v = f"[[0.8, {y0:.4f}], [4.0, {y0:.4f}], [4.0, {y1:.4f}], [0.8, {y1:.4f}]]"
    return [f"obstacles.H.vertices={v}", f"human.dangers=[{v}]",
            f"human.avoid_turn={d['avoid_turn']:.4f}",
            f"human.avoid_distance={d['avoid_distance']:.4f}",
            f"human.lookahead={d['lookahead']:.4f}"]


def as_params(items: list[str]) -> dict[str, object]:
    return {k: parse_value(v) for k, v in (s.split("=", 1) for s in items)}


@pytest.fixture(scope="module")
def fig9():
    return load_spec(FIG9_SPEC)


def test_fig9_spec_reproduces_the_legacy_draws_overrides_and_seeds(fig9):
    trials = fig9.trials()
    legacy = legacy_draws(200)
    assert len(trials) == 200
    for i, (t, d) in enumerate(zip(trials, legacy, strict=True)):
        assert t.draws == d  # the raw draws, bit for bit (what the figure plots)
        assert t.params == as_params(legacy_overrides(d)), i
        assert (t.seed, t.sample, t.mode) == (i, i, "collaborative")
    assert len({t.key for t in trials}) == 200


def test_fig9_spec_gives_the_legacy_scenarios(fig9):
    for t, d in list(zip(fig9.trials(), legacy_draws(200), strict=True))[::25]:
        assert load_scenario(t.scenario, t.overrides) == \
            load_scenario("paper-limitation", legacy_overrides(d))


def test_per_trial_order_draws_a_prefix_whatever_n(fig9):
    doc = read_toml(FIG9_SPEC)
    for r in doc["random"].values():
        r["n"] = 4
    quick = spec_from_dict(doc, str(FIG9_SPEC), FIG9_SPEC.parent)
    assert [t.draws for t in quick.trials()] == [t.draws for t in fig9.trials()[:4]]
    assert [t.key for t in quick.trials()] == [t.key for t in fig9.trials()[:4]]


def _spec(**extra):
    doc = {"scenario": "paper-doorway", "sample_seed": 3,
           "random": {"mediator.P0": {"low": 0.4, "high": 0.9, "n": 5},
                      "mediator.C": {"low": 0.5, "high": 1.5, "n": 5}}}
    doc.update(extra)
    return spec_from_dict(doc)


def test_key_order_is_the_default_and_draws_columns_in_sorted_key_order():
    sw = _spec()
    rng = np.random.default_rng(3)
    c = rng.uniform(0.5, 1.5, size=5)  # mediator.C sorts first
    p0 = rng.uniform(0.4, 0.9, size=5)
    assert [s["mediator.C"] for s in sw.samples] == list(c)
    assert [s["mediator.P0"] for s in sw.samples] == list(p0)
    # A spec that uses none of the new keys keeps the hash and trial keys it always had.
    assert set(sw.canonical()) == {"scenario", "scenario_sha256", "modes", "seeds", "set",
                                   "grid", "random", "sample_seed", "backend", "horizon",
                                   "trial"}


def test_trial_order_follows_the_keys_as_written():
    sw = _spec(sample_order="trial")
    rng = np.random.default_rng(3)
    for s in sw.samples:  # mediator.P0 is written first
        assert s["mediator.P0"] == rng.uniform(0.4, 0.9)
        assert s["mediator.C"] == rng.uniform(0.5, 1.5)
    assert sw.spec_hash != _spec().spec_hash


def test_seeds_per_sample_and_derived_keys_reach_the_scenario():
    sw = spec_from_dict({
        "scenario": "paper-doorway", "seeds": "sample", "seed_base": 10,
        "modes": ["human", "collaborative"], "sample_order": "trial",
        "random": {"w": {"low": 0.6, "high": 0.8, "n": 3}},
        "derived": {"obstacles.door.width": "round(w, 2)",
                    "mediator.C": "max(0.5, 2 * w - 0.4)"},
    })
    trials = sw.trials()
    assert sw.n_trials() == len(trials) == 3 * 2
    assert [(t.sample, t.mode, t.seed) for t in trials] == [
        (i, m, 10 + i) for i in range(3) for m in ("human", "collaborative")]
    for t in trials:
        w = t.draws["w"]
        sc = load_scenario(t.scenario, t.overrides)
        assert next(o for o in sc.obstacles if o.id == "door").width == round(w, 2)
        assert sc.mediator.C == max(0.5, 2 * w - 0.4)
    assert sw.param_keys == ("mediator.C", "obstacles.door.width") and sw.variables == ("w",)


def test_the_store_records_the_draw_variables(tmp_path):
    sw = spec_from_dict({
        "scenario": "paper-doorway", "sample_order": "trial", "seeds": "sample",
        "trial": "mpcshare.sweep.testing:fake_trial",
        "random": {"w": {"low": 0.6, "high": 0.8, "n": 3}},
        "derived": {"obstacles.door.width": "round(w, 3)"},
    })
    with Store(tmp_path / "s.sqlite") as store:
        rep = run_sweep(sw, store)
        rows = list(store.rows(sw.spec_hash))
    assert rep.failed == 0 and len(rows) == 3
    for r, t in zip(rows, sw.trials(), strict=True):
        assert r["w"] == t.draws["w"] and r["obstacles.door.width"] == round(t.draws["w"], 3)
        assert r["seed"] == t.sample


def test_two_samples_rounding_alike_stay_two_trials():
    sw = spec_from_dict({
        "scenario": "paper-doorway", "sample_order": "trial",
        "random": {"w": {"low": 0.7, "high": 0.7001, "n": 4}},
        "derived": {"obstacles.door.width": "round(w, 2)"},
    })
    trials = sw.trials()
    assert len({canonical for canonical in (str(t.params) for t in trials)}) == 1
    assert len({t.key for t in trials}) == 4


@pytest.mark.parametrize(("text", "value"), [
    ("1 + 2 * 3", 7), ("-(1.5 - 0.5) / 2", -0.5), ("[1, [x, x + 1]]", [1, [0.25, 1.25]]),
    ("round(x * 10)", 2), ("round(0.123456, 4)", 0.1235), ("min(x, 1, 2)", 0.25),
    ("sqrt(x) + abs(-x) + floor(2.5) + ceil(0.1)", 3.75), ("exp(0) + log(1)", 1.0),
    ("cos(0) + sin(0)", 1.0),
])
def test_expressions_compute_what_they_say(text, value):
    assert compile_expression(text, ["x"]).evaluate({"x": 0.25}) == value  # all exact


BAD = [
    # (what is wrong, changes to a good spec, the KEY of the error, words of the message)
    ("an unknown variable", {"derived": {"obstacles.door.width": "round(v, 2)"}},
     "derived.obstacles.door.width", "'v' is not a [random] variable"),
    ("an attribute", {"derived": {"obstacles.door.width": "w.__class__"}},
     "derived.obstacles.door.width", "Attribute is not allowed"),
    ("an import", {"derived": {"obstacles.door.width": "__import__('os').getcwd()"}},
     "derived.obstacles.door.width", "unknown function"),
    ("a lambda", {"derived": {"obstacles.door.width": "(lambda: 1)()"}},
     "derived.obstacles.door.width", "unknown function"),
    ("a subscript", {"derived": {"obstacles.door.width": "[w][0]"}},
     "derived.obstacles.door.width", "Subscript is not allowed"),
    ("a power", {"derived": {"obstacles.door.width": "w ** 2"}},
     "derived.obstacles.door.width", "operator ** is not allowed"),
    ("a string", {"derived": {"obstacles.door.width": "'0.7'"}},
     "derived.obstacles.door.width", "only numbers"),
    ("a statement", {"derived": {"obstacles.door.width": "w = 1"}},
     "derived.obstacles.door.width", "not an expression"),
    ("a keyword argument", {"derived": {"obstacles.door.width": "round(w, ndigits=2)"}},
     "derived.obstacles.door.width", "by position"),
    ("too many arguments", {"derived": {"obstacles.door.width": "round(w, 2, 3)"}},
     "derived.obstacles.door.width", "round takes 1 to 2 arguments"),
    ("not a string", {"derived": {"obstacles.door.width": 0.7}},
     "derived.obstacles.door.width", "expected an expression"),
    ("deep nesting", {"derived": {"obstacles.door.width": "-" * 1999 + "w"}},
     "derived.obstacles.door.width", "nested deeper than 50"),
    ("a long sum", {"derived": {"obstacles.door.width": "w" + " + 1" * 999}},
     "derived.obstacles.door.width", "nested deeper than 50"),
    ("list arithmetic", {"derived": {"obstacles.door.width": "[w] * 100"}},
     "derived.obstacles.door.width", "not lists"),
    ("a division by zero", {"derived": {"obstacles.door.width": "w / (w - w)"}},
     "derived.obstacles.door.width", "(sample 0: w = "),
    ("a value the scenario refuses", {"derived": {"obstacles.door.width": "-w"}},
     "derived.obstacles.door.width", ""),
    ("an unknown derived key", {"derived": {"obstacles.door.widht": "w"}},
     "derived.obstacles.door.widht", "unknown key"),
    ("a key set twice", {"set": {"obstacles.door.width": 0.7}},
     "derived.obstacles.door.width", "also given in [set]"),
    ("an unused variable", {"random": {"w": {"low": 0.6, "high": 0.8, "n": 3},
                                       "mediator_C": {"low": 0.5, "high": 1.0, "n": 3}}},
     "random.mediator_C", "no [derived] key uses it"),
    ("a variable named like a function", {"random": {"round": {"low": 0.6, "high": 0.8,
                                                               "n": 3}}},
     "random.round", "is a function"),
    ("a variable that is no name", {"random": {"1w": {"low": 0.6, "high": 0.8, "n": 3}}},
     "random.1w", "must be a name"),
    ("a bad draw order", {"sample_order": "column"}, "sample_order", ""),
    ("seeds per sample without draws", {"random": {}, "derived": {}}, "seeds", "no [random]"),
    ("a bad seeds word", {"seeds": "each"}, "seeds", ""),
]

GOOD = {"scenario": "paper-doorway", "sample_order": "trial", "seeds": "sample",
        "random": {"w": {"low": 0.6, "high": 0.8, "n": 3}},
        "derived": {"obstacles.door.width": "round(w, 2)"}}


@pytest.mark.parametrize(("what", "change", "key", "words"), BAD, ids=[b[0] for b in BAD])
def test_bad_specs_name_the_file_and_key(what, change, key, words):
    with pytest.raises(InputError) as e:
        spec_from_dict({**GOOD, **change}, "bad.toml")
    assert (e.value.file, e.value.key) == ("bad.toml", key), str(e.value)
    assert words in e.value.message


def test_a_bad_derived_key_is_one_error_line_and_exit_2(tmp_path, write_spec, capsys):
    spec = write_spec("""
        scenario = "paper-doorway"
        sample_order = "trial"
        [random]
        w = { low = 0.6, high = 0.8, n = 3 }
        [derived]
        "obstacles.door.width" = "open('/etc/passwd')"
        """)
    db = tmp_path / "s.sqlite"
    assert main(["sweep", str(spec), "--store", str(db), "--workers", "0"]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(f"error: {spec}: derived.obstacles.door.width: unknown function "
                          "'open'") and err.count("\n") == 1
    assert out == "" and not db.exists()
