"""Study (issue 16, item 5): the simulated LMS200 against real scanners' returns.

Every laser recording in ``../shared/realdata`` (CARMEN logs and ROS 1 / ROS 2 bags; the MRPT
rawlog is read through its ROS 2 conversion) is measured by
:func:`mpcshare.world.scanstats.scan_statistics`, and so is a simulated LMS200 driven through
paper-doorway's world for comparison; the fragment states which of the simulator's
assumptions the real data contradicts, from those numbers.

    nice -n 10 python experiments/study_laser.py figures

writes ``figures/studies/laser.md`` and ``figures/studies/laser.png``. Without
``../shared/realdata`` it says so in one line and writes nothing.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare import plotting
from mpcshare.atomic import atomic_write_text
from mpcshare.laser_preset import read_preset
from mpcshare.runspec import RunSpec
from mpcshare.scenario import load_scenario
from mpcshare.sweep.study import md_table, realdata_present
from mpcshare.world.laser_fit import MATCHED, compare_preset, laser_params
from mpcshare.world.recordings import Recording, read_recording
from mpcshare.world.scanstats import scan_statistics

NAME = "laser"
HERE = Path(__file__).resolve().parent
REALDATA = Path(os.environ.get("MPCSHARE_REALDATA", HERE.parent.parent / "shared" / "realdata"))
RECORDINGS = {
    "Intel lab (SICK LMS, CARMEN)": "radish_intel-corrected.log.gz",
    "Freiburg 079 (SICK LMS, CARMEN)": "radish_freiburg-079-corrected.log.gz",
    "ACES (SICK LMS, CARMEN)": "radish_aces-corrected.log.gz",
    "MbICP laserazos (SICK LMS 8 m, CARMEN text)": "csm_laserazosSM3.log",
    "laserazos as ROS 1 bag": "laserazos_ros1.bag",
    "leg tracker, standing still (Hokuyo, ROS 1)": "leg_tracker_demo_stationary_simple.bag",
    "SENA wheelchair (SICK LMS, ROS 2)": "sena_wheelchair_ros2",
}
#: The preset fitted from each recording (``mpcshare laser fit``; mpcshare/scenarios/lasers).
PRESET_OF = {
    "radish_intel-corrected.log.gz": "intel",
    "radish_freiburg-079-corrected.log.gz": "freiburg-079",
    "radish_aces-corrected.log.gz": "aces",
    "csm_laserazosSM3.log": "laserazos-carmen",
    "laserazos_ros1.bag": "laserazos",
    "leg_tracker_demo_stationary_simple.bag": "leg-tracker",
    "sena_wheelchair_ros2": "sena-wheelchair",
}
#: How far a fitted statistic may be from the recording's (issue 22's target).
FACTOR = 1.5


def simulated(seed: int = 0, still_steps: int = 40) -> Recording:
    """The simulated LMS200 in paper-doorway: a closed-loop run, then standing at the start.

    At the start the doorway's wall is 2 m ahead, in view: the still scans measure noise.
    """
    sc = load_scenario("paper-doorway")
    loop = RunSpec(sc, seed=seed).make_loop()
    scans, poses = [], []

    def sensed(rec: Any) -> None:
        scans.append(loop.last_scan)
        poses.append([rec.x, rec.y, rec.theta])

    loop.run(on_step=sensed)
    rng = np.random.default_rng(seed)
    pose = np.asarray(sc.start, dtype=float)
    for k in range(still_steps):  # standing still: the noise alone changes the ranges
        scans.append(loop.laser.scan(pose, rng, t=(len(poses) + k) * sc.sim.T))
        poses.append(list(pose))
    return Recording(source="simulated LMS200 (paper-doorway)", format="simulation",
                     scans=scans, poses=np.array(poses), pose_source="simulation")


def _pct(v: float) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{100 * v:.3g} %"


def _mm(v: float) -> str:
    return "-" if v is None or math.isnan(v) else f"{1000 * v:.3g}"


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any] | None:
    """Measure every recording and the simulator; write the fragment and the figure."""
    t0 = time.perf_counter()
    if not realdata_present("study_laser", REALDATA, "the recordings are"):
        return None
    out = Path(out_dir) / "studies"
    out.mkdir(parents=True, exist_ok=True)
    stats: dict[str, dict[str, Any]] = {}
    fits: dict[str, tuple[str, dict[str, Any], dict[str, Any]]] = {}
    for label, f in RECORDINGS.items():
        path = REALDATA / f
        if path.exists():
            rec = read_recording(path)
            stats[label] = scan_statistics(rec, max_scans=200 if quick else 2000)
            preset = PRESET_OF[f]
            fits[label] = (preset, *compare_preset(rec, laser_params(read_preset(preset)),
                                                   max_scans=200 if quick else 2000))
    sim = scan_statistics(simulated())
    stats["simulated LMS200 (paper-doorway, noise 5 mm)"] = sim
    fig = plotting.plot_laser_comparison(stats)
    plotting.save_figure(fig, out / f"{NAME}.png")
    text = fragment(stats, sim, time.perf_counter() - t0, quick)
    text += fitted_fragment(fits)
    atomic_write_text(out / f"{NAME}.md", text)
    return {"stats": stats, "fits": fits}


def _ratio(m: Any, s: Any) -> float:
    ok = m is not None and s is not None and math.isfinite(m) and math.isfinite(s)
    return s / m if ok and m > 0 else math.nan


def fitted_fragment(fits: dict[str, tuple[str, dict[str, Any], dict[str, Any]]]) -> str:
    """The second table: each recording's statistics beside its fitted preset's."""
    rows, met, judged = [], 0, 0
    for label, (preset, m, s) in fits.items():
        row = [label, f"`{preset}`"]
        for _, stat in MATCHED:
            r = _ratio(m.get(stat), s.get(stat))
            fmt = _mm if stat == "static_noise_m" else _pct
            row.append(f"{fmt(m.get(stat))} / {fmt(s.get(stat))}"
                       + (f" ({r:.2f})" if math.isfinite(r) else ""))
            if math.isfinite(r):
                judged += 1
                met += 1 / FACTOR <= r <= FACTOR
        rows.append(row)
    heads = ["recording", "preset", "NaN", "dropouts", "mixed pixels", "static noise [mm]",
             "beyond 5 sigma"]
    return "\n".join([
        "### The fitted presets against their recordings (issue 22, item 2)", "",
        "Each recording's statistics beside those of the preset fitted from it (`mpcshare "
        "laser fit`, shipped in `mpcshare/scenarios/lasers/`), the preset replayed on the "
        "recording's own geometry (`mpcshare.world.laser_fit.compare_preset`: the returns "
        "with their measured artefacts taken out as the exact ranges, the recording's "
        "angles and poses, scans at a repeated pose sharing one geometry), with draws other "
        "than the fit's and the rates averaged over 4 replays. Cells: recording / fitted "
        "model (simulated over recorded); a blank ratio where the recording's own is 0 or "
        "not measurable (the Radish logs have no static pairs: their presets keep 5 mm, "
        "no tail).", "",
        md_table(heads, rows), "",
        f"Target (within a factor {FACTOR}): {met} of the {judged} measurable statistics.",
        ""]) + "\n"


def contradictions(stats: dict[str, dict[str, Any]], sim: dict[str, Any]) -> list[str]:
    """The simulator's assumptions each contradicted by some recording, from the numbers."""
    real = {k: v for k, v in stats.items() if not k.startswith("simulated")}
    out = []

    def which(pred) -> list[str]:
        return [k for k, v in real.items() if pred(v)]

    geo = which(lambda v: v["beams"] != [361] or abs(v["span_deg"] - 180.0) > 0.01)
    if geo:
        out.append("**361 beams over 180 deg at 0.5 deg**: " + "; ".join(
            f"{k}: {'/'.join(map(str, real[k]['beams']))} beams over "
            f"{real[k]['span_deg']:.2f} deg at {real[k]['increment_deg']:.3g} deg"
            for k in geo) + " (CARMEN's 180- and 360-beam lasers drop the last beam).")
    nan = which(lambda v: v["nan_fraction"] > 0)
    if nan:
        out.append("**never NaN**: " + ", ".join(f"{k} {_pct(real[k]['nan_fraction'])}"
                                                 for k in nan) + " of the beams are NaN.")
    drop = which(lambda v: v["dropout_fraction"] > 0)
    if drop:
        out.append("**a beam that meets a surface within range returns it (+inf only beyond "
                   "range_max)**: dropouts, no-returns with both neighbours nearer than 3 m, "
                   "are " + ", ".join(f"{_pct(real[k]['dropout_fraction'])} ({k})"
                                      for k in drop)
                   + f" of the beams; the simulator's {_pct(sim['dropout_fraction'])}.")
    mixed = which(lambda v: v["mixed_pixel_fraction"] > max(2 * sim["mixed_pixel_fraction"],
                                                            1e-4))
    if mixed:
        out.append("**no mixed pixels**: returns between a foreground and a background edge "
                   "(both jumps > 0.3 m) are " + ", ".join(
                       f"{_pct(real[k]['mixed_pixel_fraction'])} ({k})" for k in mixed)
                   + f" of the returns, the simulator's {_pct(sim['mixed_pixel_fraction'])} "
                   "(its own at oblique surfaces and edges).")
    quant = which(lambda v: v["quantum_m"] >= 0.0009)
    if quant:
        out.append("**continuous ranges**: the real ranges come in steps of " + ", ".join(
            sorted({f"{1000 * real[k]['quantum_m']:.0f} mm" for k in quant}))
            + " (1 cm: the SICK logs; 1 mm: the Hokuyo and the 8 m-mode SICK).")
    def k_not_in(v: dict[str, Any], names: list[str]) -> bool:
        return all(real[k] is not v for k in names)

    noisy = which(lambda v: v["static_pairs"] > 0 and (
        v["static_noise_m"] > 1.5 * 0.005 or v["static_noise_m"] < 0.005 / 1.5))
    if noisy:
        out.append("**5 mm of Gaussian noise**: on static scenes the robust deviation is "
                   + ", ".join(f"{_mm(real[k]['static_noise_m'])} mm ({k})" for k in noisy)
                   + ".")
    tails = which(lambda v: v["static_pairs"] > 0 and v["static_outlier_fraction"] > 1e-3)
    if tails:
        out.append("**Gaussian (light) tails**: differences beyond 5 deviations are "
                   + ", ".join(f"{_pct(real[k]['static_outlier_fraction'])} ({k})"
                               for k in tails)
                   + f", against {_pct(sim['static_outlier_fraction'])} simulated (a Gaussian "
                   "gives 6e-5 %).")
    calm = which(lambda v: v["static_pairs"] > 0 and k_not_in(v, noisy))
    if calm:
        out.append("(Not contradicted: the noise's size on " + ", ".join(
            f"{k}, {_mm(real[k]['static_noise_m'])} mm" for k in calm) + ", within 1.5x of 5 "
            "mm.)")
    ranges = which(lambda v: v["range_max"] > 8.2 or v["range_max"] < 8.0)
    if ranges:
        out.append("**range_max 8.191 m**: " + ", ".join(
            f"{k} {real[k]['range_max']:.4g} m" for k in ranges)
            + " (a SICK LMS in its 80 m mode reports 81.83 or 81.91 m for no return; "
            "the Hokuyo's range is 5.6 m).")
    return out


