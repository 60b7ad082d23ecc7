"""Importers: MovingAI ``.map`` files, ROS ``map_server`` maps (YAML + PGM/PNG), bare images.

All flip image rows so that row 0 of ``GridMap.data`` is the bottom (map_server does the
same: image row 0 is the top of the picture, the grid's row 0 is at ``origin``).
"""

import math
from pathlib import Path
from typing import Optional

import cv2
import numpy as np

from npfield_ros1.config import load_yaml
from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.gridmap import FREE, OCCUPIED, UNKNOWN, GridMap, resample

MOVINGAI_PASSABLE = set(".G")
MOVINGAI_BLOCKED = set("@OTSW")  # out of bounds, trees, swamp, water: all impassable for a Husky


def load_movingai(path, cell_size: float = 0.1, resolution: Optional[float] = None) -> GridMap:
    """Read a MovingAI ``.map`` (``type``, ``height``, ``width``, ``map``, rows).

    ``cell_size``: metres per MovingAI cell (none is given by the format; 0.1 m by default).
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="ascii").splitlines()
    except FileNotFoundError:
        raise MapError("%s: file not found" % path) from None
    except UnicodeDecodeError:
        raise MapError("%s: not a MovingAI map (non-ASCII content)" % path) from None
    header = {}
    i = 0
    for key in ("type", "height", "width"):
        if i >= len(lines) or not lines[i].split() or lines[i].split()[0] != key or len(lines[i].split()) != 2:
            raise MapError("%s:%d: bad header, expected '%s <value>'" % (path, i + 1, key))
        header[key] = lines[i].split()[1]
        i += 1
    try:
        h, w = int(header["height"]), int(header["width"])
    except ValueError:
        raise MapError("%s:2-3: height and width must be integers" % path) from None
    if h <= 0 or w <= 0:
        raise MapError("%s:2-3: height and width must be positive" % path)
    if i >= len(lines) or lines[i].strip() != "map":
        raise MapError("%s:%d: bad header, expected 'map'" % (path, i + 1))
    rows = lines[i + 1:]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != h:
        raise MapError("%s: header says height %d but %d rows follow" % (path, h, len(rows)))
    data = np.empty((h, w), dtype=np.int8)
    for r, row in enumerate(rows):
        lineno = i + 2 + r
        if len(row) != w:
            raise MapError("%s:%d: ragged row of length %d, expected width %d" % (path, lineno, len(row), w))
        bad = set(row) - MOVINGAI_PASSABLE - MOVINGAI_BLOCKED
        if bad:
            raise MapError("%s:%d: unknown character(s) %s" % (path, lineno, "".join(sorted(bad))))
        arr = np.frombuffer(row.encode("ascii"), dtype=np.uint8)
        data[h - 1 - r] = np.where((arr == ord(".")) | (arr == ord("G")), FREE, OCCUPIED)
    gmap = GridMap(data, cell_size, (0.0, 0.0), path.stem, {"source": str(path), "format": "movingai"})
    if not gmap.has_free_space():
        raise MapError("%s: map has no free space" % path)
    return resample(gmap, resolution) if resolution else gmap


def _read_image(path: Path) -> np.ndarray:
    if not path.is_file():
        raise MapError("%s: image file not found" % path)
    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if img is None:
        raise MapError("%s: not a readable image (PGM, PNG, ...)" % path)
    if img.dtype != np.uint8:
        if img.dtype == np.uint16:
            img = (img // 257).astype(np.uint8)
        else:
            raise MapError("%s: unsupported image depth %s" % (path, img.dtype))
    if img.ndim == 3:
        if img.shape[2] == 4:
            img = img[:, :, :3]  # map_server ignores alpha in trinary mode
        img = img.mean(axis=2)  # map_server averages the colour channels
    if min(img.shape[:2]) < 2:
        raise MapError("%s: image is too small to be a map (%s)" % (path, img.shape))
    return np.asarray(img, dtype=np.float64)


def image_to_grid(img: np.ndarray, negate: bool, occupied_thresh: float, free_thresh: float) -> np.ndarray:
    """map_server's trinary mode: p = (255 - v)/255 (or v/255 if negate); occupied above
    ``occupied_thresh``, free below ``free_thresh``, unknown between. Rows flipped."""
    p = img / 255.0 if negate else (255.0 - img) / 255.0
    data = np.full(p.shape, UNKNOWN, dtype=np.int8)
    data[p > occupied_thresh] = OCCUPIED
    data[p < free_thresh] = FREE
    return data[::-1].copy()


def load_image_map(path, resolution: float, target_resolution: Optional[float] = None, negate: bool = False,
                   occupied_thresh: float = 0.65, free_thresh: float = 0.196, origin=(0.0, 0.0)) -> GridMap:
    """A bare occupancy image (dark = occupied, white = free, grey = unknown)."""
    path = Path(path)
    img = _read_image(path)
    if not 0 <= free_thresh < occupied_thresh <= 1:
        raise MapError("%s: need 0 <= free_thresh < occupied_thresh <= 1" % path)
    data = image_to_grid(img, negate, occupied_thresh, free_thresh)
    gmap = GridMap(data, float(resolution), (float(origin[0]), float(origin[1])), path.stem,
                   {"source": str(path), "format": "image"})
    if not gmap.has_free_space():
        raise MapError("%s: map has no free space" % path)
    return resample(gmap, target_resolution) if target_resolution else gmap


def load_map_server(yaml_path, target_resolution: Optional[float] = None) -> GridMap:
    """A ROS ``map_server`` map: YAML with image, resolution, origin, negate, occupied_thresh, free_thresh."""
    yaml_path = Path(yaml_path)
    meta = load_yaml(yaml_path, MapError, "file")
    if not isinstance(meta, dict):
        raise MapError("%s: expected a mapping of map_server fields" % yaml_path)
    for key in ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh"):
        if key not in meta:
            raise MapError("%s: missing field '%s'" % (yaml_path, key))
    try:
        res = float(meta["resolution"])
        origin = [float(v) for v in meta["origin"]]
        occ_t, free_t = float(meta["occupied_thresh"]), float(meta["free_thresh"])
        negate = bool(int(meta["negate"]))
    except (TypeError, ValueError) as exc:
        raise MapError("%s: malformed field value (%s)" % (yaml_path, exc)) from None
    if not (math.isfinite(res) and res > 0):
        raise MapError("%s: field 'resolution' must be positive" % yaml_path)
    if len(origin) != 3 or not all(math.isfinite(v) for v in origin):
        raise MapError("%s: field 'origin' must be [x, y, yaw]" % yaml_path)
    if abs(origin[2]) > 1e-9:
        raise MapError("%s: field 'origin' has a yaw; rotated maps are not supported" % yaml_path)
    image = Path(meta["image"])
    if not image.is_absolute():
        image = yaml_path.parent / image
    try:
        gmap = load_image_map(image, res, None, negate, occ_t, free_t, origin[:2])
    except MapError as exc:
        raise MapError("%s (from %s)" % (exc, yaml_path)) from None
    gmap.name = yaml_path.stem
    gmap.meta.update({"source": str(yaml_path), "format": "map_server"})
    return resample(gmap, target_resolution) if target_resolution else gmap


def load_map(path, resolution: float = 0.1, image_resolution: Optional[float] = None) -> GridMap:
    """Load by extension: ``.map`` MovingAI, ``.yaml`` map_server, images need ``image_resolution``."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext == ".map":
        return load_movingai(path, 0.1, resolution)
    if ext in (".yaml", ".yml"):
        return load_map_server(path, resolution)
    if image_resolution is None:
        raise MapError("%s: a bare image needs its resolution (e.g. 'resolution: 0.05' in the map entry)" % path)
    return load_image_map(path, image_resolution, resolution)
