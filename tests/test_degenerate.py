"""Degenerate input that once gave NaN or undefined behaviour now gives a clear error."""

import numpy as np
import pytest

import forcehet as fh


def coincident():
    return fh.Packing([[0, 0, 0], [0, 0, 0], [1.5, 1.5, 1.5]], [0.5] * 3, [3.0, 3.0, 3.0])


def test_coincident_centres_evaluate_raises_value_error():
    with pytest.raises(ValueError, match="same centre"):
        fh.energy(coincident())


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs", "md"])
def test_coincident_centres_minimize_raises(method):
    # bad input: a ValueError naming the positions, not a numerical failure
    with pytest.raises(ValueError, match=r"positions: .*same centre"):
        fh.minimize(coincident(), method)


def test_box_much_smaller_than_a_diameter_is_refused():
    with pytest.raises(ValueError, match="box: too small"):
        fh.energy(fh.Packing([[0.0, 0.0, 0.0]], [0.5], [1e-3] * 3))


def test_positions_absurdly_far_away_are_refused():
    p = fh.Packing([[1e12, 0, 0], [0.2, 0.2, 0.2]], [0.5, 0.5], [2.0, 2.0, 2.0])
    with pytest.raises(ValueError, match="1e9 box lengths"):
        fh.energy(p)


def test_small_but_legal_box_still_works():
    # one particle in a box of half its diameter touches many of its own images
    p = fh.Packing([[0.1, 0.1, 0.1]], [0.5], [0.6, 0.6, 0.6])
    c = fh.contacts(p)
    assert c.size > 0 and np.all(c.i == 0) and np.all(c.j == 0)
    assert np.allclose(fh.forces(p), 0.0, atol=1e-12)  # a lattice of images: no net force
