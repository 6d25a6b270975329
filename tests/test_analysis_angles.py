"""P(theta): the exact fcc split and an independent brute-force reference."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def test_fcc_angles_split_24_12_24_6_of_66():
    p = fh.fcc(3)
    out = analysis.contact_angles(p)
    counts, centres = out["theta_counts"], out["theta_centres"]
    assert out["n_angle_pairs"] == 66 * p.n
    nz = np.flatnonzero(counts)
    assert nz.size == 4
    edges = out["theta_edges"]
    for b, angle, per_particle in zip(nz, (60.0, 90.0, 120.0, 180.0), (24, 12, 24, 6)):
        assert edges[b] <= angle <= edges[b + 1]
        assert counts[b] == per_particle * p.n
    width = 180.0 / counts.size
    assert np.sum(out["theta_density"]) * width == pytest.approx(1.0, rel=1e-13)
    assert centres[nz[1]] == pytest.approx(90.0)  # the default bins centre 90 degrees


def _angles_reference(c, keep):
    """All angles jik, degrees, from the contact normals (independent of the core)."""
    out = []
    for p in np.flatnonzero(keep):
        use = keep[c.i] & keep[c.j]
        u = np.concatenate([c.normal[use & (c.i == p)], -c.normal[use & (c.j == p)]])
        if len(u) < 2:
            continue
        cos = np.clip(u @ u.T, -1.0, 1.0)
        a, b = np.triu_indices(len(u), 1)
        out.append(np.degrees(np.arccos(cos[a, b])))
    return np.concatenate(out) if out else np.zeros(0)


def test_angles_match_brute_force_over_non_rattlers():
    p = fh.random_packing(150, 0.6, seed=5)
    c = fh.contacts(p)
    assert c.n_rattlers > 0  # the rattlers must be left out for the test to mean something
    out = analysis.contact_angles(c, nbins=90)
    ref = _angles_reference(c, ~c.rattlers)
    hist, _ = np.histogram(ref, bins=np.linspace(0, 180, 91))
    np.testing.assert_array_equal(out["theta_counts"], hist)
    zb = c.z_backbone[~c.rattlers]
    assert out["n_angle_pairs"] == np.sum(zb * (zb - 1) // 2)


def test_density_has_unit_area_for_any_bins():
    out = analysis.contact_angles(fh.random_packing(200, 0.62, seed=1), nbins=37)
    assert np.sum(out["theta_density"]) * 180.0 / 37 == pytest.approx(1.0, rel=1e-13)


def test_bad_nbins():
    with pytest.raises(ValueError, match="nbins"):
        analysis.contact_angles(fh.fcc(1), nbins=0)
