"""Protocols (i), (ii) and the amorphous packings A1 / A2: reproducibility, the vacancy
physics, the weak regime delta z ~ delta N, jamming of A2, and input checks."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis, protocols
from forcehet.protocols.labels import LABELS, WEAK_LABELS

P_FCC = 3.8694006206e-3


def test_labels_are_the_study_fractions():
    assert list(LABELS) == [f"C{k}" for k in range(1, 13)]
    assert list(LABELS.values()) == [
        0.006,
        0.012,
        0.018,
        0.024,
        0.030,
        0.06,
        0.09,
        0.12,
        0.15,
        0.18,
        0.24,
        0.36,
    ]
    assert WEAK_LABELS == tuple(f"C{k}" for k in range(1, 8))


def test_vacancies_by_label_counts_and_reproducibility():
    r = protocols.vacancies(4, label="C6", seed=3)
    assert r.protocol == "vacancies"
    assert r.params["n_removed"] == round(0.06 * 256) == 15
    assert r.params["fraction"] == 0.06 and r.params["label"] == "C6" and r.params["seed"] == 3
    assert r.packing.n == r.initial.n == 256 - 15
    assert r.initial.phi == pytest.approx(0.742, rel=1e-12)
    assert r.packing.phi == pytest.approx(0.742, rel=1e-12)
    assert r.minimization.converged and r.jammed
    again = protocols.vacancies(4, 0.06, seed=3)
    assert again.params["label"] == "C6"  # the fraction is named
    np.testing.assert_array_equal(again.packing.positions, r.packing.positions)
    np.testing.assert_array_equal(again.selected, r.selected)
    remade = protocols.remake(r.params)
    np.testing.assert_array_equal(remade.packing.positions, r.packing.positions)
    other = protocols.vacancies(4, label="C6", seed=4)
    assert not np.array_equal(other.selected, r.selected)


def test_one_vacancy_pressure_below_in_the_same_box_above_after_compression():
    crystal = fh.fcc(3)
    r = protocols.vacancies(3, 1 / crystal.n, seed=0)
    assert r.params["n_removed"] == 1
    (gone,) = r.selected
    # Before minimisation its 12 neighbours have z = 11, everyone else 12.
    z = analysis.coordination(r.initial)["z_all"]
    keep = np.ones(crystal.n, bool)
    keep[gone] = False
    d = crystal.positions[keep] - crystal.positions[gone]
    d -= crystal.box * np.round(d / crystal.box)
    neighbours = np.linalg.norm(d, axis=1) < 1.0
    assert neighbours.sum() == 12
    np.testing.assert_array_equal(z[neighbours], 11)
    np.testing.assert_array_equal(z[~neighbours], 12)
    # Minimised in the crystal's box the pressure falls below the crystal's ...
    same_box = fh.minimize(crystal.subset(keep))
    assert same_box.converged and same_box.pressure < P_FCC
    # ... and with the protocol's compression back to phi = 0.742 it rises above it.
    assert r.minimization.pressure > P_FCC


def test_bidisperse_shrinks_the_chosen_particles():
    r = protocols.bidisperse(4, label="C8", seed=1)
    assert r.protocol == "bidisperse"
    n_sel = round(0.12 * 256)
    assert r.params["n_resized"] == n_sel and r.params["shrink"] == 0.10
    assert r.packing.n == 256
    d = r.packing.diameters
    big = d.max()
    np.testing.assert_allclose(np.sort(d)[:n_sel], 0.9 * big, rtol=1e-14)
    np.testing.assert_allclose(d[r.selected], 0.9 * big, rtol=1e-14)
    assert r.packing.phi == pytest.approx(0.742, rel=1e-12)
    assert r.minimization.converged and r.jammed
    again = protocols.remake(r.params)
    np.testing.assert_array_equal(again.packing.positions, r.packing.positions)


def test_zero_fraction_is_the_crystal():
    r = protocols.vacancies(2, 0.0, seed=0)
    assert r.params["n_removed"] == 0
    assert r.minimization.pressure == pytest.approx(P_FCC, rel=1e-9)


def _weak_regime(cells, seeds):
    x, dz, spread, s = [], [], [], []
    for label in WEAK_LABELS:
        runs = [protocols.vacancies(cells, label=label, seed=q) for q in seeds]
        obs = [analysis.observe(r.packing) for r in runs]
        x.append(np.mean([r.params["n_removed"] / r.params["n_initial"] for r in runs]))
        dz.append(analysis.ensemble_mean([o["delta_z"] for o in obs])["mean"])
        pooled = analysis.pooled_force_distribution([o["forces"] for o in obs])
        spread.append(np.std(pooled["f"]))
        s.append(pooled["s"])
    return np.array(x), np.array(dz), np.array(spread), np.array(s)


def _check_weak_regime(x, dz, spread, s):
    slope = np.sum(x * dz) / np.sum(x * x)  # least squares through zero
    r2 = 1.0 - np.sum((dz - slope * x) ** 2) / np.sum((dz - dz.mean()) ** 2)
    assert r2 > 0.99, (slope, r2)
    # Each vacancy takes its 12 contacts: delta z ~ 12 dN / (N - dN) plus relaxation.
    assert 10.0 < slope < 16.0
    assert np.all(np.diff(spread) > 0), spread  # P(f) broadens with every label
    assert np.all(np.diff(s) > 0), s  # and so does its Gaussian primary peak


def test_weak_regime_delta_z_linear_in_delta_n_and_pf_broadens():
    _check_weak_regime(*_weak_regime(cells=6, seeds=range(3)))


@pytest.mark.slow
def test_weak_regime_at_cells_8_five_seeds():
    _check_weak_regime(*_weak_regime(cells=8, seeds=range(5)))


def _check_a2(runs):
    for r in runs:
        assert r.protocol == "amorphous" and r.params["phi"] == 0.64
        assert r.jammed and r.minimization.pressure > 0
        z = analysis.coordination(r.packing)["z_mean"]
        assert 6.0 < z < 6.7, z


def test_a2_jammed_and_a1_pressure_ten_times_higher():
    a2 = [protocols.amorphous(2000, protocols.PHI_A2, seed=q, method="cg") for q in (0, 1)]
    _check_a2(a2)
    a1 = protocols.amorphous(2000, protocols.PHI_A1, seed=0, method="cg")
    assert a1.jammed
    assert a1.minimization.pressure > 10 * max(r.minimization.pressure for r in a2)


@pytest.mark.slow
def test_a2_several_more_seeds():
    _check_a2([protocols.amorphous(2000, 0.64, seed=q, method="cg") for q in range(2, 7)])


def test_unjammed_draw_is_reported_as_unjammed():
    r = protocols.amorphous(200, 0.5, seed=0)
    assert not r.jammed
    assert r.minimization.pressure == 0.0


def test_method_is_passed_through():
    r = protocols.vacancies(3, label="C6", seed=2, method="cg")
    assert r.minimization.method == "cg" and r.params["method"] == "cg"
    with pytest.raises(ValueError, match="method"):
        protocols.vacancies(3, label="C6", seed=2, method="nope")


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: protocols.vacancies(3, -0.1, seed=0), "fraction"),
        (lambda: protocols.vacancies(3, 1.0, seed=0), "fraction"),
        (lambda: protocols.vacancies(3, seed=0), "fraction"),
        (lambda: protocols.vacancies(3, 0.1, label="C1", seed=0), "label"),
        (lambda: protocols.vacancies(3, label="C13", seed=0), "label"),
        (lambda: protocols.vacancies(0, 0.1, seed=0), "cells"),
        (lambda: protocols.vacancies(3, 0.1, phi=0.0, seed=0), "phi"),
        (lambda: protocols.vacancies(3, 0.1, phi=1.2, seed=0), "phi"),
        (lambda: protocols.vacancies(3, 0.1, seed=-1), "seed"),
        (lambda: protocols.bidisperse(3, 0.1, shrink=0.0, seed=0), "shrink"),
        (lambda: protocols.bidisperse(3, 0.1, shrink=1.0, seed=0), "shrink"),
        (lambda: protocols.bidisperse(3, 1.5, seed=0), "fraction"),
        (lambda: protocols.amorphous(1, 0.64, seed=0), "n"),
        (lambda: protocols.amorphous(10, 0.0, seed=0), "phi"),
        (lambda: protocols.amorphous(10, 1.0, seed=0), "phi"),
    ],
)
def test_bad_input(call, name):
    with pytest.raises(ValueError, match=name):
        call()


@pytest.mark.slow
def test_study_size_c6_on_one_core_within_60_s():
    import time

    t0 = time.process_time()
    r = protocols.vacancies(16, label="C6", seed=3)
    cpu = time.process_time() - t0
    assert r.params["n_initial"] == 16384 and r.params["n_removed"] == round(0.06 * 16384)
    assert r.minimization.converged and r.jammed
    assert cpu < 60.0, cpu


@pytest.mark.slow
@pytest.mark.xfail(
    raises=fh.ConvergenceWarning,
    strict=True,
    reason="known: FIRE reaches max_steps = 1e6 for A2 seed 5 at N = 2000 (max |F| 9e-7, "
    "1.3e-3 <F>); CG converges (test_a2_several_more_seeds)",
)
def test_a2_fire_seed_5():
    r = protocols.amorphous(2000, 0.64, seed=5)
    assert r.jammed


def test_removal_in_one_step_is_the_study_protocol_bit_for_bit():
    # Protocol (i) written out by hand: choose, remove, compress back, minimise with CG.
    crystal = fh.fcc(4, phi=0.742)
    rng = np.random.default_rng(5)
    chosen = rng.choice(crystal.n, size=int(np.floor(0.09 * crystal.n + 0.5)), replace=False)
    keep = np.ones(crystal.n, dtype=bool)
    keep[chosen] = False
    by_hand = fh.minimize(crystal.subset(keep).with_phi(0.742), method="cg").packing
    assert protocols.vacancies(4, label="C7", seed=5, steps=1).packing == by_hand


@pytest.mark.parametrize("kind", ["vacancies", "bidisperse"])
def test_removal_in_several_steps(kind):
    one = getattr(protocols, kind)(4, label="C9", seed=2)
    three = getattr(protocols, kind)(4, label="C9", seed=2, steps=3)
    assert three.params["n_removed"] == one.params["n_removed"]
    assert three.packing.n == one.packing.n and three.minimization.converged
    assert np.array_equal(three.selected, one.selected)  # the same particles, in batches
    assert not np.array_equal(three.packing.positions, one.packing.positions)
    assert protocols.remake(three.params).packing == three.packing
    with pytest.raises(ValueError, match="steps"):
        getattr(protocols, kind)(4, label="C9", seed=2, steps=0)
