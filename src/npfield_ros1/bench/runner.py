"""The closed-loop benchmark runner: every (scene, planner) run in worker processes,
one JSON file per run (so an interrupted benchmark resumes where it stopped), then a CSV
of runs, a JSON summary and a Markdown table.

Runs are ordered scene by scene with the planners side by side, so that the machine's
speed drift over minutes (README) hits every planner alike. Each worker gives its
planner ``threads`` intra-op threads (default: the cores shared out among the workers);
with two workers on two cores every planner runs next to another busy process, as on a
robot whose computer also runs SLAM and the tracker.
"""

import csv
import dataclasses
import json
import math
import os
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from npfield_ros1.bench import DEFAULT_PLANNERS, BenchError  # noqa: F401 (DEFAULT_PLANNERS re-exported)
from npfield_ros1.bench.metrics import run_metrics, summarise
from npfield_ros1.bench.scenes import Scene, scene_map
from npfield_ros1.config import ConfigError, read_yaml
from npfield_ros1.planners import create_planner, known_planners
from npfield_ros1.resources import config_file
from npfield_ros1.sim.closed_loop import command_delay

FOOTPRINT = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]  # the Husky, arm folded (footprints.yaml)


@dataclass
class BenchConfig:
    planners_file: str = ""  # planners YAML (empty: the package's config/planners.yaml)
    perception: str = "tracker"  # tracker: the package's tracker on the simulated laser; truth: true states
    latency: str = "measured"  # measured: compute time delays commands; ignore: it does not; "0.05": that many s
    jobs: int = 0  # worker processes (0: one per core)
    threads: int = 0  # intra-op threads per planner (0: cores / jobs, at least 1)
    goal_xy_tolerance: float = 0.2  # m (Husky's move_base xy_goal_tolerance)
    goal_yaw_tolerance: float = 0.3  # rad
    footprint: List[List[float]] = field(default_factory=lambda: [list(p) for p in FOOTPRINT])
    navigator: bool = True  # drive through the navigation core (re-planning, patience, recoveries) as the node does

    def __post_init__(self):
        if self.perception not in ("tracker", "truth"):
            raise ConfigError("--perception must be tracker or truth, got %r" % self.perception)
        command_delay(self.latency, "--latency")
        if self.jobs < 0 or self.threads < 0:
            raise ConfigError("--jobs and --threads must be >= 0")

    def resolved(self):
        cores = os.cpu_count() or 1
        jobs = self.jobs or cores
        return jobs, self.threads or max(1, cores // jobs)


NAVIGATION_YAML = config_file("navigation.yaml", strict=False)


def _planners_file(cfg: BenchConfig) -> Path:
    if cfg.planners_file:
        return Path(cfg.planners_file)
    return config_file("planners.yaml")


def slug(name: str) -> str:
    return name.replace("/", "__")


def _with_threads(d, threads: int):
    """The config mapping with every ``threads`` key set (the plugins' torch threads)."""
    if isinstance(d, dict):
        return {k: (threads if k == "threads" else _with_threads(v, threads)) for k, v in d.items()}
    return d


def run_seed(scene: Scene, planner: str) -> int:
    """Per-run seed: the same run always draws the same laser noise and sampling noise."""
    return zlib.crc32(("%d/%s/%s" % (scene.seed, scene.id, planner)).encode())


# -- one run (in a worker) ----------------------------------------------------------------
_CACHE: Dict[str, object] = {}


def _planner(name: str, cfg: BenchConfig, threads: int):
    key = "planner:" + name
    if key not in _CACHE:
        data = read_yaml(_planners_file(cfg))
        if name not in data:
            raise BenchError("%s: no section for planner %r" % (_planners_file(cfg), name))
        conf = _with_threads(dict(data[name] or {}), threads)
        goal = dict(conf.get("goal") or {})  # the planners.yaml goal section, with the benchmark's tolerances
        goal["xy_tolerance"] = cfg.goal_xy_tolerance
        if cfg.goal_yaw_tolerance is not None:
            goal["yaw_tolerance"] = cfg.goal_yaw_tolerance
        conf["goal"] = goal
        if cfg.latency != "measured" and isinstance(conf.get("mpc"), dict):
            # Compute time not simulated: a run must not depend on this machine's speed, as
            # the MPC's cycle budget would make it (the budget is never reached there).
            conf["mpc"] = dict(conf["mpc"], cycle_budget=0.0)
        local = create_planner(name, conf)
        _CACHE[key] = _navigated(local, cfg, data) if cfg.navigator else local
    return _CACHE[key]


def _navigated(local, cfg: BenchConfig, planners_yaml: dict):
    """The local plugin inside a Navigator with config/navigation.yaml's move_base
    parameters, the benchmark's goal tolerances and footprint, and the configured
    global planner."""
    from npfield_ros1.bench.navigated import NavigatedPlanner
    from npfield_ros1.config import from_dict
    from npfield_ros1.navigation import NavigatorConfig

    known = {f.name for f in dataclasses.fields(NavigatorConfig)}
    data = {k: v for k, v in read_yaml(NAVIGATION_YAML).items() if k in known}  # node-only keys stay with the node
    data.update(xy_goal_tolerance=cfg.goal_xy_tolerance, footprint=cfg.footprint,
                yaw_goal_tolerance=cfg.goal_yaw_tolerance if cfg.goal_yaw_tolerance is not None else math.pi)
    ncfg = from_dict(NavigatorConfig, data, str(NAVIGATION_YAML))
    gname = planners_yaml.get("base_global_planner", "npfield_ros1/ThetaStar")
    return NavigatedPlanner(ncfg, create_planner(gname, dict(planners_yaml.get(gname) or {})), local)


def _global_path(scene: Scene, grid, cfg: BenchConfig):
    """The configured global planner's path: one per scene, the same for every planner."""
    data = read_yaml(_planners_file(cfg))
    name = data.get("base_global_planner", "npfield_ros1/ThetaStar")
    plan = create_planner(name, dict(data.get(name) or {})).make_plan(grid, scene.start, scene.goal)
    return plan


def run_one(scene: Scene, planner_name: str, cfg: BenchConfig, threads: int = 1) -> dict:
    """One run's record (JSON-ready)."""
    import torch

    from npfield_ros1.sim.closed_loop import EpisodeConfig, EpisodeResult, simulate
    from npfield_ros1.sim.perception import TrackerPerception, TruthPerception
    from npfield_ros1.sim.walkers import Walker

    seed = run_seed(scene, planner_name)
    grid = scene_map(scene.map)
    walkers = [Walker(w, i + 1) for i, w in enumerate(scene.walkers)]
    planner = _planner(planner_name, cfg, threads)
    torch.set_num_threads(threads)
    plan = _global_path(scene, grid, cfg)
    # Seeded here, after the planner is built (a first run builds it, later ones reuse it):
    # the run's sampling noise (MPPI) is then the same whichever run came first.
    torch.manual_seed(seed)
    np.random.seed(seed % (1 << 32))
    t0 = time.perf_counter()
    if not plan.success:
        r = EpisodeResult(False, False, 0.0, math.inf, math.inf, 0.0, np.zeros((0, 6)), message="no path: " + plan.message,
                          outcome="no_path")
    else:
        perception = (TrackerPerception(grid, walkers, np.random.default_rng(seed)) if cfg.perception == "tracker"
                      else TruthPerception(walkers))
        ecfg = EpisodeConfig(latency=cfg.latency, max_time=scene.max_time, goal_xy_tolerance=cfg.goal_xy_tolerance,
                             goal_yaw_tolerance=cfg.goal_yaw_tolerance)
        r = simulate(planner, grid, scene.start, scene.goal, walkers, cfg.footprint, plan.path, ecfg, perception)
    m = run_metrics(r.trajectory)
    st = r.statuses
    avoidable = None  # a walker contact: could any manoeuvre have escaped from its first sighting (bench.avoidability)
    if r.collision_with == "walker":
        from npfield_ros1.bench.avoidability import contact_avoidable

        avoidable = contact_avoidable(grid, cfg.footprint, r.trajectory, walkers, r.collision_first_told,
                                      r.collision_time)
        if avoidable is None and r.collision_tracked:
            # Told of it only while it stood: standing still, or keeping away, was the escape.
            avoidable = True
    fallbacks = sum(("unsafe" in s or "failed" in s) for s in st)
    return {
        "scene": scene.id, "set": scene.set, "planner": planner_name, "seed": seed, "narrow": scene.narrow,
        "walkers": len(scene.walkers), "outcome": r.outcome, "collided": r.collided, "collision_with": r.collision_with,
        "collision_speed": None if not math.isfinite(r.collision_speed) else round(r.collision_speed, 3),
        "collision_tracked": r.collision_tracked,
        "collision_warning": None if not math.isfinite(r.collision_first_told) else round(
            r.collision_time - r.collision_first_told, 2),  # s from the first sighting to the contact
        "collision_avoidable": avoidable,
        "collision_bearing": None if not math.isfinite(r.collision_bearing) else round(r.collision_bearing, 1),
        "message": r.message, "time": round(r.time, 2), "path_length": round(m["path_length"], 3),
        "smoothness": round(m["smoothness"], 4), "aol": round(m["aol"], 4),
        "safety_distance": round(min(r.safety_distance, 99.0), 4),
        "clearance_static": round(min(r.min_clearance_static, 99.0), 4),
        "clearance_walkers": round(min(r.min_clearance_obstacles, 99.0), 4),
        "calls": len(r.latencies), "fallback_share": round(fallbacks / len(st), 4) if st else 0.0,
        "latencies_ms": [round(1e3 * v, 2) for v in r.latencies],
        "trajectory": np.round(r.trajectory[:, :4], 3).tolist(),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def _worker_init(threads: int):
    os.environ["OMP_NUM_THREADS"] = str(threads)
    try:
        import torch

        torch.set_num_threads(threads)
    except ImportError:  # pragma: no cover - torch is a requirement
        pass


def _task(args):
    scene_dict, planner, cfg_dict, threads, path = args
    from npfield_ros1.bench.scenes import load_scene_dict

    scene = load_scene_dict(scene_dict)
    cfg = BenchConfig(**cfg_dict)
    rec = run_one(scene, planner, cfg, threads)
    _write_json(Path(path), rec)
    return planner, scene.id, rec["outcome"], rec["message"]


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name("." + path.name + ".%d.tmp" % os.getpid())
    tmp.write_text(json.dumps(obj) + "\n")
    tmp.replace(path)  # whole or absent: a killed run leaves no half file to resume from


# -- the benchmark -------------------------------------------------------------------------
def _settings(cfg: BenchConfig, scenes: Sequence[Scene]) -> dict:
    jobs, threads = cfg.resolved()
    digest = zlib.crc32(json.dumps([s.to_dict() for s in scenes], sort_keys=True).encode())
    return {"perception": cfg.perception, "latency": cfg.latency, "goal_xy_tolerance": cfg.goal_xy_tolerance,
            "goal_yaw_tolerance": cfg.goal_yaw_tolerance, "footprint": cfg.footprint, "scenes_crc32": digest,
            "jobs": jobs, "threads": threads, "navigator": cfg.navigator}


def run_benchmark(scenes: Sequence[Scene], planners: Sequence[str], out_dir, cfg: BenchConfig = BenchConfig(),
                  progress: bool = True, limit: Optional[int] = None) -> dict:
    """Run what is missing in ``out_dir``, then write runs.csv, summary.json, table.md."""
    unknown = [p for p in planners if p not in known_planners()]
    if unknown:
        raise BenchError("unknown planners %s (known: %s)" % (", ".join(unknown), ", ".join(known_planners())))
    out = Path(out_dir)
    settings = _settings(cfg, scenes)
    sfile = out / "settings.json"
    if sfile.exists():
        old = json.loads(sfile.read_text())
        diff = [k for k in ("perception", "latency", "goal_xy_tolerance", "goal_yaw_tolerance", "footprint",
                            "scenes_crc32", "navigator") if old.get(k, False if k == "navigator" else None) != settings[k]]
        if diff:
            raise BenchError("%s holds runs made with other settings (%s): use another --out" % (out, ", ".join(diff)))
    _write_json(sfile, settings)
    jobs, threads = cfg.resolved()
    todo = []
    for s in scenes[:limit] if limit else scenes:
        for p in planners:
            path = out / "runs" / slug(p) / (s.id + ".json")
            if not path.exists():
                todo.append((s.to_dict(), p, dataclasses.asdict(cfg), threads, str(path)))
    if todo:
        _execute(todo, jobs, threads, progress)
    return write_reports(out, scenes[:limit] if limit else scenes, planners)


def _execute(todo, jobs, threads, progress):
    from tqdm import tqdm

    bar = tqdm(total=len(todo), disable=not progress, unit="run", smoothing=0.05)
    if jobs == 1:
        _worker_init(threads)
        for t in todo:
            p, sid, outcome, msg = _task(t)
            bar.set_postfix_str("%s %s: %s" % (p.split("/")[-1], sid, outcome))
            bar.update()
    else:
        import multiprocessing as mp

        # spawn: a fresh interpreter per worker, so no torch thread pool is inherited mid-state.
        with mp.get_context("spawn").Pool(jobs, initializer=_worker_init, initargs=(threads,), maxtasksperchild=200) as pool:
            for p, sid, outcome, msg in pool.imap(_task, todo, chunksize=1):
                bar.set_postfix_str("%s %s: %s" % (p.split("/")[-1], sid, outcome))
                bar.update()
    bar.close()


def load_runs(out_dir, scene_ids: Sequence[str], planners: Sequence[str]) -> Dict[str, List[dict]]:
    out = Path(out_dir)
    runs = {}
    for p in planners:
        lst = []
        for sid in scene_ids:
            path = out / "runs" / slug(p) / (sid + ".json")
            if path.exists():
                try:
                    lst.append(json.loads(path.read_text()))
                except json.JSONDecodeError as exc:
                    raise BenchError("%s: not JSON (%s); delete it to re-run" % (path, exc)) from None
        runs[p] = lst
    return runs


CSV_FIELDS = ["scene", "set", "planner", "seed", "narrow", "walkers", "outcome", "collided", "collision_with",
              "collision_speed", "collision_tracked", "collision_bearing", "collision_warning", "collision_avoidable",
              "goal_distance", "time", "path_length", "smoothness", "aol", "safety_distance", "clearance_static",
              "clearance_walkers", "calls", "fallback_share",
              "planning_ms_median", "planning_ms_p95", "message"]


def write_reports(out_dir, scenes: Sequence[Scene], planners: Sequence[str]) -> dict:
    from npfield_ros1.bench.report import failure_table, markdown_table

    out = Path(out_dir)
    scene_ids = [s.id for s in scenes]
    runs = load_runs(out, scene_ids, planners)
    goals = {s.id: s.goal for s in scenes}
    for p in planners:
        for r in runs[p]:  # where a run ended, measured from the goal (a time-out at the goal or far from it)
            end, g = r["trajectory"][-1] if r["trajectory"] else None, goals[r["scene"]]
            r["goal_distance"] = round(math.hypot(end[1] - g[0], end[2] - g[1]), 3) if end else None
    rows = []
    for p in planners:
        for r in runs[p]:
            lat = np.asarray(r["latencies_ms"], float)
            row = {k: r.get(k) for k in CSV_FIELDS}
            row["planning_ms_median"] = round(float(np.median(lat)), 2) if len(lat) else None
            row["planning_ms_p95"] = round(float(np.percentile(lat, 95)), 2) if len(lat) else None
            rows.append(row)
    tmp = out / ".runs.csv.tmp"
    with open(tmp, "w", newline="") as f:
        wr = csv.DictWriter(f, CSV_FIELDS)
        wr.writeheader()
        wr.writerows(rows)
    tmp.replace(out / "runs.csv")
    settings = json.loads((out / "settings.json").read_text()) if (out / "settings.json").exists() else {}
    summary = {"settings": settings, "scenes": len(scene_ids),
               "planners": {p: summarise(runs[p]) for p in planners if runs[p]},
               "failures": {p: [{"scene": r["scene"], "message": r["message"]} for r in runs[p]
                                if r["outcome"] != "goal" or r["collided"]] for p in planners}}
    _write_json(out / "summary.json", summary)
    (out / "table.md").write_text(markdown_table(summary) + "\n\n" + failure_table(runs) + "\n")
    return summary
