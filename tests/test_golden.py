"""Golden jammed packings (tests/data/*.npz, made by tools/make_golden.py with their seeds).

For each stored packing: first the force balance (max net force <= ftol <F>, with the core's
forces and with a NumPy force sum written here), then the stored energy, stress, pressure,
contact count, mean contact force and rattler count, which make_golden.py computed with
NumPy, not with the core.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import forcehet

DATA = pathlib.Path(__file__).resolve().parent / "data"
FILES = sorted(DATA.glob("*.npz"))


def numpy_forces(x, radii, box):
    """Harmonic net forces (N, 3) and contact forces (C,) by minimum image (L > 2 reach)."""
    assert np.all(box > 4 * radii.max())
    i, j = np.triu_indices(len(x), 1)
    d = x[j] - x[i]
    d -= box * np.round(d / box)
    r = np.linalg.norm(d, axis=1)
    h = radii[i] + radii[j] - r
    c = h > 0
    f = 2.0 * h[c]
    fvec = (f / r[c])[:, None] * d[c]
    out = np.zeros_like(x)
    np.add.at(out, j[c], fvec)
    np.add.at(out, i[c], -fvec)
    return out, f


def test_golden_files_exist():
    assert len(FILES) >= 3


@pytest.fixture(params=FILES, ids=[f.stem for f in FILES])
def golden(request):
    with np.load(request.param, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    p = forcehet.Packing(
        data["positions"], data["radii"], data["box"], tuple(bool(b) for b in data["periodic"])
    )
    return p, data


def test_golden(golden):
    p, g = golden
    assert 64 <= p.n <= 500
    np.testing.assert_allclose(p.phi, float(g["phi"]), rtol=1e-12)
    ftol = float(g["ftol"])
    # 1. Force balance, before anything else is compared.
    f_np, fc = numpy_forces(p.positions, p.radii, p.box)
    criterion = ftol * fc.mean()
    assert np.linalg.norm(f_np, axis=1).max() <= criterion
    ev = forcehet.evaluate(p)
    assert np.linalg.norm(ev["forces"], axis=1).max() <= criterion
    # 2. The stored quantities.
    np.testing.assert_allclose(ev["energy"], float(g["energy"]), rtol=1e-12)
    assert ev["contacts"] == int(g["contacts"])
    np.testing.assert_allclose(ev["mean_contact_force"], float(g["mean_contact_force"]), rtol=1e-12)
    stress = forcehet.stress(p)
    np.testing.assert_allclose(stress, g["stress"], rtol=0, atol=1e-12 * np.abs(g["stress"]).max())
    np.testing.assert_allclose(forcehet.pressure(p), float(g["pressure"]), rtol=1e-12)
    c = forcehet.contacts(p)
    assert c.size == int(g["contacts"])
    assert c.n_rattlers == int(g["rattlers"])
    # Jammed: positive pressure, z of the backbone at or above the isostatic 6.
    assert float(g["pressure"]) > 0 and c.z_mean >= 6.0


def test_golden_is_a_minimum(golden):
    """Both minimisers accept the stored packing at once at its own tolerance."""
    p, g = golden
    for method in ("fire", "cg"):
        res = forcehet.minimize(p, method, ftol=float(g["ftol"]))
        assert res.converged and res.steps == 0
        np.testing.assert_array_equal(res.packing.positions, p.positions)
