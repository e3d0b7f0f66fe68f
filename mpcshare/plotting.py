"""Every figure of the project is drawn here (the only module that imports matplotlib).

Functions take records (:class:`~mpcshare.loop.RunResult`) and scenarios, never state
inside a run. Colours tell perception apart: laser-visible obstacles are drawn solid, the
human-only ones hatched; holes are dark with a dashed edge.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from mpcshare.analysis import alpha_total_variation  # noqa: E402
from mpcshare.atomic import temp_beside  # noqa: E402
from mpcshare.execution.plant import footprint_corners  # noqa: E402
from mpcshare.loop import RunResult  # noqa: E402
from mpcshare.scenario import Scenario  # noqa: E402
from mpcshare.world.obstacles import Circle, Doorway, GridMap, Hole, Polygon, Wall  # noqa: E402

MODE_STYLE = {
    "human": {"color": "0.55", "ls": "-", "lw": 2.0, "label": "Human agent alone"},
    "anm": {"color": "tab:blue", "ls": "--", "lw": 1.8, "label": "Autonomous module alone"},
    "collaborative": {"color": "black", "ls": "-", "lw": 1.8, "label": "Collaborative"},
}
OUTCOME_MARK = {"goal": ("*", "tab:green"), "collision": ("X", "tab:red"),
                "fall": ("v", "tab:purple"), "timeout": ("s", "tab:orange"),
                "stopped": ("o", "tab:orange")}


def _perception_style(ob: Any, laser_height: float) -> dict[str, Any]:
    seen_by_laser = not isinstance(ob, Hole) and getattr(ob, "height", 0.0) > laser_height
    human = ob.perceived_by_human
    if seen_by_laser and human:
        return {"fc": "tab:brown", "ec": "k", "hatch": None, "who": "both"}
    if seen_by_laser:
        return {"fc": "tab:red", "ec": "darkred", "hatch": None, "who": "laser only"}
    if human:
        return {"fc": "0.15", "ec": "k", "hatch": "///", "who": "human only"}
    return {"fc": "white", "ec": "k", "hatch": "..", "who": "nobody"}


def doorway_segments(d: Doorway) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    """The two wall segments of a doorway (for drawing)."""
    x, y, th = d.pose
    nx, ny = -math.sin(th), math.cos(th)
    h = d.width / 2
    return [((x + s * nx * h, y + s * ny * h),
             (x + s * nx * (h + d.wall_length), y + s * ny * (h + d.wall_length))) for s in (1, -1)]


def draw_world(ax: Any, sc: Scenario, labels: bool = True) -> None:
    """Draw a scenario's obstacles, start and goal on ``ax`` (equal aspect)."""
    lh = sc.laser.height
    for ob in sc.obstacles:
        st = _perception_style(ob, lh)
        label_xy = None
        if isinstance(ob, Circle):
            ax.add_patch(patches.Circle(ob.center, ob.radius, fc=st["fc"], ec=st["ec"],
                                        hatch=st["hatch"], alpha=0.8))
            label_xy = ob.center
        elif isinstance(ob, Polygon | Hole):
            ax.add_patch(patches.Polygon(ob.vertices, closed=True, fc=st["fc"], ec=st["ec"],
                                         hatch=st["hatch"], alpha=0.8,
                                         ls="--" if isinstance(ob, Hole) else "-"))
            label_xy = tuple(np.mean(np.asarray(ob.vertices), axis=0))
        elif isinstance(ob, Wall):
            ax.plot(*zip(ob.start, ob.end, strict=True), color=st["fc"], lw=3)
            label_xy = ob.end
        elif isinstance(ob, Doorway):
            for a, b in doorway_segments(ob):
                ax.plot([a[0], b[0]], [a[1], b[1]], color=st["fc"], lw=4, solid_capstyle="butt")
            label_xy = doorway_segments(ob)[0][1]
        elif isinstance(ob, GridMap):
            continue
        if labels and label_xy is not None:
            ax.annotate(f"{ob.id} ({st['who']})", label_xy, textcoords="offset points",
                        xytext=(4, 6), fontsize=7)
    ax.plot(*sc.start[:2], "o", color="k", ms=5)
    ax.plot(*sc.goal[:2], "*", color="tab:green", ms=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)


def _trajectory(res: RunResult) -> np.ndarray:
    return np.array([[r.x, r.y] for r in res.records])


def plot_trajectories(runs: Sequence[RunResult], title: str = "") -> Figure:
    """Fig. 6: the trajectories of several runs over the world, each outcome marked."""
    fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
    draw_world(ax, runs[0].scenario)
    for res in runs:
        st = MODE_STYLE.get(res.mode, {"color": "k", "ls": "-", "lw": 1, "label": res.mode})
        xy = _trajectory(res)
        ax.plot(xy[:, 0], xy[:, 1], color=st["color"], ls=st["ls"], lw=st["lw"],
                label=f"{st['label']}: {res.termination}" + (f" ({res.hit})" if res.hit else ""))
        m, c = OUTCOME_MARK.get(res.termination, ("o", "k"))
        ax.plot(xy[-1, 0], xy[-1, 1], m, color=c, ms=11, mec="k")
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(title, fontsize=9)
    return fig


def plot_alpha_vs_x(
    res: RunResult, marks: dict[str, float] | None = None, title: str = ""
) -> Figure:
    """Fig. 7: alpha against x, with the obstacles' x positions marked."""
    fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
    ax.plot(res.column("x"), res.column("alpha"), color="k", lw=1.4, label="alpha (ANM weight)")
    for name, x in (marks or {}).items():
        ax.axvline(x, color="0.6", ls=":")
        ax.text(x, 1.03, name, ha="center", fontsize=8)
    ax.set_ylim(-0.03, 1.1)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("ANM contribution level alpha")
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    return fig


def plot_alpha_vs_k(runs: Sequence[RunResult], title: str = "") -> Figure:
    """Fig. 8: alpha against step k, several trials overlaid."""
    fig, ax = plt.subplots(figsize=(7, 3.2), layout="constrained")
    for i, res in enumerate(runs):
        ax.plot(res.column("k"), res.column("alpha"), lw=0.9, alpha=0.8,
                label=f"seed {res.seed}: {res.termination}" if i < 10 else None)
    ax.set_ylim(-0.03, 1.05)
    ax.set_xlabel("step k")
    ax.set_ylabel("contribution level alpha")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6, ncol=2, loc="upper left")
    ax.set_title(title, fontsize=9)
    return fig


