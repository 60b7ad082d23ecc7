import math

import numpy as np
import pytest

from npfield_ros1.config import ConfigError
from npfield_ros1.geometry import GeometryError, validate_polygon
from npfield_ros1.potential import (
    PotentialConfig,
    PotentialError,
    cell_potential,
    footprint_kernels,
    footprint_potential,
    footprint_potential_batch,
    min_sdf_at_cell_centres,
    occupancy_mask,
    potential_field,
    sdf_cells,
)

from helpers import ARM, FOLDED, brute_footprint_potential, brute_sdf


def test_sdf_signs_and_half_cell_border():
    occ = np.zeros((9, 9), bool)
    occ[4, 4:7] = True
    sdf = sdf_cells(occ)
    assert sdf[4, 3] == pytest.approx(0.5)  # free neighbour: distance 1 cell centre-to-centre, minus half a cell
    assert sdf[4, 4] == pytest.approx(-0.5)  # occupied border cell
    assert sdf[3, 5] == pytest.approx(0.5)
    assert sdf[0, 5] == pytest.approx(3.5)
    assert sdf[4, 1] == pytest.approx(2.5)
    assert (sdf[occ] < 0).all() and (sdf[~occ] > 0).all()
    thick = np.zeros((9, 9), bool)
    thick[2:7, 2:7] = True
    assert sdf_cells(thick)[4, 4] == pytest.approx(-2.5)  # 3 cells to the nearest free cell


def test_sdf_matches_brute_force(rng):
    for _ in range(5):
        occ = rng.random((23, 31)) < 0.1
        np.testing.assert_allclose(sdf_cells(occ), brute_sdf(occ), atol=1e-5)


def test_sdf_empty_and_full():
    assert np.isposinf(sdf_cells(np.zeros((5, 5), bool))).all()
    assert np.isneginf(sdf_cells(np.ones((5, 5), bool))).all()
    grid = np.zeros((10, 10), np.int8)
    assert footprint_potential(grid, 0.1, FOLDED, (0.5, 0.5, 0.3)) == 0.0


def test_occupancy_conventions():
    g = np.array([[0, 49, 50, 100, -1]], dtype=np.int8)
    assert occupancy_mask(g).tolist() == [[False, False, True, True, True]]
    assert occupancy_mask(g, unknown_is_occupied=False).tolist() == [[False, False, True, True, False]]


def test_cell_potential_monotone_and_bounded():
    s = np.linspace(-50, 50, 2001)
    j = cell_potential(s)
    assert ((j > 0) & (j < 1)).all()
    assert (np.diff(j) < 0).all()
    assert cell_potential(np.inf) == 0.0
    assert cell_potential(1.0) == pytest.approx(0.5)  # arctan(0) at s = 1 cell
    assert cell_potential(0.0, w1=2.0, w2=1.0) == pytest.approx(2.0 * (math.pi / 2 + math.atan(1.0)))


def test_footprint_potential_equals_brute_force_on_random_rotated_poses(rng):
    for poly in (FOLDED, ARM):
        for trial in range(4):
            grid = np.where(rng.random((24, 28)) < 0.08, 100, 0).astype(np.int8)
            grid[rng.random(grid.shape) < 0.02] = -1
            poses = np.column_stack([rng.uniform(0, 2.8, 15), rng.uniform(0, 2.4, 15), rng.uniform(-4, 4, 15)])
            poses[:5, :2] = np.round(poses[:5, :2] * 20) / 20  # on cell centres and corners: boundary cases
            occ = occupancy_mask(grid)
            batch = footprint_potential_batch(sdf_cells(occ), 0.1, poly, poses)
            for p, b in zip(poses, batch):
                want = brute_footprint_potential(grid, 0.1, poly, p)
                assert footprint_potential(grid, 0.1, poly, p) == pytest.approx(want, abs=1e-6)
                assert b == pytest.approx(want, abs=1e-6)


def test_erosion_fast_path_equals_brute_force_at_cell_centres(rng):
    grid = np.where(rng.random((20, 20)) < 0.07, 100, 0).astype(np.int8)
    angles = rng.uniform(-math.pi, math.pi, 6).astype(np.float32).astype(np.float64)
    angles[0] = 0.0
    angles[1] = math.pi / 2
    sdf = sdf_cells(occupancy_mask(grid))
    for poly in (FOLDED, ARM):
        mins = min_sdf_at_cell_centres(sdf, footprint_kernels(poly, 0.1, angles))
        fast = cell_potential(mins)
        for _ in range(40):
            a, r, c = int(rng.integers(6)), int(rng.integers(20)), int(rng.integers(20))
            want = brute_footprint_potential(grid, 0.1, poly, ((c + 0.5) * 0.1, (r + 0.5) * 0.1, angles[a]))
            assert fast[a, r, c] == pytest.approx(want, abs=1e-6)


def test_footprint_not_containing_origin_falls_back_to_own_cell():
    poly = [[2.0, -0.1], [2.2, -0.1], [2.2, 0.1], [2.0, 0.1]]  # a sensor boom ahead of base_link
    grid = np.zeros((10, 10), np.int8)
    grid[0, 0] = 100
    pose = (0.55, 0.55, 0.0)  # the boom lies wholly outside the grid
    want = brute_footprint_potential(grid, 0.1, poly, pose)
    assert footprint_potential(grid, 0.1, poly, pose) == pytest.approx(want)
    field = potential_field(grid, 0.1, poly, 0.0)
    assert field[5, 5] == pytest.approx(want, abs=1e-6)


def test_bad_inputs():
    grid = np.zeros((10, 10), np.int8)
    with pytest.raises(GeometryError, match="NaN"):
        footprint_potential(grid, 0.1, FOLDED, (float("nan"), 0.5, 0.0))
    with pytest.raises(PotentialError, match="resolution"):
        footprint_potential(grid, 0.0, FOLDED, (0.5, 0.5, 0.0))
    with pytest.raises(PotentialError, match="2-D"):
        footprint_potential(np.zeros(5), 0.1, FOLDED, (0.5, 0.5, 0.0))
    with pytest.raises(PotentialError, match="outside the grid"):
        footprint_potential(grid, 0.1, FOLDED, (50.0, 50.0, 0.0))
    with pytest.raises(GeometryError, match="self-intersecting"):
        footprint_potential(grid, 0.1, [[0, 0], [1, 1], [1, 0], [0, 1]], (0.5, 0.5, 0.0))
    with pytest.raises(ConfigError, match="w2"):
        PotentialConfig(w2=-1.0)
    assert validate_polygon(FOLDED).shape == (4, 2)
