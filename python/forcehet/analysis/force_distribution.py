"""The normal contact force distribution P(f), f = F / <F>, and the Gaussian fit to its
primary peak (physics.md, "Observables"; the study's Fig. 5).

Binning. Linear bins have width LIN_WIDTH = 1 / 25.5 (so that f = 1, the fcc value, sits at a
bin centre) from f = 0 to past the largest f. The bins for a log axis are logarithmically
spaced in f from LOG_MIN (or the smallest f) to the largest f, LOG_BINS_PER_DECADE a decade,
on a fixed grid with the powers of ten (f = 1 among them) at bin centres; they resolve the
many small forces of the disordered packings. Both densities are per unit f, normalised to
unit area: sum(density * width) = 1 over the forces that fall in the bins (every force, for
the linear bins); empty bins have density 0.

Gaussian fit (window rule). On a histogram of bin width h = 2 IQR(f) n^(-1/3)
(Freedman-Diaconis), clipped to [FIT_WIDTH_MIN, LIN_WIDTH], the peak bin is the maximum of
the three-bin running mean; the window is the contiguous run of bins around it whose running
mean stays at or above half the peak, widened to at least 2 bins each side. A Gaussian
A exp(-(f - f_peak)^2 / (2 s^2)) is fitted by scipy.optimize.curve_fit to the densities in the
window, weighted by their Poisson errors (absolute_sigma), and the standard errors of f_peak
and s are the square roots of the covariance diagonal.

Goodness and validity. Every fit reports its reduced chi^2 (sum of squared normalised
residuals over points - 3), the points used and the window. It is valid ("fit_valid" 1) only
when all of these hold, otherwise "fit_reason" names each that fails:
- a peak exists: the peak bin is neither the first nor the last populated bin, and its
  running-mean count exceeds the raw count of each window-edge bin by at least
  PEAK_SIGMAS = 3 Poisson standard deviations, sqrt(peak + edge);
- the fitted centre lies inside the window, and the width is no wider than the
  distribution: s - PEAK_SIGMAS s_err <= std(f) over the whole sample (a peak on a broad
  background has s well below std(f); a pure Gaussian has s = std(f));
- the reduced chi^2 is at most CHI2_RED_MAX = 5;
- the window holds at least 5 populated bins (fewer: a delta peak such as fcc's).
When curve_fit cannot fit (too few populated bins, or no convergence), f_peak and s are the
mean and standard deviation of the forces in the window, labelled "fit_method" = "moments",
and the result is never valid. Figures and summaries show valid fits only.
"""

from __future__ import annotations

import warnings

import numpy as np

from forcehet._validate import integer, is_pair, real_array, real_number
from forcehet.system.model import K_RANGE
from forcehet.system.packing import LENGTH_RANGE

LIN_WIDTH = 1.0 / 25.5
LOG_BINS_PER_DECADE = 10
LOG_MIN = 1e-4
FIT_WIDTH_MIN = 1e-3
#: At most this many bins span a sample's histogram: a few outliers far above the peak widen
#: the bins instead of allocating one bin per FIT_WIDTH_MIN up to them.
MAX_BINS = 100_000
#: The peak must stand this many Poisson standard deviations above each window edge.
PEAK_SIGMAS = 3.0
#: Largest reduced chi^2 of a valid Gaussian peak fit.
CHI2_RED_MAX = 5.0
#: Default slab width (d0) of the depth normalisation of protocol (iii) forces.
SLAB_WIDTH = 2.0


#: The largest contact force the model's ranges allow: k <= 1e100 and overlaps below a
#: diameter <= 1e50 d0 (system.model.K_RANGE, system.packing.LENGTH_RANGE). Larger values
#: would overflow the sums of squares of the fits.
MAX_FORCE = K_RANGE[1] * LENGTH_RANGE[1]


def _positive_forces(forces, name: str = "forces") -> np.ndarray:
    if all(hasattr(forces, attr) for attr in ("force", "backbone", "rattlers")):
        forces = forces.force[forces.backbone]  # a Contacts: its backbone contacts
    f = real_array(forces, name, (-1,))
    if f.size and not np.all((f > 0) & (f <= MAX_FORCE)):
        raise ValueError(
            f"{name} must be in (0, {MAX_FORCE:g}] (contact force magnitudes), got "
            f"{f.min():.6g} to {f.max():.6g}"
        )
    return f


def _density(f: np.ndarray, edges: np.ndarray):
    counts, _ = np.histogram(f, bins=edges)
    width = np.diff(edges)
    total = counts.sum()
    density = counts / (total * width) if total else np.zeros(width.size)
    return counts, density


