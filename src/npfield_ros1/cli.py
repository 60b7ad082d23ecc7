"""The ``npfield`` command line: ``dataset generate|export|show|verify``, ``train``,
``evaluate``, ``figure``, ``demo``, ``bag report``, ``replay``, ``octomap project|info`` and
``bench scenarios|closed-loop|figure``.
Every project error (:class:`npfield_ros1.errors.NPFieldError`) ends in a one-line message
on stderr and exit code 2; anything else is a bug and keeps its traceback. Commands
import what they need when they run, so ``npfield dataset ...`` never loads torch."""

import argparse
import json
import logging
import os
import sys
from pathlib import Path

from npfield_ros1.bench.errors import BenchError
from npfield_ros1.errors import NPFieldError
from npfield_ros1.resources import config_file

DEFAULT_DATASET_CONFIG = config_file("dataset.yaml", strict=False)
DEFAULT_TRAIN_CONFIG = config_file("train.yaml", strict=False)
DEFAULT_PLANNERS_CONFIG = config_file("planners.yaml", strict=False)


def _map_sources(paths):
    """``PATH`` or ``PATH:RES`` (images need their m/pixel) into source entries."""
    from npfield_ros1.dataset.config import MapSourceConfig

    out = []
    for p in paths:
        res = None
        head, sep, tail = p.rpartition(":")
        if sep and head:
            try:
                res = float(tail)
                p = head
            except ValueError:
                pass
        out.append(MapSourceConfig(kind="file", path=str(Path(p).resolve()), resolution=res))
    return out


def cmd_generate(args) -> int:
    from npfield_ros1.dataset import DatasetConfig, generate

    cfg = DatasetConfig.from_yaml(args.config, num_submaps=args.submaps, seed=args.seed, workers=args.workers)
    if args.maps:
        cfg.sources = _map_sources(args.maps)
    stats = generate(cfg, args.out, overwrite=args.overwrite, progress=not args.quiet)
    print(json.dumps(stats))
    return 0


def cmd_export(args) -> int:
    from npfield_ros1.dataset.export import export

    n = export(args.data, args.out, split=args.split, limit=args.limit, fmt=args.format)
    print("wrote %d rows to %s" % (n, args.out))
    return 0


def cmd_show(args) -> int:
    from npfield_ros1.dataset.show import show

    print(show(args.data, args.out, submap=args.submap, footprint=args.footprint, direction=args.direction))
    return 0


def cmd_verify(args) -> int:
    from npfield_ros1.dataset import PotentialDataset

    ds = PotentialDataset(args.data)
    ds.verify()
    print("%s: %d sub-maps, %d labels, checksums OK" % (args.data, len(ds), ds.manifest["counts"]["labels"]))
    return 0


def cmd_train(args) -> int:
    from npfield_ros1.models.train import load_train_config, strip_train_state, train

    cfg, model_over = load_train_config(args.config, args.variant, args.stage)
    if args.steps:
        cfg.steps = args.steps
    if args.threads:
        cfg.threads = args.threads
    if args.init:
        cfg.init = args.init
    metrics = train(args.variant, args.data, args.out, cfg, model_over, device=args.device,
                    resume=not args.no_resume, progress=not args.quiet)
    if args.strip and int(os.environ.get("RANK", "0")) == 0:
        strip_train_state(args.out)
    print(json.dumps(metrics))
    return 0


def cmd_evaluate(args) -> int:
    from npfield_ros1.models.evaluate import evaluate, format_speed_table, format_table, write_json

    res = evaluate(args.model, args.data, queries=args.queries, device=args.device, threads=args.threads)
    if args.out:
        write_json(res, args.out)
    print(json.dumps(res, indent=1))
    print(format_table([res]))
    print(format_speed_table([res]))
    return 0


def cmd_figure(args) -> int:
    from npfield_ros1.models.evaluate import comparison_figure

    print(comparison_figure(args.models, args.data, args.out, submap=args.submap, footprint=args.footprint))
    return 0


