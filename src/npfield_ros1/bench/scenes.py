"""Seeded scenario sets for the closed-loop benchmark, written to and read from JSON.

A scene is a map (a generator and its seed, or a crop of a map file), a start and goal
pose 6-15 m apart, and walkers that cross the robot's route where the robot will be.
Sets:

* ``single``: one walker at 0.3 m/s (the paper's speed); a third of the scenes have a free
  gap under 1.5 m on the route (twice the route's smallest clearance, its first and last
  metre excluded).
* ``multi``: the same kind of scene with 2 to 5 walkers.
* ``human``: the ``single`` scenes (same maps and routes; walkers drawn from the same
  random stream, so mostly the same paths) with the walkers at 0.8-1.4 m/s, the speed
  people walk, re-timed to cross where the robot will be.
* ``turning``: the ``single`` maps and routes; each walker changes its motion at the
  robot's route: it stops there for 2-5 s, or turns and walks 1.5-3 m along the route
  (towards the robot or away from it) before turning again and leaving.

Walkers walk in free space: each leg is planned by Theta* with the walker's circumscribed
circle (plus half a cell) and checked exactly, the rectangle at every 5 cm of its legs
against the occupied cells' squares. Maps are never dataset sub-maps: generated maps come
from the benchmark's own seeds (the dataset draws its generator maps from its own random
stream), and a file map is cropped to a 20 m window.
"""

import dataclasses
import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import List, Optional, Sequence, Tuple

import numpy as np

from npfield_ros1.bench.errors import BenchError
from npfield_ros1.config import ConfigError, from_dict
from npfield_ros1.geometry import point_at, project, rectangle_polygon, transform_points
from npfield_ros1.geometry.path import path_length
from npfield_ros1.maps import GridMap, MapError, city_map, crop_cells, load_map, office_map
from npfield_ros1.planners.footprint_path import FootprintPathConfig
from npfield_ros1.planners.theta_star import ThetaStarConfig, ThetaStarPlanner
from npfield_ros1.potential import StaticContact
from npfield_ros1.sim.walkers import WalkerConfig

FORMAT = 1
RESOLUTION = 0.1  # m per cell of every scene map: the models' and the MPC's cell
NOMINAL_SPEED = 0.4  # m/s, the planners' desired speed: when the robot gets to a route point
ROBOT_WIDTH = 0.66  # m, the Husky: the route is planned for it
WALKER_LENGTH, WALKER_WIDTH = 0.7, 0.5  # m, the dataset's walker box


@dataclass
class SetConfig:
    count: int  # scenes in the set by default
    walkers: Tuple[int, int]  # walkers per scene, inclusive range
    speed: Tuple[float, float]  # m/s, uniform per walker
    motion: str = "straight"  # straight | turning
    narrow_share: float = 1.0 / 3.0  # scenes whose route passes a gap under narrow_gap
    narrow_gap: float = 1.5  # m
    distance: Tuple[float, float] = (6.0, 15.0)  # m between start and goal
    geometry: str = ""  # take the scenes' maps and routes from this set's generation (same seeds)


SCENE_SETS = {
    "single": SetConfig(100, (1, 1), (0.3, 0.3)),
    "multi": SetConfig(50, (2, 5), (0.3, 0.3)),
    "human": SetConfig(100, (1, 1), (0.8, 1.4), geometry="single"),
    "turning": SetConfig(100, (1, 1), (0.3, 1.0), motion="turning", geometry="single"),
}


@dataclass
class Scene:
    id: str  # "<set>-<index>"
    set: str
    seed: int
    map: dict  # {"generator": office|city, "seed", "size"} or {"file", "image_resolution", "crop": [r0, c0, rows, cols]}
    start: List[float]  # map (x, y, yaw)
    goal: List[float]  # map (x, y, yaw): yaw of the route's last segment
    walkers: List[WalkerConfig] = field(default_factory=list)
    gap: float = math.inf  # m, smallest free gap on the route
    narrow: bool = False
    route_length: float = 0.0  # m, Theta*'s route when the scene was made
    max_time: float = 60.0  # s before a run is a time-out

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["gap"] = None if not math.isfinite(self.gap) else round(self.gap, 3)
        return d


