"""The sweep studies' shared command line (:func:`mpcshare.sweep.study.study_options`)."""

from __future__ import annotations

import pytest

from mpcshare.sweep.study import study_options


def test_no_arguments_give_the_defaults():
    """Break tried: ``run`` read as ``"--report" in argv`` fails it."""
    assert study_options([], 2) == {"out_dir": "figures", "quick": False, "run": True,
                                    "workers": 2, "only": None}


@pytest.mark.parametrize("argv, expected", [
    (["out", "--quick"], {"out_dir": "out", "quick": True}),
    (["--report", "--workers=3"], {"run": False, "workers": 3}),
    (["--schemes=paper,collaborative", "d"], {"out_dir": "d",
                                               "only": ("paper", "collaborative")}),
    (["--schemes=paper"], {"only": ("paper",)}),
])
def test_each_option_sets_its_keyword_and_only_it(argv, expected):
    """Every option as the studies documented it (``--workers=N``, ``--schemes=A,B``), and the
    first positional argument as the output folder; the rest keep their defaults."""
    defaults = study_options([], 1)
    assert study_options(argv, 1) == {**defaults, **expected}
