"""The CasADi export of NPField-DynamicMLP equals the PyTorch model (values and gradients)."""

import numpy as np
import casadi as ca
import pytest

from npfield_ros1.models.checkpoint import load_model
from npfield_ros1.mpc import MPCError
from npfield_ros1.mpc.export import export_dynamic_mlp, replan_inputs

from helpers import FOLDED, REPO


def _check_export(model):
    from npfield_ros1.models.inference import NeuralPotential

    npf = NeuralPotential(model, threads=1)
    grid = np.zeros((50, 50), np.int8)
    grid[10:40, 32:35] = 100
    obstacle = [1.2, 3.5, -0.7] + ([1.1] if model.cfg.speed_input else [])  # a walker at 1.1 m/s
    ctx_t = npf.encode(grid, FOLDED, [obstacle])
    f = export_dynamic_mlp(model)
    inputs = replan_inputs(model, ctx_t.enc, obstacle)  # ctx, fmap, sdf
    pose = ca.MX.sym("p", 3)

    def call(p):
        return f(p, *inputs, obstacle)

    jac_f = ca.Function("jf", [pose], [ca.jacobian(call(pose), pose)])
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(0.05, 4.95, 12), rng.uniform(0.05, 4.95, 12), rng.uniform(-3, 3, 12)])
    poses[0, :2] = [0.03, 4.97]  # the border-padding region of grid_sample (off the 0.1 m kink at 0.05)
    vals, jac = ctx_t.potential(poses)
    for p, v, j in zip(poses, vals, jac):
        np.testing.assert_allclose(np.array(call(p)).ravel(), v, atol=1e-5)
        np.testing.assert_allclose(np.array(jac_f(p)), j, atol=1e-5, rtol=1e-5)  # torch is float32


def test_export_matches_torch_values_and_gradients():
    """The shipped weights."""
    _check_export(load_model(REPO / "models" / "dynamic_mlp.pt", "dynamic_mlp")[0])


@pytest.mark.parametrize("legacy", [False, True])
def test_export_matches_torch_for_both_architectures(legacy):
    """Footprint probes with the distance channel and the walker's potential offsets, and
    the single-probe form without them."""
    import torch
    from npfield_ros1.config import from_dict
    from npfield_ros1.models import DynamicMLPConfig, build_model

    enc = {"channels": 16, "map_embed": 16, "fp_embed": 8, "fourier": 2}
    if legacy:
        enc.update(sdf_input=False, probe_x=[0.0], probe_y=[0.0])
    torch.manual_seed(1)
    model = build_model("dynamic_mlp", from_dict(DynamicMLPConfig, {"encoder": enc, "hidden": 32, "head_hidden": 8,
                                                                      "speed_potentials": not legacy}))
    with torch.no_grad():  # the speed inputs' weights start at zero: give them values to export
        for name, p in model.named_parameters():
            if "speed" in name or "pot" in name:
                p.normal_(0.0, 0.5)
    _check_export(model)


def test_export_rejects_other_variants():
    from npfield_ros1.config import from_dict
    from npfield_ros1.models import GPTConfig, build_model

    with pytest.raises(MPCError, match="DynamicMLP only"):
        export_dynamic_mlp(build_model("gpt", from_dict(GPTConfig, {"d_model": 16, "n_layer": 1, "n_head": 2})))
