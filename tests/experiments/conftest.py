"""Fixtures of the experiment-script tests: what every quick run of a study must have written."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpcshare.cli.figures import load_experiment

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def _check_outputs(out: Path, name: str) -> str:
    """The quick run wrote its fragment and figure under ``out/studies``; return the text."""
    md = out / "studies" / f"{name}.md"
    png = out / "studies" / f"{name}.png"
    text = md.read_text()
    assert text.startswith("## "), text[:80]
    assert f"](studies/{name}.png)" in text
    assert "QUICK" in text
    assert "|---|" in text  # a table is there
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return text


@pytest.fixture
def check_outputs():
    """``check_outputs(out_dir, name) -> fragment text``, asserting the outputs exist."""
    return _check_outputs


def _script(name: str):
    return load_experiment(EXPERIMENTS / f"{name}.py")


@pytest.fixture(scope="session")
def script():
    """``script(NAME)``: the module ``experiments/NAME.py`` (loaded by path, as a script)."""
    return _script


@pytest.fixture(scope="session")
def quick_run(tmp_path_factory):
    """``quick_run(NAME) -> (out folder, result)`` of ``experiments/study_NAME.py``'s quick run."""

    def run(name: str):
        out = tmp_path_factory.mktemp(name)
        return out, _script(f"study_{name}").main(out, quick=True)

    return run