def force_distribution(
    forces,
    mean: float | None = None,
    *,
    lin_width: float = LIN_WIDTH,
    log_bins_per_decade: int = LOG_BINS_PER_DECADE,
    log_min: float | None = None,
) -> dict:
    """P(f) of one set of contact forces on linear and logarithmic bins.

    Args:
        forces: (C,) contact force magnitudes F > 0 (units k d0), rattlers' contacts removed,
            or a forcehet.Contacts (its backbone contacts are taken).
        mean: <F> to normalise by; default the mean of `forces` (per configuration).
        lin_width: width of the linear bins in f.
        log_bins_per_decade: bins a decade of f on the log bins.
        log_min: lowest edge of the log bins; default min(LOG_MIN, smallest f).

    Returns:
        dict: "f" (C,) the normalised forces F / <F>; "f_mean" <F> (k d0);
        "pf_lin_edges", "pf_lin_centres", "pf_lin_counts", "pf_lin_density";
        "pf_log_edges", "pf_log_centres" (geometric centres), "pf_log_counts",
        "pf_log_density" (per unit f).
    """
    f_raw = _positive_forces(forces)
    if f_raw.size == 0:
        raise ValueError("forces: need at least one contact force")
    f_mean = (
        float(f_raw.mean()) if mean is None else real_number(mean, "mean", low=0.0, low_open=True)
    )
    lin_width = real_number(lin_width, "lin_width", low=0.0, low_open=True)
    f = f_raw / f_mean
    n_lin = float(np.floor(f.max() / lin_width)) + 1
    if not n_lin <= MAX_BINS:
        raise ValueError(
            f"lin_width={lin_width:g} needs {n_lin:.3g} linear bins up to f = {f.max():.3g} "
            f"(at most {MAX_BINS}); use a wider lin_width or check mean"
        )
    n_lin = int(n_lin)
    lin_edges = lin_width * np.arange(n_lin + 1)
    lin_counts, lin_density = _density(f, lin_edges)
    lo = (
        min(LOG_MIN, float(f.min()))
        if log_min is None
        else real_number(log_min, "log_min", low=0.0, low_open=True)
    )
    hi = float(f.max())
    # A fixed grid with the powers of ten (f = 1 among them) at bin centres.
    bpd = integer(log_bins_per_decade, "log_bins_per_decade", low=1, high=1000)
    k_lo = int(np.floor(np.log10(lo) * bpd - 0.5))
    k_hi = max(int(np.floor(np.log10(hi) * bpd - 0.5)) + 1, k_lo + 1)
    log_edges = 10.0 ** ((np.arange(k_lo, k_hi + 1) + 0.5) / bpd)
    log_counts, log_density = _density(f, log_edges)
    return {
        "f": f,
        "f_mean": f_mean,
        "pf_lin_edges": lin_edges,
        "pf_lin_centres": 0.5 * (lin_edges[1:] + lin_edges[:-1]),
        "pf_lin_counts": lin_counts,
        "pf_lin_density": lin_density,
        "pf_log_edges": log_edges,
        "pf_log_centres": np.sqrt(log_edges[1:] * log_edges[:-1]),
        "pf_log_counts": log_counts,
        "pf_log_density": log_density,
    }


def _gauss(x, a, mu, s):
    return a * np.exp(-0.5 * ((x - mu) / s) ** 2)


def _window(f: np.ndarray):
    q75, q25 = np.percentile(f, [75, 25])
    h = float(np.clip(2.0 * (q75 - q25) * f.size ** (-1.0 / 3.0), FIT_WIDTH_MIN, LIN_WIDTH))
    h = max(h, float(f.max()) / MAX_BINS)
    edges = h * np.arange(int(np.floor(f.max() / h)) + 2)
    counts, _ = np.histogram(f, bins=edges)
    smooth = np.convolve(counts, np.ones(3) / 3.0, mode="same")
    peak = int(np.argmax(smooth))
    lo = hi = peak
    while lo > 0 and smooth[lo - 1] >= 0.5 * smooth[peak]:
        lo -= 1
    while hi < counts.size - 1 and smooth[hi + 1] >= 0.5 * smooth[peak]:
        hi += 1
    lo, hi = max(0, min(lo, peak - 2)), min(counts.size - 1, max(hi, peak + 2))
    return edges, counts, lo, hi, h


