"""The safety layer in the closed loop: faults stop the platform, invariants always hold.

Loop level: ``RunSpec("paper-obstacles", overrides=...).make_loop()``
stepped to its end. The fault tests need the loop's safety hooks (``loop.injector``,
``loop.supervisor``) and skip, saying so, until the loop has them. The invariants under
hypothesis (alpha in [0, 1], commands within the limits, no NaN in the trace) hold with or
without them; the speed limit near obstacles needs them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

T = 0.1
ONSET = 1.0  # [s]: the platform is at speed by then, and far from B, C and D


def build(overrides=(), human=None, mode="collaborative", seed=0):
    from mpcshare.runspec import RunSpec

    return RunSpec("paper-obstacles", mode=mode, seed=seed,
                   overrides=tuple(overrides)).make_loop(human=human)


def has_hooks(loop) -> bool:
    return hasattr(loop, "supervisor") and hasattr(loop, "injector")


def need_hooks(loop):
    assert has_hooks(loop), "the loop lost its safety hooks (loop.injector, loop.supervisor)"


def forward_stick():
    """Neutral at switch-on (t = 0), then 60 % forward: straight along +x at 0.3 m/s."""
    from mpcshare.human.sources import ScriptedSource

    return ScriptedSource([(0.0, 0.0, 0.0), (0.1, 0.6, 0.0)])


class Watch:
    """Steps a loop to its end, keeping every record and every set point handed to the
    execution layer."""

    def __init__(self, loop):
        self.loop = loop
        self.setpoints: list[np.ndarray] = []
        step = loop.execution.step

        def watched(state, setpoint, T, *a, **k):
            self.setpoints.append(np.array(setpoint, dtype=float))
            return step(state, setpoint, T, *a, **k)

        loop.execution.step = watched
        self.result = loop.run()
        self.records = self.result.records

    def col(self, name):
        return np.array([getattr(r, name) for r in self.records])


def fault_spec(kind, start=ONSET, duration=None):
    dur = "inf" if duration is None else repr(float(duration))
    return f'faults=[{{kind="{kind}", start={start!r}, duration={dur}}}]'


# -- the paper's runs are untouched by the supervisor ----------------------------------------

@pytest.mark.parametrize("mode", ["collaborative", "human", "anm"])
def test_without_faults_the_supervisor_stays_silent(mode):
    loop = build(["sim.t_max=3.0"], mode=mode)
    need_hooks(loop)
    res = loop.run()
    faults = {r.fault for r in res.records}
    assert faults == {""}, (
        f"faults {faults - {''}} in a run without injected faults (a human model whose "
        "first sample is deflected is held by the switch-on latch: it must start in neutral)")
    assert res.termination != "stopped"
    assert math.hypot(res.records[-1].x, res.records[-1].y) > 0.2 or mode == "anm"


# -- each fault: named in the same step, a stop within the braking distance, "stopped" -------

FAULTS = {
    # kind: (duration [s] or None for the rest of the run, detection delay [steps])
    "joystick_nan": (1.0, 0),
    "joystick_inf": (1.0, 0),
    "joystick_out_of_range": (1.0, 0),
    "joystick_invalid": (1.0, 0),
    "joystick_stale": (1.0, 3),   # 0.3 s > the 0.2 s timeout, at T = 0.1 s
    "scan_stale": (None, 3),      # 0.3 s > 2 periods
    "scan_empty": (None, 0),
    "scan_invalid": (None, 0),
}


@pytest.mark.parametrize("kind", sorted(FAULTS))
def test_fault_stops_the_platform_within_the_braking_distance(kind):
    duration, delay = FAULTS[kind]
    loop = build(["sim.t_max=20", fault_spec(kind, duration=duration)], human=forward_stick())
    need_hooks(loop)
    a_max = loop.scenario.platform.a_max
    w = Watch(loop)
    k_onset = round(ONSET / T)
    faults = w.col("fault")
    k_f = int(np.flatnonzero(faults != "")[0])
    assert k_f == k_onset + delay, (k_f, k_onset, delay)  # named in the step it is due
    assert faults[k_f] == kind
    assert all(f == "" for f in faults[:k_f])
    # Speed at detection: the distance covered in the step before, over T (at 0.3 m/s by
    # then, constant: the script is a constant forward stick).
    x, y = w.col("x"), w.col("y")
    v0 = math.hypot(x[k_f] - x[k_f - 1], y[k_f] - y[k_f - 1]) / T
    assert v0 > 0.25
    end = loop.pose
    travel = math.hypot(end[0] - x[k_f], end[1] - y[k_f])
    assert travel <= v0 ** 2 / (2 * a_max) + v0 * T + 1e-6, (travel, v0)
    # The run ends "stopped", the fault named; and nothing after the stop moved it.
    assert w.result.termination == "stopped"
    assert loop.supervisor.end_fault == kind
    stop_after = loop.scenario.safety.stop_after
    assert (len(w.records) - k_f) * T <= v0 / a_max + stop_after + 3 * T
    assert all(np.isfinite(s).all() for s in w.setpoints)


def test_stopped_run_summary_names_the_fault(tmp_path):
    import json

    from mpcshare.cli import main

    loop = build()
    need_hooks(loop)
    out = tmp_path / "o"
    assert main(["run", "paper-obstacles", "--set", "sim.t_max=10",
                 "--set", fault_spec("scan_invalid"), "--out", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["termination"] == "stopped" and s["fault"] == "scan_invalid"


def test_a_fault_that_clears_under_a_released_stick_lets_the_run_go_on():
    from mpcshare.human.sources import ScriptedSource

    # NaN from 1.0 s to 1.3 s; the human lets go at 1.5 s and pushes again at 2.0 s.
    stick = ScriptedSource([(0.0, 0.0, 0.0), (0.1, 0.6, 0.0), (1.5, 0.0, 0.0), (2.0, 0.6, 0.0)])
    loop = build(["sim.t_max=4", fault_spec("joystick_nan", duration=0.3)], human=stick)
    need_hooks(loop)
    w = Watch(loop)
    t, fault, x = w.col("t"), w.col("fault"), w.col("x")
    assert set(fault[(t > 0.95) & (t < 1.45)]) == {"joystick_nan"}  # latched past 1.3 s
    assert set(fault[t > 1.55]) == {""}
    assert w.result.termination == "timeout" and x[-1] > x[round(2.0 / T)] + 0.3


def test_switch_on_with_the_stick_deflected_no_motion_until_neutral():
    from mpcshare.human.sources import ScriptedSource

    # Held fully forward from switch-on; released at 1.0 s; pushed at 1.5 s.
    stick = ScriptedSource([(0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (1.5, 0.6, 0.0)])
    loop = build(["sim.t_max=3"], human=stick)
    need_hooks(loop)
    w = Watch(loop)
    t, x, fault = w.col("t"), w.col("x"), w.col("fault")
    still = t < 1.5 + 1e-9  # the record at t holds the pose at the start of step t
    assert np.all(x[still] == x[0]) and np.all(w.col("v")[t < 1.0 - 1e-9] == 0.0)
    assert set(fault[t < 1.0 - 1e-9]) == {"switch_on_deflected"}
    assert set(fault[t > 1.0 - 1e-9]) == {""}
    assert x[-1] > x[0] + 0.2


def test_switch_on_deflected_injected_holds_a_modelled_human():
    loop = build(["sim.t_max=10", fault_spec("joystick_deflected", start=0.0, duration=0.5)])
    need_hooks(loop)
    w = Watch(loop)
    assert np.all(w.col("x") == 0.0) and np.all(w.col("y") == 0.0)
    assert w.result.termination == "stopped"
    assert loop.supervisor.end_fault == "switch_on_deflected"


def test_injected_sequencer_failure_is_the_counted_fallback():
    loop = build(["sim.t_max=3", fault_spec("sequencer_fail", duration=0.5)],
                 human=forward_stick())
    need_hooks(loop)
    res = loop.run()
    assert res.fallbacks >= 5, "sequencer_fail injected for 0.5 s: expected >= 5 fallbacks"
    for name in ("u_x", "u_y", "u_theta", "v", "omega"):
        assert np.isfinite(res.column(name)).all()
    assert res.termination != "stopped"


# -- invariants under hypothesis ------------------------------------------------------------

POSE_AND_COMMAND = ("x", "y", "theta", "jv", "jw", "uh_x", "uh_y", "uh_theta", "uc_x", "uc_y",
                    "uc_theta", "ua_x", "ua_y", "ua_theta", "u_x", "u_y", "u_theta", "v",
                    "omega")

scenario_overrides = st.fixed_dictionaries({
    "human.tremor_amplitude": st.floats(0.0, 0.4),
    "human.lapse_rate": st.floats(0.0, 2.0),
    "human.lapse_duration": st.floats(0.0, 1.0),
    "human.speed": st.floats(0.05, 0.5),
    "mediator.C": st.floats(0.05, 3.0),
    "mediator.P0": st.floats(0.0, 1.0),
    "platform.v_max": st.floats(0.3, 1.0),
    "platform.omega_max": st.floats(0.3, 2.0),
    "anm.v_nominal": st.floats(0.05, 0.3),
})
faults_drawn = st.lists(
    st.tuples(st.sampled_from(["joystick_nan", "joystick_stale", "scan_stale", "scan_empty",
                               "joystick_deflected", "joystick_out_of_range"]),
              st.floats(0.0, 4.0), st.floats(0.1, 2.0)),
    max_size=2,
)


def _run_invariants(values, faults, mode, seed, extra=()):
    ov = [f"{k}={v!r}" for k, v in values.items()] + ["sim.t_max=5"]
    ov += list(extra)
    loop = build(ov, mode=mode, seed=seed)
    if faults and has_hooks(loop):
        items = ", ".join(f'{{kind="{k}", start={s!r}, duration={d!r}}}' for k, s, d in faults)
        loop = build(ov + [f"faults=[{items}]"], mode=mode, seed=seed)
    scans = []
    scan = loop.laser.scan

    def watched(*a, **k):
        s = scan(*a, **k)
        scans.append(s)
        return s

    loop.laser.scan = watched
    w = Watch(loop)
    return loop, w, scans


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(values=scenario_overrides, faults=faults_drawn,
       mode=st.sampled_from(["collaborative", "collaborative", "human", "anm"]),
       seed=st.integers(0, 2**31 - 1))
def test_invariants_hold_in_every_run(values, faults, mode, seed):
    loop, w, _ = _run_invariants(values, faults, mode, seed)
    p = loop.scenario.platform
    alpha = w.col("alpha")
    assert np.all((alpha >= 0.0) & (alpha <= 1.0)), alpha
    for name in POSE_AND_COMMAND:
        assert np.isfinite(w.col(name)).all(), name
    assert np.all(np.abs(w.col("v")) <= p.v_max + 1e-9)
    assert np.all(np.abs(w.col("omega")) <= p.omega_max + 1e-9)
    assert all(np.isfinite(s).all() for s in w.setpoints)
    s = loop.state
    assert math.isfinite(s.v) and math.isfinite(s.omega)
    assert abs(s.v) <= p.v_max + 1e-9 and abs(s.omega) <= p.omega_max + 1e-9
    if not faults or not has_hooks(loop):  # not vacuous: without faults the platform moves
        x, y = w.col("x"), w.col("y")
        assert math.hypot(x[-1] - x[0], y[-1] - y[0]) > 0.05 or len(x) < 10, (
            "the platform did not move in a run without faults")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(values=scenario_overrides, limit=st.floats(0.05, 0.25), near=st.floats(0.8, 2.0),
       speed=st.floats(0.2, 0.5), seed=st.integers(0, 2**31 - 1))
def test_speed_limit_near_obstacles_is_never_exceeded(values, limit, near, speed, seed):
    # Start past the hole B, heading for the box C 1.1 m ahead: the zone is entered early.
    values = {**values, "human.speed": speed, "platform.v_max": max(values["platform.v_max"],
                                                                      speed)}
    extra = [f"safety.speed_limit_near_obstacles={limit!r}", f"safety.near_distance={near!r}",
             "start=[2.2, 0.0, 0.0]", "human.route=[[7.0, 0.0]]", "sim.t_max=6"]
    loop, w, scans = _run_invariants(values, [], "collaborative", seed, extra)
    need_hooks(loop)
    x = np.append(w.col("x"), loop.pose[0])
    y = np.append(w.col("y"), loop.pose[1])
    realised = np.hypot(np.diff(x), np.diff(y)) / T  # the plant's speed over each period
    NEAR_STEPS["runs"] += 1
    for rec, scan in zip(w.records, scans, strict=True):
        pts = scan.hit_points()
        if len(pts) == 0:
            continue
        d = float(np.min(np.hypot(pts[:, 0] - rec.x, pts[:, 1] - rec.y)))
        if d <= near:
            NEAR_STEPS["n"] += 1
            applied = math.hypot(rec.u_x, rec.u_y) / T
            assert applied <= limit + 1e-9, (rec.k, applied, limit, d)
            # The plant too, from its first step in the zone (entered slowed down:
            # limit_increment is given the plant's speed and a_max), within 1 %: the tracking
            # law adds k_x e_x to catch up the previous period's residual (0.26 % at worst
            # in 60 random runs). A hard cap would need the execution layer to saturate v.
            assert realised[rec.k] <= limit * 1.01, (rec.k, realised[rec.k], limit, d)


NEAR_STEPS = {"n": 0, "runs": 0}


def test_speed_limit_test_was_not_vacuous():
    # Runs after the property test (file order): the zone must have been entered.
    if NEAR_STEPS["runs"] == 0:
        pytest.skip("run with the speed-limit property test (this checks it saw the zone)")
    assert NEAR_STEPS["n"] > 0, "the speed-limit property never saw a step near an obstacle"
