"""Writing a :class:`GridMap` as a ROS ``map_server`` map (YAML + PGM), as map_saver does.

The PGM is map_saver's trinary picture (occupied 0, free 254, unknown 205; image row 0 is
the top, the grid's last row), the YAML its fields (``negate: 0``, ``occupied_thresh:
0.65``, ``free_thresh: 0.196``, ``origin: [x, y, 0]``), so map_server and
:func:`npfield_ros1.maps.load_map_server` read the same cells back.
"""

import os
from pathlib import Path
from typing import Tuple, Union

import cv2
import numpy as np
import yaml

from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.gridmap import GridMap

OCCUPIED_PX, FREE_PX, UNKNOWN_PX = 0, 254, 205  # map_saver's values


def save_map_server(gmap: GridMap, yaml_path: Union[str, Path]) -> Tuple[Path, Path]:
    """Write ``yaml_path`` and the PGM beside it (same stem); returns both paths. Each file
    goes through a temporary and is renamed into place, the PGM first, so a YAML never
    names a missing or partial image; a failure leaves neither temporary behind."""
    yaml_path = Path(yaml_path)
    if yaml_path.suffix not in (".yaml", ".yml"):
        raise MapError("%s: a map_server map is written as NAME.yaml (with NAME.pgm)" % yaml_path)
    if not yaml_path.parent.is_dir():
        raise MapError("%s: directory %s does not exist" % (yaml_path, yaml_path.parent))
    pgm_path = yaml_path.with_suffix(".pgm")
    img = np.full(gmap.shape, UNKNOWN_PX, np.uint8)
    img[(gmap.data >= 0) & (gmap.data < 50)] = FREE_PX
    img[gmap.data >= 50] = OCCUPIED_PX
    ok, pgm = cv2.imencode(".pgm", img[::-1])
    if not ok:
        raise MapError("%s: OpenCV could not encode the PGM" % pgm_path)
    meta = {"image": pgm_path.name, "resolution": float(gmap.resolution),
            "origin": [float(gmap.origin[0]), float(gmap.origin[1]), 0.0],
            "negate": 0, "occupied_thresh": 0.65, "free_thresh": 0.196}
    tmps = []
    try:
        for path, payload in ((pgm_path, pgm.tobytes()), (yaml_path, yaml.safe_dump(meta, sort_keys=False).encode())):
            tmp = path.parent / (".%s.partial-%d%s" % (path.stem, os.getpid(), path.suffix))
            tmps.append(tmp)
            tmp.write_bytes(payload)
        for tmp, path in zip(tmps, (pgm_path, yaml_path)):
            os.replace(tmp, path)
    except OSError as exc:
        raise MapError("%s: cannot write the map (%s)" % (yaml_path, exc)) from None
    finally:
        for tmp in tmps:
            if tmp.exists():
                tmp.unlink()
    return yaml_path, pgm_path
