"""The walker's potential offsets: the footprint's distance to the walker's box as the
dataset rasterises it (cut at the window), the reference potential of that distance, and
the hand-written forward-mode Jacobian against autograd."""

import math

import numpy as np
import torch

from npfield_ros1.models.features import (
    WalkerBox, probe_matrix, speed_potentials, walker_distances, walker_potential,
)
from npfield_ros1.models.jacobians import speed_potentials_dual
from npfield_ros1.potential import cell_potential

HALF = (0.35, 0.25)  # the dataset's 0.7 x 0.5 m walker


def _one_probe(xy):
    return torch.tensor(xy, dtype=torch.float64).reshape(1, -1, 1, 2)  # (B=1, Q, K=1, 2)


def test_box_distance_outside_inside_and_along_the_walk():
    obstacle = torch.tensor([[2.5, 2.5, 0.0, 0.0]], dtype=torch.float64)
    pts = _one_probe([[3.5, 2.5], [2.5, 3.0], [2.5, 2.5], [2.85 + 0.3, 2.75 + 0.4]])
    d, present, _ = walker_distances(pts, obstacle, [0.5], torch.zeros(1, 1, 1, 1, dtype=torch.float64), HALF, 5.0)
    np.testing.assert_allclose(d[0, :, 0, 0], [0.65, 0.25, -0.25, 0.5], atol=2e-4)  # last: 0.3-0.4-0.5 off the corner (+1e-4: the smooth outside norm)
    assert present.all()
    # Walking at 1 m/s along +x for 1 s puts the centre at 3.5: the first probe is inside.
    d, _, _ = walker_distances(pts, obstacle, [1.0], torch.ones(1, 1, 1, 1, dtype=torch.float64), HALF, 5.0)
    np.testing.assert_allclose(d[0, 0, 0, 0], -0.25, atol=2e-4)


def test_the_box_is_cut_where_it_leaves_the_window_and_absent_once_out():
    """The dataset draws only the walker's cells inside the window."""
    obstacle = torch.tensor([[4.9, 2.5, 0.0, 1.0]], dtype=torch.float64)
    pts = _one_probe([[4.0, 2.5], [5.5, 2.5]])
    speed = torch.ones(1, 1, 1, 1, dtype=torch.float64)
    d, present, _ = walker_distances(pts, obstacle, [0.0, 0.5], speed, HALF, 5.0)
    assert present[0, 0, 0].tolist() == [True, False]  # at 0.5 s the box spans x 5.05..5.75
    np.testing.assert_allclose(d[0, :, 0, 0], [0.55, 0.5], atol=2e-4)  # the box ends at the window's edge, x = 5
    pot, _ = speed_potentials(torch.tensor([[[4.0, 2.5, 0.0]]]), obstacle.float(), probe_matrix(torch.zeros(1, 2)),
                              [0.0, 0.5], 0.3, WalkerBox(), 0.1, 5.0)
    ref_d, _, _ = walker_distances(_one_probe([[4.0, 2.5]]).float(), obstacle.float(), [0.5],
                                   torch.full((1, 1, 1, 1), 0.3), HALF, 5.0)
    j_ref = walker_potential(ref_d[0, 0, 0, 0], 0.1, 1 / math.pi, 0.5)
    np.testing.assert_allclose(pot[0, 0, 1, 0], -j_ref, atol=1e-6)  # gone at 1 m/s, still there at 0.3 m/s


def test_walker_potential_is_the_reference_potential():
    d = torch.linspace(-0.3, 3.0, 34, dtype=torch.float64)
    np.testing.assert_allclose(walker_potential(d, 0.1, 1 / math.pi, 0.5), cell_potential(d.numpy() / 0.1), atol=1e-12)


def test_offsets_vanish_at_the_reference_speed_only():
    probes = probe_matrix(torch.tensor([[x, y] for x in (-0.45, 0.0, 0.45, 0.9) for y in (-0.3, 0.0, 0.3)]))
    poses = torch.rand(2, 30, 3) * torch.tensor([5.0, 5.0, 6.0]) - torch.tensor([0.0, 0.0, 3.0])
    times = [0.5 * (k + 1) for k in range(10)]
    at_ref, _ = speed_potentials(poses, torch.tensor([[1.0, 2.0, 0.3, 0.3], [3.0, 4.0, -2.0, 0.3]]), probes, times, 0.3,
                                 WalkerBox(), 0.1, 5.0)
    fast, _ = speed_potentials(poses, torch.tensor([[1.0, 2.0, 0.3, 1.4], [3.0, 4.0, -2.0, 0.0]]), probes, times, 0.3,
                               WalkerBox(), 0.1, 5.0)
    assert at_ref.abs().max() == 0.0
    assert fast.abs().max() > 0.1


def test_dual_equals_autograd():
    from torch.autograd.functional import jacobian

    torch.manual_seed(3)
    probes = probe_matrix(torch.tensor([[x, y] for x in (-0.45, 0.0, 0.45, 0.9) for y in (-0.3, 0.0, 0.3)])).double()
    poses = torch.rand(2, 9, 3, dtype=torch.float64) * torch.tensor([5.0, 5.0, 6.0]) - torch.tensor([0.0, 0.0, 3.0])
    poses[0, 0] = torch.tensor([1.4, 2.3, 0.2])  # overlapping the walker's box early in the horizon
    obs = torch.tensor([[1.0, 2.0, 0.3, 1.2], [3.0, 4.0, -2.0, 0.0]], dtype=torch.float64)
    times = [0.5 * (k + 1) for k in range(10)]
    args = (probes, times, 0.3, WalkerBox(), 0.1, 5.0)
    val, tan = speed_potentials_dual(poses, obs, *args)  # (B, Q, T, 2), (B, Q, 3, T, 2)
    full = jacobian(lambda p: speed_potentials(p, obs, *args)[0], poses)  # (B, Q, T, 2, B, Q, 3)
    ref = torch.stack([torch.stack([full[b, q, :, :, b, q] for q in range(9)]) for b in range(2)])  # (B, Q, T, 2, 3)
    torch.testing.assert_close(tan, ref.permute(0, 1, 4, 2, 3), rtol=0, atol=1e-9)
    assert ref.abs().max() > 1e-3
