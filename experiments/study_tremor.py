"""Study 2c (issue 6): how much of the human's tremor the sequencer carries into U (eq. 22).

The paper's eq. 22 reads dU/dU_h = I + F_h and asks I + F_h < (1 - alpha) I, i.e. that the
sequencer passes less of the human's variation than the plain blend of eq. 6,
U = (1 - alpha) U_h + alpha U_c. Counting U_h's path through the reference X_m as well, the
sequencer's U(k) = (1 - g) U_h + g U_m under constant prediction (g the first Riccati gain),
so dU/dU_h = 1 - g alpha >= 1 - alpha: no attenuation below the blend. This study measures it
in the closed loop, whatever it shows.

Sweep (``experiments/sweeps/tremor.toml``): horizon M x R_a = r I x tremor amplitude on
paper-obstacles, collaborative. The human model's tremor is 4-8 Hz noise read once per
period T = 0.1 s, so it is aliased into 2-5 Hz (its RMS is kept): the band measured here is
2-5 Hz, where the power is (the figure's PSDs show it). For each of U_h, U and the blend U_m
(the trace's ``um_*`` columns), the forward part (along the heading) and
the turn part (U_theta) are high-passed at 2 Hz (4th-order Butterworth, zero phase), and their
energy is summed over all steps and over the correction-phase steps (alpha > 0) alone; a
cell's gain is 10 log10 of the energy of U (or U_m) over that of U_h, pooled over its trials.

The trial function is :func:`mpcshare.sweep.trials.tremor_trial` (the real closed loop plus
those energies; a cell's gains are :func:`mpcshare.sweep.cells.tremor_cell`'s), on a
local process pool (fork start), into ``runs/tremor.sqlite`` (resumable)::

    python experiments/study_tremor.py figures
"""

from __future__ import annotations

import json
import math
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from scipy import signal

from mpcshare import plotting
from mpcshare.analysis import BAND, signal_parts
from mpcshare.runner import simulate
from mpcshare.sweep import Sweep, load_spec
from mpcshare.sweep.cells import TREMOR_PARTS as PARTS
from mpcshare.sweep.cells import carried_vs_blend, tremor_cell
from mpcshare.sweep.study import Study, group_rows, md_table, narrow, store_timing, timing_text
from mpcshare.sweep.trials import TREMOR_SIGNALS as SIGNALS
from mpcshare.sweep.trials import tremor_trial

NAME = "tremor"
HERE = Path(__file__).resolve().parent
SPEC = HERE / "sweeps" / "tremor.toml"
RUNS = HERE.parent / "runs"
WORKERS = 2


def _r(value: Any) -> float:
    v = json.loads(value) if isinstance(value, str) else value
    return float(v[0])


def psd_example(seed: int = 0, amplitude: float = 0.08) -> dict[str, Any]:
    """Welch PSDs of U_h, U and U_m (forward and turn parts) of one run, and U_h without tremor.

    At the paper's M = 1, R_a = 1e-3 I, for the figure.
    """
    out: dict[str, Any] = {}
    for amp in (amplitude, 0.0):
        res, _ = simulate("paper-obstacles", "collaborative", seed,
                             [f"human.tremor_amplitude={amp}"])
        fs = 1.0 / res.scenario.sim.T
        for w in (SIGNALS if amp > 0 else ("uh",)):
            for p, x in signal_parts(res, w).items():
                f, pxx = signal.welch(x, fs=fs, nperseg=min(64, len(x)))
                out[(p, w, amp)] = pxx
                out["f"] = f
    return out


def _quick(sweep: Sweep) -> Sweep:
    return narrow(sweep, {"sequencer.horizon": (1,), "sequencer.r": sweep.grid["sequencer.r"][:1],
                          "human.tremor_amplitude": (0.0, 0.08)}, seeds=(0,))


def cell(r: dict[str, Any]) -> tuple:
    """A cell: horizon M, R_a = r I's r, tremor amplitude."""
    return int(r["sequencer.horizon"]), _r(r["sequencer.r"]), float(r["human.tremor_amplitude"])