def plot_runs_and_outcome_maps(
    runs: Sequence[tuple[str, RunResult]],
    maps: Sequence[tuple[str, np.ndarray, np.ndarray, Sequence[str]]] = (),
    map_labels: tuple[str, str] = ("", ""),
    footprint_every: int = 8,
    title: str = "",
) -> Figure:
    """Runs side by side over their world, and below them Monte Carlo outcome maps.

    Parameters
    ----------
    runs : sequence of (label, RunResult)
        One panel each: the world, the trajectory coloured by alpha (the ANM's weight), the
        platform's footprint every ``footprint_every`` steps and the outcome marked.
    maps : sequence of (label, x, y, terminations)
        One scatter panel each (e.g. one per scheme): each trial at (x, y), marked by how it
        ended (``OUTCOME_MARK``).
    map_labels : (str, str)
        Axis labels of the outcome maps.
    footprint_every : int
        Steps between drawn footprints.
    title : str
        The figure's title.
    """
    n = max(len(runs), len(maps), 1)
    rows = 2 if maps else 1
    fig, axes = plt.subplots(rows, n, figsize=(5.6 * n, 3.3 * rows), layout="constrained",
                             squeeze=False)
    cmap = plt.get_cmap("viridis")
    for ax, (label, res) in zip(axes[0], runs, strict=False):
        sc = res.scenario
        draw_world(ax, sc)
        xy = _trajectory(res)
        alpha = res.column("alpha")
        for r in res.records[::max(1, footprint_every)]:
            ax.add_patch(patches.Polygon(
                footprint_corners((r.x, r.y, r.theta), sc.platform.length, sc.platform.width),
                closed=True, fill=False, ec="0.6", lw=0.5))
        if len(xy) > 1:
            seg = np.stack((xy[:-1], xy[1:]), axis=1)
            lc = LineCollection(seg, cmap=cmap, norm=plt.Normalize(0.0, 1.0), lw=2.2)
            lc.set_array(alpha[:-1])
            ax.add_collection(lc)
        m, c = OUTCOME_MARK.get(res.termination, ("o", "k"))
        if len(xy):
            ax.plot(xy[-1, 0], xy[-1, 1], m, color=c, ms=12, mec="k",
                    label=res.termination + (f" ({res.hit})" if res.hit else ""))
        ax.legend(loc="best", fontsize=8)
        ax.set_title(label, fontsize=9)
        ax.autoscale_view()
    if len(runs) > 1:  # the same window on every run's world, so the panels compare
        lims = np.array([[*ax.get_xlim(), *ax.get_ylim()] for ax in axes[0][:len(runs)]])
        for ax in axes[0][:len(runs)]:
            ax.set_xlim(lims[:, 0].min(), lims[:, 1].max())
            ax.set_ylim(lims[:, 2].min(), lims[:, 3].max())
    if runs:
        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0.0, 1.0))
        fig.colorbar(sm, ax=axes[0].tolist(), shrink=0.8, label="alpha (ANM weight)")
    for ax in axes[0][len(runs):]:
        ax.set_axis_off()
    if maps:
        for ax, (label, x, y, ends) in zip(axes[1], maps, strict=False):
            ends = np.asarray(ends)
            for end, (m, c) in OUTCOME_MARK.items():
                sel = ends == end
                if sel.any():
                    ax.scatter(np.asarray(x)[sel], np.asarray(y)[sel], marker=m, c=c,
                               s=28, edgecolors="k", linewidths=0.4,
                               label=f"{end}: {int(sel.sum())}")
            ax.set_xlabel(map_labels[0])
            ax.set_ylabel(map_labels[1])
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, loc="upper right")
            ax.set_title(label, fontsize=9)
        for ax in axes[1][len(maps):]:
            ax.set_axis_off()
    fig.suptitle(title, fontsize=10)
    return fig


def save_figure(fig: Figure, path: str | Path, dpi: int = 130) -> None:
    """Save a figure whole or not at all (temporary file, then rename), and close it."""
    path = Path(path)
    fd, tmp = temp_beside(path, suffix=path.suffix)  # the suffix tells savefig the format
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)


#: Who perceives an obstacle, as the legend of an animation says it (``_perception_style``).
_WHO_LABEL = {"laser only": "seen by the laser only", "human only": "seen by the person only",
              "both": "seen by both", "nobody": "seen by nobody"}


def _obstacle_points(sc: Scenario) -> np.ndarray:
    """(n, 2) points whose bounding box holds every drawn obstacle (maps excluded) [m]."""
    pts: list[Sequence[float]] = []
    for ob in sc.obstacles:
        if isinstance(ob, Circle):
            cx, cy = ob.center
            pts += [(cx - ob.radius, cy - ob.radius), (cx + ob.radius, cy + ob.radius)]
        elif isinstance(ob, Polygon | Hole):
            pts += [tuple(v) for v in ob.vertices]
        elif isinstance(ob, Wall):
            pts += [tuple(ob.start), tuple(ob.end)]
        elif isinstance(ob, Doorway):
            pts += [p for seg in doorway_segments(ob) for p in seg]
    return np.asarray(pts, dtype=float).reshape(-1, 2)


def _draw_grids(ax: Any, sc: Scenario, lo: np.ndarray, hi: np.ndarray,
                pt_per_m: float) -> bool:
    """Draw the occupied cells of the scenario's maps inside [lo, hi]; whether any were.

    ``pt_per_m``: the axes' scale in [points / m], so that a cell is drawn its own size.
    """
    if not any(isinstance(ob, GridMap) for ob in sc.obstacles):
        return False
    grids = sc.build_world().grids
    drawn = False
    for ob in sc.obstacles:
        g = grids.get(ob.id) if isinstance(ob, GridMap) else None
        if g is None:
            continue
        rows, cols = np.nonzero(g.occupied)
        c, s = math.cos(g.origin[2]), math.sin(g.origin[2])
        u, v = (cols + 0.5) * g.resolution, (rows + 0.5) * g.resolution
        x, y = g.origin[0] + c * u - s * v, g.origin[1] + s * u + c * v
        keep = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])
        st = _perception_style(ob, sc.laser.height)
        ax.scatter(x[keep], y[keep], s=(g.resolution * pt_per_m) ** 2, marker="s",
                   c=st["fc"], lw=0, zorder=1)
        drawn = drawn or bool(np.any(keep))
    return drawn