def cmd_demo(args) -> int:
    import numpy as np

    from npfield_ros1.planners import create_planner, planner_config
    from npfield_ros1.sim import run_episode
    from npfield_ros1.sim.render import render_episode
    from npfield_ros1.sim.scenarios import make_scenario

    footprint = [[-0.5, -0.33], [0.5, -0.33], [0.5, 0.33], [-0.5, 0.33]]
    grid, start, goal, walkers = make_scenario(args.scenario, args.seed)
    cfg = planner_config(args.planner, DEFAULT_PLANNERS_CONFIG)
    r = run_episode(create_planner(args.planner, cfg), grid, start, goal, walkers, footprint, max_time=args.max_time)
    title = "%s on %s (seed %d): %s in %.1f s, min clearance to walkers %.2f m, re-plan median %.1f ms" % (
        args.planner, args.scenario, args.seed, r.message, r.time, r.min_clearance_obstacles,
        1e3 * float(np.median(r.latencies)) if r.latencies else float("nan"))
    print(title)
    print(render_episode(grid, r, walkers, footprint, args.out, title))
    return 0 if r.success else 1


def cmd_bag_report(args) -> int:
    from npfield_ros1.bag import read_run
    from npfield_ros1.bag.report import write_report
    from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS, load_footprints

    run = read_run(args.bag)
    footprint = load_footprints(DEFAULT_FOOTPRINTS)[args.footprint].polygon
    m = write_report(run, footprint, args.out, title=Path(args.bag).name)
    print(json.dumps(m, indent=1))
    print("wrote %s/trajectory.png, replans.gif, metrics.json" % args.out)
    for line in run.skipped:
        print("npfield: warning: %s: %s" % (args.bag, line), file=sys.stderr)
    return 0


def cmd_replay(args) -> int:
    from npfield_ros1.bag.replay import ReplayConfig, replay
    from npfield_ros1.bag.replay_report import replay_metrics

    cfg = ReplayConfig(planner=args.planner, global_planner=args.global_planner, planners_config=args.planners_config,
                       footprint=args.footprint, obstacles=args.obstacles, ns=args.ns, global_frame=args.global_frame,
                       base_frame=args.base_frame, seed=args.seed)
    r = replay(args.bag, cfg, out_bag=args.out, report_dir=args.report, progress=not args.quiet)
    print(json.dumps(replay_metrics(r), indent=1))
    for line in r.span_lines():
        print("npfield: warning: %s: %s" % (args.bag, line), file=sys.stderr)
    if args.report:
        print("wrote %s/replay.json, replay.csv, replay.png" % args.report)
    if r.out_bag:
        print("wrote %s" % r.out_bag)
    return 0 if len(r.rows) else 1


def cmd_octomap_project(args) -> int:
    from npfield_ros1.geometry.polygon import DEFAULT_FOOTPRINTS
    from npfield_ros1.maps import MapError, save_map_server
    from npfield_ros1.maps.octomap import HeightBand, footprint_band, load_octomap

    if args.footprint:
        band = footprint_band(args.footprint, DEFAULT_FOOTPRINTS)
    elif args.z_min is None or args.z_max is None:
        raise MapError("octomap project: give --z-min and --z-max, or --footprint NAME")
    else:
        band = HeightBand(args.z_min, args.z_max)
    omap = load_octomap(args.file)
    grid = omap.project(band, args.resolution, Path(args.out).stem)
    yaml_path, pgm_path = save_map_server(grid, args.out)
    d = grid.data
    print("%s: band [%g, %g] m -> %d x %d cells at %g m, origin (%g, %g): %d occupied, %d free, %d unknown; wrote %s, %s"
          % (args.file, band.z_min, band.z_max, d.shape[1], d.shape[0], grid.resolution, grid.origin[0],
             grid.origin[1], int((d >= 50).sum()), int(((d >= 0) & (d < 50)).sum()), int((d < 0).sum()), yaml_path,
             pgm_path))
    return 0


def cmd_octomap_info(args) -> int:
    from npfield_ros1.maps.octomap import load_octomap

    omap = load_octomap(args.file)
    lo, hi = omap.bounds
    centres, _ = omap.leaves()
    print(json.dumps({"file": args.file, "type": omap.tree_type, "resolution": omap.resolution,
                      "nodes": omap.num_nodes, "occupied_leaves": int(len(centres)),
                      "min": [round(float(v), 6) for v in lo], "max": [round(float(v), 6) for v in hi]}, indent=1))
    return 0


