"""Joystick and keyboard sources: axis signs, deadzone, ramp, an unplugged stick."""

from __future__ import annotations

import numpy as np
import pygame
import pytest

from mpcshare.drive.joystick import (
    JoystickSource,
    KeyboardSource,
    apply_deadzone,
)

POSE = np.zeros(3)


class FakeStick:
    """pygame's joystick API: get_axis(i) in [-1, 1], up is negative y, right positive x."""

    def __init__(self, x=0.0, y=0.0):
        self.axes = [x, y]
        self.gone = False

    def get_axis(self, i):
        if self.gone:
            raise pygame.error("Joystick not initialized")
        return self.axes[i]


def test_deadzone_removes_the_centre_and_rescales_to_full():
    assert apply_deadzone(0.05, 0.1) == 0.0
    assert apply_deadzone(-0.1, 0.1) == 0.0
    assert apply_deadzone(1.0, 0.1) == 1.0
    assert apply_deadzone(-1.0, 0.1) == -1.0
    assert apply_deadzone(0.55, 0.1) == pytest.approx(0.5)
    assert np.isnan(apply_deadzone(float("nan"), 0.1))


def test_stick_up_is_forward_and_stick_right_turns_clockwise():
    js = FakeStick(x=0.0, y=-1.0)  # pygame: pushed up reads y = -1
    src = JoystickSource(js, deadzone=0.1)
    inp = src.step(0.0, POSE)
    assert inp.valid and inp.v_axis == 1.0 and inp.omega_axis == 0.0
    js.axes = [1.0, 0.0]  # pushed right: a clockwise turn is a negative omega
    inp = src.step(0.1, POSE)
    assert inp.v_axis == 0.0 and inp.omega_axis == -1.0
    js.axes = [-0.05, 0.08]  # drift inside the deadzone reads as a released stick
    inp = src.step(0.2, POSE)
    assert inp.v_axis == 0.0 and inp.omega_axis == 0.0


def test_unplugged_stick_gives_invalid_released_input():
    js = FakeStick(y=-1.0)
    src = JoystickSource(js)
    assert src.step(0.0, POSE).valid
    js.gone = True
    inp = src.step(0.1, POSE)
    assert not inp.valid and inp.v_axis == 0.0 and inp.omega_axis == 0.0
    assert not src.step(0.2, POSE).valid  # stays disconnected


def test_keyboard_ramps_up_and_releases_at_its_rates():
    held: set[int] = set()
    src = KeyboardSource(ramp=2.0, release=4.0, pressed=lambda: held)
    src.reset(np.random.default_rng(0))
    assert src.step(0.0, POSE).v_axis == 0.0
    held.add(pygame.K_UP)
    vs = [src.step(0.1 * k, POSE).v_axis for k in range(1, 8)]
    # 2 /s: 0.2 per 0.1 s step, saturating at 1 after 0.5 s.
    assert vs == pytest.approx([0.2, 0.4, 0.6, 0.8, 1.0, 1.0, 1.0])
    held.clear()
    held.add(pygame.K_LEFT)
    inp = src.step(0.8, POSE)
    assert inp.v_axis == pytest.approx(0.6)  # released: back toward 0 at 4 /s
    assert inp.omega_axis == pytest.approx(0.2)  # left turns counter-clockwise: positive
    held.clear()
    held.add(pygame.K_RIGHT)
    assert src.step(0.9, POSE).omega_axis == pytest.approx(-0.2)  # reversing at 4 /s
    held.add(pygame.K_SPACE)
    inp = src.step(1.0, POSE)
    assert inp.v_axis == 0.0 and inp.omega_axis == 0.0  # brake


def test_keyboard_ramp_depends_on_loop_time_not_on_calls():
    held = {pygame.K_DOWN}
    a = KeyboardSource(pressed=lambda: held)
    b = KeyboardSource(pressed=lambda: held)
    a.step(0.0, POSE)
    b.step(0.0, POSE)
    a.step(0.2, POSE)
    for t in (0.05, 0.1, 0.15, 0.2):
        out = b.step(t, POSE)
    assert out.v_axis == pytest.approx(a.v) == pytest.approx(-0.4)