def main(out_dir: str | Path = "figures", quick: bool = False) -> dict[str, Any]:
    """Run the sweep and write ``studies/tremor.md`` and ``studies/tremor.png``.

    ``out_dir`` and ``quick`` as every study takes them
    (:class:`~mpcshare.sweep.study.Study`). Returns ``cells`` (one per M x r x amplitude),
    ``markdown``, ``figure``, ``report``.
    """
    sweep = load_spec(SPEC)
    if quick:
        sweep = _quick(sweep)
    with Study(NAME, out_dir, quick, runs=RUNS, workers=WORKERS) as st:
        rows, rep = st.run(sweep, tremor_trial)
    cells = group_rows(rows, cell, ("M", "r", "amp"), tremor_cell)

    psd = psd_example()
    f = psd["f"]
    style = {"uh": ("U_h (human)", "0.45", "-"), "u": ("U (sequencer)", "k", "-"),
             "um": ("blend (1-alpha) U_h + alpha U_c", "tab:red", "--")}
    psd_panels = []
    for p, unit in (("fwd", "m^2/Hz"), ("rot", "rad^2/Hz")):
        series = [(style[w][0], f, psd[(p, w, 0.08)], style[w][1], style[w][2])
                  for w in SIGNALS]
        series.append(("U_h without tremor", f, psd[(p, "uh", 0.0)], "0.7", ":"))
        psd_panels.append({"title": f"{'forward' if p == 'fwd' else 'turn'} part, one run "
                                    "(M = 1, R_a = 1e-3 I, tremor 0.08, seed 0)",
                           "series": series, "xlabel": "frequency [Hz]",
                           "ylabel": f"PSD [{unit}]", "logy": True, "band": BAND})
    amps = sorted({c["amp"] for c in cells if c["amp"] > 0})
    a_show = 0.08 if 0.08 in amps else (amps[-1] if amps else None)
    gain_panels = []
    for suffix, what in (("corr", "tremor carried, 20 log10 |beta|"),
                         ("pow_corr", "total band power re U_h")):
        for p in PARTS:
            series = []
            for k, m in enumerate(sorted({c["M"] for c in cells})):
                sel = sorted((c for c in cells if c["M"] == m and c["amp"] == a_show),
                             key=lambda c: c["r"])
                if not sel:
                    continue
                x = [c["r"] for c in sel]
                series.append((f"U, M = {m}", x, [c[f"{p}_seq_{suffix}"] for c in sel],
                               f"C{k}", "-"))
                series.append((f"blend, M = {m}", x, [c[f"{p}_blend_{suffix}"] for c in sel],
                               f"C{k}", "--"))
            gain_panels.append({
                "title": f"{'forward' if p == 'fwd' else 'turn'} part, correction steps, "
                         f"tremor {a_show}: {what}",
                "series": series, "xlabel": "R_a = r I, r", "ylabel": "gain [dB]",
                "logx": True, "marker": "o"})
    fig = plotting.plot_line_panels(
        psd_panels + gain_panels, ncols=2,
        title="Tremor carried from U_h into U (2-5 Hz, the aliased 4-8 Hz tremor)")
    plotting.save_figure(fig, st.png)
    md = st.write(fragment(sweep, cells, rep, store_timing(rows), st.elapsed(), quick))
    return {"cells": cells, "markdown": md, "figure": st.png, "report": rep}


#: What the algebra says of eq. 22, before the simulation (issue 13, item 6).
ALGEBRA = (
    "**What the algebra says, before the simulation.** Eq. 22 reads dU/dU_h = I + F_h and "
    "asks I + F_h < (1 - alpha) I. It has two readings. (a) With X_m built from the current "
    "U_h, as the paper's fig. 1 and eq. 1 build it (X_m = X + U_m, U_m = (1 - alpha) U_h + "
    "alpha U_c), the sequencer's first step under constant prediction is U = (1 - g) U_h + "
    "g U_m, g in (0, 1) its first-step gain (`mpcshare.sequencer.first_step_gain`; "
    "g = q / (q + r) at M = 1), so with U_c held dU/dU_h = 1 - g alpha >= 1 - alpha for "
    "every horizon M and every R_a > 0: eq. 22 cannot hold; U lies between U_h and the "
    "blend. (b) With X_m held fixed (the paper's own reading in eq. 15's F_h, the "
    "sensitivity with the reference fixed), I + F_h = (1 - g) I, which at M = 1 is "
    "(I + R_a^-1 Q_a)^-1 = 0.000999 I at the paper's Q_a = I, R_a = 1e-3 I: the condition "
    "is met on paper (for every alpha < g = 0.999). Checked numerically on the sequencer "
    "(M in {1, 2, 5, 10, 25, 50}, r from 1e-4 to 100): U = (1 - g) U_h + g U_m to 3e-17, "
    "dU/dU_h = 1 - g alpha to 3e-11 by finite differences, never below 1 - alpha, and the "
    "derivative with X_m fixed equal to 1 - g (to (1 + 1/r)^-1 at M = 1, within 1e-5). In "
    "floating point g rounds to 1 at long horizons and small r (1 - g below 1e-15 for "
    "M >= 5 at r <= 1e-3), where reading (a) gives the blend itself. The table's '1 - g' column is "
    "reading (b)'s I + F_h; the measured dB beside it are reading (a) in the closed loop, "
    "where U_c itself also moves with U_h."
)


