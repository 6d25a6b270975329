"""Limits of the core: boxes from far smaller to far larger than the particles (the cell list
must neither overflow nor allocate per unit of volume), minima independent of the stiffness
scale k, and the representable range of k."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

import forcehet as fh
from forcehet import _core


def reference_energy(x, radii, box):
    """All pairs, minimum image, V = (d - r)^2 (k = 1): valid while no pair touches through
    two images (every box here is larger than two diameters)."""
    e = 0.0
    n = len(radii)
    for i in range(n):
        d = x[i + 1 :] - x[i]
        d -= box * np.round(d / box)
        r = np.sqrt((d * d).sum(axis=1))
        h = radii[i] + radii[i + 1 :] - r
        e += float((h[h > 0] ** 2).sum())
    return e


def run_isolated(code: str) -> subprocess.CompletedProcess:
    """Run code in a fresh interpreter, so that a crash of the core fails the test instead of
    killing pytest."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=120,
    )


# fcc with 4 or 32 particles at phi from far above jamming to phi = 1e-23 (box ~1e8 d0).
PHIS = [0.9, 0.742, 0.5, 1e-2, 1e-6, 1e-12, 1e-15, 1e-18, 1e-20, 1e-23, 1e-26, 1e-30]


@pytest.mark.parametrize("cells", [1, 2])
def test_fcc_over_box_sizes_in_subprocess(cells):
    code = f"""
        import json
        import forcehet as fh
        out = []
        for phi in {PHIS!r}:
            p = fh.fcc({cells}, phi=phi)
            c = fh.contacts(p)
            out.append((phi, float(p.box[0]), fh.energy(p), int(len(c.i))))
        print(json.dumps(out))
    """
    res = run_isolated(code)
    assert res.returncode == 0, f"core crashed (rc {res.returncode}): {res.stderr[-2000:]}"
    import json

    for phi, box, e, ncontacts in json.loads(res.stdout):
        p = fh.fcc(cells, phi=phi)
        assert box == pytest.approx(p.box[0])
        if phi < 0.74:
            assert e == 0.0 and ncontacts == 0, phi
        else:  # physics.md: 12 contacts of overlap 1 - a each, a = (phi_fcc / phi)^(1/3)
            a = (np.sqrt(2) * np.pi / 6 / phi) ** (1 / 3)
            assert e == pytest.approx(6 * p.n * (1 - a) ** 2, rel=1e-9), phi
            assert ncontacts == 6 * p.n, phi


@pytest.mark.parametrize("length", [1e-3 * 40, 1.0e4, 1.0e7, 3.0e9, 1.0e12])
def test_random_cluster_in_box(length):
    """A cluster of overlapping spheres around the origin (some across the periodic faces)
    and a few isolated ones, in boxes from a few diameters to 1e12 d0."""
    rng = np.random.default_rng(7)
    n = 60
    scale = min(1.0, length / 40.0)  # the 4e-2 box holds a cluster shrunk to fit
    x = rng.uniform(-1.2, 1.2, size=(n, 3)) * scale
    x[-5:] = rng.uniform(0.0, length, size=(5, 3))
    radii = rng.uniform(0.35, 0.5, size=n) * scale
    box = np.full(3, float(length))
    e_ref = reference_energy(x, radii, box)
    assert e_ref > 0.0
    code = f"""
        import numpy as np
        import forcehet as fh
        x = np.array({x.tolist()!r})
        radii = np.array({radii.tolist()!r})
        p = fh.Packing(x, radii, np.array({box.tolist()!r}), (True, True, True))
        print(repr(fh.energy(p)))
    """
    res = run_isolated(code)
    assert res.returncode == 0, f"core crashed (rc {res.returncode}): {res.stderr[-2000:]}"
    assert float(res.stdout) == pytest.approx(e_ref, rel=1e-9)


def vacancy_fcc():
    """fcc with 2^3 cells, one particle removed, compressed back to phi = 0.742."""
    return fh.fcc(2).subset(np.arange(1, 32)).with_phi(0.742)


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs"])
def test_minimum_is_independent_of_k(method):
    """Times in units of sqrt(m / k) and steps x += alpha F in units of 1/k: the same
    minimum at every k, energies scaling by k. Positions agree to 1e-9 d0 (the minimum is
    resolved to max |F| <= 1e-10 <F>, displacements of ~1e-13; the margin covers the
    round-off of the different paths)."""
    p = vacancy_fcc()
    ref = fh.minimize(p, method, model=fh.Model(k=1.0))
    assert ref.converged
    for k in (1e-6, 1e6):
        r = fh.minimize(p, method, model=fh.Model(k=k))
        assert r.converged, (k, r.stopped_by)
        np.testing.assert_allclose(r.packing.positions, ref.packing.positions, rtol=0, atol=1e-9)
        assert r.energy / k == pytest.approx(ref.energy, rel=1e-9)
        assert r.max_force / k <= 1e-10 * ref.mean_contact_force * 1.01


@pytest.mark.parametrize("k", [1e-300, 1e-101, 1e101, 1e300])
def test_stiffness_outside_representable_range_is_refused(k):
    p = vacancy_fcc()
    with pytest.raises(ValueError, match=r"k .*1e-100.*1e\+?100"):
        _core.evaluate(p.positions, p.radii, p.box, p.periodic, "harmonic", k)
    with pytest.raises(ValueError, match=r"k .*1e-100.*1e\+?100"):
        fh.minimize(p, "fire", model=fh.Model(k=k))


@pytest.mark.parametrize("k", [1e-100, 1e100])
def test_stiffness_at_the_ends_of_the_range(k):
    p = vacancy_fcc()
    r = fh.minimize(p, "cg", model=fh.Model(k=k))
    assert r.converged and r.max_force > 0.0
