"""Procedural map generators so the project needs nothing downloaded.

* :func:`city_map`: street blocks like the MovingAI street maps: blocks of buildings
  separated by streets of varied width, courtyards, and small street furniture.
* :func:`office_map`: office floors by recursive (BSP) splitting into rooms and
  corridors, thin walls, doorways, and furniture in rooms.
"""

import numpy as np

from npfield_ros1.maps.errors import MapError
from npfield_ros1.maps.gridmap import OCCUPIED, GridMap


def _cells(metres, resolution):
    return max(1, int(round(metres / resolution)))


def city_map(rng: np.random.Generator, size_m: float = 25.6, resolution: float = 0.1) -> GridMap:
    """A city quarter of ``size_m`` x ``size_m`` metres."""
    if size_m <= 0 or resolution <= 0:
        raise MapError("city_map: size_m and resolution must be positive")
    n = _cells(size_m, resolution)
    data = np.zeros((n, n), dtype=np.int8)
    y = int(rng.integers(0, _cells(3.0, resolution)))
    while y < n:
        bh = _cells(rng.uniform(4.0, 12.0), resolution)
        x = int(rng.integers(0, _cells(3.0, resolution)))
        while x < n:
            bw = _cells(rng.uniform(4.0, 12.0), resolution)
            _fill_block(rng, data, y, x, bh, bw, resolution)
            x += bw + _cells(rng.uniform(1.5, 4.0), resolution)  # street width
        y += bh + _cells(rng.uniform(1.5, 4.0), resolution)
    # Street furniture: posts, bins, parked cars.
    for _ in range(int(rng.integers(5, 25))):
        hh = _cells(rng.uniform(0.2, 1.8), resolution)
        ww = _cells(rng.uniform(0.2, 0.8), resolution)
        if rng.random() < 0.5:
            hh, ww = ww, hh
        r, c = int(rng.integers(0, n)), int(rng.integers(0, n))
        data[r:r + hh, c:c + ww] = OCCUPIED
    return GridMap(data, resolution, (0.0, 0.0), "city", {"generator": "city"})


def _fill_block(rng, data, y, x, bh, bw, res):
    """A block is one building, or several separated by alleys, with an optional courtyard."""
    if rng.random() < 0.15:
        return  # a square or a park
    parts = int(rng.integers(1, 4))
    edges = np.sort(rng.integers(0, bw, size=parts - 1)) if parts > 1 else np.array([], int)
    start = 0
    for e in list(edges) + [bw]:
        gap = _cells(rng.uniform(0.8, 1.5), res) if e != bw else 0
        data[y:y + bh, x + start:x + max(start + 1, e - gap)] = OCCUPIED
        start = e
    if rng.random() < 0.3 and bh > 40 and bw > 40:
        m = _cells(1.5, res)
        data[y + m:y + bh - m, x + m:x + bw - m] = 0


def office_map(rng: np.random.Generator, size_m: float = 25.6, resolution: float = 0.1) -> GridMap:
    """An office floor: rooms, corridors, doorways, 0.1-0.2 m walls, furniture."""
    if size_m <= 0 or resolution <= 0:
        raise MapError("office_map: size_m and resolution must be positive")
    n = _cells(size_m, resolution)
    data = np.zeros((n, n), dtype=np.int8)
    wall = lambda: _cells(rng.choice([0.1, 0.2]), resolution)  # noqa: E731
    data[:wall(), :] = OCCUPIED
    data[-wall():, :] = OCCUPIED
    data[:, :wall()] = OCCUPIED
    data[:, -wall():] = OCCUPIED
    rooms = []
    _split(rng, data, 0, 0, n, n, resolution, wall, rooms, depth=0)
    for (r0, c0, h, w) in rooms:
        for _ in range(int(rng.integers(0, 4))):  # desks, cabinets
            fh = _cells(rng.uniform(0.4, 1.6), resolution)
            fw = _cells(rng.uniform(0.4, 0.8), resolution)
            if rng.random() < 0.5:
                fh, fw = fw, fh
            if h > fh + 4 and w > fw + 4:
                r = r0 + 2 + int(rng.integers(0, h - fh - 3))
                c = c0 + 2 + int(rng.integers(0, w - fw - 3))
                data[r:r + fh, c:c + fw] = OCCUPIED
    return GridMap(data, resolution, (0.0, 0.0), "office", {"generator": "office"})


def _split(rng, data, r0, c0, h, w, res, wall, rooms, depth):
    min_room = _cells(3.0, res)
    if depth > 6 or (h < 2 * min_room and w < 2 * min_room) or (depth > 2 and rng.random() < 0.2):
        rooms.append((r0, c0, h, w))
        return
    horizontal = h > w if abs(h - w) > min_room else bool(rng.random() < 0.5)
    length = h if horizontal else w
    if length < 2 * min_room:
        rooms.append((r0, c0, h, w))
        return
    at = int(rng.integers(min_room, length - min_room + 1))
    corridor = depth < 2 and rng.random() < 0.6
    t = _cells(rng.uniform(1.5, 2.5), res) if corridor else wall()
    door = _cells(rng.uniform(0.9, 1.4), res)
    if horizontal:
        if corridor:  # a corridor strip bounded by two walls with doorways
            for rr in (r0 + at, r0 + at + t):
                _wall_with_doors(rng, data, rr, c0, w, True, wall(), door)
            _split(rng, data, r0, c0, at, w, res, wall, rooms, depth + 1)
            _split(rng, data, r0 + at + t, c0, h - at - t, w, res, wall, rooms, depth + 1)
        else:
            _wall_with_doors(rng, data, r0 + at, c0, w, True, t, door)
            _split(rng, data, r0, c0, at, w, res, wall, rooms, depth + 1)
            _split(rng, data, r0 + at + t, c0, h - at - t, w, res, wall, rooms, depth + 1)
    else:
        if corridor:
            for cc in (c0 + at, c0 + at + t):
                _wall_with_doors(rng, data, cc, r0, h, False, wall(), door)
            _split(rng, data, r0, c0, h, at, res, wall, rooms, depth + 1)
            _split(rng, data, r0, c0 + at + t, h, w - at - t, res, wall, rooms, depth + 1)
        else:
            _wall_with_doors(rng, data, c0 + at, r0, h, False, t, door)
            _split(rng, data, r0, c0, h, at, res, wall, rooms, depth + 1)
            _split(rng, data, r0, c0 + at + t, h, w - at - t, res, wall, rooms, depth + 1)


def _wall_with_doors(rng, data, pos, start, length, horizontal, thickness, door):
    if horizontal:
        data[pos:pos + thickness, start:start + length] = OCCUPIED
    else:
        data[start:start + length, pos:pos + thickness] = OCCUPIED
    for _ in range(int(rng.integers(1, 3))):
        if length <= door + 4:
            break
        d = start + 2 + int(rng.integers(0, length - door - 3))
        if horizontal:
            data[pos:pos + thickness, d:d + door] = 0
        else:
            data[d:d + door, pos:pos + thickness] = 0
