"""OctoMap 3-D maps (``.bt`` binary, ``.ot`` full) and their projection to a 2-D grid per
footprint height band.

The files are read by Debian's OctoMap library (``liboctomap``) through the package's
small pybind11 module :mod:`npfield_ros1._octomap` (``src/native/octomap_binding.cpp``,
built by catkin into the devel / install space), so every file octomap_server and RTAB-Map
write is read exactly as the library reads it; the module says why a binding.

Projection: the leaves whose vertical extent overlaps the band (z_min, z_max) are laid
onto a grid over the map's whole x-y extent (so every band of a map gives the same
geometry): a cell is occupied (100) where an occupied leaf in the band covers part of it,
else free (0) where a free one does, else unknown (-1), as octomap_server's projected map.
"""

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Optional, Tuple, Union

import numpy as np

from npfield_ros1.config import load_yaml
from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.gridmap import MAX_CELLS, GridMap

# The most octree nodes a file may hold: 3e7 nodes are about 1.5 GB as the library keeps
# them (a 100 x 100 x 5 m building at 5 cm is a few million), so a corrupt header or a
# wrong file is an error, not the machine's memory.
MAX_NODES = 30_000_000
SUFFIXES = (".bt", ".ot")
BUILD_HINT = ("the OctoMap module npfield_ros1._octomap is not built: run `make ws` (catkin_make builds "
              "src/native/octomap_binding.cpp against liboctomap-dev and pybind11-dev) and source "
              ".ws/devel/setup.bash")


# Where `make ws` puts the module in this checkout's workspace: found there too when the devel
# space is not sourced (the venv's `npfield` in a plain shell).
DEVEL_DIR = Path(__file__).resolve().parents[3] / ".ws" / "devel" / "lib" / "python3" / "dist-packages" / "npfield_ros1"


def _binding():
    try:
        from npfield_ros1 import _octomap
        return _octomap
    except ImportError as exc:
        error = exc
    import importlib.machinery
    import importlib.util
    import sys

    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = DEVEL_DIR / ("_octomap" + suffix)
        if path.is_file():
            spec = importlib.util.spec_from_file_location("npfield_ros1._octomap", path)
            mod = importlib.util.module_from_spec(spec)
            try:
                spec.loader.exec_module(mod)
            except ImportError as exc:
                error = exc
                break
            sys.modules["npfield_ros1._octomap"] = mod
            return mod
    raise MapError("%s (%s)" % (BUILD_HINT, error))


def binding_available() -> bool:
    try:
        _binding()
    except MapError:
        return False
    return True


@dataclass(frozen=True)
class HeightBand:
    """The heights [m, map frame] a footprint occupies: voxels overlapping it are obstacles."""

    z_min: float
    z_max: float

    def __post_init__(self):
        if not (math.isfinite(self.z_min) and math.isfinite(self.z_max) and self.z_min < self.z_max):
            raise MapError("height band: need finite z_min < z_max, got [%r, %r]" % (self.z_min, self.z_max))

    @classmethod
    def parse(cls, value, where: str) -> "HeightBand":
        """From a ``[z_min, z_max]`` list (a YAML field named ``where``)."""
        try:
            lo, hi = (float(v) for v in value)
        except (TypeError, ValueError):
            raise MapError("%s: a height band is [z_min, z_max] in metres, got %r" % (where, value)) from None
        try:
            return cls(lo, hi)
        except MapError as exc:
            raise MapError("%s: %s" % (where, exc)) from None


def footprint_bands(path: Union[str, Path]) -> Dict[str, HeightBand]:
    """The ``height_bands`` of a footprints YAML (``config/footprints.yaml``): name -> band."""
    path = Path(path)
    data = load_yaml(path, MapError, "footprint file")
    bands = data.get("height_bands") if isinstance(data, dict) else None
    if not isinstance(bands, dict) or not bands:
        raise MapError("%s: missing field 'height_bands' (a mapping of footprint name -> [z_min, z_max])" % path)
    return {str(n): HeightBand.parse(v, "%s: height_bands.%s" % (path, n)) for n, v in bands.items()}


def footprint_band(name: str, path: Union[str, Path]) -> HeightBand:
    """The height band of footprint ``name`` in the footprints YAML ``path``."""
    bands = footprint_bands(path)
    if name not in bands:
        raise MapError("footprint %r: not in %s (height bands: %s)" % (name, path, ", ".join(bands)))
    return bands[name]


