"""The benchmark end to end on two small scenes and two planners, resumed after an
interruption, with every output written."""

import csv
import dataclasses
import json

import numpy as np
import pytest

from npfield_ros1.bench import BenchError
from npfield_ros1.bench.runner import BenchConfig, run_benchmark
from npfield_ros1.bench.scenes import Scene
from npfield_ros1.sim.walkers import WalkerConfig


def _room(path):
    """An 8 x 4 m walled room as a MovingAI map (0.1 m cells)."""
    rows = ["@" * 80] + ["@" + "." * 78 + "@" for _ in range(38)] + ["@" * 80]
    path.write_text("type octile\nheight 40\nwidth 80\nmap\n" + "\n".join(rows) + "\n")
    return {"file": str(path), "image_resolution": 0.05, "crop": [0, 0, 40, 80]}


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    room = _room(tmp_path_factory.mktemp("maps") / "room.map")
    # The walker crosses the route about when the robot gets there (~6 s).
    walker = WalkerConfig(waypoints=[[3.5, 0.6], [3.5, 3.4]], speed=0.3, mode="once", start_delay=1.5)
    return [Scene("t-000", "t", 0, room, [1.0, 2.0, 0.0], [4.5, 2.0, 0.0], [], max_time=15.0),
            Scene("t-001", "t", 0, room, [1.0, 2.0, 0.0], [4.5, 2.0, 0.0], [walker], max_time=15.0)]


def test_benchmark_end_to_end_and_resume(scenes, tmp_path):
    planners = ["npfield_ros1/NPFieldDynamicMLP", "npfield_ros1/CIAOStar"]
    cfg = BenchConfig(jobs=1, threads=1, perception="tracker")
    s1 = run_benchmark(scenes, planners, tmp_path, cfg, progress=False)
    runs = sorted(tmp_path.glob("runs/*/*.json"))
    assert len(runs) == 4
    rec = json.loads(runs[0].read_text())
    assert {"outcome", "safety_distance", "smoothness", "aol", "latencies_ms", "trajectory"} <= set(rec)
    assert set(s1["planners"]) == set(planners)
    # Interrupted: one run lost. The rerun makes that one only and keeps the others.
    lost = tmp_path / "runs" / "npfield_ros1__CIAOStar" / "t-001.json"
    lost.unlink()
    mtimes = {p: p.stat().st_mtime_ns for p in tmp_path.glob("runs/*/*.json")}
    s2 = run_benchmark(scenes, planners, tmp_path, cfg, progress=False)
    assert lost.exists()
    assert all(p.stat().st_mtime_ns == m for p, m in mtimes.items())
    assert s2["planners"]["npfield_ros1/NPFieldDynamicMLP"] == s1["planners"]["npfield_ros1/NPFieldDynamicMLP"]
    rows = list(csv.DictReader(open(tmp_path / "runs.csv")))
    assert len(rows) == 4 and {r["planner"] for r in rows} == set(planners)
    table = (tmp_path / "table.md").read_text()
    assert "NPFieldDynamicMLP" in table and "safety distance" in table
    from npfield_ros1.bench.figures import episode_figure

    png = episode_figure(scenes[1], tmp_path, planners, tmp_path / "fig.png")
    assert png.stat().st_size > 10000
    # Other settings are never mixed into the same directory.
    with pytest.raises(BenchError, match="perception"):
        run_benchmark(scenes, planners, tmp_path, BenchConfig(jobs=1, threads=1, perception="truth"), progress=False)


def test_same_seed_same_run(scenes, tmp_path):
    """With compute time ignored and true states, a run is deterministic (MPPI samples
    with a seeded torch generator)."""
    cfg = BenchConfig(jobs=1, threads=1, perception="truth", latency="ignore")
    short = [dataclasses.replace(scenes[1], max_time=8.0)]  # the walker's crossing included
    a = run_benchmark(short, ["npfield_ros1/MPPI"], tmp_path / "a", cfg, progress=False)
    b = run_benchmark(short, ["npfield_ros1/MPPI"], tmp_path / "b", cfg, progress=False)
    ta = json.loads((tmp_path / "a" / "runs" / "npfield_ros1__MPPI" / "t-001.json").read_text())["trajectory"]
    tb = json.loads((tmp_path / "b" / "runs" / "npfield_ros1__MPPI" / "t-001.json").read_text())["trajectory"]
    assert np.array_equal(ta, tb)
    assert a["planners"]["npfield_ros1/MPPI"]["success_rate"] == b["planners"]["npfield_ros1/MPPI"]["success_rate"]
