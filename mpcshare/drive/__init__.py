"""Drive a scenario yourself: a joystick or the keyboard, a live view, record and replay.

``mpcshare drive SCENARIO [--joystick N | --keyboard] [--record FILE] [--set KEY=VALUE]``
opens a window (:mod:`mpcshare.drive.view`) and runs the closed loop in real time, one step
per scenario period T, with a person's stick as the human source
(:mod:`mpcshare.drive.joystick`). Without ``--joystick`` or ``--keyboard`` it takes
joystick 0 if one is connected, else the keyboard. Esc or closing the window ends the
session (termination ``stopped``); a run that ends by itself (goal, collision, fall,
timeout) stays on screen until Esc, Enter, Space or closing the window.

``--record FILE`` writes the whole session as one file (:mod:`mpcshare.drive.record`: JSON
Lines holding the scenario and overrides, mode, seed, T, the raw human input of every step,
and the trace and summary exactly as ``mpcshare run`` writes them).
``mpcshare replay FILE --out DIR`` re-runs the loop on the recorded inputs and writes
``DIR/trace.csv`` and ``DIR/summary.json`` like ``run``; it says whether the replayed trace
matches the recorded one step for step (every column but the measured ``solve_us``).

For scripts and tests, :func:`drive_session` runs a session with any human source (a
scripted one needs no keyboard), with or without a window and real-time pacing.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.loop import Loop, RunResult, StepRecord
from mpcshare.runner import summarize
from mpcshare.runspec import RunSpec

from .record import (
    ReplaySource,
    Session,
    check_writable,
    compare_traces,
    read_session,
    replay_session,
    session_header,
    write_session,
)

__all__ = [
    "DriveResult",
    "ReplaySource",
    "Session",
    "compare_traces",
    "drive_session",
    "open_window",
    "read_session",
    "replay_session",
]

#: Window size in [px].
WINDOW_SIZE = (1120, 560)


def open_window(size: tuple[int, int] = WINDOW_SIZE, title: str = "mpcshare drive") -> Any:
    """Open the pygame window; no usable display is an :class:`InputError`.

    Without a display server SDL falls back to an invisible ``offscreen`` driver: that is
    refused unless ``SDL_VIDEODRIVER`` was set on purpose (``dummy`` for headless tests).
    """
    from .joystick import import_pygame

    pg = import_pygame()
    explicit = os.environ.get("SDL_VIDEODRIVER")
    hint = "(no X11/Wayland session? set SDL_VIDEODRIVER=dummy to drive without a window)"
    if (not explicit and sys.platform.startswith("linux")
            and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))):
        raise InputError("display", "(pygame)", f"no display available {hint}")
    try:
        pg.display.init()
    except pg.error as e:
        raise InputError("display", "(pygame)", f"no display available: {e} {hint}") from None
    if not explicit and pg.display.get_driver() in ("offscreen", "dummy"):
        pg.display.quit()
        raise InputError("display", "(pygame)", f"no display available {hint}")
    try:
        screen = pg.display.set_mode(size)
    except pg.error as e:
        raise InputError("display", "(pygame)", f"cannot open a window: {e} {hint}") from None
    pg.display.set_caption(title)
    return screen


@dataclass
class DriveResult:
    """A finished driven session.

    Attributes
    ----------
    result : RunResult
        The records, termination and the human inputs, as a ``run`` would give.
    summary : dict
        Exactly ``summary.json`` (termination ``stopped`` if the driver quit first).
    header : dict
        The recording's header (scenario, overrides, mode, seed, T, ...).
    loop : Loop
        The loop, at the session's last pose.
    periods : numpy.ndarray
        Wall-clock time between successive steps in [s] (real-time pacing check).
    """

    result: RunResult
    summary: dict[str, Any]
    header: dict[str, Any]
    loop: Loop
    periods: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def realtime(self) -> dict[str, Any]:
        """Real-time figures: mean and max step period [s], and steps later than 1.5 T."""
        T = self.loop.scenario.sim.T
        p = self.periods
        return {
            "T_s": T,
            "mean_period_s": float(p.mean()) if len(p) else None,
            "max_period_s": float(p.max()) if len(p) else None,
            "late_steps": int(np.sum(p > 1.5 * T)),
        }


class _Display:
    """The window (or an off-screen view for a screenshot), its events and its pacing."""

    def __init__(self, loop: Loop, source: Any, label: str, *, window: bool,
                 screenshot: bool, realtime: bool, size: tuple[int, int]) -> None:
        self.loop, self.source, self.label = loop, source, label
        self.view: Any = None
        self.screen: Any = None
        self.pg: Any = None
        if window or screenshot:
            from .joystick import import_pygame
            from .view import DriveView

            self.pg = import_pygame()
            if window:
                self.screen = open_window(size, f"mpcshare drive: {loop.scenario.name}")
            self.view = DriveView(loop.scenario, loop.world, size=size)
        self.clock = self.pg.time.Clock() if (self.pg is not None and realtime) else None
        self.trail: list[tuple[float, float]] = [(float(loop.pose[0]), float(loop.pose[1]))]
        self.last: StepRecord | None = None
        self.stamps: list[float] = []

    def lines(self) -> list[str]:
        """The text beside the view: mode, seed, source, the measured period."""
        loop = self.loop
        out = [f"mode: {loop.mode}   seed: {loop.seed}", f"source: {self.label}"]
        if len(self.stamps) > 1:
            p = np.diff(self.stamps[-50:])
            out.append(f"period {1e3 * p.mean():.0f} ms (T = {1e3 * loop.T:.0f} ms)")
        out.append("Esc: quit")
        return out

    def show(self, outcome: str | None = None, hit: str | None = None) -> None:
        """Draw the current pose (and the run's end, if given)."""
        if self.view is None:
            return
        from .view import Frame

        loop = self.loop
        pose = loop.pose
        hits = loop.laser.scan(pose, None, loop.t).hit_points()
        self.view.draw(Frame(pose=pose, record=self.last, hits=hits,
                             trail=np.asarray(self.trail), outcome=outcome, hit=hit, t=loop.t,
                             lines=self.lines()))
        if self.screen is not None:
            self.screen.blit(self.view.surface, (0, 0))
            self.pg.display.flip()

    def quit_asked(self) -> bool:
        """Handle window events; True when the driver asks to quit (Esc, window closed)."""
        if self.screen is None:
            return False
        pg, asked = self.pg, False
        for ev in pg.event.get():
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key == pg.K_ESCAPE):
                asked = True
            elif (ev.type == getattr(pg, "JOYDEVICEREMOVED", -1)
                  and hasattr(self.source, "connected")):
                self.source.connected = False
        return asked

    def tick(self) -> None:
        """Wait for the next period T (real-time pacing) and stamp the time."""
        if self.clock is not None:
            self.clock.tick(1.0 / self.loop.T)
        self.stamps.append(time.perf_counter())

    def on_step(self, rec: StepRecord) -> None:
        """After each step: remember it, draw it, keep the pace."""
        self.last = rec
        self.trail.append((float(self.loop.pose[0]), float(self.loop.pose[1])))
        self.show()
        self.tick()