def _one_minus(g: float) -> str:
    """``1 - g`` to 3 significant digits (0 where g rounds to 1 or above)."""
    v = 1.0 - g
    return "0" if v <= 0 else f"{v:.3g}"


def _pm(v: float, se: float, anti: bool = False) -> str:
    """``v +- se`` in dB to 2 decimals (``-`` when undefined), a Markdown ``*`` if antiphase."""
    if math.isnan(v):
        return "-"
    return f"{v:+.2f}" + ("" if math.isnan(se) else f" ± {se:.2f}") + ("\\*" if anti else "")


def verdict_text(tremor_cells: list[dict]) -> str:
    """The fragment's verdict on eq. 22: U against the blend, part by part, over the cells."""
    verdicts = {p: defaultdict(list) for p in PARTS}
    for c in tremor_cells:
        for p in PARTS:
            verdicts[p][carried_vs_blend(c, p)].append(c)

    def count(p: str) -> str:
        v = verdicts[p]
        return (f"U carries less tremor than the blend in {len(v['below'])}, more in "
                f"{len(v['above'])}, and the two are not told apart in {len(v['same'])} of "
                f"the {len(tremor_cells)} cells with tremor")

    fwd_above = sorted(verdicts["fwd"]["above"], key=lambda c: -c["fwd_diff_corr"])
    turn_below = verdicts["rot"]["below"]
    turn_out = sum(c["rot_blend_anti_corr"] or c["rot_blend_corr"] > 0 for c in turn_below)
    turn_se = [c["rot_diff_se_corr"] for c in tremor_cells if not math.isnan(c["rot_diff_se_corr"])]
    turn_pow = [c["rot_blend_pow_corr"] for c in tremor_cells
                if not math.isnan(c["rot_blend_pow_corr"])]
    if not tremor_cells:
        return "No cell with tremor."
    return (
        f"**Forward part** (the v axis's tremor): {count('fwd')} (over the correction "
        "steps; below / above: more than 0.1 dB and two jackknife standard errors over "
        "the trials)"
        + (f"; the largest excess of U over the blend is {fwd_above[0]['fwd_diff_corr']:+.2f}"
           f" ± {fwd_above[0]['fwd_diff_se_corr']:.2f} dB (M = {fwd_above[0]['M']}, r = "
           f"{fwd_above[0]['r']:g}, tremor {fwd_above[0]['amp']:g})" if fwd_above else "")
        + ". **Turn part** (the omega axis's): " + count("rot")
        + (f"; but there the ANM's own heading commands (U_c's theta part, mostly not "
           f"correlated with U_h) put {min(turn_pow):+.0f} to {max(turn_pow):+.0f} dB of "
           "band power re U_h into the blend over the correction steps, so the turn "
           f"part's carried tremor is poorly resolved (standard error of U - blend up to "
           f"{max(turn_se):.1f} dB)" if turn_se and turn_pow else "")
        + ". "
        + (f"U comes out below the blend in the turn part only where the blend's in-phase "
           f"gain beta is outside [0, 1]: in {turn_out} of those {len(turn_below)} cells "
           "the blend's turn part is in antiphase with U_h's tremor (beta < 0, marked *) "
           "or larger than it (beta > 1); with U = (1 - g) U_h + g U_m, beta_U = (1 - g) + "
           "g beta_m, so U can be below the blend only there: in that sense the claim holds "
           "for the turn part in those cells, by mixing back some of U_h. "
           if turn_below else "")
        + ("So the paper's claim of eq. 22, that the sequencer passes less of the human's "
           "variation than the plain blend, does not hold in our model where it is "
           "measured cleanly (the forward part), as reading (a) says it cannot: with "
           "U_h's path through X_m counted, "
           "U = (1 - g) U_h + g U_m lies between U_h and the blend, the same as the blend "
           "at the paper's R_a = 1e-3 I (g = 0.999) and for M >= 5 (g -> 1 at r <= 1), nearer "
           "U_h as R_a grows (g = Q/(Q + R) at M = 1). Note also that the blend itself "
           "passes far more of the forward tremor than 1 - alpha would: U_c's step length "
           "is the human's, so the ANM carries the v axis's tremor too."
           if not verdicts["fwd"]["below"] else
           "In the forward part U is below the blend in some cells: see the table.")
    )


