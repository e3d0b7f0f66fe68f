"""``mpcshare assess``: open-loop on a recording of a simulated run, the closed loop's numbers.

A closed-loop run of paper-obstacles (collaborative) is recorded as the scans the loop used,
the platform's poses and the human's commands; assessing that recording must give back the
loop's U_h, P_h, P_c, alpha and phase at every step, and a clearance to the scan's returns
that is never below the loop's clearance to the true obstacles (returns lie on surfaces).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from mpcshare.assess import assess, footprint_clearance, summarize_assessment
from mpcshare.cli import main
from mpcshare.human import HumanInput, joystick_to_command
from mpcshare.runspec import RunSpec
from mpcshare.scenario import load_scenario
from mpcshare.world.recordings import Recording, read_recording, write_bag

SCENARIO = "paper-obstacles"


def closed_loop_recording(overrides=()):
    """Run the closed loop; return its records and a Recording of what it sensed and did."""
    sc = load_scenario(SCENARIO, list(overrides))
    loop = RunSpec(sc).make_loop()
    scans, poses, cmds = [], [], []

    def sensed(rec):
        scans.append(loop.last_scan)
        poses.append([rec.x, rec.y, rec.theta])
        cmds.append(joystick_to_command(HumanInput(rec.t, rec.jv, rec.jw, True), sc.platform))

    records = loop.run(on_step=sensed).records
    recording = Recording(source="<closed loop>", format="memory", scans=scans,
                          poses=np.array(poses), mount=(sc.laser.mount_x, 0.0, 0.0),
                          commands=np.array(cmds), command_kind="twist",
                          pose_source="simulation", topics={"scan": "/scan"})
    return sc, records, recording


@pytest.fixture(scope="module")
def run():
    return closed_loop_recording()


def _check_equal(records, res, atol):
    assert len(res.records) == len(records)
    for name in ("uh_x", "uh_y", "uh_theta", "p_h", "p_c", "d_h", "d_c", "alpha",
                 "u_x", "u_y", "u_theta"):
        got = res.column(name)
        want = np.array([getattr(r, name) for r in records])
        np.testing.assert_allclose(got, want, atol=atol, rtol=0, err_msg=name)
    assert list(res.column("phase")) == [r.phase for r in records]


def test_assess_gives_the_closed_loops_alpha_back(run):
    sc, records, recording = run
    res = assess(recording, RunSpec(sc).make_loop())
    # The loop corrects the human near C: the claim is not met trivially by alpha = 0.
    assert max(r.alpha for r in records) > 0.9
    _check_equal(records, res, atol=1e-12)


def test_assess_clearance_to_the_returns_bounds_the_true_clearance():
    # Without range noise every return lies on a surface the laser sees: the footprint's
    # distance to the returns is never below its distance to the obstacles; and on the
    # approaches to C (x <= 3.25, C ahead) and to the doorway (5.0 <= x <= 5.9), where the
    # nearest obstacle is in the laser's view, it is that distance to within the beams'
    # spacing. (Beside and behind, the scan does not see it: no equality there.)
    sc, records, recording = closed_loop_recording(["laser.noise_std=0.0"])
    res = assess(recording, RunSpec(sc).make_loop())
    ours = res.column("clearance")
    loop = np.array([r.clearance for r in records])
    assert np.all(ours >= loop - 1e-9)
    x = np.array([r.x for r in records])
    ahead = (loop < 1.0) & (((x >= 2.0) & (x <= 3.25)) | ((x >= 5.0) & (x <= 5.9)))
    assert ahead.sum() > 50
    gap = ours[ahead] - loop[ahead]
    # LMS200 0.5 deg beams. Measured: median 0.2 mm, 90th percentile 1.8 mm, largest 30 mm
    # (where the footprint's nearest point on C is at the edge of the laser's view).
    assert np.median(gap) < 0.002
    assert np.percentile(gap, 90) < 0.01


@pytest.mark.parametrize("version", [1, 2])
def test_assess_through_a_bag_matches_to_float32(tmp_path, run, version):
    sc, records, recording = run
    bag = tmp_path / ("run.bag" if version == 1 else "run")
    write_bag(bag, recording.scans, recording.poses, recording.commands, version=version,
              mount=recording.mount)
    rec = read_recording(bag)
    res = assess(rec, RunSpec(sc).make_loop())
    # Ranges travel as float32 (about 1e-7 m); headings as quaternions.
    assert [r.phase for r in res.records] == [r.phase for r in records]
    np.testing.assert_allclose(res.column("alpha"), [r.alpha for r in records], atol=1e-4)


def test_footprint_clearance_is_the_distance_to_the_nearest_point():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert footprint_clearance(sq, np.array([[2.0, 0.5], [0.5, 3.0]])) == pytest.approx(1.0)
    assert footprint_clearance(sq, np.array([[2.0, 2.0]])) == pytest.approx(math.sqrt(2))
    assert footprint_clearance(sq, np.array([[0.5, 0.5], [5.0, 5.0]])) == 0.0
    assert footprint_clearance(sq, np.zeros((0, 2))) == math.inf


def test_motion_between_poses_stands_in_for_a_missing_command(run):
    # The same run without its commands: U_h from the recorded motion, which is the plant's
    # (not the human's) motion, so alpha differs, but a straight stretch gives its speed back.
    sc, records, recording = run
    bare = Recording(source="<bare>", format="memory", scans=recording.scans,
                     poses=recording.poses, pose_source="simulation")
    res = assess(bare, RunSpec(sc).make_loop())
    assert res.command_source == "motion between poses"
    v = np.hypot(np.diff(recording.poses[:, 0]), np.diff(recording.poses[:, 1])) / sc.sim.T
    np.testing.assert_allclose(np.abs(res.column("v_h")[:-1]), v, rtol=1e-3, atol=1e-9)


def test_assess_command_writes_trace_summary_and_figure(tmp_path, capsys, run):
    sc, records, recording = run
    bag = tmp_path / "run.bag"
    write_bag(bag, recording.scans, recording.poses, recording.commands,
              mount=recording.mount)
    out = tmp_path / "out"
    assert main(["assess", str(bag), "--out", str(out), "--scenario", SCENARIO]) == 0
    assert "outputs in" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["scans"] == len(records)
    assert summary["command_source"] == "twist /cmd_vel"
    assert summary["max_alpha"] == pytest.approx(max(r.alpha for r in records), abs=1e-4)
    with open(out / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records)
    assert {"p_h", "p_c", "d_h", "d_c", "alpha", "phase", "uh_x", "u_x", "clearance",
            "would_hit", "solve_us"} <= set(rows[0])
    assert (out / "assess.png").stat().st_size > 10_000
    res = assess(read_recording(bag), RunSpec(sc).make_loop())
    assert summary["correction_fraction"] == summarize_assessment(res)["correction_fraction"]


@pytest.mark.parametrize("argv,match", [
    (["--scheme", "nope"], "--scheme: unknown scheme 'nope'"),
    (["--cmd", "/scan"], "not geometry_msgs/msg/Twist or"),
    (["--scan", "/nothere"], "no topic '/nothere'"),
    (["--period", "-1"], "--period: must be > 0"),
])
def test_assess_bad_arguments_are_one_error_line(tmp_path, capsys, run, argv, match):
    _, _, recording = run
    bag = tmp_path / "r.bag"
    write_bag(bag, recording.scans[:5], recording.poses[:5], recording.commands[:5])
    out = tmp_path / "out"
    assert main(["assess", str(bag), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and match in err and err.count("\n") == 1
    assert not (out / "summary.json").exists()


def _assessed(tmp_path, bag, scheme):
    out = tmp_path / scheme
    assert main(["assess", str(bag), "--out", str(out), "--scheme", scheme,
                 "--scenario", SCENARIO, "--no-figure"]) == 0
    with open(out / "trace.csv") as f:
        rows = list(csv.DictReader(f))
    return out, json.loads((out / "summary.json").read_text()), rows


def _off_arc(rows) -> float:
    """Largest angle [rad] between U's chord and theta + U_theta / 2 (either way along)."""
    worst = 0.0
    for r in rows:
        ux, uy, ut, th = (float(r[k]) for k in ("u_x", "u_y", "u_theta", "theta"))
        if math.hypot(ux, uy) > 1e-6:
            off = math.remainder(math.atan2(uy, ux) - th - 0.5 * ut, math.pi)
            worst = max(worst, abs(off))
    return worst


