"""Models: shapes, exact Jacobians, multi-obstacle sums, training, checkpoints, bad input."""

import os
import subprocess
import sys

import numpy as np
import pytest
import torch
import yaml

from npfield_ros1.config import ConfigError
from npfield_ros1.dataset import DatasetConfig, generate
from npfield_ros1.models import ModelError, build_model
from npfield_ros1.models.checkpoint import load_model, read_checkpoint
from npfield_ros1.models.evaluate import comparison_figure, evaluate, format_table
from npfield_ros1.models.inference import NeuralPotential
from npfield_ros1.models.train import load_train_config, train

from helpers import ARM, FOLDED

TINY = {
    "static_mlp": {"encoder": {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}, "hidden": 32, "layers": 2},
    "dynamic_mlp": {"encoder": {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}, "hidden": 32, "head_hidden": 8},
    "gpt": {"encoder": {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}, "d_model": 32, "n_layer": 1, "n_head": 2},
}
VARIANTS = list(TINY)


@pytest.fixture(scope="module")
def tiny_data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("models")
    fp = tmp / "footprints.yaml"
    fp.write_text(yaml.safe_dump({"footprints": {"husky_folded": FOLDED, "husky_arm": ARM}}))
    cfg = DatasetConfig.from_yaml(_write(tmp / "d.yaml", {
        "seed": 3, "num_submaps": 8, "stress_submaps": 2, "workers": 1, "footprints_file": str(fp),
        "obstacle_speeds": {"values": [0.0, 0.3], "weights": [0.3, 0.3], "uniform": [0.0, 1.5]},
        "sources": [{"kind": "office", "count": 1, "size_m": 10.0}, {"kind": "city", "count": 1, "size_m": 10.0}]}))
    generate(cfg, tmp / "data", progress=False)
    recipe = {"common": {"steps": 12, "batch_frames": 4, "queries_per_frame": 16, "val_every": 6, "val_frames": 4,
                         "warmup": 2, "threads": 1}}
    recipe.update({v: {"model": TINY[v]} for v in VARIANTS})
    return tmp / "data", _write(tmp / "train.yaml", recipe), tmp


def _write(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def trained(tiny_data):
    data, recipe, tmp = tiny_data
    out = {}
    for v in VARIANTS:
        cfg, over = load_train_config(recipe, v)
        train(v, data, tmp / ("%s.pt" % v), cfg, over, progress=False, log=lambda *a: None)
        out[v] = tmp / ("%s.pt" % v)
    return out


@pytest.mark.parametrize("variant", VARIANTS)
def test_forward_shapes_and_range(variant):
    from npfield_ros1.config import from_dict
    from npfield_ros1.models import VARIANTS as REG

    m = build_model(variant, from_dict(REG[variant][1], TINY[variant]))
    grid = torch.zeros(3, 50, 50, dtype=torch.int8)
    grid[:, 20:25, 10:40] = 100
    pred, logits = m(grid, torch.ones(3, 50, 50), torch.rand(3, 7, 3) * 5, torch.rand(3, 3))
    assert pred.shape == ((3, 7, 1) if variant == "static_mlp" else (3, 7, 10))
    assert logits.shape == (3, 50, 50)
    # The head squashes into (0, 1); what can fail is a dead or constant network.
    assert torch.isfinite(pred).all() and float(pred.std()) > 1e-4


@pytest.mark.parametrize("variant", VARIANTS)
def test_inference_api_exact_jacobian(trained, variant):
    npf = NeuralPotential.load(trained[variant], threads=1)
    grid = np.zeros((50, 50), np.int8)
    grid[:, 30:33] = 100
    ctx = npf.encode(grid, FOLDED, [[1.0, 2.0, 0.3]])
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(0.5, 4.5, 10), rng.uniform(0.5, 4.5, 10), rng.uniform(-3, 3, 10)])
    vals, jac = ctx.potential(poses)
    assert vals.shape == (10, 10) and jac.shape == (10, 10, 3)
    # Reference Jacobian: autograd per pose through the same context.
    for n in (0, 7):
        def f(p):
            return ctx._all_steps(p[None].float())[0]

        ref = torch.autograd.functional.jacobian(f, torch.tensor(poses[n], dtype=torch.float32))
        np.testing.assert_allclose(jac[n], ref.numpy(), atol=1e-5)
    sv, sj = ctx.stage_potential(poses)
    np.testing.assert_allclose(sv, vals[np.arange(10), np.arange(10)], atol=1e-6)
    np.testing.assert_allclose(sj, jac[np.arange(10), np.arange(10)], atol=1e-5)
    np.testing.assert_allclose(ctx.potential(poses, jacobian=False), vals, atol=1e-6)


