"""``mpcshare map``: a map built from a synthetic recording of a known world matches it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.cli import main
from mpcshare.world import Laser, World, lms200, load_map
from mpcshare.world.mapping import MapParams, build_map
from mpcshare.world.maps import OccupancyGrid
from mpcshare.world.obstacles import Circle, Polygon, Wall
from mpcshare.world.recordings import read_recording, write_bag
from mpcshare.world.scan import LaserScan

RES = 0.05
#: Bound on the IoU of the built map's occupied cells with the cells the known world's
#: surfaces pass through. Measured 0.951 (60 scans, range noise 5 mm, 5 cm cells; 0.963
#: without noise): a cell a surface only clips is missed now and then, a return near a
#: cell's edge lands in its neighbour now and then.
IOU_MIN = 0.9


def known_world() -> World:
    """A 6 m x 4 m room, a 0.5 m pillar, a partition and a round bin.

    The surfaces lie mid-cell of 5 cm cells (x, y = 0.025 mod 0.05) except the bin's.
    """
    o = 0.125
    x1, y1 = 6.0 + o, 4.0 + o
    return World([
        Wall(id="s", start=(o, o), end=(x1, o)), Wall(id="e", start=(x1, o), end=(x1, y1)),
        Wall(id="n", start=(x1, y1), end=(o, y1)), Wall(id="w", start=(o, y1), end=(o, o)),
        Polygon(id="pillar", vertices=[(2.025, 1.525), (2.525, 1.525), (2.525, 2.025),
                                       (2.025, 2.025)]),
        Wall(id="partition", start=(4.025, y1), end=(4.025, 3.525)),
        Circle(id="bin", center=(5.3, 0.9), radius=0.25),
    ])


def surface_cells(world: World, grid: OccupancyGrid) -> np.ndarray:
    """(rows, cols) mask of the grid's cells that a surface of the world passes through."""
    pts = []
    for x0, y0, x1, y1 in world.segments:
        t = np.linspace(0.0, 1.0, int(math.hypot(x1 - x0, y1 - y0) / 0.002) + 2)
        pts.append(np.column_stack([x0 + t * (x1 - x0), y0 + t * (y1 - y0)]))
    for cx, cy, r in world.circles:
        a = np.linspace(0.0, 2 * math.pi, 4000)
        pts.append(np.column_stack([cx + r * np.cos(a), cy + r * np.sin(a)]))
    rows, cols, inside = grid.world_to_cell(np.vstack(pts))
    out = np.zeros(grid.occupied.shape, dtype=bool)
    out[rows[inside], cols[inside]] = True
    return out


def recording(n: int = 60, noise: float = 0.005):
    """The laser driven round the pillar: the world, scans (scanner poses), base poses."""
    world = known_world()
    laser = Laser(lms200(noise_std=noise, mount_x=0.2, range_max=8.0), world)
    rng = np.random.default_rng(7)
    s = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    poses = np.column_stack([3.0 + 1.9 * np.cos(s), 2.0 + 1.3 * np.sin(s), s + math.pi / 2])
    scans = [laser.scan(p, rng, t=0.1 * i) for i, p in enumerate(poses)]
    return world, scans, poses


def iou(built: OccupancyGrid, world: World) -> float:
    """IoU of the built map's occupied cells with the cells the surfaces pass through."""
    a, b = built.occupied, surface_cells(world, built)
    return float((a & b).sum() / (a | b).sum())


def test_built_map_matches_the_known_world():
    world, scans, _ = recording()
    built = build_map(scans, MapParams(resolution=RES)).grid()
    assert iou(built, world) > IOU_MIN
    # Free space: inside the room, away from every surface, nearly every cell is seen free
    # and none is occupied.
    rows, cols = np.nonzero(np.ones(built.occupied.shape, dtype=bool))
    c = built.cell_centers(rows, cols)
    room = (c[:, 0] > 0.3) & (c[:, 0] < 5.95) & (c[:, 1] > 0.3) & (c[:, 1] < 3.95)
    clear = np.array([world.clearance(np.array([[x - 0.07, y - 0.07], [x + 0.07, y - 0.07],
                                               [x + 0.07, y + 0.07], [x - 0.07, y + 0.07]]))
                      > 0 for x, y in c[room]])
    free_cells = (rows[room][clear], cols[room][clear])
    assert built.occupied[free_cells].sum() == 0
    assert built.free[free_cells].mean() > 0.95