def test_assess_runs_the_predictive_scheme_too(tmp_path, run):
    """With ``--scheme predictive`` every scan goes through the predictive layers.

    Its sequencer's U is the arc of one (v, omega) command held over T (the chord along
    theta + dtheta / 2), and its mediator's alpha is slewed (up at most 2/s, down at most
    0.5/s): the paper's scheme on the same scans has U off the arc and alpha jumping
    (eq. 5), so both checks tell the two apart. Break tried: ``if loop.predictive is not
    None:`` made ``if False:`` in ``assess.py``: this fails (it used to check only the
    echoed scheme name and the scan count, and passed).
    """
    _, _, recording = run
    bag = tmp_path / "r.bag"
    n = 120  # past B and up to C: the paper's alpha jumps there
    write_bag(bag, recording.scans[:n], recording.poses[:n], recording.commands[:n])
    out, summary, rows = _assessed(tmp_path, bag, "predictive")
    assert summary["scheme"] == "predictive" and summary["scans"] == n
    assert not (out / "assess.png").exists()
    _, _, paper = _assessed(tmp_path, bag, "paper")
    assert _off_arc(rows) < 1e-9 < _off_arc(paper)
    T = load_scenario(SCENARIO).sim.T
    da = np.diff([float(r["alpha"]) for r in rows])
    assert da.max() <= 2.0 * T + 1e-9 and da.min() >= -0.5 * T - 1e-9
    dp = np.diff([float(r["alpha"]) for r in paper])
    assert dp.max() > 2.0 * T  # the check above tells the two apart