def gaussian_peak_fit(f, window: tuple | None = None) -> dict:
    """Gaussian fit to the primary peak of P(f), with its goodness and validity (module
    docstring: window rule and validity rule).

    Args:
        f: (C,) normalised forces F / <F> (or any positive sample).
        window: (lo, hi) to fit on instead of the automatic window; it is then binned with
            the same width rule.

    Returns:
        dict: "f_peak", "f_peak_err", "s", "s_err" (in units of f); "fit_window" (2,) the
        (lo, hi) range fitted; "fit_points" bins used (forces, for moments);
        "fit_method" "gaussian" (curve_fit) or "moments" (mean and std in the window, not a
        fit); "fit_gaussian" 1 or 0 likewise; "fit_chi2_red" reduced chi^2 (NaN for
        moments); "f_std" std of the whole sample; "fit_valid" 1 when the validity rule
        holds, else 0; "fit_reason" "" or the failed conditions joined by "; ".
    """
    f = _positive_forces(f, "f")
    if f.size < 2:
        raise ValueError("f: need at least two forces to fit a peak")
    edges, counts, lo, hi, h = _window(f)
    smooth = np.convolve(counts, np.ones(3) / 3.0, mode="same")
    peak = int(np.argmax(smooth))
    if window is not None:
        if not is_pair(window):
            raise ValueError(f"window must be (lo, hi), got {window!r}")
        wlo, whi = (real_number(w, "window", low=0.0) for w in window)
        if not whi > wlo:
            raise ValueError(f"window must be (lo, hi) with hi > lo, got {window!r}")
        lo = int(np.clip(np.floor(wlo / h), 0, counts.size - 1))
        hi = int(np.clip(np.ceil(whi / h) - 1, lo, counts.size - 1))
        peak = lo + int(np.argmax(smooth[lo : hi + 1]))
    w_lo, w_hi = float(edges[lo]), float(edges[hi + 1])
    sel = counts[lo : hi + 1]
    centres = 0.5 * (edges[lo : hi + 1] + edges[lo + 1 : hi + 2])
    inside = f[(f >= w_lo) & (f < w_hi)]
    if inside.size == 0:  # only a window given by the caller can miss every force
        raise ValueError(
            f"window={window!r} holds none of the {f.size} forces (they lie in "
            f"[{f.min():.3g}, {f.max():.3g}])"
        )
    f_std = float(f.std())
    reasons = []
    populated = np.flatnonzero(counts)
    if peak <= populated[0] or peak >= populated[-1]:
        reasons.append("no interior peak (maximum at the edge of the distribution)")
    else:
        top = smooth[peak]
        for edge in (lo, hi):
            if top - counts[edge] < PEAK_SIGMAS * np.sqrt(top + counts[edge]):
                reasons.append(
                    f"peak not {PEAK_SIGMAS:g} sigma above the window edge at "
                    f"f = {0.5 * (edges[edge] + edges[edge + 1]):.3f}"
                )
                break
    fitted = False
    if np.count_nonzero(sel) >= 5:
        # imported here: scipy.optimize costs seconds at import, most users never fit
        from scipy.optimize import OptimizeWarning, curve_fit

        density = sel / (f.size * h)
        sigma = np.sqrt(np.maximum(sel, 1)) / (f.size * h)
        mu0 = float(inside.mean())
        s0 = max(float(inside.std()), h)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", OptimizeWarning)
                p, cov = curve_fit(
                    _gauss,
                    centres,
                    density,
                    p0=(density.max(), mu0, s0),
                    sigma=sigma,
                    absolute_sigma=True,
                    maxfev=10000,
                )
            err = np.sqrt(np.diag(cov))
            fitted = bool(np.all(np.isfinite(err)))
        except (RuntimeError, OptimizeWarning):
            fitted = False
    else:
        reasons.append("fewer than 5 populated bins in the window (a delta peak)")
    if fitted:
        resid = (density - _gauss(centres, *p)) / sigma
        chi2 = float(np.sum(resid**2) / max(sel.size - 3, 1))
        s = float(abs(p[2]))
        if not w_lo <= p[1] <= w_hi:
            reasons.append("fitted centre outside the window")
        if s - PEAK_SIGMAS * float(err[2]) > f_std:
            reasons.append(f"s = {s:.3g} wider than the distribution's std {f_std:.3g}")
        if not chi2 <= CHI2_RED_MAX:
            reasons.append(f"reduced chi^2 = {chi2:.3g} above {CHI2_RED_MAX:g}")
        return {
            "f_peak": float(p[1]),
            "f_peak_err": float(err[1]),
            "s": s,
            "s_err": float(err[2]),
            "fit_window": np.array([w_lo, w_hi]),
            "fit_points": int(sel.size),
            "fit_method": "gaussian",
            "fit_gaussian": 1,
            "fit_chi2_red": chi2,
            "f_std": f_std,
            "fit_valid": int(not reasons),
            "fit_reason": "; ".join(reasons),
        }
    if np.count_nonzero(sel) >= 5:
        reasons.append("curve_fit found no Gaussian")
    reasons.append("moments of the window, not a fit")
    n = inside.size
    s = float(inside.std(ddof=1)) if n > 1 else 0.0
    return {
        "f_peak": float(inside.mean()),
        "f_peak_err": s / np.sqrt(n),
        "s": s,
        "s_err": s / np.sqrt(2.0 * (n - 1)) if n > 1 else 0.0,
        "fit_window": np.array([w_lo, w_hi]),
        "fit_points": int(n),
        "fit_method": "moments",
        "fit_gaussian": 0,
        "fit_chi2_red": float("nan"),
        "f_std": f_std,
        "fit_valid": 0,
        "fit_reason": "; ".join(reasons),
    }


