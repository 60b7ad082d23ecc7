"""npfield replay on a small recorded run (bag_helpers.write_nav_bag: an 8 x 6 m room, the
robot driving east at 0.3 m/s, a walker crossing ahead): the same bit for bit twice, the
replay's bag holds the input and replay/local_plan, replay/cmd_vel; a cut bag replays
its readable part and says what it skipped; missing inputs and unknown types are named."""

import json

import numpy as np
import pytest

from npfield_ros1.bag import BagError, read_run
from npfield_ros1.bag.replay import COLUMNS, ReplayConfig, replay
from npfield_ros1.bag.stream import BagStream
from npfield_ros1.cli import main

from bag_helpers import SPEED, write_nav_bag

PLANNER = "npfield_ros1/NPFieldDynamicMLP"


def _counts(path):
    with BagStream(path) as b:
        out = {}
        for c in b.connections:
            out[c.topic] = out.get(c.topic, 0) + b.counts.get(c.id, 0)
        return out


@pytest.fixture(scope="module")
def run_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("replay") / "run.bag"
    write_nav_bag(path)  # 16 control cycles, the first one PLANNING
    return path


@pytest.fixture(scope="module")
def replayed(run_bag):
    out = run_bag.parent / "replayed.bag"
    return replay(run_bag, ReplayConfig(planner=PLANNER), out_bag=out, report_dir=run_bag.parent / "report"), out


def test_the_recorded_inputs_reach_the_planner(replayed):
    r, _ = replayed
    assert r.instants == 16 and r.rows.shape == (15, len(COLUMNS)) and dict(r.skipped) == {"recorded state PLANNING": 1}
    col = {c: r.rows[:, i] for i, c in enumerate(COLUMNS)}
    np.testing.assert_allclose(col["x"], 1.0 + SPEED * (0.15 + 0.1 * np.arange(15)), atol=1e-9)  # tf's pose
    np.testing.assert_allclose(col["w_recorded"], 0.01 * np.arange(1, 16), atol=1e-12)  # the cmd_vel of each cycle
    assert np.all(col["obstacles"] == 1)  # the recorded walker, fresh at every instant
    assert np.all(col["v"] > 0.1)  # it drives on along the recorded plan
    assert np.all((col["clearance_static"] > 0.3) & (col["clearance_static"] < 2.0))
    assert np.all(np.isfinite(col["clearance_obstacles"]))
    assert r.notes == [] and not r.spans


def test_each_cycle_is_compared_with_its_own_command(tmp_path):
    """The recorder reads cmd_vel and ~stats on two connections: where a cycle's ~stats came
    first (the first CONTROLLING cycle among them), the cycle still gets its own command."""
    path = tmp_path / "run.bag"
    write_nav_bag(path, stats_first={1, 4, 5, 9})
    r = replay(path, ReplayConfig(planner=PLANNER))
    np.testing.assert_allclose(r.rows[:, COLUMNS.index("w_recorded")], 0.01 * np.arange(1, 16), atol=1e-12)


def test_the_report(replayed, run_bag):
    r, out = replayed
    rep = run_bag.parent / "report"
    m = json.loads((rep / "replay.json").read_text())
    assert m["replayed"] == 15 and m["planner"] == PLANNER and m["out_bag"] == str(out)
    assert m["replan_ms"]["median"] > 0 and m["replan_recorded_ms"]["median"] == 20.0
    assert 0 < m["command_difference"]["rms_v_mps"] < 0.2 and m["command_difference"]["compared"] == 15
    assert m["predicted_clearance_m"]["min"] > 0 and m["instants_per_s"] > 0
    assert len((rep / "replay.csv").read_text().splitlines()) == 16
    assert (rep / "replay.png").stat().st_size > 1000
    assert not list(rep.glob(".*partial*")) and not list(out.parent.glob(".*partial*"))


def test_the_replay_bag_is_the_input_plus_the_replayed_topics(replayed, run_bag):
    r, out = replayed
    before, after = _counts(run_bag), _counts(out)
    assert after == dict(before, **{"/replay/local_plan": 15, "/replay/cmd_vel": 15})
    from npfield_ros1.bag import typestore

    store = typestore()
    with BagStream(out) as b:
        conns = [c for c in b.connections if c.topic.startswith("/replay/")]
        msgs = {c.topic: [] for c in conns}
        for c, t, raw in b.messages(conns):
            msgs[c.topic].append(store.deserialize_ros1(raw, c.msgtype))
    v = [m.linear.x for m in msgs["/replay/cmd_vel"]]
    np.testing.assert_array_equal(v, r.rows[:, COLUMNS.index("v")])
    plan = msgs["/replay/local_plan"][0]
    assert plan.header.frame_id == "map" and len(plan.poses) == 10  # the MPC's horizon
    assert plan.poses[0].pose.position.x > r.rows[0, COLUMNS.index("x")]
    assert read_run(out).local_plans == []  # the run's report does not take the replay's plans for the run's