@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("legacy", [False, True])
def test_query_jacobian_equals_autograd(variant, legacy):
    """query_jacobian (the hand-written forward mode of DynamicMLP and GPT: probes, bilinear
    sampling, border clamping, GELU, parallel heads, LayerNorm, causal attention; one
    reverse pass for StaticMLP) against autograd's full Jacobian, in float64, including poses past the window edge;
    ``legacy`` is the single-probe architecture without the distance channel."""
    from torch.autograd.functional import jacobian
    from npfield_ros1.config import from_dict
    from npfield_ros1.models import VARIANTS as REG

    over = dict(TINY[variant])
    if legacy:
        over["encoder"] = dict(over["encoder"], sdf_input=False, probe_x=[0.0], probe_y=[0.0])
    torch.manual_seed(0)
    m = build_model(variant, from_dict(REG[variant][1], over))
    with torch.no_grad():  # the speed inputs' weights start at zero: give them values to differentiate
        for name, p in m.named_parameters():
            if "speed" in name or "pot" in name:
                p.normal_(0.0, 0.5)
    grid = torch.zeros(2, 50, 50, dtype=torch.int8)
    grid[:, 10:20, 5:8] = 100
    grid[1, 30:45, 30:33] = 100
    with torch.no_grad():
        enc = {k: v.double() for k, v in m.encode(grid, torch.ones(2, 50, 50)).items()}
    m = m.double()
    poses = torch.rand(2, 7, 3, dtype=torch.float64) * torch.tensor([5.4, 5.4, 7.0]) - torch.tensor([0.2, 0.2, 3.5])
    obs = torch.tensor([[1.0, 2.0, 0.3, 1.2], [3.0, 4.0, -2.0, 0.0]], dtype=torch.float64)  # x, y, heading, speed
    with torch.no_grad():
        y, jac = m.query_jacobian(enc, poses, obs)
    full = jacobian(lambda p: m.query(enc, p, obs), poses)  # (2, 7, H, 2, 7, 3)
    ref = torch.stack([torch.stack([full[b, q, :, b, q] for q in range(7)]) for b in range(2)])
    torch.testing.assert_close(y, m.query(enc, poses, obs).detach(), rtol=0, atol=1e-12)
    torch.testing.assert_close(jac, ref, rtol=0, atol=1e-12)
    assert ref.abs().max() > 1e-4  # a Jacobian that is not trivially zero



@pytest.mark.parametrize("variant", ["dynamic_mlp", "gpt"])
@pytest.mark.parametrize("speed", [False, True])
def test_query_stage_is_the_diagonal(variant, speed):
    """query_stage (pose k at step k: DynamicMLP runs head k alone on pose k) and its
    forward-mode Jacobian equal the diagonal of query and query_jacobian, in float64."""
    from npfield_ros1.config import from_dict
    from npfield_ros1.models import VARIANTS as REG

    torch.manual_seed(1)
    m = build_model(variant, from_dict(REG[variant][1], dict(TINY[variant], speed_input=speed, speed_potentials=speed)))
    with torch.no_grad():
        for name, p in m.named_parameters():
            if "speed" in name or "pot" in name:
                p.normal_(0.0, 0.5)
    grid = torch.zeros(3, 50, 50, dtype=torch.int8)
    grid[:, 10:20, 5:8] = 100
    with torch.no_grad():
        enc = {k: v.double() for k, v in m.encode(grid, torch.ones(3, 50, 50)).items()}
    m = m.double()
    h = m.cfg.horizon
    poses = torch.rand(3, h, 3, dtype=torch.float64) * torch.tensor([5.0, 5.0, 6.0]) - torch.tensor([0.0, 0.0, 3.0])
    obs = torch.tensor([[1.0, 2.0, 0.3, 1.2], [3.0, 4.0, -2.0, 0.0], [4.0, 1.0, 2.0, 0.8]], dtype=torch.float64)
    k = torch.arange(h)
    with torch.no_grad():
        full = m.query(enc, poses, obs)  # (3, H, H)
        torch.testing.assert_close(m.query_stage(enc, poses, obs), full[:, k, k], rtol=0, atol=1e-12)
        if hasattr(m, "query_stage_jacobian"):
            y, jac = m.query_jacobian(enc, poses, obs)  # (3, H, H), (3, H, H, 3)
            ys, js = m.query_stage_jacobian(enc, poses, obs)
            torch.testing.assert_close(ys, y[:, k, k], rtol=0, atol=1e-12)
            torch.testing.assert_close(js, jac[:, k, k], rtol=0, atol=1e-12)
            assert js.abs().max() > 1e-4


