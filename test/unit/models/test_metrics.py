"""The evaluation metrics (MAE, RMSE, near-obstacle and near-dynamic-obstacle MAE, MAE per
step) of a constant predictor on a tiny dataset, against the same numbers computed here
from the stored labels, sub-maps and obstacle tracks by brute force."""

import numpy as np
import pytest
import torch
import yaml

from npfield_ros1.dataset import DatasetConfig, PotentialDataset, generate
from npfield_ros1.models.evaluate import NEAR_M, evaluate_split

from helpers import ARM, FOLDED

C = 0.3  # the constant prediction
QUERIES = 40


class ConstantPredictor(torch.nn.Module):
    """Predicts C for every query and step: its errors are |C - J|, nothing learned in between.
    ``dynamic`` picks the evaluation's path: one pass over H outputs, or H frames of one output."""

    def __init__(self, dynamic: bool, horizon: int):
        super().__init__()
        self.dynamic, self.h = dynamic, horizon

    def encode(self, grid, fp):
        return grid

    def query(self, enc, poses, obs=None):
        return torch.full(poses.shape[:2] + ((self.h if self.dynamic else 1),), C)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("metrics")
    (tmp / "footprints.yaml").write_text(yaml.safe_dump({"footprints": {"husky_folded": FOLDED, "husky_arm": ARM}}))
    (tmp / "d.yaml").write_text(yaml.safe_dump({
        "seed": 5, "num_submaps": 7, "stress_submaps": 1, "workers": 1, "footprints_file": str(tmp / "footprints.yaml"),
        "sources": [{"kind": "office", "count": 1, "size_m": 10.0}]}))
    generate(DatasetConfig.from_yaml(tmp / "d.yaml"), tmp / "data", progress=False)
    return PotentialDataset(tmp / "data")


def _by_hand(ds):
    """The metrics of the constant predictor on the test split, from the stored arrays."""
    h, nd = ds.config["obstacle"]["horizon"], ds.config["obstacle"]["headings"]
    s = ds.size
    rows, cols = np.divmod(np.arange(s * s), s)
    centres = np.column_stack([(cols + 0.5) * ds.resolution, (rows + 0.5) * ds.resolution])
    errs, near_obs, near_dyn = [], [], []
    for i in ds.split("test"):
        i = int(i)
        grid = np.asarray(ds.get("submaps", i))
        occ_r, occ_c = np.nonzero((grid >= 50) | (grid < 0))  # occupied or unknown (the convention)
        # squared distance in cells from every cell centre to the nearest occupied one
        d2 = ((rows[:, None] - occ_r[None]) ** 2 + (cols[:, None] - occ_c[None]) ** 2).min(1)
        near_cell = d2 <= round(NEAR_M / ds.resolution) ** 2
        labels = np.asarray(ds.get("labels", i))  # (variants, footprints, cells, headings) uint16
        track = np.asarray(ds.get("obstacles", i))  # (directions, H + 1, 4): x, y [m] at k = 0..H
        n_p = labels.shape[3]
        for d in range(nd):
            for f in range(labels.shape[1]):
                rng = np.random.default_rng([0, i, d, f])  # the evaluation's fixed queries (seed 0)
                cells, ps = rng.integers(0, s * s, QUERIES), rng.integers(0, n_p, QUERIES)
                target = labels[1 + d * h + np.arange(h)[:, None], f, cells[None], ps[None]].T / 65535.0  # (Q, H)
                errs.append(C - target)
                near_obs.append(np.repeat(near_cell[cells][:, None], h, 1))
                dist = np.linalg.norm(centres[cells][:, None] - track[d, 1:, :2][None], axis=-1)  # (Q, H)
                near_dyn.append(dist <= NEAR_M)
    e, no, ndyn = np.concatenate(errs), np.concatenate(near_obs), np.concatenate(near_dyn)
    assert no.any() and (~no).any() and ndyn.any() and (~ndyn).any()  # both masks select something
    return {"samples": e.size, "mae": np.abs(e).mean(), "rmse": np.sqrt((e ** 2).mean()),
            "mae_near_obstacles": np.abs(e[no]).mean(), "mae_near_dynamic": np.abs(e[ndyn]).mean(),
            "mae_per_step": np.abs(e).mean(0)}


@pytest.mark.parametrize("dynamic", [True, False], ids=["one-pass", "per-frame"])
def test_metrics_of_a_constant_predictor(data, dynamic):
    h = data.config["obstacle"]["horizon"]
    got = evaluate_split(ConstantPredictor(dynamic, h), data, "test", queries=QUERIES)
    want = _by_hand(data)
    assert got["samples"] == want["samples"]
    for key in ("mae", "rmse", "mae_near_obstacles", "mae_near_dynamic"):
        assert got[key] == pytest.approx(want[key], abs=1e-6), key
    np.testing.assert_allclose(got["mae_per_step"], want["mae_per_step"], atol=1e-6)
    # The masks matter: near obstacles the error differs from the overall one.
    assert abs(want["mae_near_obstacles"] - want["mae"]) > 1e-3