# -- maps ---------------------------------------------------------------------------------
@lru_cache(maxsize=8)
def _load_file(path: str, image_resolution: float) -> GridMap:
    return load_map(path, RESOLUTION, image_resolution)


def _map_from_key(key: str) -> GridMap:
    spec = json.loads(key)
    if "generator" in spec:
        gen = {"office": office_map, "city": city_map}.get(spec["generator"])
        if gen is None:
            raise BenchError("scene map: unknown generator %r" % spec["generator"])
        return gen(np.random.default_rng(int(spec["seed"])), float(spec["size"]), RESOLUTION)
    full = _load_file(str(spec["file"]), float(spec.get("image_resolution", 0.05)))
    r0, c0, rows, cols = (int(v) for v in spec["crop"])
    g = crop_cells(full, r0, c0, rows, cols)
    return GridMap(g.data, g.resolution, (0.0, 0.0), name=Path(spec["file"]).name)


_MAPS = {}


def scene_map(spec: dict) -> GridMap:
    """The scene's grid (0.1 m, origin at (0, 0)); kept per process (runs share maps)."""
    key = json.dumps(spec, sort_keys=True)
    if key not in _MAPS:
        if len(_MAPS) >= 16:
            _MAPS.pop(next(iter(_MAPS)))
        try:
            _MAPS[key] = _map_from_key(key)
        except (MapError, OSError, KeyError, ValueError) as exc:
            raise BenchError("scene map %s: %s" % (key, exc)) from None
    return _MAPS[key]


def _map_sources(maps: Sequence[str]):
    """Generators plus each file ('PATH' or 'PATH:M_PER_PIXEL' for bare images)."""
    out = [{"generator": "office"}, {"generator": "city"}]
    for m in maps:
        head, sep, tail = str(m).rpartition(":")
        res = 0.05
        if sep and head:
            try:
                res, m = float(tail), head
            except ValueError:
                pass
        p = Path(m).resolve()
        if not p.exists():
            raise BenchError("--maps: %s does not exist" % p)
        out.append({"file": str(p), "image_resolution": res})
    return out


def _draw_map(rng, source) -> dict:
    if "generator" in source:
        return {"generator": source["generator"], "seed": int(rng.integers(1 << 31)), "size": 16.0}
    full = _load_file(source["file"], source["image_resolution"])
    h, w = full.shape
    n = int(round(20.0 / RESOLUTION))
    rows, cols = min(n, h), min(n, w)
    return dict(source, crop=[int(rng.integers(0, h - rows + 1)), int(rng.integers(0, w - cols + 1)), rows, cols])


# -- geometry of a scene -----------------------------------------------------------------
def _route_planner() -> ThetaStarPlanner:
    # The circle's route, as the report sets were made with (the footprint check would
    # change their routes, gaps and walker timings); the planners re-plan it themselves.
    return ThetaStarPlanner(ThetaStarConfig(robot_width=ROBOT_WIDTH, footprint_path=FootprintPathConfig(enabled=False)))


def _walker_planner() -> ThetaStarPlanner:
    # The walker's circle (half its diagonal) plus half a cell diagonal keeps its box off
    # the occupied squares; the exact check after planning is what guarantees it.
    r = 0.5 * math.hypot(WALKER_LENGTH, WALKER_WIDTH) + 0.5 * math.sqrt(2) * RESOLUTION
    return ThetaStarPlanner(ThetaStarConfig(robot_width=2 * r, clearance_weight=0.5,
                                            footprint_path=FootprintPathConfig(enabled=False)))  # not the robot's body


def _sample_free(rng, clearance_m, min_clear, n=1):
    rr, cc = np.nonzero(clearance_m > min_clear)
    if len(rr) == 0:
        return None
    i = rng.integers(len(rr), size=n)
    return np.column_stack([(cc[i] + 0.5) * RESOLUTION, (rr[i] + 0.5) * RESOLUTION])


