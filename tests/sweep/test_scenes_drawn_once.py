"""write_scenes draws a folder of scenes once: again only when what decides them changes.

Break tried: the stamp check made ``if False`` (always draw) fails
``test_unchanged_scenes_are_not_drawn_again`` (the patched generator is called).
"""

from __future__ import annotations

import pytest

from mpcshare.generate import FieldParams
from mpcshare.sweep import scenes


def test_unchanged_scenes_are_not_drawn_again(tmp_path, monkeypatch):
    first = scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))
    text = [f.path.read_bytes() for f in first]

    def refuse(*args, **kwargs):
        raise AssertionError("drawn again")

    monkeypatch.setattr(scenes, "generate", refuse)
    again = scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))
    assert again == first and [f.path.read_bytes() for f in again] == text
    # Other parameters, or a scene file gone: drawn again.
    with pytest.raises(AssertionError, match="drawn again"):
        scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="route"))
    first[1].human_path.unlink()
    with pytest.raises(AssertionError, match="drawn again"):
        scenes.write_scenes(tmp_path, "field", 2, 5, FieldParams(driver="straight"))