def test_multiple_obstacles_sum_over_nearest(trained):
    npf = NeuralPotential.load(trained["dynamic_mlp"], threads=1, max_obstacles=2)
    grid = np.zeros((50, 50), np.int8)
    a, b, far = [1.0, 1.0, 0.0], [3.0, 3.5, 1.0], [4.9, 0.1, 0.0]
    poses = np.array([[2.5, 2.5, 0.0], [1.5, 3.0, 1.0]])
    both = npf.encode(grid, FOLDED, [a, b, far])  # far is the third nearest: dropped
    assert both.states.shape[0] == 2
    m = npf.model
    with torch.no_grad():
        frame = npf._render(grid.copy(), npf._obstacles([a, b]), [0])  # (1, S, S)
        enc = m.encode(torch.from_numpy(frame), torch.from_numpy(npf._footprint(FOLDED))[None])
        p = torch.tensor(poses, dtype=torch.float32)[None]
        want = sum(m.query(enc, p, torch.tensor([s], dtype=torch.float32))[0] for s in (b, a))
    np.testing.assert_allclose(both.potential(poses, jacobian=False), want.numpy(), atol=1e-6)
    none = npf.encode(grid, FOLDED, None)
    assert none.potential(poses, jacobian=False).shape == (2, 10)


def test_static_frames_encoded_once_each(trained):
    # A walker leaving the window part-way: the frames after it are the bare map, shared.
    npf = NeuralPotential.load(trained["static_mlp"], threads=1)
    grid = np.zeros((50, 50), np.int8)
    grid[:, 40:43] = 100
    ctx = npf.encode(grid, FOLDED, [[4.2, 2.5, 0.0, 0.5]])
    m = npf.model
    with torch.no_grad():
        frames = np.concatenate([npf._render(grid, npf._obstacles([[4.2, 2.5, 0.0, 0.5]]), [k]) for k in range(1, 11)])
        assert len(np.unique(frames.reshape(10, -1), axis=0)) < 10
        fps = np.broadcast_to(npf._footprint(FOLDED), frames.shape).copy()
        enc = m.encode(torch.from_numpy(frames), torch.from_numpy(fps))
        p = torch.tensor([[2.0, 2.5, 0.0], [3.5, 1.0, 1.0]], dtype=torch.float32)
        want = m.query(enc, p[None].expand(10, -1, -1))[..., 0].T
    np.testing.assert_allclose(ctx.potential(p.numpy(), jacobian=False), want.numpy(), atol=1e-5)


def test_bad_inference_inputs(trained):
    npf = NeuralPotential.load(trained["gpt"], threads=1)
    grid = np.zeros((50, 50), np.int8)
    ctx = npf.encode(grid, FOLDED, [])
    with pytest.raises(ModelError, match="NaN"):
        ctx.potential([[1.0, float("nan"), 0.0]])
    with pytest.raises(ModelError, match="outside the 5.0 m window"):
        ctx.potential([[1.0, 5.5, 0.0]])
    with pytest.raises(ModelError, match="shape"):
        npf.encode(np.zeros((40, 50), np.int8), FOLDED)
    with pytest.raises(ModelError, match="dtype"):
        npf.encode(np.zeros((50, 50), np.float32), FOLDED)
    with pytest.raises(ModelError, match="empty"):
        npf.encode(grid, np.zeros((50, 50), np.uint8))
    with pytest.raises(ModelError, match="NaN"):
        npf.encode(grid, FOLDED, [[1.0, 1.0, float("inf")]])