def _route_gap(path, clearance_m) -> float:
    """Twice the route's smallest clearance, its first and last metre excluded."""
    length = path_length(path)
    s = np.arange(1.0, length - 1.0, 0.05)
    if len(s) == 0:
        return math.inf
    pts = point_at(path, s)
    r = np.clip((pts[:, 1] / RESOLUTION).astype(int), 0, clearance_m.shape[0] - 1)
    c = np.clip((pts[:, 0] / RESOLUTION).astype(int), 0, clearance_m.shape[1] - 1)
    return float(2.0 * clearance_m[r, c].min())


def _geometry(rng, sources, cfg: SetConfig, want_narrow: bool):
    """(map spec, grid, its clearance [m], start, goal, route, gap) of one scene, by rejection sampling."""
    planner = _route_planner()
    for _ in range(200):
        spec = _draw_map(rng, sources[int(rng.integers(len(sources)))])
        grid = scene_map(spec)
        clearance = planner._clearance_m(grid)
        for _ in range(20):
            ends = _sample_free(rng, clearance, 0.7, 2)
            if ends is None:
                break
            a, b = ends
            if not cfg.distance[0] <= math.hypot(*(b - a)) <= cfg.distance[1]:
                continue
            plan = planner.make_plan(grid, a, b)
            if not plan.success or plan.cost > 2.0 * math.hypot(*(b - a)):
                continue
            gap = _route_gap(plan.path, clearance)
            if (gap < cfg.narrow_gap) != want_narrow:
                continue
            p = plan.path
            start = [float(a[0]), float(a[1]), math.atan2(p[1, 1] - p[0, 1], p[1, 0] - p[0, 0])]
            goal = [float(b[0]), float(b[1]), math.atan2(p[-1, 1] - p[-2, 1], p[-1, 0] - p[-2, 0])]
            return spec, grid, clearance, start, goal, p, gap
    raise BenchError("no scene of the wanted kind (narrow=%s) in 200 maps: check --maps" % want_narrow)


def _dist_to_path(path, pts) -> np.ndarray:
    """(N,) distance [m] from points to the polyline."""
    a, b = path[:-1], path[1:]
    e = b - a
    L2 = np.maximum((e ** 2).sum(1), 1e-12)
    d = np.asarray(pts, float)[:, None, :] - a[None]
    t = np.clip((d * e[None]).sum(-1) / L2, 0, 1)
    return np.hypot(*(d - t[..., None] * e[None]).transpose(2, 0, 1)).min(axis=1)


def walker_clear(contact: StaticContact, waypoints, step: float = 0.05) -> bool:
    """The walker's box, heading along each leg, stays off every occupied square (sampled
    every ``step`` metres, both headings at each turn)."""
    box = rectangle_polygon(WALKER_LENGTH, WALKER_WIDTH)
    pts = np.asarray(waypoints, float)
    for p, q in zip(pts[:-1], pts[1:]):
        L = math.hypot(*(q - p))
        if L < 1e-9:
            continue
        th = math.atan2(q[1] - p[1], q[0] - p[0])
        for f in np.linspace(0.0, 1.0, max(2, int(math.ceil(L / step)) + 1)):
            xy = p + f * (q - p)
            if contact.distance(transform_points(box, (xy[0], xy[1], th))) <= 0.02:
                return False
    return True


def _leg(planner, grid, a, b):
    plan = planner.make_plan(grid, a, b)
    return plan.path if plan.success else None


def _join(*legs):
    out = [legs[0]]
    for leg in legs[1:]:
        out.append(leg[1:])
    return np.vstack(out)


def _pt(route, s) -> np.ndarray:
    return point_at(route, [float(s)])[0, :2]