def fragment(stats: dict[str, dict[str, Any]], sim: dict[str, Any], elapsed: float,
             quick: bool) -> str:
    """The Markdown section (figures/studies/laser.md)."""
    rows = []
    for label, v in stats.items():
        rows.append([label, v["scans"], "/".join(map(str, v["beams"])), f"{v['span_deg']:.2f}",
                     f"{v['increment_deg']:.3g}", f"{v['range_min']:.3g}-{v['range_max']:.4g}",
                     _pct(v["no_return_fraction"]), _pct(v["nan_fraction"]),
                     _pct(v["neg_inf_fraction"]), _pct(v["below_range_min_fraction"]),
                     _pct(v["dropout_fraction"]), _pct(v["mixed_pixel_fraction"]),
                     _mm(v["quantum_m"]), _mm(v["static_noise_m"]),
                     _pct(v["static_outlier_fraction"]), v["static_pairs"]])
    held = []
    real = {k: v for k, v in stats.items() if not k.startswith("simulated")}
    if all(v["neg_inf_fraction"] == 0 and v["below_range_min_fraction"] == 0
           for v in real.values()):
        held.append("No recording has a reading below its range_min or a -inf: the "
                    "simulator's -inf below 0.05 m is never exercised by these data (not "
                    "contradicted, not confirmed).")
    lines = [
        "## Study: the simulated laser against real ones (issue 16, item 5)",
        "",
        ("QUICK setting (200 scans per recording): not the committed study. " if quick
         else "")
        + "Every laser recording in `../shared/realdata` read by `mpcshare.world.recordings` "
        "and measured by `mpcshare.world.scanstats.scan_statistics` (up to 2000 evenly "
        "spaced scans each), beside the simulated LMS200 (`mpcshare.world.laser`: 361 beams "
        "over 180 deg, 0.05-8.191 m, exact ranges plus 5 mm Gaussian noise) driven through "
        "paper-doorway and then held still for 40 scans. Dropout: a no-return whose two "
        "neighbours are returns nearer than 3 m. Mixed pixel: a return between its two "
        "neighbours with both jumps above 0.3 m. Step: the finest difference between "
        "distinct ranges. Static noise: over consecutive scans at the same pose (within 1 mm "
        "and 0.1 mrad), 1.4826 MAD of the range change / sqrt 2, changes above 0.2 m left out "
        "(people walking by); the Radish logs' corrected poses never repeat, so they have "
        "none. The CARMEN logs' no-returns are their scanner's no-return code read as +inf "
        "(81.83, 81.91 and 50 m); the ROS bags' are +inf as recorded.",
        "",
        md_table(["recording", "scans", "beams", "span [deg]", "step [deg]", "range [m]",
                  "no-return", "NaN", "-inf", "below range_min", "dropouts", "mixed pixels",
                  "range step [mm]", "static noise [mm]", "beyond 5 sigma", "static pairs"],
                 rows),
        "",
        "**Assumptions of the simulator that the real data contradicts** (each from the "
        "table's numbers):",
        "",
    ]
    lines += [f"- {c}" for c in contradictions(stats, sim)] or ["- none"]
    lines += ["", *held, "",
              "Reading the rows: the MbICP log's NaN are its readings outside (0, 8) m (its "
              "source's convention), which its ROS 1 conversion writes as +inf: the two rows "
              "differ only there. Its static pairs are consecutive scans whose recorded "
              "odometry did not change, and the 20 % of changes beyond 5 deviations say the "
              "platform or the scene was not always still then: not a clean static scene. "
              "The leg-tracker bag is (the scanner stood still; people walked by, whose "
              "changes above 0.2 m are left out): the noise of a real scanner there is 6.3 mm "
              "against the simulator's 5, but with 3 % of the changes beyond 5 deviations "
              "where a Gaussian has almost none. The SENA wheelchair's SICK reads in 1 cm "
              "steps and stood still for only 11 scan pairs.", "",
              f"Measured in {elapsed:.0f} s (`nice -n 10 python experiments/study_laser.py "
              "figures`).", "", f"![laser](studies/{NAME}.png)", ""]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures", quick="--quick" in sys.argv)
