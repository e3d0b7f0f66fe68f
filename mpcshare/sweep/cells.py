"""Statistics of a group of a study's trial rows (one cell of its table or figure).

Each function takes the store's rows of one group (dicts, one a trial: the parameters and
the flattened summary, see :func:`mpcshare.sweep.store.flatten_summary`) and returns the
group's numbers; the study script declares the groups (:func:`mpcshare.sweep.study.
group_rows`) and writes the prose. Outcome rates and intervals are
:func:`mpcshare.analysis.outcome_rate`'s.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections import defaultdict
from collections.abc import Iterable
from typing import Any

import numpy as np

from mpcshare.analysis import db, jackknife_gain_db, outcome_rate
from mpcshare.sweep.trials import EDGES_US, NO_FAULT

#: The parts of a command the tremor study splits: forward (mm) and turn (mrad).
TREMOR_PARTS = ("fwd", "rot")


def arbitration_cell(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Outcomes, alpha and disagreement of one cell's trial rows."""
    rows = list(rows)
    goal = outcome_rate(rows)
    n, k, lo, hi = goal.n, goal.k, goal.lo, goal.hi
    hits: dict[str, int] = defaultdict(int)
    for r in rows:
        if r["termination"] == "collision":
            hits[str(r.get("hit"))] += 1
    other = sum(r["termination"] not in ("goal", "collision", "fall") for r in rows)

    def mean(key: str) -> float:
        v = [r[key] for r in rows if r.get(key) is not None]
        return float(np.mean(v)) if v else float("nan")

    return {
        "n": n, "goal": k, "rate": k / n if n else float("nan"), "lo": lo, "hi": hi,
        "collisions": sum(int(r["collided"]) for r in rows),
        "hits": ", ".join(f"{v} {h}" for h, v in sorted(hits.items())) or "-",
        "falls": sum(int(r["fell"]) for r in rows), "other": other,
        "mean_alpha": mean("mean_alpha"), "correction": mean("correction_fraction"),
        "dis_mm": mean("disagreement_mm"), "dis_mrad": mean("disagreement_mrad"),
        "dis_corr_mm": mean("disagreement_corr_mm"), "step_mm": mean("step_mm"),
        "end_x": mean("final_pose_x"), "end_y": mean("final_pose_y"),
    }


