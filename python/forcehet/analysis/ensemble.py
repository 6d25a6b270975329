"""Means over an ensemble of realisations (seeds) with their standard errors."""

from __future__ import annotations

import numbers

import numpy as np


def _mean_sem(values: np.ndarray):
    n = values.shape[0]
    mean = values.mean(axis=0)
    sem = values.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.zeros_like(mean)
    return mean, sem


def ensemble_mean(samples) -> dict:
    """Mean and standard error of the mean over realisations.

    Args:
        samples: a sequence of numbers, of equally shaped arrays, or of dicts (e.g. the
            outputs of analysis.observe for several seeds).

    Returns:
        For numbers or arrays: {"mean", "sem", "n"}, sem = std(ddof=1) / sqrt(n) (0 when
        n = 1). For dicts: {key: mean, key + "_sem": sem, ..., "n": n} over every key whose
        values are numbers, or arrays of one shape in every sample (per-configuration
        arrays of varying length, such as "forces", are left out; pool them with
        pooled_force_distribution instead).
    """
    samples = list(samples)
    if not samples:
        raise ValueError("samples: need at least one realisation")
    n = len(samples)
    if all(isinstance(s, dict) for s in samples):
        out = {}
        for key in samples[0]:
            vals = [s.get(key) for s in samples]
            if any(v is None or isinstance(v, (str, bytes)) for v in vals):
                continue
            arrs = [np.asarray(v) for v in vals]
            if any(a.dtype.kind not in "biuf" for a in arrs):
                continue
            if len({a.shape for a in arrs}) != 1:
                continue
            mean, sem = _mean_sem(np.stack(arrs).astype(np.float64))
            out[key] = float(mean) if mean.ndim == 0 else mean
            out[key + "_sem"] = float(sem) if sem.ndim == 0 else sem
        out["n"] = n
        return out
    arrs = [np.asarray(s, dtype=np.float64) for s in samples]
    if len({a.shape for a in arrs}) != 1:
        raise ValueError("samples: every realisation must have the same shape")
    mean, sem = _mean_sem(np.stack(arrs))
    scalar = all(isinstance(s, numbers.Real) for s in samples) or mean.ndim == 0
    if scalar:
        return {"mean": float(mean), "sem": float(sem), "n": n}
    return {"mean": mean, "sem": sem, "n": n}
