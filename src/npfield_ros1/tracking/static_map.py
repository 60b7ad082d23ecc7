"""The tracker's static map from an OctoMap file (``.bt`` / ``.ot``) instead of a map topic:
one footprint's height band of it projected once, through :mod:`npfield_ros1.maps.octomap`
(the costmaps' static layer reads the same files the same way, so the tracker's walls are
the costmaps' walls)."""

from pathlib import Path
from typing import Union

from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS
from npfield_ros1.maps import GridMap, MapError
from npfield_ros1.maps.octomap import footprint_band, load_octomap
from npfield_ros1.tracking.errors import TrackingError


def octomap_static_map(path: Union[str, Path], footprint: str, resolution: float, frame: str,
                       footprints: Union[str, Path] = DEFAULT_FOOTPRINTS) -> GridMap:
    """The band of ``footprint`` (``height_bands`` of the ``footprints`` YAML) of the OctoMap
    ``path`` at ``resolution`` [m], named ``frame`` (the OctoMap is in the tracker's map
    frame). Any fault is one :class:`TrackingError` naming the file."""
    try:
        band = footprint_band(footprint, footprints)
        return load_octomap(path).project(band, resolution, frame)
    except MapError as exc:
        msg = str(exc)
        raise TrackingError("octomap_file: %s" % msg if str(path) in msg else
                            "octomap_file %s: %s" % (path, msg)) from None
