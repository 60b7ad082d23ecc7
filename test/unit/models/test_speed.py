"""The obstacle's speed as an input: the reference speed keeps the old behaviour, speed 0
is a standing obstacle, old checkpoints load, the shipped weights agree with the ones
trained before speeds at 0.3 m/s."""

from pathlib import Path

import numpy as np
import pytest
import torch

from npfield_ros1.config import from_dict
from npfield_ros1.models import VARIANTS as REG
from npfield_ros1.models import build_model
from npfield_ros1.models.checkpoint import load_model, read_checkpoint, save_checkpoint
from npfield_ros1.models.inference import NeuralPotential
from npfield_ros1.models.train import _init_from

from helpers import FOLDED, REPO

TINY = {
    "dynamic_mlp": {"encoder": {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}, "hidden": 32, "head_hidden": 8},
    "gpt": {"encoder": {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}, "d_model": 32, "n_layer": 1, "n_head": 2},
}
REFERENCE = Path(__file__).parent / "data" / "reference_0p3.npz"  # the pre-speed weights' predictions


def _model(variant, **over):
    torch.manual_seed(0)
    return build_model(variant, from_dict(REG[variant][1], dict(TINY[variant], **over))).eval()


def _scene():
    grid = torch.zeros(1, 50, 50, dtype=torch.int8)
    grid[0, 10:40, 35:38] = 100
    poses = torch.rand(1, 40, 3) * torch.tensor([5.0, 5.0, 6.0]) - torch.tensor([0.0, 0.0, 3.0])
    return grid, poses


@pytest.mark.parametrize("variant", list(TINY))
def test_grown_checkpoint_is_the_old_model_at_every_speed_and_trained_weights_keep_the_reference(variant, tmp_path):
    """A checkpoint from before the speed input loads as that architecture (speed ignored);
    grown into the speed-aware one (zero new weights) it predicts the same at any speed,
    and whatever the new weights, the same at the reference speed 0.3 m/s."""
    old = _model(variant, speed_input=False, speed_potentials=False)
    path = tmp_path / "old.pt"
    save_checkpoint(path, old, {"train_config": {"steps": 5}, "metrics": {"validation": {"step": 5}}})
    blob = read_checkpoint(path)
    for key in ("speed_input", "speed_potentials", "walker"):  # as written before the fields existed
        del blob["config"][key]
    torch.save(blob, path)
    loaded, _ = load_model(path)
    assert loaded.cfg.speed_input is False and loaded.cfg.speed_potentials is False
    new = _model(variant)
    hist = _init_from(new, str(path), variant, log=lambda *a: None)
    assert hist and hist[0]["steps"] == [None, 5]  # the old checkpoint's history, rebuilt
    grid, poses = _scene()
    fp = torch.ones(1, 50, 50)
    with torch.no_grad():
        enc = old.encode(grid, fp)
        ref = old.query(enc, poses, torch.tensor([[1.5, 2.0, 0.4]]))
        for v in (0.0, 0.3, 1.4):
            got = new.query(enc, poses, torch.tensor([[1.5, 2.0, 0.4, v]]))
            torch.testing.assert_close(got, ref, rtol=0, atol=1e-6)
        for name, p in new.named_parameters():
            if "speed" in name or "pot" in name:
                p.normal_(0.0, 0.5)
        at_ref = new.query(enc, poses, torch.tensor([[1.5, 2.0, 0.4, 0.3]]))
        fast = new.query(enc, poses, torch.tensor([[1.5, 2.0, 0.4, 1.4]]))
    torch.testing.assert_close(at_ref, ref, rtol=0, atol=1e-6)
    assert (fast - ref).abs().max() > 1e-3  # the speed weights do act away from 0.3


def test_inference_passes_the_speed_and_defaults_to_the_training_speed():
    npf = NeuralPotential(_model("dynamic_mlp"), threads=1)
    with torch.no_grad():
        for name, p in npf.model.named_parameters():
            if "speed" in name or "pot" in name:
                p.normal_(0.0, 0.5)
    grid = np.zeros((50, 50), np.int8)
    poses = np.array([[2.5, 2.5, 0.0], [3.5, 2.0, 1.0]])
    three = npf.encode(grid, FOLDED, [[1.5, 2.5, 0.0]]).potential(poses, jacobian=False)
    at_ref = npf.encode(grid, FOLDED, [[1.5, 2.5, 0.0, 0.3]]).potential(poses, jacobian=False)
    fast = npf.encode(grid, FOLDED, [[1.5, 2.5, 0.0, 1.4]]).potential(poses, jacobian=False)
    np.testing.assert_allclose(three, at_ref, atol=1e-7)
    assert np.abs(fast - at_ref).max() > 1e-3
    from npfield_ros1.models import ModelError

    with pytest.raises(ModelError, match="speeds must be >= 0"):
        npf.encode(grid, FOLDED, [[1.5, 2.5, 0.0, -1.0]])


