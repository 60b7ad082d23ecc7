"""The heading-aware search of :mod:`.footprint_path`: a configuration space per heading
(the occupancy dilated by OpenCV with the rotated footprint, and with its sweep to the next
heading) and A* over (heading, cell), numba-compiled (no maintained Python lattice planner
takes an arbitrary footprint)."""

import heapq
import math

import cv2
import numba
import numpy as np

from npfield_ros1.maps import GridMap
from npfield_ros1.potential import FootprintChecker

# (d_row, d_col) of the forward move along each heading: the 16-cell neighbourhood, by angle.
MOVES = np.array([(0, 1), (1, 2), (1, 1), (2, 1), (1, 0), (2, -1), (1, -1), (1, -2),
                  (0, -1), (-1, -2), (-1, -1), (-2, -1), (-1, 0), (-2, 1), (-1, 1), (-1, 2)], np.int64)
HEADINGS = np.arctan2(MOVES[:, 0], MOVES[:, 1]).astype(np.float64)  # rad, map frame (row = y)
TURNS = np.abs(np.remainder(np.roll(HEADINGS, -1) - HEADINGS + np.pi, 2 * np.pi) - np.pi)  # rad from heading k to k + 1


def cspace_kernels(checker: FootprintChecker, res: float, angle_sets, margin: float):
    """One (2k+1, 2k+1) uint8 kernel per set of angles: the offsets (d_row, d_col) + k of
    the cell squares the footprint, centred on a cell centre at any of the set's angles,
    comes within ``margin`` of. One vectorised check of every (angle, offset) pose
    against a single occupied cell."""
    k = int(math.ceil((checker.radius + margin) / res + 0.5)) + 1
    n = 4 * k + 3  # big enough that the outside of this little map is never reached
    data = np.zeros((n, n), np.int8)
    mid = n // 2
    data[mid, mid] = 100
    off = np.arange(-k, k + 1)
    dr, dc = [a.ravel() for a in np.meshgrid(off, off, indexing="ij")]
    angles = np.concatenate([np.asarray(a, float) for a in angle_sets])
    owner = np.repeat(np.arange(len(angle_sets)), [len(a) for a in angle_sets])
    poses = np.column_stack([np.tile((mid + dc + 0.5) * res, len(angles)), np.tile((mid + dr + 0.5) * res, len(angles)),
                             np.repeat(angles, len(dr))])
    hit = ~checker.clear(GridMap(data, res), poses, margin)
    out = np.zeros((len(angle_sets), 2 * k + 1, 2 * k + 1), np.uint8)
    i = np.nonzero(hit)[0]
    j = i % len(dr)
    # The pose at offset (dr, dc) from the occupied square touches it: the square lies at
    # (-dr, -dc) from the pose.
    out[np.repeat(owner, len(dr))[i], k - dr[j], k - dc[j]] = 1
    return list(out)


def dilate(occ: np.ndarray, ker: np.ndarray) -> np.ndarray:
    k = ker.shape[0] // 2
    padded = cv2.copyMakeBorder(occ.astype(np.uint8), k, k, k, k, cv2.BORDER_CONSTANT, value=1)  # outside: occupied
    return cv2.dilate(padded, ker, anchor=(k, k))[k:-k, k:-k]


@numba.njit(cache=True)
def lattice(blocked, sweep, cost, moves, dturn, turn_cost, starts, sk, gr, gc, max_exp):
    """A* over (heading, row, col). blocked[k]: the footprint at heading k touches; sweep[k]:
    turning between headings k and k+1 (dturn[k] rad apart) touches. starts (S, 2): the
    robot's cell, then the other cells whose centres are next to it; sk < 0: any start heading. Returns the
    states (M, 3) (k, r, c) from start to goal (empty: none) and the expansions."""
    nk, h, w = blocked.shape
    n = nk * h * w
    g = np.full(n, np.inf)
    parent = np.full(n, -1, np.int64)
    closed = np.zeros(n, np.bool_)
    heap = [(0.0, 0)]
    heap.pop()
    for i in range(starts.shape[0]):
        sr, sc = starts[i, 0], starts[i, 1]
        for k in range(nk):
            # The robot's own cell (the first) is free; the others where the body fits.
            if (sk < 0 or k == sk) and (i == 0 or not blocked[k, sr, sc]):
                s = (k * h + sr) * w + sc
                g[s] = 0.0
                parent[s] = s
                heapq.heappush(heap, (math.hypot(gr - sr, gc - sc), s))
    expansions = 0
    goal = -1
    while len(heap) > 0 and expansions < max_exp:
        _, s = heapq.heappop(heap)
        if closed[s]:
            continue
        closed[s] = True
        expansions += 1
        k = s // (h * w)
        r = (s // w) % h
        c = s % w
        if r == gr and c == gc:
            goal = s
            break
        # Forward along the heading: the destination and, for a knight's move, the two
        # cells it passes between, free at this heading.
        dr, dc = moves[k, 0], moves[k, 1]
        nr, nc = r + dr, c + dc
        if 0 <= nr < h and 0 <= nc < w and not blocked[k, nr, nc]:
            ok = True
            if abs(dr) + abs(dc) == 3:
                hr, hc = r + dr // 2 if abs(dr) == 2 else r, c + dc // 2 if abs(dc) == 2 else c
                ok = not blocked[k, hr, hc] and not blocked[k, hr + (dr if abs(dr) == 1 else 0), hc + (dc if abs(dc) == 1 else 0)]
            if ok:
                t = (k * h + nr) * w + nc
                cand = g[s] + math.hypot(dr, dc) * (1.0 + 0.5 * (cost[r, c] + cost[nr, nc]))
                if cand < g[t] and not closed[t]:
                    g[t] = cand
                    parent[t] = s
                    heapq.heappush(heap, (cand + math.hypot(gr - nr, gc - nc), t))
        # Turn in place to the neighbouring headings, where the sweep is free.
        for step in (-1, 1):
            k2 = (k + step) % nk
            sw = k if step == 1 else k2
            if sweep[sw, r, c] or blocked[k2, r, c]:
                continue
            t = (k2 * h + r) * w + c
            cand = g[s] + turn_cost * dturn[sw] * (1.0 + cost[r, c])
            if cand < g[t] and not closed[t]:
                g[t] = cand
                parent[t] = s
                heapq.heappush(heap, (cand + math.hypot(gr - r, gc - c), t))
    if goal < 0:
        return np.zeros((0, 3), np.int64), expansions
    states = []
    s = goal
    while parent[s] != s:
        states.append(s)
        s = parent[s]
    states.append(s)
    out = np.empty((len(states), 3), np.int64)
    for i in range(len(states)):
        s = states[len(states) - 1 - i]
        out[i, 0] = s // (h * w)
        out[i, 1] = (s // w) % h
        out[i, 2] = s % w
    return out, expansions
