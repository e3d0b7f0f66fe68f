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

import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.errors import InputError
from mpcshare.loop import MODES, Loop, RunResult, StepRecord, make_loop
from mpcshare.runner import summarize
from mpcshare.scenario import load_scenario

from .record import (
    ReplaySource,
    Session,
    check_writable,
    compare_traces,
    make_result,
    read_session,
    replay_session,
    run_until,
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


def drive_session(
    scenario: str | Path,
    source: Any,
    *,
    overrides: Sequence[str] = (),
    mode: str = "collaborative",
    seed: int = 0,
    backend: str | None = None,
    horizon: int | None = None,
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
    scenario : str or Path
        A built-in scenario name or a TOML file.
    source : HumanSource
        The human: a :class:`~mpcshare.drive.joystick.JoystickSource`,
        :class:`~mpcshare.drive.joystick.KeyboardSource`, or any scripted source.
    overrides : sequence of str
        ``KEY=VALUE`` scenario overrides.
    mode, seed, backend, horizon
        As for ``mpcshare run``.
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
    if mode not in MODES:
        raise InputError("argument", "--mode", f"must be one of {', '.join(MODES)}")
    if steps is not None and steps < 0:
        raise InputError("argument", "--steps", "must be >= 0")
    if record is not None:
        check_writable(record)
    sc = load_scenario(scenario, list(overrides))
    try:
        loop = make_loop(sc, mode=mode, seed=seed, backend=backend, horizon=horizon,
                         human=source)
    except (ImportError, KeyError, ValueError) as e:
        raise InputError(sc.source, "(scenario)", str(e)) from None
    label = source_label or getattr(source, "label", None) or (
        "human model" if source is None else type(source).__name__)
    header = session_header(loop, str(scenario), overrides, label)

    view: Any = None
    screen: Any = None
    pg: Any = None
    if window or screenshot is not None:
        from .joystick import import_pygame
        from .view import DriveView, Frame

        pg = import_pygame()
        if window:
            screen = open_window(size, f"mpcshare drive: {loop.scenario.name}")
        view = DriveView(loop.scenario, loop.world, size=size)

    T = loop.scenario.sim.T
    trail: list[tuple[float, float]] = [(float(loop.pose[0]), float(loop.pose[1]))]
    quit_flag = False
    last: list[StepRecord] = []
    stamps: list[float] = []
    clock = pg.time.Clock() if (pg is not None and realtime) else None

    def lines() -> list[str]:
        out = [f"mode: {mode}   seed: {seed}", f"source: {label}"]
        if len(stamps) > 1:
            p = np.diff(stamps[-50:])
            out.append(f"period {1e3 * p.mean():.0f} ms (T = {1e3 * T:.0f} ms)")
        out.append("Esc: quit")
        return out

    def show(outcome: str | None = None, hit: str | None = None) -> None:
        if view is None:
            return
        pose = loop.pose
        hits = loop.laser.scan(pose, None, loop.t).hit_points()
        view.draw(Frame(pose=pose, record=last[-1] if last else None, hits=hits,
                        trail=np.asarray(trail), outcome=outcome, hit=hit, t=loop.t,
                        lines=lines()))
        if screen is not None:
            screen.blit(view.surface, (0, 0))
            pg.display.flip()

    def events() -> bool:
        """Handle window events; True when the driver asks to quit."""
        if screen is None:
            return False
        asked = False
        for ev in pg.event.get():
            if ev.type == pg.QUIT or (ev.type == pg.KEYDOWN and ev.key == pg.K_ESCAPE):
                asked = True
            elif ev.type == getattr(pg, "JOYDEVICEREMOVED", -1) and hasattr(source, "connected"):
                source.connected = False
        return asked

    def stop(done: int) -> bool:
        nonlocal quit_flag
        if steps is not None and done >= steps:
            return True
        if events():
            quit_flag = True
        return quit_flag

    def on_step(rec: StepRecord) -> None:
        last.append(rec)
        trail.append((float(loop.pose[0]), float(loop.pose[1])))
        stamps.append(time.perf_counter())
        show()
        if clock is not None:
            clock.tick(1.0 / T)

    show()
    if clock is not None:
        clock.tick(1.0 / T)
    stamps.append(time.perf_counter())
    t0 = time.perf_counter()
    try:
        records, term, hit = run_until(loop, stop, on_step)
    except KeyboardInterrupt:  # Ctrl-C at the terminal ends the session like Esc
        records, term, hit = last, "stopped", None
    wall = time.perf_counter() - t0
    res = make_result(loop, records, term, hit, wall)
    summary = summarize(res, loop.pose.tolist())
    show(term, hit)
    if screenshot is not None and view is not None:
        view.save(screenshot)
    out = DriveResult(result=res, summary=summary, header=header, loop=loop,
                      periods=np.diff(np.asarray(stamps)))
    if record is not None:
        write_session(record, header, res, summary, {"realtime": out.realtime()})
    if hold and screen is not None and term != "stopped":
        _hold(pg)
    if screen is not None:
        pg.display.quit()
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