def _span(key: str, sel: list[dict]) -> str:
    """The range of a dB column over some cells ("-" when none is measured)."""
    v = [c[key] for c in sel if not math.isnan(c[key])]
    if not v:
        return "-"
    return f"{min(v):+.2f} dB" if max(v) - min(v) < 0.005 else \
        f"{min(v):+.2f} to {max(v):+.2f} dB"


def _floor_text(cells: list[dict]) -> str:
    """U_h's band RMS without tremor against with it (at M = 1, r = 1e-3), if both ran."""
    ctrl = {c["amp"]: c for c in cells if c["M"] == 1 and abs(c["r"] - 1e-3) < 1e-12}
    if not (0.0 in ctrl and 0.08 in ctrl):
        return ""
    return (f"U_h's band RMS without tremor is {ctrl[0.0]['fwd_uh_rms']:.3g} mm "
            f"(forward) and {ctrl[0.0]['rot_uh_rms']:.3g} mrad (turn) per step, against "
            f"{ctrl[0.08]['fwd_uh_rms']:.3g} mm and {ctrl[0.08]['rot_uh_rms']:.3g} mrad "
            "with tremor 0.08: U_h's band power is the tremor's. ")


def _method_text(sweep: Sweep, quick: bool, floor: str) -> str:
    """What ran, how the band and the tremor carried are measured."""
    return (
        ("QUICK setting (a handful of trials): not the committed study. " if quick else "")
        + "paper-obstacles, collaborative; horizon M in "
        f"{{{', '.join(str(v) for v in sweep.grid['sequencer.horizon'])}}} x R_a = r I, r in "
        f"{{{', '.join(f'{_r(v):g}' for v in sweep.grid['sequencer.r'])}}} (Q_a = I) x tremor "
        f"amplitude in {{{', '.join(f'{v:g}' for v in sweep.grid['human.tremor_amplitude'])}}}"
        f" RMS (4-8 Hz; 0 is the control), {len(sweep.seeds)} seeds per cell. The human model "
        "reads its 4-8 Hz tremor once per period T = 0.1 s, so the tremor is aliased into "
        "2-5 Hz with its RMS kept; the band measured is therefore 2-5 Hz (a zero-phase "
        "4th-order Butterworth high-pass at 2 Hz, up to the 5 Hz Nyquist frequency), where the "
        "power is (the PSDs in the figure). " + floor
        + "Each signal, U_h, U (the sequencer's output) and the blend U_m = (1 - alpha) U_h + "
        "alpha U_c of eq. 6 (the trace's U_m columns), is split into its "
        "forward part (along the heading: the v axis's tremor) and its turn part (U_theta: "
        "the omega axis's). **Tremor carried** = 20 log10 |beta|, beta the least-squares gain "
        "of the signal's band part on U_h's band part, pooled over a cell's trials (± its "
        "jackknife standard error over the trials): the part that moves with the human's "
        "tremor; the ANM's own band power (not correlated with U_h) is left out of it and "
        "shown apart as the total band power re U_h. Over the correction-phase steps "
        "(alpha > 0; in supervision alpha = 0 and U = U_h exactly), and over all steps in the "
        "details. 'eq. 22 via X_m' is 20 log10 of the mean of 1 - g alpha over the correction "
        "steps and 'blend, alpha only' of 1 - alpha: the per-step gains if U_c did not depend "
        "on U_h."
    )


