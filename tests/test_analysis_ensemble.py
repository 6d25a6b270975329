"""Ensemble means and standard errors, and the observe() dictionary."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def test_scalars_and_arrays():
    vals = [1.0, 2.0, 4.0]
    out = analysis.ensemble_mean(vals)
    assert out["mean"] == pytest.approx(7 / 3)
    assert out["sem"] == pytest.approx(np.std(vals, ddof=1) / np.sqrt(3))
    arrs = [np.arange(3.0), np.arange(3.0) + 2]
    out = analysis.ensemble_mean(arrs)
    np.testing.assert_allclose(out["mean"], np.arange(3.0) + 1)
    np.testing.assert_allclose(out["sem"], 1.0)
    assert analysis.ensemble_mean([5.0])["sem"] == 0.0


def test_dicts_skip_ragged_arrays():
    a = {"p": 1.0, "pz": np.array([0.5, 0.5]), "forces": np.ones(3)}
    b = {"p": 3.0, "pz": np.array([0.0, 1.0]), "forces": np.ones(5)}
    out = analysis.ensemble_mean([a, b])
    assert out["p"] == 2.0 and out["p_sem"] == pytest.approx(1.0)
    np.testing.assert_allclose(out["pz"], [0.25, 0.75])
    assert "forces" not in out and out["n"] == 2
    with pytest.raises(ValueError, match="samples"):
        analysis.ensemble_mean([])
    with pytest.raises(ValueError, match="shape"):
        analysis.ensemble_mean([np.ones(2), np.ones(3)])


REQUIRED = [
    "z_mean",
    "delta_z",
    "rattler_fraction",
    "n_contacts",
    "pz_values",
    "pz_prob",
    "theta_centres",
    "theta_density",
    "forces",
    "f_mean",
    "pf_lin_centres",
    "pf_lin_density",
    "pf_log_centres",
    "pf_log_density",
    "f_peak",
    "f_peak_err",
    "s",
    "s_err",
    "fit_window",
    "pressure",
    "energy_per_particle",
    "particle_pressure",
]


def test_observe_fcc_reference_values_and_plain_types():
    out = analysis.observe(fh.fcc(3))
    for key in REQUIRED:
        assert key in out
    for key, value in out.items():
        if key in ("fit_method", "fit_reason"):  # the fit's labels, stored as strings
            assert isinstance(value, str), key
            continue
        assert isinstance(value, (int, float, np.ndarray, np.integer, np.floating)), key
    assert out["fit_valid"] == 0 and out["fit_method"] == "moments"  # a delta peak
    assert out["pressure"] == pytest.approx(3.8694006206e-3, rel=1e-9)
    assert out["energy_per_particle"] == pytest.approx(2.7996363209e-6, rel=1e-9)
    assert out["f_mean"] == pytest.approx(1.3661713706e-3, rel=1e-9)
    assert out["f_peak"] == pytest.approx(1.0, abs=1e-12)
    assert out["fit_window"].shape == (2,)
    assert out["particle_pressure"].shape == (108,)
    assert out["pressure_backbone"] == pytest.approx(out["pressure"], rel=1e-12)
    assert out["delta_z"] == 0.0


def test_observe_drops_rattlers():
    p = fh.random_packing(300, 0.6, seed=1)
    c = fh.contacts(p)
    out = analysis.observe(p, c)
    assert out["rattler_fraction"] == pytest.approx(c.rattler_fraction)
    assert out["forces"].size == out["n_contacts"] == np.count_nonzero(c.backbone)
    assert np.all(out["particle_pressure"][c.rattlers] == 0.0)


def test_ensemble_of_observe_over_seeds():
    from forcehet import protocols

    obs = [analysis.observe(protocols.vacancies(3, label="C6", seed=q).packing) for q in range(3)]
    out = analysis.ensemble_mean(obs)
    assert out["n"] == 3
    dz = [o["delta_z"] for o in obs]
    assert out["delta_z"] == pytest.approx(np.mean(dz))
    assert out["delta_z_sem"] == pytest.approx(np.std(dz, ddof=1) / np.sqrt(3))
    np.testing.assert_allclose(out["pz_prob"], np.mean([o["pz_prob"] for o in obs], axis=0))
    assert out["theta_density"].shape == obs[0]["theta_density"].shape