def test_checkpoint_errors(trained, tmp_path):
    with pytest.raises(ModelError, match="variant 'gpt', expected 'static_mlp'"):
        load_model(trained["gpt"], "static_mlp")
    raw = trained["dynamic_mlp"].read_bytes()
    cut = tmp_path / "cut.pt"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ModelError, match="cut.pt: not a readable checkpoint"):
        load_model(cut)
    blob = read_checkpoint(trained["dynamic_mlp"])
    blob["config"]["hidden"] = 64  # the stored weights are 32 wide
    torch.save(blob, tmp_path / "wrong.pt")
    with pytest.raises(ModelError, match="weights do not fit the dynamic_mlp architecture"):
        load_model(tmp_path / "wrong.pt")
    blob = read_checkpoint(trained["gpt"])
    assert blob["dataset"]["counts"]["submaps"] == 8 and "validation" in blob["metrics"]
    assert blob["config"]["d_model"] == 32


def test_training_is_seeded_and_resumable(tiny_data, tmp_path):
    data, recipe, _ = tiny_data
    cfg, over = load_train_config(recipe, "dynamic_mlp")
    cfg.steps = 6
    train("dynamic_mlp", data, tmp_path / "a.pt", cfg, over, progress=False, log=lambda *a: None)
    train("dynamic_mlp", data, tmp_path / "b.pt", cfg, over, progress=False, log=lambda *a: None)
    sa, sb = (read_checkpoint(tmp_path / p)["state_dict"] for p in ("a.pt", "b.pt"))
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    cfg.steps = 12
    logs = []
    train("dynamic_mlp", data, tmp_path / "a.pt", cfg, over, progress=False, log=logs.append)
    assert any("resuming" in line and "step 6" in line for line in logs)
    st = read_checkpoint(tmp_path / "a.pt")["train_state"]
    assert st["step"] == 12 and len(st["history"]) == 2
    # Each run that wrote the weights is recorded, with its config and step range, and the
    # record survives stripping the training state (what ships).
    from npfield_ros1.models.train import strip_train_state

    strip_train_state(tmp_path / "a.pt")
    blob = read_checkpoint(tmp_path / "a.pt")
    assert "train_state" not in blob
    assert [r["steps"] for r in blob["history"]] == [[0, 6], [6, 12]]
    assert blob["history"][1]["resumed"] and blob["history"][1]["train_config"]["steps"] == 12
    gcfg, gover = load_train_config(recipe, "gpt")
    with pytest.raises(ModelError, match="not a resumable gpt checkpoint"):
        train("gpt", data, tmp_path / "a.pt", gcfg, gover, progress=False)


def test_training_reduces_error(tiny_data, tmp_path):
    data, recipe, _ = tiny_data
    cfg, over = load_train_config(recipe, "dynamic_mlp")
    cfg.steps, cfg.val_every, cfg.lr, cfg.batch_frames, cfg.queries_per_frame = 1, 1, 3e-3, 8, 64
    train("dynamic_mlp", data, tmp_path / "s.pt", cfg, over, progress=False, log=lambda *a: None)
    before = evaluate(tmp_path / "s.pt", data, queries=50, threads=1)["test"]["mae"]
    cfg.steps, cfg.val_every = 120, 60
    train("dynamic_mlp", data, tmp_path / "s.pt", cfg, over, progress=False, log=lambda *a: None)
    after = evaluate(tmp_path / "s.pt", data, queries=50, threads=1)["test"]["mae"]
    assert after < 0.7 * before, (before, after)