def _shipped(variant):
    path = REPO / "models" / ("%s.pt" % variant)
    return NeuralPotential.load(path, threads=1)


# *_speed: the speed-aware DynamicMLP and GPT (speed inputs and walker potential offsets),
# shipped beside the defaults (README, accuracy: the defaults stay the pre-speed weights).
SHIPPED_DYNAMIC = ["dynamic_mlp", "dynamic_mlp_speed", "gpt", "gpt_speed"]


@pytest.mark.parametrize("variant", SHIPPED_DYNAMIC)
def test_shipped_weights_agree_with_the_pre_speed_weights_at_0p3(variant):
    """Same queries (walkers at 0.3 m/s, poses near their tracks) as the weights shipped
    before the speed input: mean difference within the accuracy target (0.03)."""
    ref = np.load(REFERENCE)
    npf = _shipped(variant)
    got = np.stack([npf.encode(g, FOLDED, [o]).potential(p, jacobian=False)
                    for g, o, p in zip(ref["grids"], ref["obstacles"], ref["poses"])])
    diff = np.abs(got - ref[variant.replace("_speed", "")])
    assert diff.mean() <= 0.03, diff.mean()


@pytest.mark.parametrize("variant", SHIPPED_DYNAMIC)
def test_shipped_weights_at_speed_0_predict_a_standing_obstacle(variant):
    """At 0 m/s the reference potential is the same at every step; the shipped weights'
    predictions near the walker change over the horizon by no more than the accuracy
    target (0.03 mean), far less than they do at 1.4 m/s."""
    npf = _shipped(variant)
    if not npf.model.cfg.speed_input:
        pytest.skip("the shipped %s predates the speed input" % variant)
    ref = np.load(REFERENCE)
    spread = {}
    for v in (0.0, 1.4):
        s = []
        for g, o, p in zip(ref["grids"], ref["obstacles"], ref["poses"]):
            near = np.column_stack([o[0] + np.linspace(-0.8, 0.8, 20), np.full(20, o[1]), np.linspace(-3, 3, 20)])
            near[:, :2] = np.clip(near[:, :2], 0.05, 4.95)
            y = npf.encode(g, FOLDED, [list(o[:3]) + [v]]).potential(near, jacobian=False)  # (20, H)
            s.append(np.abs(y - y[:, :1]).mean())
        spread[v] = float(np.mean(s))
    assert spread[0.0] <= 0.03 and spread[0.0] < 0.5 * spread[1.4], spread


def test_static_mlp_at_speed_0_is_the_same_at_every_step():
    """StaticMLP sees the frames: a standing walker draws the same frame H times."""
    npf = _shipped("static_mlp")
    grid = np.zeros((50, 50), np.int8)
    grid[:, 40:43] = 100
    y = npf.encode(grid, FOLDED, [[2.0, 2.5, 0.7, 0.0]]).potential([[1.5, 2.0, 0.0], [2.8, 3.0, 1.0]], jacobian=False)
    np.testing.assert_allclose(y, np.repeat(y[:, :1], y.shape[1], 1), atol=1e-6)


@pytest.mark.parametrize("variant", ["static_mlp"] + SHIPPED_DYNAMIC)
def test_each_shipped_checkpoint_runs_one_mpc_step(variant):
    from npfield_ros1.geometry import MovingObstacle, ObstacleSet
    from npfield_ros1.maps import GridMap
    from npfield_ros1.mpc import MPCConfig, NPFieldMPC

    mpc = NPFieldMPC(MPCConfig(), _shipped(variant), FOLDED)
    grid = GridMap(np.zeros((60, 100), np.int8), 0.1)
    walker = ObstacleSet([MovingObstacle(3.5, 4.6, 0.0, vx=1.2, vy=0.0)])  # in the window, beside the path
    u, traj, info = mpc.step((1.0, 3.0, 0.0, 0.0), np.array([[1.0, 3.0], [9.0, 3.0]]), grid, walker)
    assert np.all(np.isfinite(u)) and traj.shape == (MPCConfig().horizon + 1, 4)
    assert traj[-1, 0] > 1.2  # it moved towards the goal
