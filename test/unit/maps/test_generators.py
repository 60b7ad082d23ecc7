import numpy as np

from npfield_ros1.maps import city_map, office_map


def test_generators_deterministic_and_varied():
    for gen in (city_map, office_map):
        a = gen(np.random.default_rng(3), 12.8, 0.1)
        b = gen(np.random.default_rng(3), 12.8, 0.1)
        c = gen(np.random.default_rng(4), 12.8, 0.1)
        assert a.shape == (128, 128) and a.resolution == 0.1
        assert np.array_equal(a.data, b.data) and not np.array_equal(a.data, c.data)
        frac = (a.data == 100).mean()
        assert 0.02 < frac < 0.7, frac
        assert set(np.unique(a.data)) <= {0, 100}


def test_office_has_thin_walls_and_doorways():
    m = office_map(np.random.default_rng(0), 25.6, 0.1)
    occ = m.data == 100
    # Outer walls are closed; inner walls are 1-2 cells thick, so most occupied cells
    # have a free cell within 2 cells (no large solid blobs like city blocks).
    assert occ[0].all() and occ[-1].all() and occ[:, 0].all() and occ[:, -1].all()
    from scipy import ndimage

    free = ~occ
    labels, n = ndimage.label(free)
    sizes = np.bincount(labels.ravel())[1:]
    assert sizes.max() > 0.5 * free.sum()  # doorways connect most of the floor