def _cells_table(cells: list[dict]) -> str:
    """Tremor carried per cell, over the correction steps."""
    return md_table(
        ["M", "r", "tremor", "g", "trials", "goal", "collisions", "corr. steps",
         "alpha (corr.)", "1 - g", "U fwd", "blend fwd", "U - blend fwd", "U turn",
         "blend turn",
         "U - blend turn", "eq. 22 via X_m", "blend, alpha only",
         "U_h band RMS fwd [mm]", "U_h band RMS turn [mrad]"],
        [[c["M"], f"{c['r']:g}", f"{c['amp']:g}", f"{c['g']:.4g}", c["n"], c["goal"],
          c["collisions"], int(c["n_corr"]), c["alpha_corr"], _one_minus(c["g"]),
          _pm(c["fwd_seq_corr"], c["fwd_seq_se_corr"],
              c["fwd_seq_anti_corr"]),
          _pm(c["fwd_blend_corr"], c["fwd_blend_se_corr"],
              c["fwd_blend_anti_corr"]),
          _pm(c["fwd_diff_corr"], c["fwd_diff_se_corr"]),
          _pm(c["rot_seq_corr"], c["rot_seq_se_corr"],
              c["rot_seq_anti_corr"]),
          _pm(c["rot_blend_corr"], c["rot_blend_se_corr"],
              c["rot_blend_anti_corr"]),
          _pm(c["rot_diff_corr"], c["rot_diff_se_corr"]),
          c["pred_seq_db"], c["pred_blend_db"], c["fwd_uh_rms"], c["rot_uh_rms"]]
         for c in cells])


def _details_table(cells: list[dict]) -> str:
    """Tremor carried over all steps, and the total band power re U_h."""
    return md_table(
        ["M", "r", "tremor", "U fwd, all", "blend fwd, all", "U turn, all",
         "blend turn, all", "power U fwd, corr.", "power blend fwd, corr.",
         "power U turn, corr.", "power blend turn, corr.", "power U fwd, all",
         "power U turn, all"],
        [[c["M"], f"{c['r']:g}", f"{c['amp']:g}",
          _pm(c["fwd_seq_all"], c["fwd_seq_se_all"],
              c["fwd_seq_anti_all"]),
          _pm(c["fwd_blend_all"], c["fwd_blend_se_all"],
              c["fwd_blend_anti_all"]),
          _pm(c["rot_seq_all"], c["rot_seq_se_all"],
              c["rot_seq_anti_all"]),
          _pm(c["rot_blend_all"], c["rot_blend_se_all"],
              c["rot_blend_anti_all"]), c["fwd_seq_pow_corr"],
          c["fwd_blend_pow_corr"], c["rot_seq_pow_corr"], c["rot_blend_pow_corr"],
          c["fwd_seq_pow_all"], c["rot_seq_pow_all"]] for c in cells])


def fragment(sweep: Sweep, cells: list[dict], rep: Any, timing: tuple[float, int],
             elapsed: float, quick: bool) -> str:
    """The Markdown fragment of the study (figures/studies/tremor.md)."""
    tremor_cells = [c for c in cells if c["amp"] > 0]
    paper = [c for c in tremor_cells if c["M"] == 1 and abs(c["r"] - 1e-3) < 1e-12]
    verdict = verdict_text(tremor_cells)
    lines = [
        "## Study: tremor carried into U, eq. 22 measured (issue 6, 2c)",
        "",
        _method_text(sweep, quick, _floor_text(cells)),
        "",
        ALGEBRA,
        "",
        f"At the paper's M = 1, R_a = 1e-3 I, over the correction steps, U carries "
        f"{_span('fwd_seq_corr', paper)} (forward) and {_span('rot_seq_corr', paper)} (turn) "
        f"of U_h's tremor, the blend {_span('fwd_blend_corr', paper)} and "
        f"{_span('rot_blend_corr', paper)}, across the tremor amplitudes. " + verdict,
        "",
        timing_text(rep.total, rep.run, rep.skipped, rep.failed, *timing, elapsed)
        + " (`python experiments/study_tremor.py figures`; spec "
        "`experiments/sweeps/tremor.toml`, store `runs/tremor.sqlite`).",
        "",
        f"![tremor transfer](studies/{NAME}.png)",
        "",
        "Tremor carried (dB re U_h, ± jackknife standard error; * in antiphase with U_h's, "
        "beta < 0), correction steps (the tremor-0 rows are the control: no tremor to "
        "carry):",
        "",
        _cells_table(cells),
        "",
        "<details><summary>All steps, and total band power re U_h (dB)</summary>",
        "",
        _details_table(cells),
        "",
        "</details>",
    ]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "figures")
