"""Occupancy grids in the ROS ``map_server`` convention: a YAML file and an image (PGM).

The YAML file names the image and its meta-data::

    image: room.pgm            # relative to the YAML file's folder (or absolute)
    resolution: 0.05           # [m] per cell (pixel)
    origin: [-1.0, -2.0, 0.0]  # pose (x [m], y [m], yaw [rad]) of the lower-left pixel
    occupied_thresh: 0.65      # p > occupied_thresh: occupied
    free_thresh: 0.196         # p < free_thresh: free
    negate: 0                  # 0: black is occupied; 1: white is occupied
    mode: trinary              # optional: trinary (default), scale or raw

A pixel of value x in [0, 255] has occupancy probability ``p = (255 - x) / 255``
(``p = x / 255`` when ``negate`` is 1). In ``trinary`` and ``scale`` modes a cell is
occupied when ``p > occupied_thresh``, free when ``p < free_thresh`` and unknown otherwise
(``scale`` only changes the ROS message value of unknown cells, see
:attr:`OccupancyGrid.data`). In ``raw`` mode the pixel value is the ROS value itself: 0..100
is the occupancy in percent (occupied above ``100 * occupied_thresh``), above 100 unknown.

The image's first row is the top of the map: rows are flipped on load so that row 0 of
:attr:`OccupancyGrid.pixels` is the bottom row, the one whose first pixel sits at
``origin``. The yaw rotates the whole grid counter-clockwise about that corner.

Occupied cells are positive obstacles (for the laser and for collision); free and unknown
cells are not. Bad files raise :class:`~mpcshare.errors.InputError` naming the YAML file
and the key. Numbers are read as YAML 1.2 writes them, as ROS does (``5e-2`` is a float,
not the string PyYAML's YAML 1.1 makes of it). An image has at most
:data:`MAX_MAP_CELLS` pixels (checked from its header, before it is decoded), a cell is
:data:`MIN_RESOLUTION` to :data:`MAX_RESOLUTION` wide, and the whole grid lies within
:data:`~mpcshare.world.params.MAX_COORDINATE` of the world's origin.
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from mpcshare.atomic import atomic_write_bytes
from mpcshare.errors import InputError
from mpcshare.inputs import LIMITS, read_input
from mpcshare.world.params import MAX_COORDINATE

MapMode = Literal["trinary", "scale", "raw"]
_MODES = ("trinary", "scale", "raw")

#: Most pixels of a map image (4096 x 4096: 200 m square at 5 cm): a larger image (or a
#: decompression bomb: a small PNG of 14000 x 14000) is refused before it is decoded.
MAX_MAP_CELLS = 4096 * 4096
#: Largest map image and map YAML file in bytes.
MAX_IMAGE_BYTES = LIMITS["map-image"]
MAX_YAML_BYTES = LIMITS["map-yaml"]
#: Range of a map's resolution in [m] per cell.
MIN_RESOLUTION, MAX_RESOLUTION = 1e-3, 100.0


class _MapLoader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2 floats (``5e-2``, ``1E3``), as ROS reads them."""


_MapLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