class OctoMap:
    """An OctoMap held by the library; build one with :func:`load_octomap` (or, for tests,
    :meth:`from_points`)."""

    def __init__(self, tree, source: str = ""):
        self._tree = tree
        self.source = source

    @classmethod
    def from_points(cls, resolution: float, occupied, free=(), color: bool = False) -> "OctoMap":
        """An OcTree (``color``: a ColorOcTree) in which each point is one observation of its
        voxel (occupied or free)."""
        occ = np.ascontiguousarray(np.asarray(occupied, dtype=np.float64).reshape(-1, 3))
        fr = np.ascontiguousarray(np.asarray(free, dtype=np.float64).reshape(-1, 3))
        try:
            return cls(_binding().Tree.from_points(float(resolution), occ, fr, bool(color)), "points")
        except ValueError as exc:
            raise MapError("OctoMap from points: %s" % exc) from None

    @property
    def resolution(self) -> float:
        return float(self._tree.resolution)

    @property
    def tree_type(self) -> str:
        return self._tree.type

    @property
    def num_nodes(self) -> int:
        return int(self._tree.num_nodes)

    @property
    def bounds(self) -> Tuple[np.ndarray, np.ndarray]:
        """(min, max) corners [m] of the leaves' boxes; zeros for an empty map."""
        lo, hi = self._tree.bounds()
        return np.array(lo), np.array(hi)

    def leaves(self, z_min: float = -math.inf, z_max: float = math.inf, occupied_only: bool = True):
        """Leaf voxels overlapping the band: centres (N, 3) [m] and edge lengths (N,) [m];
        with ``occupied_only=False`` also (N,) bool occupied."""
        c, s, o = self._tree.leaves(float(z_min), float(z_max))
        centres = np.frombuffer(c, np.float64).reshape(-1, 3)
        sizes = np.frombuffer(s, np.float64)
        occ = np.frombuffer(o, np.uint8).astype(bool)
        if occupied_only:
            return centres[occ], sizes[occ]
        return centres, sizes, occ

    def write(self, path: Union[str, Path]) -> Path:
        """``.bt`` (maximum likelihood, pruned: what octomap_server saves; converts this tree) or
        ``.ot`` (full probabilities), through a temporary file."""
        path = Path(path)
        if path.suffix not in SUFFIXES:
            raise MapError("%s: an OctoMap file ends in .bt or .ot" % path)
        if not path.parent.is_dir():
            raise MapError("%s: directory %s does not exist" % (path, path.parent))
        tmp = path.parent / (".%s.partial-%d%s" % (path.stem, os.getpid(), path.suffix))
        try:
            self._tree.write(str(tmp), path.suffix == ".bt")
            os.replace(tmp, path)
        except (ValueError, OSError) as exc:
            raise MapError("%s: cannot write the OctoMap (%s)" % (path, exc)) from None
        finally:
            if tmp.exists():
                tmp.unlink()
        return path

    def project(self, band: HeightBand, resolution: float, name: str = "map") -> GridMap:
        """The band's voxels on a grid at ``resolution`` over the map's x-y extent (origin
        snapped to multiples of ``resolution``, so cells line up with the voxels when the
        resolutions divide)."""
        if not (math.isfinite(resolution) and resolution > 0):
            raise MapError("%s: projection resolution must be positive, got %r" % (self.source, resolution))
        if self.num_nodes == 0:
            raise MapError("%s: the OctoMap holds no voxels" % self.source)
        lo, hi = self.bounds
        eps = 1e-6  # cells: bounds on cell edges up to rounding stay there
        c0, r0 = (math.floor(v / resolution + eps) for v in lo[:2])
        c1, r1 = (math.ceil(v / resolution - eps) for v in hi[:2])
        rows, cols = max(1, r1 - r0), max(1, c1 - c0)
        if rows * cols > MAX_CELLS:
            raise MapError("%s: projecting %.1f x %.1f m at %g m gives %d x %d cells, over the limit of %d "
                           "(use a coarser --resolution)" % (self.source, hi[0] - lo[0], hi[1] - lo[1], resolution,
                                                             cols, rows, MAX_CELLS))
        data = np.empty((rows, cols), np.int8)
        x0, y0 = c0 * resolution, r0 * resolution
        self._tree.project(band.z_min, band.z_max, x0, y0, float(resolution), data)
        return GridMap(data, float(resolution), (x0, y0), name,
                       {"source": self.source, "format": "octomap", "band": [band.z_min, band.z_max],
                        "octomap_resolution": self.resolution})


def load_octomap(path: Union[str, Path], max_nodes: int = MAX_NODES) -> OctoMap:
    """Read a ``.bt`` or ``.ot`` file (OcTree; ``.ot`` also ColorOcTree). A missing,
    truncated or corrupt file is a :class:`MapError` naming it."""
    path = Path(path)
    if path.suffix not in SUFFIXES:
        raise MapError("%s: not an OctoMap file name (.bt binary or .ot full)" % path)
    if not path.is_file():
        raise MapError("%s: file not found" % path)
    mod = _binding()
    try:
        tree = mod.Tree.read(str(path), int(max_nodes))
    except ValueError as exc:
        raise MapError(str(exc)) from None
    return OctoMap(tree, str(path))


def project_octomap(path: Union[str, Path], band: HeightBand, resolution: float,
                    name: Optional[str] = None) -> GridMap:
    """:func:`load_octomap` then :meth:`OctoMap.project` (the grid named after the file)."""
    return load_octomap(path).project(band, resolution, Path(path).stem if name is None else name)
