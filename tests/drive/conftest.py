"""Shared fixtures of the drive tests: headless pygame and a scripted human source."""

from __future__ import annotations

import math
import os

# Headless: no window, no sound card, for every test module here (pytest imports this file
# before them). Must be set before pygame is imported anywhere.
os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import pytest  # noqa: E402

from mpcshare.human import HumanInput  # noqa: E402


class ScriptedStick:
    """A person who pushes forward and weaves left and right: v = 0.8, omega = 0.6 sin(t).

    The stick is in neutral for the first two steps (t < 0.15 s), as at a switch-on.
    """

    label = "scripted weave"

    def __init__(self, v: float = 0.8, w: float = 0.6) -> None:
        self.v, self.w = v, w
        self.calls = 0

    def reset(self, rng):
        self.calls = 0

    def step(self, t, pose):
        self.calls += 1
        if t < 0.15:
            return HumanInput(t=float(t), v_axis=0.0, omega_axis=0.0, valid=True)
        return HumanInput(t=float(t), v_axis=self.v, omega_axis=self.w * math.sin(t),
                          valid=True)


@pytest.fixture
def scripted():
    return ScriptedStick()