def test_a_second_replay_is_the_same_bit_for_bit(replayed, run_bag):
    a, out_a = replayed
    out_b = run_bag.parent / "again.bag"
    b = replay(run_bag, ReplayConfig(planner=PLANNER), out_bag=out_b)
    keep = [i for i, c in enumerate(COLUMNS) if c != "replan_s"]  # measured times differ
    np.testing.assert_array_equal(a.rows[:, keep], b.rows[:, keep])
    assert a.statuses == b.statuses
    assert out_a.read_bytes() == out_b.read_bytes()


def test_a_cut_bag_replays_its_readable_part(tmp_path, capsys):
    whole = tmp_path / "whole.bag"
    write_nav_bag(whole, chunk_threshold=16384)
    data = whole.read_bytes()
    cut = tmp_path / "cut.bag"
    cut.write_bytes(data[:len(data) * 6 // 10])
    rc = main(["replay", str(cut), "--planner", PLANNER, "--quiet", "--report", str(tmp_path / "rep")])
    err = capsys.readouterr().err
    assert rc == 0
    assert "warning" in err and "skipped from" in err and "to the end of the recording" in err
    m = json.loads((tmp_path / "rep" / "replay.json").read_text())
    assert 0 < m["replayed"] < 15 and len(m["skipped_spans"]) == 1
    assert any("index is missing or damaged" in n for n in m["notes"])


def test_missing_inputs_are_named(tmp_path, capsys):
    path = tmp_path / "no_obstacles.bag"
    write_nav_bag(path, seconds=0.3, obstacles=False)
    with pytest.raises(BagError, match=r"missing the tracked obstacles \(/obstacles; --obstacles tracker"):
        replay(path, ReplayConfig(planner=PLANNER))
    assert main(["replay", str(path), "--planner", PLANNER, "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("npfield: error: ") and "/obstacles" in err and len(err.splitlines()) == 1


def test_an_unknown_message_type_is_named(run_bag, tmp_path):
    from rosbags.rosbag1 import Writer

    odd = tmp_path / "odd.bag"
    with BagStream(run_bag) as b, Writer(odd) as w:
        conns = {}
        for c in b.connections:
            if c.topic == "/obstacles":  # a type with no definition in the bag
                conns[c.id] = w.add_connection(c.topic, "foo_msgs/msg/Bar", msgdef="", md5sum="0" * 32)
            else:
                conns[c.id] = w.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data, md5sum=c.digest)
        for c, t, raw in b.messages():
            w.write(conns[c.id], t, raw)
    with pytest.raises(BagError, match="/obstacles: unknown message type foo_msgs/msg/Bar"):
        replay(odd, ReplayConfig(planner=PLANNER))


def test_without_costmaps_stats_or_plans(tmp_path):
    """A bag of another stack: cmd_vel as the control instants, the map as the grid, the
    global plan made by Theta* from the recorded goal."""
    path = tmp_path / "plain.bag"
    write_nav_bag(path, seconds=0.8, costmaps=False, stats=False, plan=False)
    r = replay(path, ReplayConfig(planner=PLANNER))
    assert r.instants == 9 and len(r.rows) == 9
    assert np.all(np.isnan(r.rows[:, COLUMNS.index("replan_recorded_s")]))
    assert np.all(r.rows[:, COLUMNS.index("v")] > 0.1)
    assert any("static map only" in n for n in r.notes) and any("re-planned" in n for n in r.notes)


def test_the_tracker_estimates_the_walker_from_the_scans(tmp_path):
    path = tmp_path / "scans.bag"
    write_nav_bag(path, seconds=1.0, obstacles=False, scans=True)
    r = replay(path, ReplayConfig(planner=PLANNER, obstacles="tracker"))
    n = r.rows[:, COLUMNS.index("obstacles")]
    assert n[0] == 0 and n[-1] == 1  # confirmed after its third scan, then tracked
