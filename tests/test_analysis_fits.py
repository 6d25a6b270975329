"""Honest fits: the Gaussian peak fit of P(f) says when it is not a fit, and the free
power-law fit recovers exponents with standard errors."""

from __future__ import annotations

import numpy as np
import pytest

from forcehet import analysis
from forcehet.analysis.force_distribution import CHI2_RED_MAX


def test_flat_distribution_is_not_a_peak():
    f = np.random.default_rng(1).uniform(0.5, 1.5, 20000)
    fit = analysis.gaussian_peak_fit(f)
    assert fit["fit_valid"] == 0
    assert fit["fit_reason"]


def test_exponential_plateau_is_not_a_peak():
    f = np.random.default_rng(2).exponential(1.0, 20000)
    fit = analysis.gaussian_peak_fit(f[f > 0])
    assert fit["fit_valid"] == 0
    assert "peak" in fit["fit_reason"]


def test_gaussian_peak_is_valid_and_recovered():
    rng = np.random.default_rng(3)
    f = np.concatenate([rng.normal(0.9, 0.08, 40000), rng.exponential(0.5, 4000)])
    fit = analysis.gaussian_peak_fit(f[f > 0])
    assert fit["fit_valid"] == 1, fit["fit_reason"]
    assert fit["fit_method"] == "gaussian" and fit["fit_reason"] == ""
    assert fit["fit_chi2_red"] < CHI2_RED_MAX
    # within 4 standard errors of the truth, and the errors are small
    assert abs(fit["f_peak"] - 0.9) < 4 * fit["f_peak_err"] and fit["f_peak_err"] < 0.003
    assert abs(fit["s"] - 0.08) < 4 * fit["s_err"] and fit["s_err"] < 0.003
    assert fit["s"] < fit["f_std"]


def test_pure_gaussian_is_valid():
    f = np.random.default_rng(5).normal(1.0, 0.1, 20000)
    fit = analysis.gaussian_peak_fit(f)
    assert fit["fit_valid"] == 1, fit["fit_reason"]
    assert fit["s"] == pytest.approx(0.1, abs=4 * fit["s_err"])


def test_two_peaks_fail_the_chi2():
    rng = np.random.default_rng(6)
    # Two overlapping peaks of equal weight: one Gaussian does not describe the window.
    f = np.concatenate([rng.normal(0.9, 0.05, 50000), rng.normal(1.05, 0.05, 50000)])
    fit = analysis.gaussian_peak_fit(f)
    assert fit["fit_valid"] == 0
    assert "chi^2" in fit["fit_reason"]


def test_delta_peak_is_moments_not_a_fit():
    fit = analysis.gaussian_peak_fit(np.ones(100))
    assert fit["fit_method"] == "moments" and fit["fit_gaussian"] == 0
    assert fit["fit_valid"] == 0
    assert "not a fit" in fit["fit_reason"]


def test_free_power_law_recovers_the_exponent():
    rng = np.random.default_rng(7)
    x = np.geomspace(0.05, 2.0, 12)
    y_err = 0.03 * 0.4 * x**1.5
    y = 0.4 * x**1.5 + rng.normal(0.0, y_err)
    fit = analysis.power_law_free_fit(x, -y, y_err)  # the magnitude is fitted
    assert fit.weighted and fit.points == 12
    assert abs(fit.exponent - 1.5) < 4 * fit.exponent_err and fit.exponent_err < 0.05
    assert abs(fit.amplitude - 0.4) < 4 * fit.amplitude_err
    assert 0.2 < fit.chi2_red < 3.0
    unweighted = analysis.power_law_free_fit(x, y)
    assert not unweighted.weighted
    assert abs(unweighted.exponent - 1.5) < 4 * unweighted.exponent_err


def test_free_power_law_bad_input():
    with pytest.raises(ValueError, match="at least 3 points"):
        analysis.power_law_free_fit([1.0, 2.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="y_err"):
        analysis.power_law_free_fit([1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [-1.0, 0.1, 0.1])
    with pytest.raises(ValueError, match="same shape"):
        analysis.power_law_free_fit([1.0, 2.0, 3.0], [1.0, 2.0])


def test_depth_normalised_forces_remove_a_linear_gradient():
    import forcehet as fh
    from forcehet.system.packing import Packing

    # A column of fcc under a pressure growing with depth: forces scaled by the height
    # factor of their contact; after normalisation each slab has mean 1.
    p0 = fh.fcc((3, 3, 6))
    p = Packing(p0.positions, p0.radii, p0.box, (True, True, False))
    c = fh.contacts(p)
    z_mid = 0.5 * (p.positions[c.i, 2] + p.positions[c.j, 2])
    force = c.force * (1.0 + 3.0 * (z_mid.max() - z_mid))
    out = analysis.depth_normalised_forces(p, {"i": c.i, "j": c.j, "force": force}, slab=1.0)
    slab = np.searchsorted(out["slab_edges"], out["z_mid"], side="right") - 1
    for s in np.unique(slab):
        assert out["f"][slab == s].mean() == pytest.approx(1.0, rel=1e-12)
    global_f = force / force.mean()
    assert np.std(out["f"]) < 0.3 * np.std(global_f)
    with pytest.raises(ValueError, match="slab"):
        analysis.depth_normalised_forces(p, c, slab=0.0)


def test_a_window_that_holds_no_force_is_refused():
    # two forces far above the window: no moments to report, so no NaN either
    with pytest.raises(ValueError, match=r"holds none of the 2 forces"):
        analysis.gaussian_peak_fit(np.array([2.477, 2.756]), (1.82, 2.19))