@dataclass(frozen=True, eq=False)
class OccupancyGrid:
    """A 2-D occupancy grid (one map_server map).

    Attributes
    ----------
    pixels : numpy.ndarray
        (rows, cols) uint8 image values, row 0 at the bottom (the origin's row), i.e. the
        image flipped upside down; column 0 on the left.
    resolution : float
        Cell size in [m].
    origin : (float, float, float)
        Pose of the lower-left corner of cell (0, 0) in the world: x [m], y [m], yaw [rad].
    occupied_thresh, free_thresh : float
        Probability thresholds (see the module docstring), in [0, 1].
    negate : bool
        Whether white means occupied.
    mode : {"trinary", "scale", "raw"}
        How pixel values become the ROS message's values (see :attr:`data`).
    """

    pixels: np.ndarray
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    negate: bool = False
    mode: MapMode = "trinary"
    _occupied: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        px = np.asarray(self.pixels)
        if px.ndim != 2 or px.shape[0] < 1 or px.shape[1] < 1:
            raise ValueError(f"pixels: need a non-empty 2-D array, got shape {px.shape}")
        if px.dtype != np.uint8:
            if np.any((px < 0) | (px > 255)) or not np.all(np.equal(np.mod(px, 1), 0)):
                raise ValueError("pixels: values must be integers in [0, 255]")
            px = px.astype(np.uint8)
        px = np.ascontiguousarray(px)
        px.setflags(write=False)
        object.__setattr__(self, "pixels", px)
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution: must be > 0 [m], got {self.resolution}")
        ox, oy, oyaw = (float(v) for v in self.origin)
        object.__setattr__(self, "origin", (ox, oy, oyaw))
        if not (0.0 <= self.free_thresh <= self.occupied_thresh <= 1.0):
            raise ValueError("thresholds: need 0 <= free_thresh <= occupied_thresh <= 1")
        if self.mode not in _MODES:
            raise ValueError(f"mode: must be one of {_MODES}, got {self.mode!r}")
        occ = self._classify()[0]
        occ.setflags(write=False)
        object.__setattr__(self, "_occupied", occ)

    @classmethod
    def from_occupied(
        cls,
        occupied: np.ndarray,
        resolution: float,
        origin: tuple[float, float, float] = (0.0, 0.0, 0.0),
        unknown: np.ndarray | None = None,
    ) -> OccupancyGrid:
        """A grid from a boolean mask (row 0 at the bottom), written as map_saver does.

        Occupied cells get pixel 0, free cells 254 and unknown cells 205 (the values ROS's
        ``map_saver`` writes), with the default thresholds 0.65 / 0.196.
        """
        occ = np.asarray(occupied, dtype=bool)
        px = np.where(occ, 0, 254).astype(np.uint8)
        if unknown is not None:
            px[np.asarray(unknown, dtype=bool) & ~occ] = 205
        return cls(px, float(resolution), tuple(origin))  # type: ignore[arg-type]

    # -- shape -------------------------------------------------------------------------------
    @property
    def height(self) -> int:
        """Number of rows (cells along the grid's y axis)."""
        return int(self.pixels.shape[0])

    @property
    def width(self) -> int:
        """Number of columns (cells along the grid's x axis)."""
        return int(self.pixels.shape[1])

    # -- values ------------------------------------------------------------------------------
    @property
    def probability(self) -> np.ndarray:
        """(rows, cols) occupancy probability p in [0, 1] (NaN for unknown in raw mode)."""
        x = self.pixels.astype(float)
        if self.mode == "raw":
            return np.where(x <= 100.0, x / 100.0, np.nan)
        return x / 255.0 if self.negate else (255.0 - x) / 255.0

    def _classify(self) -> tuple[np.ndarray, np.ndarray]:
        p = self.probability
        with np.errstate(invalid="ignore"):
            occ = p > self.occupied_thresh
            free = p < self.free_thresh
        return occ, free

    @property
    def occupied(self) -> np.ndarray:
        """(rows, cols) mask of occupied cells (the positive obstacles)."""
        return self._occupied

    @property
    def free(self) -> np.ndarray:
        """(rows, cols) mask of free cells."""
        return self._classify()[1]

    @property
    def unknown(self) -> np.ndarray:
        """(rows, cols) mask of cells neither occupied nor free."""
        occ, free = self._classify()
        return ~occ & ~free

    @property
    def data(self) -> np.ndarray:
        """(rows, cols) int8 values of a ROS ``nav_msgs/OccupancyGrid`` (row 0 at the origin).

        trinary: 100 occupied, 0 free, -1 unknown; scale: unknown cells get
        ``99 (p - free_thresh) / (occupied_thresh - free_thresh)``; raw: the pixel value
        (values above 100 become -1).
        """
        if self.mode == "raw":
            x = self.pixels.astype(np.int16)
            return np.where(x <= 100, x, -1).astype(np.int8)
        occ, free = self._classify()
        out = np.full(self.pixels.shape, -1, dtype=np.int16)
        if self.mode == "scale":
            span = self.occupied_thresh - self.free_thresh
            p = self.probability
            scaled = np.floor(99.0 * (p - self.free_thresh) / span) if span > 0 else p * 0.0
            out = scaled.astype(np.int16)
        out[occ] = 100
        out[free] = 0
        return out.astype(np.int8)

    # -- geometry ----------------------------------------------------------------------------
    def _rot(self) -> tuple[float, float]:
        yaw = self.origin[2]
        return math.cos(yaw), math.sin(yaw)

    def world_to_cell(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row and column indices of the cells containing (n, 2) world points in [m].

        Returns
        -------
        rows, cols : numpy.ndarray
            (n,) int indices (meaningless where ``inside`` is False).
        inside : numpy.ndarray
            (n,) mask of points over the grid.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        c, s = self._rot()
        dx, dy = p[:, 0] - self.origin[0], p[:, 1] - self.origin[1]
        gx = (c * dx + s * dy) / self.resolution
        gy = (-s * dx + c * dy) / self.resolution
        cols = np.floor(gx).astype(np.intp)
        rows = np.floor(gy).astype(np.intp)
        inside = (rows >= 0) & (rows < self.height) & (cols >= 0) & (cols < self.width)
        return rows, cols, inside

    def occupied_at(self, points: np.ndarray) -> np.ndarray:
        """(n,) mask: the world points (n, 2) in [m] lie in occupied cells."""
        rows, cols, inside = self.world_to_cell(points)
        out = np.zeros(rows.shape, dtype=bool)
        out[inside] = self._occupied[rows[inside], cols[inside]]
        return out

    def cell_centers(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(n, 2) world coordinates in [m] of the centres of cells (rows, cols)."""
        return self._to_world(np.asarray(cols, float) + 0.5, np.asarray(rows, float) + 0.5)

    def _to_world(self, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
        """World points of grid coordinates (in cells, from the origin corner)."""
        c, s = self._rot()
        r = self.resolution
        return np.column_stack(
            (self.origin[0] + r * (c * gx - s * gy), self.origin[1] + r * (s * gx + c * gy))
        )

    def corners(self) -> np.ndarray:
        """(4, 2) world corners in [m] of the whole grid (counter-clockwise from the origin)."""
        gx = np.array([0.0, self.width, self.width, 0.0])
        gy = np.array([0.0, 0.0, self.height, self.height])
        return self._to_world(gx, gy)

    def boundary_segments(self) -> np.ndarray:
        """(m, 4) world segments ``(x0, y0, x1, y1)`` in [m] bounding the occupied cells.

        Every edge between an occupied and a non-occupied cell (or the grid's outside) is
        on exactly one segment; collinear neighbouring edges are merged into one segment, so
        a straight wall of cells gives two long segments, not one per cell.
        """
        occ = np.pad(self._occupied, 1)
        # Horizontal edges at grid y = i (i = 0..rows), cell columns j: (rows+1, cols).
        h = occ[:-1, 1:-1] != occ[1:, 1:-1]
        # Vertical edges at grid x = j (j = 0..cols), cell rows i: (cols+1, rows).
        v = (occ[1:-1, :-1] != occ[1:-1, 1:]).T
        out = []
        for mask, horizontal in ((h, True), (v, False)):
            if not mask.any():
                continue
            d = np.diff(np.pad(mask, ((0, 0), (1, 1))).astype(np.int8), axis=1)
            line, start = np.nonzero(d == 1)
            _, stop = np.nonzero(d == -1)
            a, b = start.astype(float), stop.astype(float)
            ln = line.astype(float)
            if horizontal:
                p0, p1 = self._to_world(a, ln), self._to_world(b, ln)
            else:
                p0, p1 = self._to_world(ln, a), self._to_world(ln, b)
            out.append(np.column_stack((p0, p1)))
        if not out:
            return np.zeros((0, 4))
        return np.vstack(out)


# -- reading -------------------------------------------------------------------------------


def _pgm_tokens(data: bytes, count: int, start: int) -> tuple[list[bytes], int]:
    """The first ``count`` header tokens from ``start`` (comments skipped) and the end."""
    toks: list[bytes] = []
    i, n = start, len(data)
    while len(toks) < count:
        while i < n and data[i : i + 1].isspace():
            i += 1
        if i < n and data[i : i + 1] == b"#":
            while i < n and data[i : i + 1] not in (b"\n", b"\r"):
                i += 1
            continue
        if i >= n:
            break
        j = i
        while j < n and not data[j : j + 1].isspace() and data[j : j + 1] != b"#":
            j += 1
        toks.append(data[i:j])
        i = j
    return toks, i


def _read_pgm(data: bytes, where: str) -> np.ndarray:
    """Decode a binary (P5) or ASCII (P2) PGM into (rows, cols) values scaled to 0..255."""
    magic = data[:2]
    toks, end = _pgm_tokens(data, 3, 2)
    if len(toks) < 3 or not all(t.isdigit() for t in toks):
        raise InputError(where, "image", "bad PGM header (need width, height and maxval)")
    w, h, maxval = (int(t) for t in toks)
    if w < 1 or h < 1:
        raise InputError(where, "image", f"PGM has no pixels ({w} x {h})")
    _check_cells(w, h, where)
    if not 0 < maxval < 65536:
        raise InputError(where, "image", f"PGM maxval {maxval} not in 1..65535")
    n = w * h
    if magic == b"P5":
        body = data[end + 1 :]  # exactly one whitespace byte after maxval
        size = 1 if maxval < 256 else 2
        if len(body) < n * size:
            raise InputError(
                where, "image", f"truncated PGM: {len(body)} of {n * size} pixel bytes"
            )
        vals = np.frombuffer(body, dtype=np.uint8 if size == 1 else ">u2", count=n)
    else:
        words = data[end:].split()
        if len(words) < n:
            raise InputError(where, "image", f"truncated PGM: {len(words)} of {n} pixel values")
        try:
            vals = np.array([int(t) for t in words[:n]], dtype=np.int64)
        except ValueError:
            raise InputError(where, "image", "PGM pixel values are not integers") from None
    if vals.max(initial=0) > maxval:
        raise InputError(where, "image", f"PGM pixel value above maxval {maxval}")
    vals = vals.astype(np.int64)
    if maxval != 255:
        vals = (vals * 255 + maxval // 2) // maxval
    return vals.reshape(h, w).astype(np.uint8)


# -- the limits of a map: one set, for the maps read here and those `mpcshare map` builds --

def resolution_problem(resolution: float) -> str | None:
    """Why a cell size [m] is refused (outside [MIN_RESOLUTION, MAX_RESOLUTION]), or None."""
    if math.isfinite(resolution) and MIN_RESOLUTION <= resolution <= MAX_RESOLUTION:
        return None
    return (f"must be in [{MIN_RESOLUTION:g}, {MAX_RESOLUTION:g}] m per cell, "
            f"got {resolution:g}")


def cells_problem(w: int, h: int) -> str | None:
    """Why a grid of w x h cells is refused (more than MAX_MAP_CELLS), or None."""
    if w * h <= MAX_MAP_CELLS:
        return None
    return (f"{w} x {h} pixels: a map has at most {MAX_MAP_CELLS} "
            f"({math.isqrt(MAX_MAP_CELLS)} squared)")


def extent_problem(resolution: float, w: int, h: int, origin: Sequence[float]) -> str | None:
    """Why a grid reaching beyond MAX_COORDINATE [m] of the world's origin is refused."""
    extent = resolution * max(w, h)
    if max(abs(origin[0]), abs(origin[1])) + math.sqrt(2) * extent <= MAX_COORDINATE:
        return None
    return (f"the map ({extent:g} m across from origin {list(origin[:2])}) reaches beyond "
            f"{MAX_COORDINATE:g} m")


def _check_cells(w: int, h: int, where: str) -> None:
    why = cells_problem(w, h)
    if why is not None:
        raise InputError(where, "image", why)


def _read_image(path: Path, where: str) -> np.ndarray:
    """(rows, cols) uint8 grey values of an image file, first row at the top."""
    try:
        data = read_input(path, "map-image")
    except InputError as e:  # the YAML file's key names it
        raise InputError(where, "image", f"{str(path)!r}: {e.message}") from None
    if data[:2] in (b"P5", b"P2"):
        return _read_pgm(data, where)
    # Any other format (PNG, BMP, ...): pillow; colours are averaged as map_server does.
    import io

    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():  # pillow warns from 89 M pixels: ours refuses them
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            im = Image.open(io.BytesIO(data))
        with im:
            _check_cells(*im.size, where)  # from the header: before decoding a bomb
            im.load()
            arr = np.asarray(im.convert("RGB") if im.mode not in ("L", "1") else im.convert("L"))
    except UnidentifiedImageError:
        raise InputError(where, "image", f"{str(path)!r} is not an image (PGM, PNG, ...)") from None
    except Image.DecompressionBombError:  # pillow's own check, at open: far above ours
        raise InputError(where, "image", f"{str(path)!r} has more than {MAX_MAP_CELLS} "
                         "pixels: a map has at most that many") from None
    except (OSError, ValueError) as e:
        raise InputError(where, "image", f"cannot decode {str(path)!r}: {e}") from None
    if arr.ndim == 3:
        arr = arr.astype(np.uint16).sum(axis=2) // 3
    return arr.astype(np.uint8)


def _number(doc: dict[str, Any], key: str, where: str) -> float:
    if key not in doc:
        raise InputError(where, key, "missing required key")
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise InputError(where, key, f"must be a number, got {v!r}")
    if not math.isfinite(v):
        raise InputError(where, key, f"must be finite, got {v!r}")
    return float(v)


def read_map_files(yaml_path: str | Path) -> tuple[str, str, bytes]:
    """A map's YAML text, its image's file name and the image's bytes.

    :func:`load_map` reads the files first, so they are known to be a good map.
    """
    load_map(yaml_path)
    path = Path(yaml_path)
    text = path.read_text(encoding="utf-8")
    image = str(yaml.load(text, Loader=_MapLoader)["image"])  # noqa: S506 (a SafeLoader)
    img_path = Path(image) if Path(image).is_absolute() else path.parent / image
    return text, Path(image).name, img_path.read_bytes()


def load_map(yaml_path: str | Path) -> OccupancyGrid:
    """Load a ROS map_server map (YAML + image).

    Parameters
    ----------
    yaml_path : str or Path
        The YAML file; its ``image`` is relative to the YAML file's folder (or absolute).

    Returns
    -------
    OccupancyGrid
        With the image rows flipped (row 0 at the origin).

    Raises
    ------
    InputError
        Naming the YAML file and the key: missing or unreadable file, not a mapping, a
        missing key, a wrong type, a non-positive resolution, thresholds outside [0, 1],
        an unknown mode, a missing, unreadable, truncated or undecodable image.
    """
    path = Path(yaml_path)
    where = str(yaml_path)
    f = _map_fields(_read_yaml(path, where), where)
    img_path = Path(f.image)
    if not img_path.is_absolute():
        img_path = path.parent / img_path
    pixels = _read_image(img_path, where)
    origin = f.origin
    why = extent_problem(f.resolution, pixels.shape[1], pixels.shape[0], origin)
    if why is not None:
        raise InputError(where, "resolution", why)
    return OccupancyGrid(
        pixels=np.flipud(pixels),
        resolution=f.resolution,
        origin=(float(origin[0]), float(origin[1]), float(origin[2])),
        occupied_thresh=f.occupied_thresh,
        free_thresh=f.free_thresh,
        negate=bool(f.negate),
        mode=f.mode,
    )


def _read_yaml(path: Path, where: str) -> dict[str, Any]:
    """The map YAML's mapping (at most ``MAX_YAML_BYTES``, UTF-8, YAML, a mapping)."""
    try:
        text = read_input(path, "map-yaml", where).decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(where, "(file)", "not UTF-8 text") from None
    try:
        doc = yaml.load(text, Loader=_MapLoader)  # noqa: S506 (a SafeLoader)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise InputError(where, "(yaml)", f"malformed YAML{at}") from None
    if not isinstance(doc, dict):
        raise InputError(where, "(top)", "a map YAML must be a mapping of keys to values")
    return doc


@dataclass(frozen=True)
class _MapFields:
    """A map YAML's keys, checked (see :func:`load_map`)."""

    image: str
    resolution: float
    origin: list[float]
    occupied_thresh: float
    free_thresh: float
    negate: int
    mode: str


def _map_fields(doc: dict[str, Any], where: str) -> _MapFields:
    """Check a map YAML's keys, in the order map_server documents them."""
    if "image" not in doc:
        raise InputError(where, "image", "missing required key")
    image = doc["image"]
    if not isinstance(image, str) or not image:
        raise InputError(where, "image", f"must be a file name, got {image!r}")
    resolution = _number(doc, "resolution", where)
    if resolution <= 0:
        raise InputError(where, "resolution", f"must be > 0 [m/cell], got {resolution}")
    why = resolution_problem(resolution)
    if why is not None:
        raise InputError(where, "resolution", why)
    if "origin" not in doc:
        raise InputError(where, "origin", "missing required key")
    origin = doc["origin"]
    if (
        not isinstance(origin, list)
        or len(origin) != 3
        or any(isinstance(v, bool) or not isinstance(v, int | float) for v in origin)
        or not all(math.isfinite(v) for v in origin)
    ):
        raise InputError(where, "origin", f"must be [x, y, yaw] (3 numbers), got {origin!r}")
    if max(abs(v) for v in origin) > MAX_COORDINATE:
        raise InputError(where, "origin", f"each of x, y, yaw at most {MAX_COORDINATE:g} in "
                         f"size, got {origin!r}")
    occ_t = _number(doc, "occupied_thresh", where)
    free_t = _number(doc, "free_thresh", where)
    for key, val in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not 0.0 <= val <= 1.0:
            raise InputError(where, key, f"must be in [0, 1], got {val}")
    if free_t > occ_t:
        raise InputError(where, "free_thresh", f"{free_t} is above occupied_thresh {occ_t}")
    if "negate" not in doc:
        raise InputError(where, "negate", "missing required key")
    negate = doc["negate"]
    if negate not in (0, 1) or not isinstance(negate, int):
        raise InputError(where, "negate", f"must be 0 or 1, got {negate!r}")
    mode = doc.get("mode", "trinary")
    if mode not in _MODES:
        raise InputError(where, "mode", f"must be one of {', '.join(_MODES)}, got {mode!r}")
    return _MapFields(image, resolution, origin, occ_t, free_t, negate, mode)


# -- writing -------------------------------------------------------------------------------


def save_map(grid: OccupancyGrid, yaml_path: str | Path) -> Path:
    """Write a grid as a map_server map: ``NAME.yaml`` and a binary PGM ``NAME.pgm`` beside it.

    Each file is written whole or not at all (a temporary file, then ``os.replace``); the
    image is written first, so the YAML never names a missing image. The pixels are written
    as they are (the image's top row is the grid's last row), so a load gives them back.

    Parameters
    ----------
    grid : OccupancyGrid
        The map.
    yaml_path : str or Path
        Where to write the YAML file; the PGM takes its name with the suffix ``.pgm``.

    Returns
    -------
    Path
        The image file written.

    Raises
    ------
    InputError
        If the folder does not exist or a file cannot be written.
    """
    ypath = Path(yaml_path)
    ipath = ypath.with_suffix(".pgm")
    if ipath == ypath:
        raise InputError(str(yaml_path), "(file)", "the YAML file cannot end in .pgm")
    img = np.flipud(grid.pixels)
    header = f"P5\n# mpcshare map\n{grid.width} {grid.height}\n255\n".encode("ascii")
    doc = {
        "image": ipath.name,
        "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin],
        "negate": int(grid.negate),
        "occupied_thresh": float(grid.occupied_thresh),
        "free_thresh": float(grid.free_thresh),
        "mode": grid.mode,
    }
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    try:
        atomic_write_bytes(ipath, header + np.ascontiguousarray(img).tobytes())
        atomic_write_bytes(ypath, text.encode("utf-8"))
    except FileNotFoundError:
        raise InputError(str(yaml_path), "(file)", "no such folder") from None
    except OSError as e:
        raise InputError(str(yaml_path), "(file)", f"cannot write: {e.strerror}") from None
    return ipath
