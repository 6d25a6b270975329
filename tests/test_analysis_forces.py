"""P(f) binning and normalisation, and the Gaussian peak fit."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import analysis


def test_fcc_pf_is_a_delta_at_one():
    c = fh.contacts(fh.fcc(3))
    out = analysis.force_distribution(c.force)
    assert out["f_mean"] == pytest.approx(1.3661713706e-3, rel=1e-9)
    np.testing.assert_allclose(out["f"], 1.0, rtol=1e-12)
    lin = np.flatnonzero(out["pf_lin_counts"])
    assert lin.size == 1
    assert out["pf_lin_edges"][lin[0]] < 1.0 < out["pf_lin_edges"][lin[0] + 1]
    assert np.flatnonzero(out["pf_log_counts"]).size == 1
    fit = analysis.gaussian_peak_fit(out["f"])
    assert fit["f_peak"] == pytest.approx(1.0, abs=1e-12)
    assert fit["s"] < 1e-10
    assert fit["fit_valid"] == 0 and fit["fit_method"] == "moments"


@pytest.mark.parametrize("which", ["lin", "log"])
def test_unit_area(which):
    f = np.random.default_rng(0).exponential(size=5000)
    out = analysis.force_distribution(f)
    width = np.diff(out[f"pf_{which}_edges"])
    inside = out[f"pf_{which}_counts"].sum()
    assert np.sum(out[f"pf_{which}_density"] * width) == pytest.approx(1.0, rel=1e-12)
    if which == "lin":
        assert inside == f.size  # the linear bins hold every force
    assert out["f"].mean() == pytest.approx(1.0)


def test_gaussian_fit_recovers_a_known_peak():
    rng = np.random.default_rng(3)
    # A Gaussian peak at 0.9, s = 0.08 on top of a broad exponential background.
    f = np.concatenate([rng.normal(0.9, 0.08, 40000), rng.exponential(0.5, 4000)])
    f = f[f > 0]
    fit = analysis.gaussian_peak_fit(f)
    assert fit["fit_gaussian"] == 1 and fit["fit_valid"] == 1
    assert abs(fit["f_peak"] - 0.9) < max(5 * fit["f_peak_err"], 0.005)
    assert abs(fit["s"] - 0.08) < max(5 * fit["s_err"], 0.008)
    lo, hi = fit["fit_window"]
    assert lo < 0.9 < hi and hi - lo < 0.5
    assert 0 < fit["f_peak_err"] < 0.01 and 0 < fit["s_err"] < 0.01


def test_explicit_window():
    rng = np.random.default_rng(4)
    f = np.concatenate([rng.normal(1.0, 0.05, 20000), rng.normal(0.3, 0.05, 20000)])
    fit = analysis.gaussian_peak_fit(f[f > 0], window=(0.8, 1.2))
    assert fit["f_peak"] == pytest.approx(1.0, abs=0.01)
    assert fit["s"] == pytest.approx(0.05, rel=0.1)


def test_pooled_normalisation_per_configuration_and_per_ensemble():
    a, b = np.full(10, 1.0), np.full(30, 3.0)
    per_conf = analysis.pooled_force_distribution([a, b])
    np.testing.assert_allclose(per_conf["f"], 1.0)
    per_ens = analysis.pooled_force_distribution([a, b], normalise="ensemble")
    mean = (10 * 1.0 + 30 * 3.0) / 40
    assert per_ens["f_mean"] == pytest.approx(mean)
    np.testing.assert_allclose(np.sort(per_ens["f"]), np.sort(np.r_[a, b] / mean))
    assert per_conf["n_configurations"] == 2


def test_bad_input():
    with pytest.raises(ValueError, match="forces"):
        analysis.force_distribution(np.array([1.0, -1.0]))
    with pytest.raises(ValueError, match="forces"):
        analysis.force_distribution(np.zeros(0))
    with pytest.raises(ValueError, match="normalise"):
        analysis.pooled_force_distribution([np.ones(3)], normalise="bad")
    with pytest.raises(ValueError, match="window"):
        analysis.gaussian_peak_fit(np.ones(10) + np.arange(10), window=(1.0, 0.5))