def depth_normalised_forces(packing, contacts, slab: float = SLAB_WIDTH) -> dict:
    """Forces normalised by the mean force at their depth (protocol iii, under gravity).

    The contacts are binned by the height z of their midpoint (z_i + z_j) / 2 in slabs of
    width `slab` from the lowest midpoint up, and each force is divided by the mean force of
    its slab, so that P(f) shows the heterogeneity at one depth, not the pressure gradient.
    Only backbone contacts (both ends non-rattlers, rattlers removed iteratively) enter.

    Args:
        packing: the Packing (z is axis 2, not periodic under gravity).
        contacts: its forcehet.Contacts, or a dict / tuple with i, j, force (a store
            record's contacts_arrays; the rattlers are then found from i, j).
        slab: slab width in d0, > 0.

    Returns:
        dict: "f" (C_b,) F / <F>_slab; "z_mid" (C_b,) midpoint heights (d0);
        "slab_edges" (S + 1,) d0; "slab_mean_force" (S,) k d0 (NaN for empty slabs);
        "slab_counts" (S,) contacts per slab.
    """
    from forcehet import _core
    from forcehet.system.contact_network import MIN_CONTACTS, Contacts, contact_arrays
    from forcehet.system.packing import Packing

    if not isinstance(packing, Packing):
        raise ValueError(f"packing must be a forcehet.Packing, got {type(packing).__name__}")
    slab = real_number(slab, "slab", low=0.0, low_open=True)
    if isinstance(contacts, Contacts):
        keep = np.asarray(contacts.backbone, dtype=bool)
        i, j = np.asarray(contacts.i)[keep], np.asarray(contacts.j)[keep]
        force = np.asarray(contacts.force)[keep]
    else:
        arr = contact_arrays(contacts, packing.n)
        if arr is None:
            raise ValueError("contacts: need the contacts (i, j, force) of the packing")
        rattlers = np.asarray(_core.rattlers(arr["i"], arr["j"], packing.n, MIN_CONTACTS))
        keep = ~(rattlers[arr["i"]] | rattlers[arr["j"]])
        i, j, force = arr["i"][keep], arr["j"][keep], arr["force"][keep]
    force = _positive_forces(force)
    if force.size == 0:
        raise ValueError("contacts: no backbone contact to normalise")
    z = np.asarray(packing.positions)[:, 2]
    z_mid = 0.5 * (z[i] + z[j])
    z0 = float(z_mid.min())
    idx = np.floor((z_mid - z0) / slab).astype(np.int64)
    n_slab = int(idx.max()) + 1
    counts = np.bincount(idx, minlength=n_slab)
    sums = np.bincount(idx, weights=force, minlength=n_slab)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(counts > 0, sums / np.maximum(counts, 1), np.nan)
    return {
        "f": force / mean[idx],
        "z_mid": z_mid,
        "slab_edges": z0 + slab * np.arange(n_slab + 1),
        "slab_mean_force": mean,
        "slab_counts": counts,
    }


def pooled_force_distribution(force_arrays, normalise: str = "configuration", **binning) -> dict:
    """P(f) of an ensemble: the forces of several configurations pooled into one histogram.

    Args:
        force_arrays: sequence of (C_k,) contact force arrays, one per configuration.
        normalise: "configuration" (default): each configuration's forces are divided by
            its own <F> before pooling; "ensemble": all by the mean over every contact of
            the ensemble.
        **binning: lin_width, log_bins_per_decade, log_min of force_distribution.

    Returns:
        the dict of force_distribution over the pooled f (with "f_mean" the ensemble mean
        <F>, in k d0), plus the Gaussian peak fit keys of gaussian_peak_fit, "normalise"
        and "n_configurations".
    """
    arrays = [_positive_forces(a) for a in force_arrays]
    if not arrays or any(a.size == 0 for a in arrays):
        raise ValueError("force_arrays: need at least one non-empty force array")
    if normalise not in ("configuration", "ensemble"):
        raise ValueError(f"normalise must be 'configuration' or 'ensemble', got {normalise!r}")
    pooled = np.concatenate(arrays)
    ensemble_mean = float(pooled.mean())
    if normalise == "configuration":
        pooled = np.concatenate([a / a.mean() for a in arrays])
        out = force_distribution(pooled, mean=1.0, **binning)
    else:
        out = force_distribution(pooled, mean=ensemble_mean, **binning)
    out["f_mean"] = ensemble_mean
    out.update(gaussian_peak_fit(out["f"]))
    out["normalise"] = normalise
    out["n_configurations"] = len(arrays)
    return out