def door_cell(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Success, collisions, clearance and time to pass of one cell's trial rows."""
    rows = list(rows)
    goal = outcome_rate(rows)
    n, k, lo, hi = goal.n, goal.k, goal.lo, goal.hi
    clear = np.array([r["min_clearance_m"] for r in rows if r["min_clearance_m"] is not None])
    t_pass = [r["pass_time_s"] for r in rows if r["reached_goal"] and r["pass_time_s"] is not None]
    other = defaultdict(int)
    for r in rows:
        if r["termination"] not in ("goal", "collision"):
            other[r["termination"]] += 1
    return {
        "n": n, "goal": k, "rate": k / n if n else float("nan"), "lo": lo, "hi": hi,
        "collisions": sum(int(r["collided"]) for r in rows),
        "other": ", ".join(f"{v} {t}" for t, v in sorted(other.items())) or "-",
        "clear_min": float(clear.min()) if clear.size else float("nan"),
        "clear_p5": float(np.percentile(clear, 5)) if clear.size else float("nan"),
        "t_pass": float(np.median(t_pass)) if t_pass else float("nan"),
    }


def protective(r: dict[str, Any]) -> str:
    """"on" if the trial ran with the protective stop (its summary counts the stops)."""
    return "off" if r.get("protective_stops") is None else "on"


def same_as(r: dict[str, Any], base: dict[str, Any] | None) -> bool:
    """Whether a trial ends as the no-fault run of its seed: same termination, steps, hit."""
    return base is not None and all(r.get(k) == base.get(k)
                                    for k in ("termination", "steps", "hit"))


def fault_of(value: Any) -> tuple[str, float]:
    """(kind, onset [s]) of a row's ``faults`` column; (NO_FAULT, nan) for none."""
    faults = json.loads(value) if isinstance(value, str) else value
    if not faults:
        return NO_FAULT, float("nan")
    (f,) = faults
    return str(f["kind"]), float(f["start"])


def fault_group(rows: Iterable[dict[str, Any]],
                baseline: dict[tuple, dict[str, Any]] | None = None) -> dict[str, Any]:
    """Outcomes and stops of one (scenario, kind) group of trial rows.

    ``baseline`` maps (scenario, protective, seed) to the no-fault row of that seed (and
    setting of the protective stop): a fault trial's collision that the baseline has too
    (same step, same obstacle) is counted apart.
    """
    rows = list(rows)
    baseline = baseline or {}
    if rows and rows[0]["fault_kind"] == NO_FAULT:
        act = rows
    else:
        act = [r for r in rows if r["fault_reached"]]

    def base(r: dict[str, Any]) -> dict[str, Any] | None:
        return baseline.get((r["scenario_name"], protective(r), int(r["seed"])))

    stops = [r for r in act if r["stop_dist_m"] is not None]
    dist = np.array([r["stop_dist_m"] for r in stops], dtype=float)
    tim = np.array([r["stop_time_s"] for r in stops], dtype=float)
    ratio = np.array([r["stop_dist_m"] / r["stop_bound_m"] for r in stops
                      if r["stop_bound_m"] and r["stop_bound_m"] > 1e-9], dtype=float)
    worst = np.array([r["stop_dist_m"] / r["stop_bound_worst_m"] for r in stops
                      if r.get("stop_bound_worst_m") and r["stop_bound_worst_m"] > 1e-9],
                     dtype=float)
    det = [r["detect_s"] for r in act if r["detect_s"] is not None]
    hits: dict[str, int] = defaultdict(int)
    for r in act:
        if r["collided"]:
            hits[str(r.get("hit"))] += 1

    def count(rs: list, term: str) -> int:
        return sum(r["termination"] == term for r in rs)

    def q(a: np.ndarray, p: float) -> float:
        return float(np.percentile(a, p)) if a.size else float("nan")

    return {
        "n": len(rows), "active": len(act),
        "collisions": sum(int(r["collided"]) for r in act),
        "collisions_as_baseline": sum(int(r["collided"]) and same_as(r, base(r))
                                      for r in act),
        "as_baseline": sum(same_as(r, base(r)) for r in act),
        "hits": ", ".join(f"{v} {h}" for h, v in sorted(hits.items())) or "-",
        "collisions_before": sum(int(r["collided"]) for r in rows if not r["fault_reached"]),
        "falls": sum(int(r["fell"]) for r in act), "stopped": count(act, "stopped"),
        "protective_stops": sum(int(r.get("protective_stops") or 0) > 0 for r in act),
        "goal": count(act, "goal"), "timeout": count(act, "timeout"),
        "v_max": max((r["v_onset"] for r in act if r["v_onset"] is not None),
                     default=float("nan")),
        "dist_med": q(dist, 50), "dist_max": q(dist, 100),
        "time_med": q(tim, 50), "time_max": q(tim, 100),
        "ratio_max": q(ratio, 100), "within_bound": int(np.sum(ratio <= 1.0 + 1e-9)),
        "worst_max": q(worst, 100), "within_worst": int(np.sum(worst <= 1.0 + 1e-9)),
        "n_worst": int(worst.size),
        "n_ratio": int(ratio.size),
        "detect_max": max(det) if det else float("nan"), "detected": len(det),
    }


def tremor_cell(rows: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Pooled band gains (dB) of U and of the blend relative to U_h, and the outcomes."""
    rows = list(rows)

    def total(key: str) -> float:
        return float(sum(r[key] for r in rows if r.get(key) is not None))

    out: dict[str, Any] = {"n": len(rows), "goal": sum(int(r["reached_goal"]) for r in rows),
                           "collisions": sum(int(r["collided"]) for r in rows),
                           "mean_alpha": float(np.mean([r["mean_alpha"] for r in rows])),
                           "n_corr": total("band_n_corr"),
                           "g": rows[0]["band_g"] if rows else float("nan")}
    nc = [r for r in rows if r.get("band_pred_seq_corr") is not None]
    w = np.array([r["band_n_corr"] for r in nc], dtype=float)
    for key in ("pred_seq_corr", "pred_blend_corr", "alpha_corr"):
        v = np.array([r[f"band_{key}"] for r in nc], dtype=float)
        out[key] = float(np.sum(v * w) / np.sum(w)) if w.sum() > 0 else float("nan")
    for key in ("pred_seq", "pred_blend"):
        v = out[f"{key}_corr"]
        out[f"{key}_db"] = 20 * math.log10(v) if v > 0 else float("nan")
    n_all = total("band_n_all")
    for p in TREMOR_PARTS:
        for where in ("all", "corr"):
            uh = total(f"band_{p}_uh_{where}")
            u_i = np.array([r[f"band_{p}_uh_{where}"] or 0.0 for r in rows], dtype=float)
            gains = {}
            for sig, name in (("u", "seq"), ("um", "blend")):
                # Total band power of the signal over U_h's, and the part of it coherent with
                # U_h's band signal: 20 log10 |beta|, beta the least-squares gain on U_h.
                out[f"{p}_{name}_pow_{where}"] = db(total(f"band_{p}_{sig}_{where}"), uh)
                c_i = np.array([r[f"band_{p}_{sig}x_{where}"] or 0.0 for r in rows], dtype=float)
                gains[name] = (c_i, u_i)
                g_db, se = jackknife_gain_db(c_i, u_i)
                out[f"{p}_{name}_{where}"], out[f"{p}_{name}_se_{where}"] = g_db, se
                out[f"{p}_{name}_anti_{where}"] = bool(c_i.sum() < 0)  # beta < 0
            d, se = jackknife_gain_db(*gains["seq"], *gains["blend"])
            out[f"{p}_diff_{where}"], out[f"{p}_diff_se_{where}"] = d, se
        # RMS of U_h's band part per step: mm (fwd) or mrad (rot).
        out[f"{p}_uh_rms"] = 1e3 * math.sqrt(total(f"band_{p}_uh_all") / n_all) \
            if n_all > 0 else float("nan")
    return out


def carried_vs_blend(c: dict[str, Any], part: str, where: str = "corr") -> str:
    """``below``, ``above`` or ``same``: U's carried tremor against the blend's in one cell.

    Below / above: the difference is more than 0.1 dB and more than two jackknife standard
    errors from 0; otherwise the two are not told apart (``same``).
    """
    d, se = c[f"{part}_diff_{where}"], c[f"{part}_diff_se_{where}"]
    if math.isnan(d) or math.isnan(se) or abs(d) <= max(0.1, 2 * se):
        return "same"
    return "below" if d < 0 else "above"


def quantile_from_hist(counts: np.ndarray, q: float) -> float:
    """The q-quantile of pooled solve times from histogram counts (geometric bin centre)."""
    c = np.cumsum(counts)
    if c[-1] == 0:
        return float("nan")
    i = int(np.searchsorted(c, q * c[-1]))
    return float(math.sqrt(EDGES_US[i] * EDGES_US[i + 1]))


def backend_group(rows: Iterable[dict[str, Any]], backend: str) -> dict[str, Any]:
    """One (scenario, horizon, backend) group: agreement with riccati and solve times."""
    rows = list(rows)
    p = f"cmp_{backend}_"
    hist = np.sum([json.loads(r[p + "hist"]) for r in rows], axis=0) if rows \
        else np.zeros(len(EDGES_US) - 1)
    med = np.array([r[p + "solve_us_median"] for r in rows], dtype=float)
    p99 = np.array([r[p + "solve_us_p99"] for r in rows], dtype=float)
    return {
        "n": len(rows),
        "same": sum(int(r[p + "same_outcome"]) for r in rows),
        "goal": sum(r[p + "termination"] == "goal" for r in rows),
        "max_dpose_m": max((r[p + "max_dpose_m"] for r in rows), default=float("nan")),
        "max_dtheta_rad": max((r[p + "max_dtheta_rad"] for r in rows), default=float("nan")),
        "max_du": max((r[p + "max_du"] for r in rows), default=float("nan")),
        "fallbacks": sum(int(r[p + "fallbacks"]) for r in rows),
        "median_of_medians_us": float(np.median(med)) if med.size else float("nan"),
        "median_p99_us": float(np.median(p99)) if p99.size else float("nan"),
        "max_p99_us": float(np.max(p99)) if p99.size else float("nan"),
        "pooled_p50_us": quantile_from_hist(hist, 0.5),
        "pooled_p99_us": quantile_from_hist(hist, 0.99),
        "steps": int(hist.sum()),
        "hist": hist,
        "medians": med,
    }


def scheme_cell(trials: list[dict[str, Any]], passable: dict[str, bool]) -> dict[str, Any]:
    """Outcome counts with 95 % Wilson intervals and the metrics' spread, for some trials."""
    n = len(trials)
    ok = [t for t in trials if passable.get(t["scene"], False)]
    rates = {
        "success": outcome_rate(trials, outcome="reached_goal"),
        "collision": outcome_rate(trials, outcome="collided"),
        "fall": outcome_rate(trials, outcome="fell"),
        "freeze": outcome_rate(ok, outcome=lambda t: t["termination"] == "timeout"),
    }
    out: dict[str, Any] = {"n": n, "passable": len(ok)}
    out.update({key: dataclasses.asdict(r) for key, r in rates.items()})
    out["intervention_mm"] = [1e3 * float(t["mean_intervention_m"]) for t in trials]
    out["alpha_tv"] = [float(t["alpha_total_variation"]) for t in trials]
    out["other"] = sorted({t["termination"] for t in trials} - {"goal", "collision", "fall",
                                                                   "timeout"})
    return out