@contextlib.contextmanager
def _ctrl_c_stops(flag: list[bool]) -> Iterator[None]:
    """Ctrl-C at the terminal ends the session like Esc: it sets ``flag[0]``."""
    def handler(signum: int, frame: Any) -> None:
        flag[0] = True

    try:
        old = signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread: Ctrl-C stays an exception
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


def drive_session(
    spec: RunSpec | str | Path,
    source: Any,
    *,
    steps: int | None = None,
    record: str | Path | None = None,
    screenshot: str | Path | None = None,
    window: bool = True,
    realtime: bool = True,
    hold: bool = False,
    source_label: str | None = None,
    size: tuple[int, int] = WINDOW_SIZE,
) -> DriveResult:
    """Drive one session with any human source; optionally record it and screenshot it.

    Parameters
    ----------
    spec : RunSpec, or a scenario (a built-in name or a TOML file)
        What to run: scenario, overrides, mode, seed, backend, horizon, as for
        ``mpcshare run``.
    source : HumanSource
        The human: a :class:`~mpcshare.drive.joystick.JoystickSource`,
        :class:`~mpcshare.drive.joystick.KeyboardSource`, or any scripted source.
    steps : int, optional
        Stop (termination ``stopped``) after this many steps if the run has not ended.
    record : path, optional
        Write the session recording here (:mod:`mpcshare.drive.record`).
    screenshot : path, optional
        Save the last frame of the view here (PNG).
    window : bool
        Open a window, handle its events (Esc / close quits) and show each step.
    realtime : bool
        Pace the loop at one step per period T (``pygame.time.Clock``); False runs flat out.
    hold : bool
        After a run ends by itself, keep the window until Esc, Enter, Space or close.
    source_label : str, optional
        How the recording names the source (default: the source's ``label`` or class name).
    size : (int, int)
        View size in [px].

    Returns
    -------
    DriveResult
    """
    if not isinstance(spec, RunSpec):
        spec = RunSpec(spec)
    if steps is not None and steps < 0:
        raise InputError("argument", "--steps", "must be >= 0")
    if record is not None:
        check_writable(record)
    loop = spec.make_loop(human=source)
    label = source_label or getattr(source, "label", None) or (
        "human model" if source is None else type(source).__name__)
    header = session_header(loop, spec.source, spec.overrides, label)
    display = _Display(loop, source, label, window=window, screenshot=screenshot is not None,
                       realtime=realtime, size=size)
    quit_flag = [False]

    def stop(done: int) -> bool:
        if steps is not None and done >= steps:
            return True
        if display.quit_asked():
            quit_flag[0] = True
        return quit_flag[0]

    display.show()
    display.tick()
    with _ctrl_c_stops(quit_flag):
        res = loop.run(stop, display.on_step)
    summary = summarize(res)
    display.show(res.termination, res.hit)
    if screenshot is not None and display.view is not None:
        display.view.save(screenshot)
    out = DriveResult(result=res, summary=summary, header=header, loop=loop,
                      periods=np.diff(np.asarray(display.stamps)))
    if record is not None:
        write_session(record, header, res, summary, {"realtime": out.realtime()})
    if hold and display.screen is not None and res.termination != "stopped":
        _hold(display.pg)
    if display.screen is not None:
        display.pg.display.quit()
    return out


def _hold(pg: Any) -> None:
    """Keep the last frame on screen until Esc, Enter, Space or the window is closed."""
    clock = pg.time.Clock()
    while True:
        for ev in pg.event.get():
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key in (
                    pg.K_ESCAPE, pg.K_RETURN, pg.K_KP_ENTER, pg.K_SPACE)):
                return
        clock.tick(30)