def _walker_route(rng, grid, contact, route, clearance, s_cross, motion):
    """Waypoints (K, 2), the index of the crossing point, per-waypoint pauses; or None."""
    wp = _walker_planner()
    C = _pt(route, s_cross)
    r, c = int(C[1] / RESOLUTION), int(C[0] / RESOLUTION)
    if clearance[r, c] < 0.5:
        return None  # no room for a walker at this point of the route
    tan = _pt(route, min(s_cross + 0.2, path_length(route))) - _pt(route, max(s_cross - 0.2, 0.0))
    along = math.atan2(tan[1], tan[0])
    th = along + math.pi / 2 * (1 if rng.random() < 0.5 else -1) + rng.uniform(-0.5, 0.5)
    u = np.array([math.cos(th), math.sin(th)])
    A, B = C - rng.uniform(1.5, 4.0) * u, C + rng.uniform(1.5, 4.0) * u
    for P in (A, B):
        rr, cc = int(P[1] / RESOLUTION), int(P[0] / RESOLUTION)
        if not (0 <= rr < grid.shape[0] and 0 <= cc < grid.shape[1]) or clearance[rr, cc] < 0.55:
            return None
    # Standing at either end, the walker keeps off the robot's route.
    if _dist_to_path(route, [A, B]).min() < 1.2:
        return None
    first = _leg(wp, grid, A, C)
    if first is None:
        return None
    pauses_at_c = 0.0
    if motion == "turning" and rng.random() < 0.5:
        # Turn at the route and walk along it towards or away from the robot, then leave.
        L = path_length(route)
        s_q = s_cross + (1 if rng.random() < 0.5 else -1) * rng.uniform(1.5, 3.0)
        if not 1.0 <= s_q <= L - 1.0:
            return None
        Q = _pt(route, s_q)
        legs = [_leg(wp, grid, C, Q), _leg(wp, grid, Q, C), _leg(wp, grid, C, B)]
        if any(x is None for x in legs):
            return None
        pts = _join(first, *legs)
    else:
        if motion == "turning":
            pauses_at_c = float(rng.uniform(2.0, 5.0))  # stops on the robot's route
        second = _leg(wp, grid, C, B)
        if second is None:
            return None
        pts = _join(first, second)
    if not walker_clear(contact, pts):
        return None
    i_cross = len(first) - 1
    pauses = [0.0] * len(pts)
    pauses[i_cross] = pauses_at_c
    return pts, i_cross, pauses


def _timed(pts, i_cross, pauses, speed, t_meet) -> WalkerConfig:
    """A walker on ``pts`` at ``speed`` that reaches waypoint ``i_cross`` at ``t_meet``:
    it waits at the first point, or starts part-way along, as the timing needs."""
    seg = np.hypot(*np.diff(pts, axis=0).T)
    before = float(seg[:i_cross].sum())
    need = speed * max(t_meet, 0.0)
    if before <= need:
        return WalkerConfig(waypoints=pts.tolist(), speed=speed, pauses=list(pauses), mode="once",
                            start_delay=round((need - before) / speed, 3), length=WALKER_LENGTH, width=WALKER_WIDTH)
    # Start at arc length before - need along the polyline.
    cut = before - need
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    k = int(np.searchsorted(cum, cut, side="right") - 1)
    f = (cut - cum[k]) / max(seg[k], 1e-12)
    p0 = pts[k] + f * (pts[k + 1] - pts[k])
    new = np.vstack([p0[None], pts[k + 1:]])
    return WalkerConfig(waypoints=new.tolist(), speed=speed, pauses=[0.0] + list(pauses[k + 1:]), mode="once",
                        length=WALKER_LENGTH, width=WALKER_WIDTH)


def _walkers(rng, grid, clearance, route, start, n, cfg: SetConfig):
    """n walkers with their paths; None when the scene cannot host them."""
    contact = StaticContact(grid, reach=0.2)
    L = path_length(route)
    robot = transform_points(rectangle_polygon(1.0, ROBOT_WIDTH), start)
    out = []
    for i in range(n):
        lo, hi = 0.2 + 0.6 * i / n, 0.2 + 0.6 * (i + 1) / n  # spread crossings along the route
        for _ in range(40):
            s = rng.uniform(lo, hi) * L
            got = _walker_route(rng, grid, contact, route, clearance, s, cfg.motion)
            if got is None:
                continue
            speed = float(rng.uniform(*cfg.speed))
            t_meet = s / NOMINAL_SPEED + 1.5 + rng.uniform(-1.0, 1.0)  # 1.5 s: the robot's start-up
            w = _timed(*got, speed, t_meet)
            p0 = np.asarray(w.waypoints[0])
            box = transform_points(rectangle_polygon(WALKER_LENGTH, WALKER_WIDTH), (p0[0], p0[1], 0.0))
            if np.hypot(*(box.mean(0) - robot.mean(0))) < 2.0:
                continue  # never on top of the robot at the start
            out.append(w)
            break
        else:
            return None
    return out