def _animation_handles(sc: Scenario, plans: bool) -> list[Any]:
    """The legend of an animation: who perceives what (``_perception_style``), the rest."""
    handles, seen = [], set()
    for ob in sc.obstacles:
        st = _perception_style(ob, sc.laser.height)
        key = (st["who"], isinstance(ob, Hole))
        if key in seen:
            continue
        seen.add(key)
        label = _WHO_LABEL[st["who"]] + (" (a hole)" if isinstance(ob, Hole) else "")
        handles.append(patches.Patch(fc=st["fc"], ec=st["ec"], hatch=st["hatch"], alpha=0.8,
                                     ls="--" if isinstance(ob, Hole) else "-", label=label))
    handles += [patches.Patch(fc="tab:cyan", ec="k", alpha=0.7, label="platform"),
                Line2D([], [], color="k", lw=1.2, label="path so far")]
    if plans:
        handles.append(Line2D([], [], color="tab:purple", lw=1.0, label="plan, ending at rest"))
    return handles + [Line2D([], [], ls="", marker="o", color="k", ms=5, label="start"),
                      Line2D([], [], ls="", marker="*", color="tab:green", ms=10,
                             label="goal")]


def _scene_box(res: RunResult) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(lo, hi) of what an animation shows, and the window (lo, hi) a map is drawn in [m].

    Every obstacle, the path, start and goal, 0.3 m around; a map only where it is within
    2 m of the path (a building would make the platform a dot). The box is widened about
    its centre to an aspect ratio within 1:3 and 3:2.
    """
    sc = res.scenario
    near = np.vstack([_trajectory(res).reshape(-1, 2),
                      np.array([sc.start[:2], sc.goal[:2]], dtype=float)])
    win_lo, win_hi = near.min(axis=0) - 2.0, near.max(axis=0) + 2.0
    obs = _obstacle_points(sc)
    pts = np.vstack([near, obs]) if len(obs) else near
    lo, hi = pts.min(axis=0) - 0.3, pts.max(axis=0) + 0.3
    if any(isinstance(ob, GridMap) for ob in sc.obstacles):
        lo, hi = np.minimum(lo, win_lo), np.maximum(hi, win_hi)
    size = np.maximum(hi - lo, 1.0)
    size = np.maximum(size, [size[1] / 1.5, size[0] / 3.0])
    mid = (lo + hi) / 2
    return mid - size / 2, mid + size / 2, win_lo, win_hi


def _animation_axes(res: RunResult, plans: bool) -> tuple[Any, Any, np.ndarray]:
    """The figure of an animation, framed on the scene: every obstacle, the path, the goal.

    The axes are sized to the scene's box (:func:`_scene_box`) at equal scale, so that the
    scene, not a margin, fills the frame; the legend sits below them.
    """
    sc = res.scenario
    lo, hi, win_lo, win_hi = _scene_box(res)
    handles = _animation_handles(sc, plans)
    ncol = 4
    aw = 7.1  # axes width [in]; the rest of the 8 in is the y label's
    ah = aw * (hi[1] - lo[1]) / (hi[0] - lo[0])
    bottom, top, left = 0.6 + 0.22 * math.ceil(len(handles) / ncol), 0.35, 0.75
    width, height = 8.0, ah + bottom + top
    fig = plt.figure(figsize=(width, height))
    ax = fig.add_axes((left / width, bottom / height, aw / width, ah / height))
    _draw_grids(ax, sc, win_lo, win_hi, aw * 72.0 / (hi[0] - lo[0]))
    draw_world(ax, sc)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])  # the box's aspect is the axes': equal scale, no margin
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=ncol,
               fontsize=7, frameon=False)
    return fig, ax, _trajectory(res)


def animate_run(res: RunResult, path: str | Path, every: int = 2, fps: int = 15,
                progress: Callable[[int, int], Any] | None = None) -> None:
    """Write the run as a GIF (matplotlib animation, pillow writer).

    Framed on the scene (every obstacle, the path, start and goal), with a legend of who
    perceives which obstacle; the last step is always the last frame. A run of the
    predictive scheme also shows each step's plan: its path and the footprint where it ends
    at rest. ``progress(frame, frames)`` is called as each frame is written.
    """
    from matplotlib.animation import FuncAnimation, PillowWriter

    sc = res.scenario
    plans = getattr(res, "plans", None)  # the predictive scheme's plans, drawn if there
    fig, ax, xy = _animation_axes(res, bool(plans))
    (trail,) = ax.plot([], [], color="k", lw=1.2)
    w, ln = sc.platform.width, sc.platform.length
    body = patches.Rectangle((0, 0), ln, w, fc="tab:cyan", ec="k", alpha=0.7)
    ax.add_patch(body)
    n = len(res.records)
    frames = sorted({*range(0, n, every), n - 1}) if n else [0]
    (plan_line,) = ax.plot([], [], color="tab:purple", lw=1.0)
    plan_end = patches.Rectangle((0, 0), ln, w, fc="none", ec="tab:purple", lw=0.8)
    plan_end.set_visible(False)
    ax.add_patch(plan_end)
    scheme = f", {sc.scheme} scheme" if res.mode == "collaborative" else ""
    head = f"{sc.name} ({res.mode}{scheme}, seed {res.seed})"

    def update(i: int) -> Any:
        r = res.records[min(i, len(res.records) - 1)]
        trail.set_data(xy[: i + 1, 0], xy[: i + 1, 1])
        if plans:
            pl = plans[min(i, len(plans) - 1)]
            plan_line.set_data(pl[:, 0], pl[:, 1])
            ex, ey, eth = pl[-1]
            ce, se = math.cos(eth), math.sin(eth)
            plan_end.set_xy((ex - ce * ln / 2 + se * w / 2, ey - se * ln / 2 - ce * w / 2))
            plan_end.set_angle(math.degrees(eth))
            plan_end.set_visible(True)
        c, s = math.cos(r.theta), math.sin(r.theta)
        corner = (r.x - c * ln / 2 + s * w / 2, r.y - s * ln / 2 - c * w / 2)
        body.set_xy(corner)
        body.set_angle(math.degrees(r.theta))
        end = f"; {res.termination}" if i == n - 1 else ""
        ax.set_title(f"{head}: k={r.k}  t={r.t:.1f} s  alpha={r.alpha:.2f}  {r.phase}{end}",
                     fontsize=8)
        return trail, body, plan_line, plan_end

    anim = FuncAnimation(fig, update, frames=frames, blit=False)
    path = Path(path)
    fd, name = temp_beside(path, suffix=path.suffix)
    os.close(fd)
    tmp = Path(name)  # a fresh name: two runs into one folder never share a temporary GIF
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps),
                  progress_callback=None if progress is None
                  else (lambda i, n: progress(i + 1, n)))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)


# -- studies (experiments/study_*.py) ---------------------------------------------------------


def plot_success_grid(
    cells: Sequence[dict[str, Any]],
    row_key: str | None,
    col_key: str | None,
    x_key: str,
    series_key: str,
    row_label: str = "{}",
    col_label: str = "{}",
    x_label: str = "",
    title: str = "",
) -> Figure:
    """Success rates with their intervals in a grid of panels, one line per series.

    Parameters
    ----------
    cells : sequence of dict
        One per (row, column, x, series) with ``rate``, ``lo`` and ``hi`` (the interval's
        bounds, e.g. 95 % Wilson) in [0, 1], and the four keys named below.
    row_key, col_key : str or None
        Keys whose values index the panels' rows and columns (None: one row / column).
    x_key : str
        Key of the x axis within a panel.
    series_key : str
        Key of the series (a mode: styled as :data:`MODE_STYLE`).
    row_label, col_label : str
        Format strings of the row and column values (panel titles).
    x_label, title : str
    """
    def val(c: dict[str, Any], key: str | None) -> Any:
        return None if key is None else c[key]

    rows = sorted({val(c, row_key) for c in cells}, key=lambda v: (v is None, v))
    cols = sorted({val(c, col_key) for c in cells}, key=lambda v: (v is None, v))
    series = list(dict.fromkeys(c[series_key] for c in cells))
    fig, axes = plt.subplots(len(rows), len(cols),
                             figsize=(max(6.4, 3.0 * len(cols) + 0.6),
                                      max(3.2, 2.3 * len(rows) + 0.6)),
                             sharex=True, sharey=True, squeeze=False, layout="constrained")
    for i, rv in enumerate(rows):
        for j, cv in enumerate(cols):
            ax = axes[i][j]
            for k, s in enumerate(series):
                pts = sorted((c[x_key], c["rate"], c["lo"], c["hi"]) for c in cells
                             if val(c, row_key) == rv and val(c, col_key) == cv
                             and c[series_key] == s)
                if not pts:
                    continue
                x, r, lo, hi = (np.array(v, dtype=float) for v in zip(*pts, strict=True))
                st = MODE_STYLE.get(s, {"color": f"C{k}", "ls": "-", "lw": 1.5, "label": s})
                dx = (k - (len(series) - 1) / 2) * 0.006
                ax.errorbar(x + dx, r, yerr=[r - lo, hi - r], color=st["color"], ls=st["ls"],
                            lw=1.2, marker="o", ms=3, capsize=2,
                            label=st["label"] if (i, j) == (0, 0) else None)
            ax.set_ylim(-0.04, 1.04)
            ax.grid(alpha=0.3)
            parts = [lab.format(v) for lab, v in ((row_label, rv), (col_label, cv))
                     if v is not None]
            ax.set_title(", ".join(parts), fontsize=8)
            if i == len(rows) - 1:
                ax.set_xlabel(x_label)
            if j == 0:
                ax.set_ylabel("success rate")
    fig.legend(loc="outside lower center", ncol=max(1, len(series)), fontsize=8)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_heatmaps(
    cells: Sequence[dict[str, Any]],
    x_key: str,
    y_key: str,
    col_key: str | None,
    metrics: Sequence[tuple[str, str, float | None, float | None]],
    col_label: str = "{}",
    x_label: str = "",
    y_label: str = "",
    title: str = "",
) -> Figure:
    """Metrics over a two-parameter grid: one row of heatmaps per metric, one column per panel.

    Parameters
    ----------
    cells : sequence of dict
        One per (x, y, column) grid point, holding every metric's key.
    x_key, y_key : str
        The grid's two axes (each value a tick; cells are equally spaced whatever the values).
    col_key : str or None
        Key of the panels' columns (None: one column).
    metrics : sequence of (key, label, vmin, vmax)
        What each row shows; vmin / vmax None: the data's range. Each cell is annotated
        with its value.
    col_label, x_label, y_label, title : str
    """
    xs = sorted({c[x_key] for c in cells})
    ys = sorted({c[y_key] for c in cells})
    cols = sorted({None if col_key is None else c[col_key] for c in cells},
                  key=lambda v: (v is None, v))
    fig, axes = plt.subplots(len(metrics), len(cols),
                             figsize=(2.9 * len(cols) + 1.2, 2.3 * len(metrics) + 0.6),
                             squeeze=False, layout="constrained")
    for i, (key, label, vmin, vmax) in enumerate(metrics):
        allv = np.array([c[key] for c in cells], dtype=float)
        lo = float(np.nanmin(allv)) if vmin is None else vmin
        hi = float(np.nanmax(allv)) if vmax is None else vmax
        im = None
        for j, cv in enumerate(cols):
            ax = axes[i][j]
            grid = np.full((len(ys), len(xs)), np.nan)
            for c in cells:
                if col_key is None or c[col_key] == cv:
                    grid[ys.index(c[y_key]), xs.index(c[x_key])] = float(c[key])
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=lo,
                           vmax=hi if hi > lo else lo + 1e-9)
            for (yi, xi), v in np.ndenumerate(grid):
                if np.isfinite(v):
                    shade = (v - lo) / (hi - lo) if hi > lo else 0.0
                    ax.text(xi, yi, f"{v:.2g}", ha="center", va="center", fontsize=6,
                            color="k" if shade > 0.6 else "w")
            ax.set_xticks(range(len(xs)), [f"{x:g}" for x in xs], fontsize=7)
            ax.set_yticks(range(len(ys)), [f"{y:g}" for y in ys], fontsize=7)
            if i == 0 and cv is not None:
                ax.set_title(col_label.format(cv), fontsize=8)
            if i == len(metrics) - 1:
                ax.set_xlabel(x_label, fontsize=8)
            if j == 0:
                ax.set_ylabel(y_label, fontsize=8)
        if im is not None:
            cb = fig.colorbar(im, ax=list(axes[i]), shrink=0.9)
            cb.set_label(label, fontsize=7)
            cb.ax.tick_params(labelsize=6)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_line_panels(panels: Sequence[dict[str, Any]], ncols: int = 2, title: str = "") -> Figure:
    """Panels of lines, each described by data only.

    Parameters
    ----------
    panels : sequence of dict
        Each with ``series``: a list of ``(label, x, y, color, linestyle)``; optional
        ``title``, ``xlabel``, ``ylabel``, ``logx``, ``logy`` (bool), ``marker``, and
        ``band`` ``(low, high)``: an x range shaded grey.
    ncols : int
        Panels per row.
    title : str
    """
    n = len(panels)
    nrows = max(1, math.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols, 3.1 * nrows),
                             squeeze=False, layout="constrained")
    for i, p in enumerate(panels):
        ax = axes[i // ncols][i % ncols]
        if p.get("band") is not None:
            ax.axvspan(*p["band"], color="0.9", zorder=0)
        for label, x, y, color, ls in p["series"]:
            ax.plot(x, y, color=color, ls=ls, lw=1.3, marker=p.get("marker"), ms=3,
                    label=label)
        if p.get("logx"):
            ax.set_xscale("log")
        if p.get("logy"):
            ax.set_yscale("log")
        else:
            ax.ticklabel_format(axis="y", useOffset=False)
        ax.set_xlabel(p.get("xlabel", ""), fontsize=8)
        ax.set_ylabel(p.get("ylabel", ""), fontsize=8)
        ax.set_title(p.get("title", ""), fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    for j in range(n, nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    fig.suptitle(title, fontsize=9)
    return fig


BACKEND_COLORS = {"riccati": "k", "casadi": "tab:orange", "osqp": "tab:blue",
                  "daqp": "tab:green"}


def plot_solve_times(groups: Sequence[dict[str, Any]], edges: np.ndarray,
                     title: str = "") -> Figure:
    """Distributions of per-step solve times, one panel per (scenario, horizon M).

    Parameters
    ----------
    groups : sequence of dict
        One per (scenario, M, backend) with ``scenario``, ``M``, ``backend``, ``hist``
        (counts of steps per bin of ``edges``) and ``pooled_p50_us``, ``pooled_p99_us``.
    edges : array
        Bin edges in [us] (log-spaced).
    title : str
    """
    panels = list(dict.fromkeys((g["scenario"], g["M"]) for g in groups))
    ncols = 2
    nrows = max(1, math.ceil(len(panels) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(10, 3.0 * nrows), squeeze=False,
                             sharex=True, layout="constrained")
    for i, (sc, m) in enumerate(panels):
        ax = axes[i // ncols][i % ncols]
        for g in groups:
            if (g["scenario"], g["M"]) != (sc, m):
                continue
            h = np.asarray(g["hist"], dtype=float)
            if h.sum() == 0:
                continue
            c = BACKEND_COLORS.get(g["backend"], "0.5")
            ax.stairs(h / h.sum(), edges, color=c, lw=1.3,
                      label=f"{g['backend']}: median {g['pooled_p50_us']:.3g} us, "
                            f"p99 {g['pooled_p99_us']:.3g} us")
            ax.axvline(g["pooled_p99_us"], color=c, ls=":", lw=0.9)
        ax.set_xscale("log")
        ax.set_title(f"{sc}, M = {m}", fontsize=8)
        ax.set_xlabel("sequencer step wall time [us] (dotted: p99)", fontsize=8)
        ax.set_ylabel("fraction of steps", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    for j in range(len(panels), nrows * ncols):
        axes[j // ncols][j % ncols].set_visible(False)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_fault_stops(points: Sequence[dict[str, Any]], a_max: float, T: float,
                     title: str = "", delays: Sequence[float] = (0.0,)) -> Figure:
    """Stopping distance and time after a fault against the speed at its onset.

    Parameters
    ----------
    points : sequence of dict
        One per stopped run: ``scenario``, ``kind`` (the fault), ``v`` [m/s] at the onset,
        ``dist`` [m] from the onset to rest, ``time`` [s] from the onset to rest.
    a_max : float
        The platform's acceleration limit in [m/s^2], for the reference curve
        v^2 / (2 a_max) + v T (and the time v / a_max + T).
    T : float
        Control period in [s].
    title : str
    delays : sequence of float
        Detection delays t_d in [s]: one reference curve each, v^2 / (2 a_max) + v (T + t_d)
        (and v / a_max + T + t_d).
    """
    scen = list(dict.fromkeys(p["scenario"] for p in points)) or [""]
    kinds = list(dict.fromkeys(p["kind"] for p in points))
    markers = "osD^v<>PX*"
    fig, axes = plt.subplots(2, len(scen), figsize=(5.2 * len(scen), 6.4), squeeze=False,
                             layout="constrained")
    vmax = max([p["v"] for p in points], default=0.5)
    v = np.linspace(0.0, max(vmax, 1e-3) * 1.05, 50)
    for j, sc in enumerate(scen):
        for i, (key, ylabel) in enumerate((("dist", "stopping distance [m]"),
                                           ("time", "stopping time [s]"))):
            ax = axes[i][j]
            for n, d in enumerate(delays):
                ref = v * v / (2 * a_max) + v * (T + d) if key == "dist" else v / a_max + T + d
                extra = f" + {d:g} s" if d else ""
                ax.plot(v, ref, color="0.4", ls=("--", ":", "-.")[n % 3], lw=1,
                        label=(f"v^2/(2 a_max) + v (T{extra})" if key == "dist"
                               else f"v / a_max + T{extra}"))
            for k, kind in enumerate(kinds):
                sel = [p for p in points if p["scenario"] == sc and p["kind"] == kind]
                if sel:
                    ax.scatter([p["v"] for p in sel], [p[key] for p in sel], s=12,
                               marker=markers[k % len(markers)], color=f"C{k}", alpha=0.6,
                               label=kind)
            ax.set_xlabel("speed at the fault's onset [m/s]", fontsize=8)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.set_title(sc, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=6, ncol=2)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_rates_and_spreads(
    rates: Sequence[dict[str, Any]],
    spreads: Sequence[dict[str, Any]],
    outcomes: Sequence[tuple[str, str]],
    metrics: Sequence[tuple[str, str]],
    title: str = "",
) -> Figure:
    """Outcome rates with intervals as grouped bars, and per-trial metrics as box plots.

    Parameters
    ----------
    rates : sequence of dict
        One per (group, series, outcome): ``group``, ``series``, ``outcome``, ``rate``,
        ``lo``, ``hi`` (the interval's bounds, e.g. 95 % Wilson, in [0, 1]) and ``n``.
    spreads : sequence of dict
        One per (group, series): ``group``, ``series`` and, for each metric key, the list
        of its per-trial values.
    outcomes, metrics : sequence of (key, label)
        The outcome panels (first row) and the metric panels (second row), in order.
    title : str
    """
    groups = list(dict.fromkeys(r["group"] for r in rates))
    series = list(dict.fromkeys(r["series"] for r in rates))
    ncols = max(len(outcomes), len(metrics))
    fig, axes = plt.subplots(2, ncols, figsize=(3.4 * ncols, 6.6), squeeze=False,
                             layout="constrained")
    width = 0.8 / max(1, len(series))
    x = np.arange(len(groups))
    for j, (key, label) in enumerate(outcomes):
        ax = axes[0][j]
        for k, s in enumerate(series):
            cells = {r["group"]: r for r in rates if r["series"] == s and r["outcome"] == key}
            have = [i for i, g in enumerate(groups) if g in cells]
            r = np.array([cells[groups[i]]["rate"] for i in have], dtype=float)
            lo = np.array([cells[groups[i]]["lo"] for i in have], dtype=float)
            hi = np.array([cells[groups[i]]["hi"] for i in have], dtype=float)
            pos = x[have] + (k - (len(series) - 1) / 2) * width
            ax.bar(pos, r, width * 0.9, color=f"C{k}", label=s if j == 0 else None)
            # Clipped at 0: a Wilson bound of 0 / 1 can sit a rounding error past the rate.
            err = np.clip(np.nan_to_num([r - lo, hi - r]), 0.0, None)
            ax.errorbar(pos, r, yerr=err, fmt="none", ecolor="black", lw=0.8, capsize=2)
        ax.set_xticks(x, groups, rotation=30, ha="right", fontsize=7)
        ax.set_ylim(0.0, 1.04)
        ax.set_title(label, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    for j, (key, label) in enumerate(metrics):
        ax = axes[1][j]
        for k, s in enumerate(series):
            cells = {c["group"]: c for c in spreads if c["series"] == s}
            have = [i for i, g in enumerate(groups) if g in cells and cells[g][key]]
            if not have:
                continue
            pos = x[have] + (k - (len(series) - 1) / 2) * width
            bp = ax.boxplot([cells[groups[i]][key] for i in have], positions=pos,
                            widths=width * 0.8, patch_artist=True, showfliers=True,
                            flierprops={"markersize": 2},
                            medianprops={"color": "black"})
            for box in bp["boxes"]:
                box.set_facecolor(f"C{k}")
                box.set_alpha(0.6)
        ax.set_xticks(x, groups, rotation=30, ha="right", fontsize=7)
        ax.set_title(label, fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    for j in range(len(metrics), ncols):
        axes[1][j].set_visible(False)
    for j in range(len(outcomes), ncols):
        axes[0][j].set_visible(False)
    fig.legend(loc="outside lower center", ncol=max(1, len(series)), fontsize=8)
    fig.suptitle(title, fontsize=9)
    return fig


def plot_assessment(res: Any, max_points: int = 150_000, title: str = "") -> Figure:
    """An assessed recording: its scans along the path, alpha, corrections and stops.

    The returns of the scans at their poses accumulate into a map; the recorded path is
    coloured by alpha; markers show where the assist would have corrected or stopped.

    Parameters
    ----------
    res : mpcshare.assess.AssessResult
        The assessment (its recording's scans at their poses, its records).
    max_points : int
        At most this many returns are drawn (every j-th scan's, evenly).
    """
    rec = res.recording
    fig, ax = plt.subplots(figsize=(8.0, 7.0))
    total = sum(int(np.count_nonzero(s.valid())) for s in rec.scans)
    every = max(1, int(math.ceil(total / max_points)))
    pts = [s.hit_points() for s in rec.scans[::every]]
    pts = [p for p in pts if len(p)]
    if pts:
        p = np.vstack(pts)
        ax.scatter(p[:, 0], p[:, 1], s=0.3, c="0.55", lw=0, rasterized=True,
                   label=f"returns of every {_ordinal(every)} scan" if every > 1
                   else "returns")
    col = res.column
    x, y, alpha = col("x"), col("y"), col("alpha")
    if len(x) > 1:
        seg = np.stack([np.column_stack([x[:-1], y[:-1]]), np.column_stack([x[1:], y[1:]])],
                       axis=1)
        lc = LineCollection(seg, cmap="viridis", norm=plt.Normalize(0.0, 1.0), lw=1.6,
                            zorder=2)
        lc.set_array(alpha[:-1])
        ax.add_collection(lc)
        fig.colorbar(lc, ax=ax, shrink=0.75, label="alpha (ANM's weight)")
    corr = col("phase") == "correction"
    stop = col("stopped")
    hit = col("would_hit")
    if np.any(hit) and len(x) > 1:  # a halo wider than the path, under it: both show
        ax.add_collection(LineCollection(seg[hit[:-1]], colors="tab:orange", lw=7.0,
                                         alpha=0.45, zorder=1.5, capstyle="round"))
        ax.plot([], [], color="tab:orange", lw=7.0, alpha=0.45,
                label=f"recorded motion, held straight, meets a return within "
                      f"{res.lookahead:g} m ({_scans(int(hit.sum()))})")
    if np.any(corr):
        ax.scatter(x[corr], y[corr], s=14, marker="^", c="tab:blue", zorder=4,
                   label=f"assist corrects ({_scans(int(corr.sum()))})")
    if np.any(stop):
        ax.scatter(x[stop], y[stop], s=30, marker="X", c="tab:red", zorder=5,
                   label=f"assist stops ({_scans(int(stop.sum()))})")
    if len(x):
        ax.plot(x[0], y[0], "o", c="k", ms=6, label="start")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="best", fontsize=7, markerscale=1.5)
    fig.suptitle(title or f"{Path(rec.source).name}: {len(rec)} scans, {res.scheme} scheme; "
                 f"U_h: {res.command_source}", fontsize=9)  # the figure's width: room
    import textwrap

    # Said where the figure is looked at, in a band of its own under the axes.
    lines = [line for w in getattr(res, "warnings", ())
             for line in textwrap.wrap("warning: " + w, 115)]
    if lines:
        fig.text(0.02, 0.01, "\n".join(lines), va="bottom", ha="left", fontsize=8,
                 color="tab:red")
    fig.tight_layout(rect=(0.0, 0.025 * len(lines) + (0.01 if lines else 0.0), 1.0, 1.0))
    return fig


def _scans(n: int) -> str:
    return f"{n} scan" if n == 1 else f"{n} scans"


def _ordinal(n: int) -> str:
    """``2nd``, ``3rd``, ``11th``, ``21st``: the English ordinal of a count."""
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def plot_building_trials(grid: Any, groups: Sequence[tuple[str, Sequence[dict[str, Any]]]],
                         title: str = "") -> Figure:
    """A map built from a recording, one panel per scheme: each trial's path and outcome.

    Parameters
    ----------
    grid : mpcshare.world.OccupancyGrid
        The building's map (occupied black, free white, unknown grey).
    groups : sequence of (label, trials)
        Each trial a dict with ``xy`` (its path, (k, 2) [m]), ``route`` (the human's
        waypoints) and ``termination`` (marked with ``OUTCOME_MARK``); ``freeze`` trials
        get an orange ring.
    """
    n = max(len(groups), 1)
    aspect = grid.height / max(grid.width, 1)
    fig, axes = plt.subplots(1, n, figsize=(6.2 * n, 1.0 + 6.2 * min(max(aspect, 0.3), 1.6)),
                             layout="constrained", squeeze=False)
    px = np.where(grid.occupied, 0.0, np.where(grid.free, 1.0, 0.8))
    c = grid.corners()
    extent = (c[:, 0].min(), c[:, 0].max(), c[:, 1].min(), c[:, 1].max())
    term_color = {"goal": "tab:green", "collision": "tab:red", "fall": "tab:purple",
                  "timeout": "tab:orange", "stopped": "tab:orange"}
    for ax, (label, trials) in zip(axes[0], groups, strict=False):
        ax.imshow(px, origin="lower", extent=extent, cmap="gray", vmin=0, vmax=1,
                  interpolation="nearest")
        counts: dict[str, int] = {}
        for t in trials:
            route = np.asarray(t["route"], dtype=float)
            ax.plot(route[:, 0], route[:, 1], ":", c="0.6", lw=0.6)
            xy = np.asarray(t["xy"], dtype=float)
            col = term_color.get(t["termination"], "k")
            ax.plot(xy[:, 0], xy[:, 1], "-", c=col, lw=0.9, alpha=0.85)
            ax.plot(xy[0, 0], xy[0, 1], "o", c="k", ms=2.5)
            mark, mcol = OUTCOME_MARK.get(t["termination"], ("o", "k"))
            ax.plot(xy[-1, 0], xy[-1, 1], mark, c=mcol, ms=7, mec="k", mew=0.4)
            if t.get("freeze"):
                ax.plot(xy[-1, 0], xy[-1, 1], "o", ms=11, mfc="none", mec="tab:orange", mew=1.2)
            counts[t["termination"]] = counts.get(t["termination"], 0) + 1
        summary = ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
        ax.set_title(f"{label}: {summary}", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_laser_comparison(stats: dict[str, dict[str, Any]]) -> Figure:
    """Real scanners against the simulated LMS200: the fractions of odd readings, the noise.

    Parameters
    ----------
    stats : dict
        Label -> :func:`mpcshare.world.scanstats.scan_statistics` of a recording.
    """
    labels = list(stats)
    keys = [("no_return_fraction", "no-return"), ("nan_fraction", "NaN"),
            ("dropout_fraction", "dropout"), ("mixed_pixel_fraction", "mixed pixel")]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13.0, 5.0), layout="constrained")
    y = np.arange(len(labels))
    h = 0.8 / len(keys)
    for i, (k, name) in enumerate(keys):
        v = [100 * stats[lb][k] if stats[lb][k] > 0 else np.nan for lb in labels]  # 0: none
        a1.barh(y + (i - 1.5) * h, v, h, label=name)
    a1.set_xscale("log")
    a1.set_xlim(1e-4, 150.0)
    a1.set_yticks(y, labels, fontsize=7)
    a1.invert_yaxis()
    a1.set_xlabel("share of beams (mixed pixels: of returns) [%], log scale; no bar: none")
    a1.legend(fontsize=7)
    a1.set_title("odd readings", fontsize=9)
    noise = [1000 * stats[lb]["static_noise_m"] for lb in labels]
    a2.barh(y, [n if n == n else 0.0 for n in noise], 0.6, color="0.4")
    for yi, n in zip(y, noise, strict=True):
        a2.text(0.2, yi, "no static scans" if n != n else f"{n:.2f} mm", va="center",
                fontsize=7, color="k" if n != n else "w")
    a2.axvline(5.0, color="tab:red", ls="--", lw=1, label="simulator's noise_std (5 mm)")
    a2.set_yticks(y, [""] * len(labels))
    a2.invert_yaxis()
    a2.set_xlabel("range noise on static scenes (robust std) [mm]")
    a2.legend(fontsize=7)
    a2.set_title("noise", fontsize=9)
    return fig


# -- the predictive scheme (issue 14) -------------------------------------------------------


def _draw_footprint(ax: Any, pose: Sequence[float], width: float, length: float,
                    **style: Any) -> None:
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    c, s = math.cos(th), math.sin(th)
    corner = (x - c * length / 2 + s * width / 2, y - s * length / 2 - c * width / 2)
    ax.add_patch(patches.Rectangle(corner, length, width, angle=math.degrees(th), **style))


def draw_plan(ax: Any, plan: np.ndarray, width: float, length: float,
              color: str = "tab:purple", every: int = 6) -> None:
    """A predicted plan: its path, and the footprint every ``every`` stages and at its end."""
    plan = np.asarray(plan, dtype=float)
    ax.plot(plan[:, 0], plan[:, 1], color=color, lw=0.9)
    for j in [*range(every, len(plan) - 1, every), len(plan) - 1]:
        _draw_footprint(ax, plan[j], width, length, fc="none", ec=color, lw=0.6,
                        alpha=0.4 + 0.6 * (j == len(plan) - 1))


def plot_predictive(panels: Sequence[dict[str, Any]], title: str = "") -> Figure:
    """Fig. 10: both schemes on scenes, predicted footprints at a few steps, alpha against x.

    Parameters
    ----------
    panels : sequence of dict
        One column each: ``runs`` ({scheme: RunResult}), ``plans`` ([(k, (N + 1, 3) poses)]
        of the predictive run, drawn over the world) and ``label``.
    """
    n = len(panels)
    fig, axes = plt.subplots(2, n, figsize=(6.2 * n, 6.4), layout="constrained",
                             squeeze=False, height_ratios=(1.3, 1))
    colors = {"paper": "tab:orange", "predictive": "tab:blue"}
    for i, p in enumerate(panels):
        ax, ax2 = axes[0, i], axes[1, i]
        first = next(iter(p["runs"].values()))
        sc = first.scenario
        draw_world(ax, sc, labels=False)
        pl = sc.platform
        for scheme, res in p["runs"].items():
            xy = _trajectory(res)
            col = colors.get(scheme, "k")
            ax.plot(xy[:, 0], xy[:, 1], color=col, lw=1.4,
                    label=f"{scheme}: {res.termination}" + (f" ({res.hit})" if res.hit else ""))
            m, c = OUTCOME_MARK.get(res.termination, ("o", "k"))
            ax.plot(xy[-1, 0], xy[-1, 1], m, color=c, ms=9, mec="k")
            ax2.plot(res.column("x"), res.column("alpha"), color=col, lw=1.2,
                     label=f"{scheme} (total variation "
                           f"{alpha_total_variation(res.column('alpha')):.1f})")
        for _, plan in p.get("plans", []):
            draw_plan(ax, plan, pl.width, pl.length)
        ax.plot([], [], color="tab:purple", lw=0.9, label="predicted plans (footprints)")
        ax.set_aspect("equal")
        ax.legend(loc="best", fontsize=7)
        ax.set_title(p.get("label", sc.name), fontsize=9)
        ax2.set_xlabel("x [m]")
        ax2.set_ylabel("alpha")
        ax2.set_ylim(-0.03, 1.08)
        ax2.grid(alpha=0.3)
        ax2.legend(loc="best", fontsize=7)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_two_perception(runs: dict[str, RunResult], title: str = "") -> Figure:
    """Fig. 11: the schemes side by side on one two-perception scene.

    One column per scheme: the trajectory over the world (the footprint every 2 s, the
    outcome marked), then alpha against time, then the intervention |U - U_h| (the
    executed increment's position part against the person's) in [mm per step].

    Parameters
    ----------
    runs : dict
        ``{scheme: RunResult}``, in the columns' order (all on the same scenario).
    """
    n = len(runs)
    fig, axes = plt.subplots(3, n, figsize=(4.2 * n, 8.4), layout="constrained",
                             squeeze=False, height_ratios=(1.6, 1, 1))
    for i, (scheme, res) in enumerate(runs.items()):
        ax, ax_a, ax_u = axes[0, i], axes[1, i], axes[2, i]
        sc = res.scenario
        draw_world(ax, sc, labels=False)
        route = np.array([sc.start[:2], *sc.human.route], dtype=float)
        ax.plot(route[:, 0], route[:, 1], ":", color="0.4", lw=0.9, label="the person's route")
        xy = _trajectory(res)
        col = f"C{i}"
        every = max(1, int(round(2.0 / sc.sim.T)))
        for r in res.records[::every]:
            _draw_footprint(ax, (r.x, r.y, r.theta), sc.platform.width, sc.platform.length,
                            fc="none", ec=col, lw=0.5, alpha=0.6)
        ax.plot(xy[:, 0], xy[:, 1], color=col, lw=1.4)
        m, c = OUTCOME_MARK.get(res.termination, ("o", "k"))
        ax.plot(xy[-1, 0], xy[-1, 1], m, color=c, ms=9, mec="k")
        ax.set_aspect("equal")
        ax.set_title(f"{scheme}: {res.termination}" + (f" ({res.hit})" if res.hit else ""),
                     fontsize=9)
        ax.legend(loc="best", fontsize=6)
        t = res.column("t")
        ax_a.plot(t, res.column("alpha"), color=col, lw=1.1)
        ax_a.set_ylim(-0.03, 1.08)
        ax_a.set_ylabel("alpha")
        ax_a.set_title(f"total variation {alpha_total_variation(res.column('alpha')):.1f}",
                       fontsize=8)
        du = 1e3 * np.hypot(res.column("u_x") - res.column("uh_x"),
                            res.column("u_y") - res.column("uh_y"))
        ax_u.plot(t, du, color=col, lw=1.0)
        ax_u.set_ylabel("|U - U_h| [mm per step]")
        ax_u.set_xlabel("t [s]")
        ax_u.set_title(f"mean {du.mean() if du.size else 0.0:.1f} mm", fontsize=8)
        for a in (ax_a, ax_u):
            a.grid(alpha=0.3)
    if title:
        fig.suptitle(title, fontsize=10)
    return fig
