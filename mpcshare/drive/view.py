"""The live view of a driven session, drawn with pygame (the map from above and gauges).

The map (left) shows the obstacles coloured by who perceives them, the laser's hits, the
platform's footprint and trail, and three arrows from the platform's centre: the human's
signal U_h, the ANM's U_c and the applied U. The panel (right) shows alpha as a gauge, the
non-collision indices P_h (with the supervision threshold P0) and P_c, the phase, the
joystick's deflection, the clock and the outcome.

Colours (:data:`PERCEPTION_COLOURS`): laser and human (both), laser only, human only,
nobody; holes are dark, edged in their perception colour. The classification is the
world's own physics (:meth:`mpcshare.world.World.visible_to_laser`: a positive obstacle
taller than the scan plane), and the human's declared perception.

The view draws on an off-screen ``pygame.Surface`` (:attr:`DriveView.surface`): a window
blits it, a Gymnasium ``rgb_array`` render reads it (:meth:`DriveView.to_array`), a test
saves it (:meth:`DriveView.save`). It reads records and the world; it changes nothing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mpcshare.drive.joystick import import_pygame
from mpcshare.execution.plant import footprint_corners
from mpcshare.world import Circle, Doorway, GridMap, Hole, Polygon, Wall, World

Colour = tuple[int, int, int]

BACKGROUND: Colour = (238, 237, 230)
GRID: Colour = (218, 217, 208)
PANEL: Colour = (250, 250, 247)
TEXT: Colour = (25, 25, 30)
PERCEPTION_COLOURS: dict[str, Colour] = {
    "both": (150, 95, 50),      # brown: the laser and the human (S_hc)
    "laser": (210, 45, 40),     # red: the laser only (S_c)
    "human": (55, 95, 200),     # blue: the human only (S_h)
    "nobody": (160, 160, 160),  # grey outline: neither
}
PERCEPTION_LABELS = {"both": "laser + human", "laser": "laser only", "human": "human only",
                     "nobody": "nobody"}
HOLE_FILL: Colour = (30, 30, 36)
HITS: Colour = (20, 175, 70)
PLATFORM: Colour = (250, 200, 55)
PLATFORM_EDGE: Colour = (70, 60, 20)
TRAIL: Colour = (130, 130, 150)
GOAL: Colour = (30, 160, 60)
ARROW_H: Colour = (0, 160, 215)      # U_h, the human's signal
ARROW_C: Colour = (245, 135, 0)      # U_c, the ANM's signal
ARROW_U: Colour = (15, 15, 15)       # U, the applied signal
PHASE_COLOURS = {"supervision": (0, 140, 200), "correction": (230, 110, 0)}
OUTCOME_TEXT = {"goal": ("GOAL REACHED", (20, 140, 50)), "collision": ("COLLISION", (200, 30, 30)),
                "fall": ("FALL", (120, 40, 160)), "timeout": ("TIMEOUT", (200, 120, 0)),
                "stopped": ("STOPPED", (90, 90, 90))}


def perception_classes(world: World, laser_height: float) -> dict[str, str]:
    """Who perceives each obstacle: ``both``, ``laser``, ``human`` or ``nobody`` by id."""
    seen = set(world.visible_to_laser(laser_height).ids)
    out = {}
    for ob in world.obstacles:
        laser, human = ob.id in seen, bool(ob.perceived_by_human)
        out[ob.id] = ("both" if laser and human else "laser" if laser
                      else "human" if human else "nobody")
    return out


@dataclass
class Frame:
    """What one frame shows (all lengths in [m], angles in [rad]).

    Attributes
    ----------
    pose : (3,) array
        The platform's pose X(k).
    record : StepRecord or None
        The last step's record (arrows, gauges, phase); None before the first step.
    hits : (k, 2) array or None
        The laser's hit points in the world frame.
    trail : (n, 2) array or None
        The platform's past positions.
    outcome : str or None
        How the run ended (goal, collision, fall, timeout, stopped), None while running.
    hit : str or None
        The obstacle hit or fallen into.
    t : float
        Time in [s].
    lines : list of str
        Extra text lines for the panel (mode, source, real-time figures, ...).
    """

    pose: np.ndarray
    record: Any = None
    hits: np.ndarray | None = None
    trail: np.ndarray | None = None
    outcome: str | None = None
    hit: str | None = None
    t: float = 0.0
    lines: list[str] = field(default_factory=list)


class DriveView:
    """Draws a scenario and the state of its loop onto an off-screen pygame surface.

    Parameters
    ----------
    scenario : Scenario
        The scenario (obstacles, start, goal, platform, laser, mediator's P0).
    world : World, optional
        The loop's world (default: built from the scenario).
    size : (int, int)
        Surface size in [px]; the panel takes ``panel_width`` px on the right.
    arrow_seconds : float
        Arrows show an increment U (a displacement over one period T) as the displacement
        it would make in ``arrow_seconds`` [s] at that rate: length ``|U| / T * arrow_seconds``.
    margin : float
        Map margin around the obstacles, start and goal in [m].
    """

    def __init__(
        self,
        scenario: Any,
        world: World | None = None,
        size: tuple[int, int] = (1120, 560),
        panel_width: int = 270,
        arrow_seconds: float = 2.0,
        margin: float = 1.0,
    ) -> None:
        pg = import_pygame()
        self.pg = pg
        pg.font.init()
        self.sc = scenario
        self.world = world if world is not None else scenario.build_world()
        self.size = (int(size[0]), int(size[1]))
        self.panel_width = int(panel_width)
        self.arrow_seconds = float(arrow_seconds)
        self.surface = pg.Surface(self.size)
        self.classes = perception_classes(self.world, scenario.laser.height)
        self.font = pg.font.Font(None, 20)
        self.font_small = pg.font.Font(None, 17)
        self.font_big = pg.font.Font(None, 44)
        self._fit(margin)

    # -- geometry ----------------------------------------------------------------------------
    def _points(self) -> np.ndarray:
        pts: list[Sequence[float]] = [self.sc.start[:2], self.sc.goal[:2]]
        for ob in self.world.obstacles:
            if isinstance(ob, Circle):
                cx, cy = ob.center
                pts += [(cx - ob.radius, cy - ob.radius), (cx + ob.radius, cy + ob.radius)]
            elif isinstance(ob, Polygon | Hole):
                pts += list(ob.vertices)
            elif isinstance(ob, Wall):
                pts += [ob.start, ob.end]
            elif isinstance(ob, Doorway):
                for a, b in ob.walls():
                    pts += [a, b]
        seg = self.world.segments
        if len(seg):
            pts += [tuple(p) for p in np.vstack((seg[:, :2], seg[:, 2:]))]
        return np.asarray(pts, dtype=float)

    def _fit(self, margin: float) -> None:
        pts = self._points()
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
        w, h = self.size[0] - self.panel_width, self.size[1]
        span = np.maximum(hi - lo, 1e-6)
        self.scale = float(min(w / span[0], h / span[1]))  # [px/m]
        centre = (lo + hi) / 2
        self._origin = (w / 2 - centre[0] * self.scale, h / 2 + centre[1] * self.scale)
        self.map_width = w

    def world_to_screen(self, x: float, y: float) -> tuple[int, int]:
        """Pixel (column, row) of the world point (x, y) [m] (y up on the screen)."""
        return (int(round(self._origin[0] + x * self.scale)),
                int(round(self._origin[1] - y * self.scale)))

    def _px(self, pts: Any) -> list[tuple[int, int]]:
        return [self.world_to_screen(float(p[0]), float(p[1])) for p in pts]

    # -- primitives --------------------------------------------------------------------------
    def _dashed(self, colour: Colour, a: tuple[int, int], b: tuple[int, int], w: int = 2) -> None:
        pg = self.pg
        ax, ay = a
        dx, dy = b[0] - ax, b[1] - ay
        n = max(1, int(math.hypot(dx, dy) // 6))
        for i in range(0, n, 2):
            s, e = i / n, min(1.0, (i + 1) / n)
            pg.draw.line(self.surface, colour, (ax + dx * s, ay + dy * s),
                         (ax + dx * e, ay + dy * e), w)

    def _arrow(self, colour: Colour, start: np.ndarray, vec: np.ndarray, width: int) -> None:
        pg = self.pg
        length = float(np.hypot(*vec))
        if not math.isfinite(length) or length * self.scale < 3:
            return
        a = self.world_to_screen(*start)
        b = self.world_to_screen(*(start + vec))
        pg.draw.line(self.surface, colour, a, b, width)
        ang = math.atan2(a[1] - b[1], a[0] - b[0])
        head = 6 + 2 * width
        left = (b[0] + head * math.cos(ang + 0.45), b[1] + head * math.sin(ang + 0.45))
        right = (b[0] + head * math.cos(ang - 0.45), b[1] + head * math.sin(ang - 0.45))
        pg.draw.polygon(self.surface, colour, [b, left, right])

    def _text(self, text: str, pos: tuple[int, int], colour: Colour = TEXT,
              font: Any = None) -> int:
        img = (font or self.font).render(text, True, colour)
        self.surface.blit(img, pos)
        return img.get_height()

    # -- layers of a frame -------------------------------------------------------------------
    def _draw_grid(self) -> None:
        pg = self.pg
        w, h = self.map_width, self.size[1]
        x0 = math.floor(-self._origin[0] / self.scale)
        x1 = math.ceil((w - self._origin[0]) / self.scale)
        y0 = math.floor((self._origin[1] - h) / self.scale)
        y1 = math.ceil(self._origin[1] / self.scale)
        for gx in range(x0, x1 + 1):
            px = self.world_to_screen(gx, 0)[0]
            pg.draw.line(self.surface, GRID, (px, 0), (px, h), 1)
        for gy in range(y0, y1 + 1):
            py = self.world_to_screen(0, gy)[1]
            pg.draw.line(self.surface, GRID, (0, py), (w, py), 1)
        self._text("grid 1 m", (6, h - 18), (150, 150, 140), self.font_small)

    def _draw_obstacles(self) -> None:
        pg = self.pg
        for ob in self.world.obstacles:
            cls = self.classes.get(ob.id, "nobody")
            col = PERCEPTION_COLOURS[cls]
            label_at: tuple[float, ...] | None = None
            if isinstance(ob, Hole):
                pts = self._px(ob.vertices)
                pg.draw.polygon(self.surface, HOLE_FILL, pts)
                for i in range(len(pts)):
                    self._dashed(col, pts[i], pts[(i + 1) % len(pts)], 3)
                label_at = tuple(np.max(np.asarray(ob.vertices), axis=0))
            elif isinstance(ob, Polygon):
                pts = self._px(ob.vertices)
                if cls == "nobody":
                    pg.draw.polygon(self.surface, col, pts, 2)
                else:
                    pg.draw.polygon(self.surface, col, pts)
                label_at = tuple(np.max(np.asarray(ob.vertices), axis=0))
            elif isinstance(ob, Circle):
                c = self.world_to_screen(*ob.center)
                r = max(2, int(round(ob.radius * self.scale)))
                pg.draw.circle(self.surface, col, c, r, 2 if cls == "nobody" else 0)
                label_at = (ob.center[0] + ob.radius, ob.center[1] + ob.radius)
            elif isinstance(ob, Wall):
                pg.draw.line(self.surface, col, self.world_to_screen(*ob.start),
                             self.world_to_screen(*ob.end), 9)
                label_at = tuple(ob.end)
            elif isinstance(ob, Doorway):
                if ob.thickness > 0:
                    for quad in ob.wall_polygons():
                        pg.draw.polygon(self.surface, col, self._px(quad))
                else:
                    for a, b in ob.walls():
                        pg.draw.line(self.surface, col, self.world_to_screen(*a),
                                     self.world_to_screen(*b), 9)
                label_at = tuple(ob.walls()[0][1])
            elif isinstance(ob, GridMap):
                grid = self.world.grids.get(ob.id)
                if grid is not None:
                    for x0, y0, x1, y1 in grid.boundary_segments():
                        pg.draw.line(self.surface, col, self.world_to_screen(x0, y0),
                                     self.world_to_screen(x1, y1), 2)
            if label_at is not None:
                p = self.world_to_screen(*label_at)
                self._text(ob.id, (p[0] + 3, p[1] - 16), TEXT, self.font)

    def _draw_goal(self) -> None:
        pg = self.pg
        s = self.world_to_screen(*self.sc.start[:2])
        pg.draw.circle(self.surface, TEXT, s, 4)
        g = self.world_to_screen(*self.sc.goal[:2])
        r = max(4, int(round(self.sc.sim.goal_tolerance * self.scale)))
        pg.draw.circle(self.surface, GOAL, g, r, 3)
        pg.draw.line(self.surface, GOAL, (g[0] - 6, g[1]), (g[0] + 6, g[1]), 2)
        pg.draw.line(self.surface, GOAL, (g[0], g[1] - 6), (g[0], g[1] + 6), 2)

    def _draw_platform(self, f: Frame) -> None:
        pg = self.pg
        if f.trail is not None and len(f.trail) > 1:
            pg.draw.lines(self.surface, TRAIL, False, self._px(f.trail), 2)
        x, y, th = (float(v) for v in f.pose[:3])
        hl = self.sc.platform.length / 2
        c, s = math.cos(th), math.sin(th)
        pts = self._px(footprint_corners(f.pose, self.sc.platform.length, self.sc.platform.width))
        pg.draw.polygon(self.surface, PLATFORM, pts)
        pg.draw.polygon(self.surface, PLATFORM_EDGE, pts, 2)
        nose = self.world_to_screen(x + c * hl, y + s * hl)
        pg.draw.line(self.surface, PLATFORM_EDGE, self.world_to_screen(x, y), nose, 2)
        if f.hits is not None and len(f.hits):
            for p in self._px(f.hits):
                pg.draw.circle(self.surface, HITS, p, 2)
        r = f.record
        if r is not None:
            k = self.arrow_seconds / self.sc.sim.T
            centre = np.array([x, y])
            self._arrow(ARROW_C, centre, k * np.array([r.uc_x, r.uc_y]), 2)
            self._arrow(ARROW_H, centre, k * np.array([r.uh_x, r.uh_y]), 3)
            self._arrow(ARROW_U, centre, k * np.array([r.u_x, r.u_y]), 3)

    def _bar(self, y: int, label: str, value: float, colour: Colour,
             mark: float | None = None) -> int:
        pg = self.pg
        x0 = self.map_width + 14
        w = self.panel_width - 28
        self._text(f"{label} {value:.2f}" if math.isfinite(value) else f"{label} -", (x0, y))
        y += 18
        pg.draw.rect(self.surface, (225, 225, 222), (x0, y, w, 14))
        v = float(np.clip(value, 0.0, 1.0)) if math.isfinite(value) else 0.0
        pg.draw.rect(self.surface, colour, (x0, y, int(round(v * w)), 14))
        pg.draw.rect(self.surface, TEXT, (x0, y, w, 14), 1)
        if mark is not None:
            mx = x0 + int(round(mark * w))
            pg.draw.line(self.surface, TEXT, (mx, y - 3), (mx, y + 16), 2)
        return y + 22

    def _draw_panel(self, f: Frame) -> None:
        pg = self.pg
        x0 = self.map_width
        pg.draw.rect(self.surface, PANEL, (x0, 0, self.panel_width, self.size[1]))
        pg.draw.line(self.surface, (190, 190, 185), (x0, 0), (x0, self.size[1]), 2)
        x, y = x0 + 14, 10
        r = f.record
        y += self._text(f"{self.sc.name}", (x, y), TEXT, self.font) + 2
        k = r.k if r is not None else 0
        y += self._text(f"t = {f.t:6.1f} s    k = {k}", (x, y)) + 6
        alpha = float(r.alpha) if r is not None else 0.0
        mix = tuple(int(round((1 - alpha) * a + alpha * b))
                    for a, b in zip(ARROW_H, ARROW_C, strict=True))
        y = self._bar(y, "alpha (ANM weight)", alpha, mix)  # type: ignore[arg-type]
        p0 = float(self.sc.mediator.P0)
        y = self._bar(y, "P_h (human)", float(r.p_h) if r is not None else 1.0, ARROW_H, p0)
        y = self._bar(y, "P_c (ANM)", float(r.p_c) if r is not None else 1.0, ARROW_C)
        phase = str(r.phase) if r is not None else "-"
        y += self._text(f"phase: {phase}", (x, y), PHASE_COLOURS.get(phase, TEXT)) + 4
        if r is not None:
            y += self._text(f"v = {r.v:+.2f} m/s   omega = {r.omega:+.2f} rad/s", (x, y),
                            TEXT, self.font_small) + 2
            if math.isfinite(r.clearance):
                y += self._text(f"clearance {r.clearance:.2f} m", (x, y), TEXT,
                                self.font_small) + 2
        # The stick: its deflection, forward up, counter-clockwise (left) to the left.
        pad = 70
        px, py = x, y + 6
        pg.draw.rect(self.surface, (225, 225, 222), (px, py, pad, pad))
        pg.draw.rect(self.surface, TEXT, (px, py, pad, pad), 1)
        cx, cy = px + pad // 2, py + pad // 2
        pg.draw.line(self.surface, GRID, (px, cy), (px + pad, cy), 1)
        pg.draw.line(self.surface, GRID, (cx, py), (cx, py + pad), 1)
        if r is not None:
            jv = float(r.jv) if math.isfinite(r.jv) else 0.0
            jw = float(r.jw) if math.isfinite(r.jw) else 0.0
            dot = (cx - int(round(jw * pad / 2)), cy - int(round(jv * pad / 2)))
            pg.draw.circle(self.surface, ARROW_H, dot, 6)
            self._text(f"stick v {jv:+.2f}", (px + pad + 8, py + 10), TEXT, self.font_small)
            self._text(f"stick w {jw:+.2f}", (px + pad + 8, py + 28), TEXT, self.font_small)
        y = py + pad + 8
        for line in f.lines:
            y += self._text(line, (x, y), TEXT, self.font_small) + 1
        # Legend at the bottom.
        items: list[tuple[str, Colour, str]] = [
            (PERCEPTION_LABELS[c], PERCEPTION_COLOURS[c], "box")
            for c in ("both", "laser", "human") if c in self.classes.values()
        ]
        if any(isinstance(ob, Hole) for ob in self.world.obstacles):
            items.append(("hole (dark)", HOLE_FILL, "box"))
        items += [("laser hits", HITS, "dot"),
                  ("U_h human", ARROW_H, "line"), ("U_c ANM", ARROW_C, "line"),
                  ("U applied", ARROW_U, "line")]
        ly = self.size[1] - 16 * len(items) - 8
        for label, col, kind in items:
            if kind == "box":
                pg.draw.rect(self.surface, col, (x, ly + 2, 14, 10))
            elif kind == "dot":
                pg.draw.circle(self.surface, col, (x + 7, ly + 7), 3)
            else:
                pg.draw.line(self.surface, col, (x, ly + 7), (x + 14, ly + 7), 3)
            self._text(label, (x + 20, ly), TEXT, self.font_small)
            ly += 16

    def _draw_outcome(self, f: Frame) -> None:
        if f.outcome is None:
            return
        pg = self.pg
        text, col = OUTCOME_TEXT.get(f.outcome, (f.outcome.upper(), TEXT))
        if f.hit:
            text += f" ({f.hit})"
        img = self.font_big.render(text, True, col)
        w = img.get_width() + 30
        x = (self.map_width - w) // 2
        banner = pg.Surface((w, img.get_height() + 16), pg.SRCALPHA)
        banner.fill((255, 255, 255, 215))
        self.surface.blit(banner, (x, 12))
        pg.draw.rect(self.surface, col, (x, 12, w, img.get_height() + 16), 2)
        self.surface.blit(img, (x + 15, 20))

    def draw(self, frame: Frame) -> Any:
        """Draw one frame onto :attr:`surface` and return it."""
        self.surface.fill(BACKGROUND)
        self._draw_grid()
        self._draw_obstacles()
        self._draw_goal()
        self._draw_platform(frame)
        self._draw_panel(frame)
        self._draw_outcome(frame)
        return self.surface

    def to_array(self) -> np.ndarray:
        """The current surface as an (H, W, 3) uint8 RGB array (Gymnasium's ``rgb_array``)."""
        arr = self.pg.surfarray.array3d(self.surface)
        return np.ascontiguousarray(np.transpose(arr, (1, 0, 2)), dtype=np.uint8)

    def save(self, path: str | Path) -> None:
        """Save the current surface as an image (PNG by the file's extension)."""
        self.pg.image.save(self.surface, str(path))