def generate_set(name: str, count: Optional[int] = None, seed: int = 0, maps: Sequence[str] = ()) -> List[Scene]:
    """The scenes of set ``name`` (see :data:`SCENE_SETS`), reproducible from ``seed``."""
    if name not in SCENE_SETS:
        raise BenchError("unknown scenario set %r (known: %s)" % (name, ", ".join(SCENE_SETS)))
    cfg = SCENE_SETS[name]
    count = cfg.count if count is None else int(count)
    if count < 1:
        raise BenchError("--count must be >= 1")
    sources = _map_sources(maps)
    geo_name = cfg.geometry or name
    scenes = []
    for i in range(count):
        g_rng = np.random.default_rng([seed, i, sum(map(ord, geo_name))])
        want_narrow = (i % round(1 / cfg.narrow_share)) == 0 if cfg.narrow_share > 0 else False
        w_rng = np.random.default_rng([seed, i, sum(map(ord, geo_name)), 1])  # human: the single walkers, faster
        for _ in range(50):
            spec, grid, clearance, start, goal, route, gap = _geometry(g_rng, sources, SCENE_SETS[geo_name], want_narrow)
            n = int(w_rng.integers(cfg.walkers[0], cfg.walkers[1] + 1))
            walkers = _walkers(w_rng, grid, clearance, route, start, n, cfg)
            if walkers is not None:
                break
        else:
            raise BenchError("set %s scene %d: no walker placement in 50 scenes" % (name, i))
        L = path_length(route)
        scenes.append(Scene("%s-%03d" % (name, i), name, seed, spec, start, goal, walkers, gap, gap < cfg.narrow_gap,
                            round(L, 3), float(max(60.0, math.ceil(2.5 * L / NOMINAL_SPEED)))))
    return scenes


def save_scenes(scenes: Sequence[Scene], path) -> None:
    path = Path(path)
    doc = {"format": FORMAT, "scenes": [s.to_dict() for s in scenes]}
    tmp = path.with_name("." + path.name + ".tmp")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(path)  # no partial file on an interruption


def load_scene_dict(d: dict, where: str = "scene") -> Scene:
    """A Scene from its JSON mapping; a BenchError names ``where`` and the field."""
    try:
        walkers = [from_dict(WalkerConfig, w, "%s.walkers[%d]" % (where, j)) for j, w in enumerate(d["walkers"])]
        sc = Scene(str(d["id"]), str(d["set"]), int(d["seed"]), dict(d["map"]), [float(v) for v in d["start"]],
                   [float(v) for v in d["goal"]], walkers, math.inf if d.get("gap") is None else float(d["gap"]),
                   bool(d.get("narrow", False)), float(d.get("route_length", 0.0)), float(d["max_time"]))
    except (KeyError, TypeError, ValueError, ConfigError) as exc:
        raise BenchError("%s: %s" % (where, exc)) from None
    if len(sc.start) != 3 or len(sc.goal) != 3:
        raise BenchError("%s: start and goal need (x, y, yaw)" % where)
    return sc


def load_scenes(path) -> List[Scene]:
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise BenchError("%s: scenario file not found" % path) from None
    except json.JSONDecodeError as exc:
        raise BenchError("%s: not JSON (%s)" % (path, exc)) from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or not isinstance(doc.get("scenes"), list):
        raise BenchError("%s: not a scenario file of format %d" % (path, FORMAT))
    out = [load_scene_dict(d, "%s: scenes[%d]" % (path, i)) for i, d in enumerate(doc["scenes"])]
    ids = [s.id for s in out]
    if len(set(ids)) != len(ids):
        raise BenchError("%s: scene ids are not unique" % path)
    return out
