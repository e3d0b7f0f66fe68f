"""ROS map_server maps: YAML + PGM round trip, row flipping, thresholds, bad files named."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mpcshare.cli import main
from mpcshare.errors import InputError
from mpcshare.scenario import load_scenario
from mpcshare.world import Laser, OccupancyGrid, lms200, load_map, save_map

CM = 0.01
META = ("resolution: 0.05\norigin: [-1.0, 2.0, 0.0]\noccupied_thresh: 0.65\n"
        "free_thresh: 0.196\nnegate: 0\n")


def write_pgm_p5(path, img, maxval=255):
    h, w = img.shape
    data = img.astype(">u2" if maxval > 255 else np.uint8).tobytes()
    path.write_bytes(f"P5\n# made by the test\n{w} {h}\n{maxval}\n".encode() + data)


def write_pgm_p2(path, img):
    h, w = img.shape
    rows = "\n".join(" ".join(str(int(v)) for v in row) for row in img)
    path.write_text(f"P2\n# ascii\n{w} {h}\n255\n{rows}\n")


def write_map(tmp_path, img, meta=META, writer=write_pgm_p5, name="m"):
    writer(tmp_path / f"{name}.pgm", img)
    y = tmp_path / f"{name}.yaml"
    y.write_text(f"image: {name}.pgm\n{meta}")
    return y


@pytest.mark.parametrize("writer", [write_pgm_p5, write_pgm_p2])
def test_top_left_pixel_lands_in_the_top_left_world_cell(tmp_path, writer):
    img = np.full((4, 6), 254, np.uint8)  # 4 rows, 6 columns, all free
    img[0, 0] = 0  # black = occupied, the image's top-left pixel
    grid = load_map(write_map(tmp_path, img, writer=writer))
    assert (grid.height, grid.width) == (4, 6)
    assert grid.occupied.sum() == 1
    assert grid.occupied[3, 0]  # row 0 is the bottom: the top image row is row 3
    # World cell: x in [-1, -0.95], y in [2 + 3 * 0.05, 2 + 4 * 0.05].
    assert grid.occupied_at(np.array([[-0.975, 2.175]]))[0]
    assert not grid.occupied_at(np.array([[-0.975, 2.025]]))[0]  # the bottom-left cell
    assert not grid.occupied_at(np.array([[-1.001, 2.175]]))[0]  # off the map
    centre = grid.cell_centers(np.array([3]), np.array([0]))[0]
    assert centre == pytest.approx((-0.975, 2.175))


def test_yaw_rotates_the_grid_about_its_origin_corner(tmp_path):
    img = np.full((4, 6), 254, np.uint8)
    img[3, 5] = 0  # bottom-right pixel: grid cell (row 0, col 5)
    meta = META.replace("[-1.0, 2.0, 0.0]", f"[1.0, 1.0, {math.pi / 2}]")
    grid = load_map(write_map(tmp_path, img, meta))
    # Along the grid's x axis (world +y after a quarter turn) 5.5 cells, 0.5 cell across.
    c = grid.cell_centers(np.array([0]), np.array([5]))[0]
    assert c == pytest.approx((1.0 - 0.025, 1.0 + 5.5 * 0.05))
    assert grid.occupied_at(c[None])[0]


def test_occupancy_thresholds_and_negate(tmp_path):
    # p = (255 - x) / 255: x = 89 -> p = 0.651 (occupied); x = 90 -> p = 0.647 (unknown);
    # x = 206 -> p = 0.192 (free); x = 205 -> p = 0.196078 (unknown: not < 0.196).
    img = np.array([[89, 90, 206, 205]], np.uint8)
    g = load_map(write_map(tmp_path, img))
    assert g.occupied.tolist() == [[True, False, False, False]]
    assert g.free.tolist() == [[False, False, True, False]]
    assert g.data.tolist() == [[100, -1, 0, -1]]
    neg = load_map(write_map(tmp_path, img, META.replace("negate: 0", "negate: 1"), name="n"))
    # p = x / 255: 206 and 205 are occupied, 89 and 90 unknown (0.349, 0.353).
    assert neg.occupied.tolist() == [[False, False, True, True]]


def test_raw_and_scale_modes(tmp_path):
    img = np.array([[0, 50, 100, 101, 255]], np.uint8)
    raw = load_map(write_map(tmp_path, img, META + "mode: raw\n"))
    assert raw.data.tolist() == [[0, 50, 100, -1, -1]]
    assert raw.occupied.tolist() == [[False, False, True, False, False]]
    scale = load_map(write_map(tmp_path, np.array([[0, 128, 255]], np.uint8),
                               META + "mode: scale\n", name="s"))
    p = (255 - 128) / 255
    assert scale.data.tolist() == [[100, int(99 * (p - 0.196) / (0.65 - 0.196)), 0]]


def test_sixteen_bit_pgm_is_scaled_to_eight_bits(tmp_path):
    img = np.array([[0, 65535, 32768]], np.uint16)
    write_pgm_p5(tmp_path / "w.pgm", img, maxval=65535)
    (tmp_path / "w.yaml").write_text("image: w.pgm\n" + META)
    g = load_map(tmp_path / "w.yaml")
    assert g.pixels.tolist() == [[0, 255, 128]]


def test_png_images_load_through_pillow(tmp_path):
    from PIL import Image

    img = np.full((3, 5), 254, np.uint8)
    img[0, 4] = 0
    Image.fromarray(img).save(tmp_path / "p.png")
    (tmp_path / "p.yaml").write_text("image: p.png\n" + META)
    g = load_map(tmp_path / "p.yaml")
    assert g.occupied[2, 4] and g.occupied.sum() == 1


def test_save_then_load_round_trips_everything(tmp_path):
    rng = np.random.default_rng(1)
    px = rng.integers(0, 256, (17, 23)).astype(np.uint8)
    g = OccupancyGrid(px, 0.07, (-3.5, 1.25, 0.3), occupied_thresh=0.7, free_thresh=0.2,
                      negate=True, mode="scale")
    img = save_map(g, tmp_path / "sub.yaml")
    assert img == tmp_path / "sub.pgm"
    h = load_map(tmp_path / "sub.yaml")
    assert np.array_equal(h.pixels, g.pixels)
    assert (h.resolution, h.origin, h.occupied_thresh, h.free_thresh, h.negate, h.mode) == (
        0.07, (-3.5, 1.25, 0.3), 0.7, 0.2, True, "scale")
    assert np.array_equal(h.occupied, g.occupied)
    # Written whole: no temporary files are left behind.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sub.pgm", "sub.yaml"]
    # And the file is a P5 PGM whose first row is the grid's top row.
    data = (tmp_path / "sub.pgm").read_bytes()
    assert data.startswith(b"P5")
    assert data[-23:] == bytes(px[0])


def test_save_map_into_a_missing_folder_is_an_input_error(tmp_path):
    g = OccupancyGrid.from_occupied(np.eye(3, dtype=bool), 0.1)
    with pytest.raises(InputError) as e:
        save_map(g, tmp_path / "nope" / "m.yaml")
    assert e.value.key == "(file)"


def _bad(tmp_path, text, image=True):
    if image:
        write_pgm_p5(tmp_path / "m.pgm", np.zeros((2, 2), np.uint8))
    y = tmp_path / "bad.yaml"
    y.write_text(text)
    return y


GOOD = "image: m.pgm\n" + META


@pytest.mark.parametrize(
    ("text", "key"),
    [
        (GOOD.replace("image: m.pgm\n", ""), "image"),
        (GOOD.replace("resolution: 0.05\n", ""), "resolution"),
        (GOOD.replace("origin: [-1.0, 2.0, 0.0]\n", ""), "origin"),
        (GOOD.replace("occupied_thresh: 0.65\n", ""), "occupied_thresh"),
        (GOOD.replace("free_thresh: 0.196\n", ""), "free_thresh"),
        (GOOD.replace("negate: 0\n", ""), "negate"),
        (GOOD.replace("resolution: 0.05", "resolution: fine"), "resolution"),
        (GOOD.replace("resolution: 0.05", "resolution: -0.05"), "resolution"),
        (GOOD.replace("resolution: 0.05", "resolution: 0"), "resolution"),
        (GOOD.replace("[-1.0, 2.0, 0.0]", "[1.0, 2.0]"), "origin"),
        (GOOD.replace("[-1.0, 2.0, 0.0]", "[1.0, a, 0.0]"), "origin"),
        (GOOD.replace("occupied_thresh: 0.65", "occupied_thresh: 1.5"), "occupied_thresh"),
        (GOOD.replace("free_thresh: 0.196", "free_thresh: 0.9"), "free_thresh"),
        (GOOD.replace("negate: 0", "negate: 2"), "negate"),
        (GOOD + "mode: fancy\n", "mode"),
        (GOOD.replace("image: m.pgm", "image: missing.pgm"), "image"),
        (GOOD.replace("image: m.pgm", "image: 3"), "image"),
        ("- image: m.pgm\n- resolution: 0.05\n", "(top)"),
        ("just a string\n", "(top)"),
        ("image: [unclosed\n", "(yaml)"),
    ],
)
def test_bad_map_yaml_is_an_input_error_naming_the_key(tmp_path, text, key):
    y = _bad(tmp_path, text)
    with pytest.raises(InputError) as e:
        load_map(y)
    assert e.value.file == str(y)
    assert e.value.key == key


@pytest.mark.parametrize(
    "data",
    [
        b"P5\n4 4\n255\n" + bytes(10),  # truncated raster
        b"P2\n3 2\n255\n0 0 0 0\n",  # truncated ASCII
        b"P5\n4 4\n",  # header cut short
        b"P2\n2 1\n255\n0 300\n",  # value above maxval
        b"P5\n0 4\n255\n",  # no pixels
        b"not an image at all",
        b"",
    ],
)
def test_bad_images_are_an_input_error_on_the_image_key(tmp_path, data):
    (tmp_path / "m.pgm").write_bytes(data)
    y = _bad(tmp_path, GOOD, image=False)
    with pytest.raises(InputError) as e:
        load_map(y)
    assert (e.value.file, e.value.key) == (str(y), "image")


def test_missing_yaml_and_a_directory_are_input_errors(tmp_path):
    with pytest.raises(InputError) as e:
        load_map(tmp_path / "nope.yaml")
    assert e.value.key == "(file)" and "nope.yaml" in e.value.file
    with pytest.raises(InputError):
        load_map(tmp_path)


def _map_scenario(tmp_path, yaml_ref):
    toml = tmp_path / "room.toml"
    toml.write_text(
        'name = "room"\nstart = [0.0, 0.0, 0.0]\ngoal = [1.0, 0.0, 0.0]\n'
        f'[[obstacles]]\nid = "room"\ntype = "map"\nyaml = "{yaml_ref}"\nheight = 1.0\n'
    )
    return toml


def test_a_scenario_map_is_a_positive_obstacle_for_laser_and_collision(tmp_path):
    # A wall of occupied cells x in [2.0, 2.1], y in [-1, 1] (0.05 m cells, origin (-1, -2)).
    img = np.full((80, 80), 254, np.uint8)
    img[80 - 60 : 80 - 20, 60:62] = 0  # image rows from the top: grid rows 20..59
    (tmp_path / "maps").mkdir()
    write_map(tmp_path / "maps", img, META.replace("[-1.0, 2.0, 0.0]", "[-1.0, -2.0, 0.0]"))
    sc = load_scenario(_map_scenario(tmp_path, "maps/m.yaml"))
    world = sc.build_world()
    assert world.grids["room"].occupied.sum() == 80
    s = Laser(lms200(noise_std=0.0, mount_x=0.0), world).scan((0.0, 0.0, 0.0))
    assert s.ranges[180] == pytest.approx(2.0, abs=1e-9)
    sq = np.array([[1.5, -0.25], [2.0, -0.25], [2.0, 0.25], [1.5, 0.25]])
    assert world.collides(sq) == "room"
    assert world.collides(sq - [CM, 0]) is None
    assert world.clearance(sq - [CM, 0]) == pytest.approx(CM, abs=1e-9)



def test_a_bad_map_in_a_scenario_is_one_line_on_the_cli(tmp_path, capsys):
    (tmp_path / "m.yaml").write_text(GOOD.replace("resolution: 0.05", "resolution: -1"))
    toml = _map_scenario(tmp_path, "m.yaml")
    rc = main(["run", str(toml), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    assert "m.yaml: resolution:" in lines[0]
    assert not (tmp_path / "out" / "summary.json").exists()


def test_a_missing_map_in_a_scenario_names_the_file(tmp_path):
    sc = load_scenario(_map_scenario(tmp_path, "gone.yaml"))
    with pytest.raises(InputError) as e:
        sc.build_world()
    assert e.value.file == str(tmp_path / "gone.yaml") and e.value.key == "(file)"


def test_the_shipped_corridor_map_loads_by_name(tmp_path):
    sc = load_scenario(_map_scenario(tmp_path, "corridor"))
    world = sc.build_world()
    g = world.grids["room"]
    assert g.occupied.any() and g.free.any()
    s = Laser(lms200(noise_std=0.0), world).scan((1.0, 0.0, 0.0))
    assert np.isfinite(s.ranges).any()