@pytest.mark.parametrize("dynamic", [True, False])
def test_sampler_targets_are_the_stored_labels(tiny_data, dynamic):
    from npfield_ros1.dataset import PotentialDataset
    from npfield_ros1.models.data import BatchSampler

    ds = PotentialDataset(tiny_data[0])
    cells, ps = np.array([0, 77, 1234, 2499]), np.array([0, 3, 9, 5])
    for stress in (False, True):
        s = BatchSampler(ds, "test", dynamic, 0, stress=stress)
        i = int(s.ids[0])
        labels = ds.stress("labels", i) if stress else ds.labels(i)
        v0 = 0 if stress else 1
        if dynamic:
            target = s.frame(i, 2, 1, cells, ps)[4]
            want = labels[v0 + 20:v0 + 30, 1][:, cells, ps].T
        else:
            target = s.frame(i, 2, 1, cells, ps, step=4)[4]
            want = labels[v0 + 23, 1][cells, ps][:, None]
        np.testing.assert_allclose(target, want, atol=1e-7)


def test_sampler_near_dynamic_share(tiny_data):
    from npfield_ros1.dataset import PotentialDataset
    from npfield_ros1.models.data import BatchSampler

    ds = PotentialDataset(tiny_data[0])
    uniform = BatchSampler(ds, "train", True, 0).sample(60, 40)
    near = BatchSampler(ds, "train", True, 0, near_dynamic=0.5).sample(60, 40)
    # dist is the query's distance to the obstacle at each step: the redrawn share lies
    # within near_radius (1.25 m) of some step's position; "absent" frames have dist = inf
    share = [(b["dist"].min(-1).values < 1.25).float().mean().item() for b in (uniform, near)]
    assert share[1] >= share[0] + 0.3, share
    # with a share of 1 every cell is redrawn near the track
    s = BatchSampler(ds, "train", True, 0, near_dynamic=1.0)
    cells = s._near_track(int(s.ids[0]), 1, np.zeros(8, dtype=np.int64))
    track = np.asarray(ds.get("obstacles", int(s.ids[0]))[1])[1:, :2]
    d = np.sqrt(((s.xy[cells][:, None] - track[None]) ** 2).sum(-1)).min(1)
    assert track.size > 0 and (d < 1.25).all()
    with pytest.raises(ModelError):
        BatchSampler(ds, "train", True, 0, near_dynamic=1.5)


def test_evaluate_and_figure(trained, tiny_data, tmp_path):
    data = tiny_data[0]
    res = [evaluate(trained[v], data, queries=20, threads=1) for v in VARIANTS]
    for r in res:
        assert len(r["test"]["mae_per_step"]) == 10 and r["test"]["mae"] > 0 and "stress" in r
    assert "| gpt | stress |" in format_table(res)
    png = comparison_figure([trained[v] for v in VARIANTS], data, tmp_path / "cmp.png")
    assert png.stat().st_size > 1000


def test_torchrun_two_cpu_processes(tiny_data, tmp_path):
    data, recipe, _ = tiny_data
    torchrun = os.path.join(os.path.dirname(sys.executable), "torchrun")
    out = tmp_path / "ddp.pt"
    r = subprocess.run([torchrun, "--nproc_per_node=2", "--master_port=29517", "-m", "npfield_ros1.cli", "train",
                        "--variant", "dynamic_mlp", "--data", str(data), "--out", str(out), "--config", str(recipe),
                        "--steps", "6", "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert read_checkpoint(out)["train_state"]["step"] == 6


def test_train_config_validation(tmp_path):
    p = _write(tmp_path / "t.yaml", {"common": {"steps": 0}})
    with pytest.raises(ConfigError, match="steps"):
        load_train_config(p, "gpt")
    with pytest.raises(ConfigError, match="near_dynamic"):
        load_train_config(_write(tmp_path / "n.yaml", {"gpt": {"near_dynamic": -0.1}}), "gpt")
    staged = _write(tmp_path / "s.yaml", {"common": {"steps": 10}, "gpt": {"lr": 0.001, "stages": {
        "speed": {"steps": 3, "init": "old.pt", "freeze": ["map_enc"], "model": {"d_model": 32}}}}})
    cfg, over = load_train_config(staged, "gpt", "speed")
    assert (cfg.steps, cfg.lr, cfg.init, cfg.freeze, over) == (3, 0.001, "old.pt", ["map_enc"], {"d_model": 32})
    assert load_train_config(staged, "gpt")[0].steps == 10
    with pytest.raises(ConfigError, match="no stage 'fast'"):
        load_train_config(staged, "gpt", "fast")
    with pytest.raises(ModelError, match="unknown model variant"):
        build_model("transformer")