def cmd_bench_scenarios(args) -> int:
    from npfield_ros1.bench.scenes import generate_set, save_scenes

    scenes = generate_set(args.set, args.count, args.seed, args.maps or ())
    save_scenes(scenes, args.out)
    narrow = sum(s.narrow for s in scenes)
    print("wrote %d %s scenes (%d through gaps under 1.5 m) to %s" % (len(scenes), args.set, narrow, args.out))
    return 0


def cmd_bench_closed_loop(args) -> int:
    from npfield_ros1.bench.scenes import load_scenes
    from npfield_ros1.bench.report import markdown_table
    from npfield_ros1.bench.runner import BenchConfig, run_benchmark

    cfg = BenchConfig(planners_file=args.planners_config, perception=args.perception, latency=args.latency,
                      jobs=args.jobs, threads=args.threads, goal_xy_tolerance=args.goal_xy_tolerance,
                      goal_yaw_tolerance=args.goal_yaw_tolerance, navigator=not args.no_navigator)
    summary = run_benchmark(load_scenes(args.set), args.planners, args.out, cfg, progress=not args.quiet,
                            limit=args.limit)
    print(markdown_table(summary))
    return 0


def cmd_bench_figure(args) -> int:
    from npfield_ros1.bench.scenes import load_scenes
    from npfield_ros1.bench.figures import episode_figure, replan_strip

    scenes = {s.id: s for s in load_scenes(args.set)}
    if args.scene not in scenes:
        raise BenchError("%s: no scene %r" % (args.set, args.scene))
    print(episode_figure(scenes[args.scene], args.results, args.planners, args.out))
    if args.strip:
        print(replan_strip(scenes[args.scene], args.strip, planner=args.strip_planner))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="npfield", description="Dynamic Neural Potential Field tools")
    sub = p.add_subparsers(dest="command", required=True)
    ds = sub.add_parser("dataset", help="reference-potential dataset").add_subparsers(dest="action", required=True)

    g = ds.add_parser("generate", help="generate a dataset")
    g.add_argument("--config", default=str(DEFAULT_DATASET_CONFIG), help="dataset recipe YAML")
    g.add_argument("--out", required=True, help="output directory (created atomically)")
    g.add_argument("--submaps", type=int, help="number of sub-maps (overrides the config)")
    g.add_argument("--seed", type=int, help="random seed (overrides the config)")
    g.add_argument("--maps", nargs="+", metavar="PATH[:RES]", help="map files replacing the config's sources")
    g.add_argument("--workers", type=int, help="worker processes (0 = one per core)")
    g.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    g.add_argument("--quiet", action="store_true", help="no progress bar")
    g.set_defaults(func=cmd_generate)

    e = ds.add_parser("export", help="export labels to a flat CSV or .npy table")
    e.add_argument("--data", required=True)
    e.add_argument("--out", required=True, help="FILE.csv or FILE.npy")
    e.add_argument("--split", default="test", help="train, val, test or all")
    e.add_argument("--limit", type=int, default=0, help="at most this many sub-maps (0 = all)")
    e.add_argument("--format", default="", choices=["", "csv", "npy"])
    e.set_defaults(func=cmd_export)

    s = ds.add_parser("show", help="render one sub-map to a PNG")
    s.add_argument("--data", required=True)
    s.add_argument("--out", required=True)
    s.add_argument("--submap", type=int, default=0)
    s.add_argument("--footprint", type=int, default=0)
    s.add_argument("--direction", type=int, default=0)
    s.set_defaults(func=cmd_show)

    t = sub.add_parser("train", help="train a neural potential model")
    t.add_argument("--variant", required=True, choices=["static_mlp", "dynamic_mlp", "gpt"])
    t.add_argument("--data", required=True, help="dataset directory")
    t.add_argument("--out", required=True, help="checkpoint file (resumed from if it exists)")
    t.add_argument("--config", default=str(DEFAULT_TRAIN_CONFIG))
    t.add_argument("--steps", type=int, help="override the number of steps")
    t.add_argument("--stage", help="a stage of the variant's recipe (e.g. speed: fine-tuning the shipped weights)")
    t.add_argument("--threads", type=int, help="override the CPU threads")
    t.add_argument("--init", help="checkpoint to start from (fine-tuning); overrides the recipe's init")
    t.add_argument("--device", default="cpu", help="cpu or cuda")
    t.add_argument("--no-resume", action="store_true", help="start afresh even if the checkpoint exists")
    t.add_argument("--strip", action="store_true", help="drop the optimizer state at the end (for shipping)")
    t.add_argument("--quiet", action="store_true")
    t.set_defaults(func=cmd_train)

    ev = sub.add_parser("evaluate", help="accuracy on the test split and the reversal stress set")
    ev.add_argument("--model", required=True)
    ev.add_argument("--data", required=True)
    ev.add_argument("--queries", type=int, default=500, help="fixed random queries per frame")
    ev.add_argument("--device", default="cpu")
    ev.add_argument("--threads", type=int, default=2)
    ev.add_argument("--out", help="write the metrics JSON here")
    ev.set_defaults(func=cmd_evaluate)

    fg = sub.add_parser("figure", help="heat maps of models next to the reference on a held-out scene")
    fg.add_argument("--models", nargs="+", required=True)
    fg.add_argument("--data", required=True)
    fg.add_argument("--out", required=True)
    fg.add_argument("--submap", type=int)
    fg.add_argument("--footprint", type=int, default=0)
    fg.set_defaults(func=cmd_figure)

    dm = sub.add_parser("demo", help="one closed-loop episode of a planner, rendered to a PNG")
    dm.add_argument("--planner", default="npfield_ros1/NPFieldDynamicMLP")
    dm.add_argument("--scenario", default="corridor_crossing")
    dm.add_argument("--seed", type=int, default=0)
    dm.add_argument("--max-time", type=float, default=60.0)
    dm.add_argument("--out", default="out/demo_episode.png")
    dm.set_defaults(func=cmd_demo)

    bg = sub.add_parser("bag", help="recorded runs (ROS 1 bags, read without ROS)").add_subparsers(dest="action",
                                                                                                 required=True)
    br = bg.add_parser("report", help="trajectory figure, re-plan animation and metrics of a recorded run")
    br.add_argument("bag", help="a bag recorded by husky_npfield.launch record:=true or make demo")
    br.add_argument("--out", default="out/bag_report")
    br.add_argument("--footprint", default="husky_folded", help="a name in config/footprints.yaml")
    br.set_defaults(func=cmd_bag_report)

    rp = sub.add_parser("replay", help="re-run a local planner on a recorded run's inputs, without a ROS master")
    rp.add_argument("bag", help="a bag recorded with record:=true (launch/record.launch) or by make demo")
    rp.add_argument("--planner", required=True, help="local planner plugin, e.g. npfield_ros1/NPFieldDynamicMLP")
    rp.add_argument("--out", help="a copy of the bag with replay/local_plan and replay/cmd_vel added")
    rp.add_argument("--report", help="directory for replay.json, replay.csv and replay.png")
    rp.add_argument("--obstacles", default="recorded", choices=["recorded", "tracker", "none"],
                    help="tracked obstacles as recorded, re-estimated by the tracker from the scans, or none")
    rp.add_argument("--global-planner", default="npfield_ros1/ThetaStar", help="plans when the bag holds no global plan")
    rp.add_argument("--planners-config", default="", help="planners YAML (default: the package's)")
    rp.add_argument("--footprint", default="husky_folded", help="a name in config/footprints.yaml")
    rp.add_argument("--ns", default="", help="robot namespace in the bag (default: found from its topics)")
    rp.add_argument("--global-frame", default="map")
    rp.add_argument("--base-frame", default="base_link", help="with a tf_prefix: husky1/base_link")
    rp.add_argument("--seed", type=int, default=0)
    rp.add_argument("--quiet", action="store_true", help="no progress bar")
    rp.set_defaults(func=cmd_replay)

    om = sub.add_parser("octomap", help="OctoMap 3-D maps (.bt, .ot)").add_subparsers(dest="action", required=True)
    op = om.add_parser("project", help="a height band of an OctoMap as a map_server map (YAML + PGM)")
    op.add_argument("file", help="OctoMap file (.bt binary or .ot full)")
    op.add_argument("--z-min", type=float, help="band bottom [m, map frame]")
    op.add_argument("--z-max", type=float, help="band top [m]")
    op.add_argument("--footprint", help="the band of a footprint in config/footprints.yaml (husky_folded, husky_arm)")
    op.add_argument("--resolution", type=float, default=0.1, help="m per cell")
    op.add_argument("--out", required=True, help="map_server YAML (the PGM is written beside it)")
    op.set_defaults(func=cmd_octomap_project)
    oi = om.add_parser("info", help="type, resolution, bounds and leaf counts of an OctoMap")
    oi.add_argument("file")
    oi.set_defaults(func=cmd_octomap_info)

    from npfield_ros1.bench import DEFAULT_PLANNERS

    bn = sub.add_parser("bench", help="closed-loop scenario benchmark").add_subparsers(dest="action", required=True)
    bs = bn.add_parser("scenarios", help="write a seeded scenario set to JSON")
    bs.add_argument("--set", required=True, help="single, multi, human or turning")
    bs.add_argument("--out", required=True, help="scenario JSON file")
    bs.add_argument("--count", type=int, help="scenes (default: the set's: 100, 50, 100, 100)")
    bs.add_argument("--seed", type=int, default=0, help="0: the report set; use others for tuning")
    bs.add_argument("--maps", nargs="+", metavar="PATH[:M_PER_PX]", help="map files added to the office and city generators")
    bs.set_defaults(func=cmd_bench_scenarios)

    bc = bn.add_parser("closed-loop", help="run planners on a scenario set (resumable)")
    bc.add_argument("--set", required=True, help="scenario JSON file (npfield bench scenarios)")
    bc.add_argument("--planners", nargs="+", default=DEFAULT_PLANNERS)
    bc.add_argument("--out", required=True, help="results directory (runs already there are kept)")
    bc.add_argument("--perception", default="tracker", choices=["tracker", "truth"])
    bc.add_argument("--latency", default="measured",
                    help="measured (each command delayed by its compute time), ignore, or a fixed delay in s (0.05)")
    bc.add_argument("--jobs", type=int, default=0, help="worker processes (0: one per core)")
    bc.add_argument("--threads", type=int, default=0, help="threads per planner (0: cores / jobs)")
    bc.add_argument("--goal-xy-tolerance", type=float, default=0.2)
    bc.add_argument("--goal-yaw-tolerance", type=float, default=0.3)
    bc.add_argument("--no-navigator", action="store_true",
                    help="call the local planner directly on the fixed global path (no re-planning, no recoveries)")
    bc.add_argument("--planners-config", default="", help="planners YAML (default: the package's)")
    bc.add_argument("--limit", type=int, help="only the first N scenes")
    bc.add_argument("--quiet", action="store_true")
    bc.set_defaults(func=cmd_bench_closed_loop)

    bf = bn.add_parser("figure", help="trajectories of every planner on one scene over the potential")
    bf.add_argument("--set", required=True)
    bf.add_argument("--scene", required=True, help="scene id, e.g. single-004")
    bf.add_argument("--results", required=True, help="results directory of npfield bench closed-loop")
    bf.add_argument("--planners", nargs="+", default=DEFAULT_PLANNERS)
    bf.add_argument("--out", required=True, help="PNG")
    bf.add_argument("--strip", help="also a five-step strip of re-plans to this PNG")
    bf.add_argument("--strip-planner", default="npfield_ros1/NPFieldGPT")
    bf.set_defaults(func=cmd_bench_figure)

    v = ds.add_parser("verify", help="check a dataset's files against its manifest")
    v.add_argument("--data", required=True)
    v.set_defaults(func=cmd_verify)
    return p


def main(argv=None) -> int:
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except NPFieldError as exc:
        # One line whatever the message holds (a YAML parser's error spans several).
        print("npfield: error: %s" % " ".join(str(exc).split()), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("npfield: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