def test_no_returns_clear_to_range_max_and_mark_nothing():
    # One scanner in open space: every beam a no-return clears out to range_max (REP 117).
    n = 181
    s = LaserScan(angle_min=-math.pi / 2, angle_max=math.pi / 2, angle_increment=math.pi / 180,
                  range_min=0.05, range_max=2.0, ranges=np.full(n, np.inf), pose=(0, 0, 0))
    # A return far away fixes the map's extent beyond range_max.
    far = LaserScan(angle_min=0.0, angle_max=0.0, angle_increment=1.0, range_min=0.05,
                    range_max=10.0, ranges=np.array([5.0]), pose=(0, 0, 0))
    m = build_map([s, far], MapParams(resolution=RES, margin=2.5))
    g = m.grid()
    assert g.occupied.sum() == 1 and m.hits.sum() == 1  # only the far return
    only_far = build_map([far], MapParams(resolution=RES, margin=2.5))
    assert only_far.passes.shape == m.passes.shape  # same extent: no-returns add none
    centres = g.cell_centers(*np.nonzero(m.passes - only_far.passes))
    d = np.hypot(centres[:, 0], centres[:, 1])
    behind = centres[:, 0] < -RES  # the scanner faces +x: nothing behind it is cleared
    assert d.max() <= 2.0 + RES and d.max() > 2.0 - 2 * RES and not behind.any()
    # NaN and -inf are skipped: they neither clear nor mark.
    bad = LaserScan(angle_min=-1, angle_max=1, angle_increment=1.0, range_min=0.05,
                    range_max=2.0, ranges=np.array([np.nan, -np.inf, np.nan]), pose=(0, 0, 0))
    m2 = build_map([bad, far], MapParams(resolution=RES, margin=0.0))
    assert m2.passes.sum() == build_map([far], MapParams(resolution=RES, margin=0.0)).passes.sum()


def test_log_odds_do_not_depend_on_the_order_of_the_scans():
    _, scans, _ = recording(n=20)
    a = build_map(scans, MapParams(resolution=RES), batch=3)
    b = build_map(scans[::-1], MapParams(resolution=RES), batch=7)
    np.testing.assert_array_equal(a.hits, b.hits)
    np.testing.assert_array_equal(a.passes, b.passes)


@pytest.mark.parametrize("version", [1, 2])
def test_map_command_writes_what_load_map_reads_back_exactly(tmp_path, capsys, version):
    world, scans, poses = recording()
    bag = tmp_path / ("room.bag" if version == 1 else "room")
    write_bag(bag, scans, poses, version=version, mount=(0.2, 0.0, 0.0))
    out = tmp_path / "room.yaml"
    assert main(["map", str(bag), "--out", str(out), "--resolution", str(RES)]) == 0
    assert "room.yaml" in capsys.readouterr().out
    loaded = load_map(out)
    direct = build_map(read_recording(bag).scans, MapParams(resolution=RES)).grid()
    np.testing.assert_array_equal(loaded.pixels, direct.pixels)
    assert loaded.resolution == direct.resolution and loaded.origin == direct.origin
    np.testing.assert_array_equal(loaded.occupied, direct.occupied)
    assert iou(loaded, world) > IOU_MIN


@pytest.mark.parametrize("argv,match", [
    (["--resolution", "0"], "--resolution: must be in [0.001, 100]"),
    (["--resolution", "nan"], "--resolution: must be in [0.001, 100]"),
    (["--resolution", "1e-5"], "--resolution: must be in [0.001, 100]"),
    (["--resolution", "0.001"], "a map has at most"),  # the grid the map's readers refuse
])
def test_map_command_bad_arguments(tmp_path, capsys, argv, match):
    _, scans, poses = recording(n=5)
    bag = tmp_path / "r.bag"
    write_bag(bag, scans, poses)
    assert main(["map", str(bag), "--out", str(tmp_path / "m.yaml"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and match in err and err.count("\n") == 1
    assert not (tmp_path / "m.yaml").exists() and not (tmp_path / "m.pgm").exists()


@pytest.mark.parametrize("make,match", [
    (lambda p: p.write_bytes(b"FLASER 181 1 2 3 0 0 0 0 0 0 1 h 1\n"), "declares 181 ranges"),
    (lambda p: p.write_bytes(b"#ROSBAG V2.0\n" + b"\x00" * 50), "bag"),
    (lambda p: p.write_bytes(b"\x1f\x8b\x08\x00garbage"), "gzip"),
])
def test_map_command_bad_recordings_are_one_error_line(tmp_path, capsys, make, match):
    rec = tmp_path / "bad.log"
    make(rec)
    assert main(["map", str(rec), "--out", str(tmp_path / "m.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {rec}: ") and match in err and err.count("\n") == 1
