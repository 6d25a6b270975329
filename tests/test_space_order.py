"""Centres numbered in space order (forcehet.system.space_order) and random_packing's order."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import forcehet as fh
from forcehet.system.space_order import space_order


def _rows(a):
    return sorted(map(tuple, a))


def test_same_centres_among_each_radius_and_radii_in_place():
    rng = np.random.default_rng(3)
    box = np.array([7.0, 9.0, 11.0])
    x = rng.uniform(0.0, 1.0, (500, 3)) * box
    radii = rng.choice([0.5, 0.6, 0.7], 500)
    y = space_order(x, radii, box)
    for r in (0.5, 0.6, 0.7):
        assert _rows(y[radii == r]) == _rows(x[radii == r])
    assert not np.array_equal(y, x)


def test_each_radius_in_cell_order():
    """Within a radius, the cells (x fastest, then y, then z) never decrease with the index."""
    rng = np.random.default_rng(4)
    box = np.full(3, 10.0)
    x = rng.uniform(0.0, 10.0, (2000, 3))
    radii = np.where(np.arange(2000) % 3 == 0, 0.7, 0.5)
    y = space_order(x, radii, box)
    cells = np.floor(box / 1.4).astype(int)  # cells at least the largest diameter wide
    c = np.floor(y / box * cells).astype(int)
    key = (c[:, 2] * cells[1] + c[:, 1]) * cells[0] + c[:, 0]
    for r in (0.5, 0.7):
        assert np.all(np.diff(key[radii == r]) >= 0)


def test_neighbours_in_space_are_near_in_index():
    """The point of the order: pairs in reach have close indices, unlike in the order drawn."""
    drawn = fh.random_packing(4000, 0.64, 5, order="drawn")
    ordered = fh.random_packing(4000, 0.64, 5)
    spans = []
    for p in (drawn, ordered):
        pairs = cKDTree(p.positions, boxsize=p.box).query_pairs(1.0, output_type="ndarray")
        spans.append(np.median(np.abs(pairs[:, 0] - pairs[:, 1])))
    assert spans[0] > 0.2 * 4000  # random indices: about N / 3 apart
    assert spans[1] < 0.05 * spans[0]


def test_random_packing_orders_the_same_draw():
    p = fh.random_packing(300, 0.5, 7, order="drawn")
    q = fh.random_packing(300, 0.5, 7)
    side = p.box[0]
    assert np.array_equal(p.positions, np.random.default_rng(7).uniform(0.0, side, (300, 3)))
    assert _rows(q.positions) == _rows(p.positions)
    assert np.array_equal(q.radii, p.radii) and np.array_equal(q.box, p.box)


def test_random_packing_keeps_each_particles_radius():
    radii = np.r_[np.full(100, 0.5), np.full(100, 0.7)]
    p = fh.random_packing(200, 0.3, 1, radii=radii)
    assert np.array_equal(p.radii, radii)


def test_random_packing_rejects_an_unknown_order():
    with pytest.raises(ValueError, match="order"):
        fh.random_packing(10, 0.3, 1, order="hilbert")


def test_space_order_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="positions"):
        space_order(np.zeros((4, 3)), np.full(5, 0.5), np.ones(3))
    for box in (np.ones(2), np.array([1.0, 0.0, 1.0]), np.array([1.0, np.inf, 1.0])):
        with pytest.raises(ValueError, match="box"):
            space_order(np.zeros((4, 3)), np.full(4, 0.5), box)
