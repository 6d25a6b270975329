"""Checks for arguments crossing into forcehet: every failure names the parameter and the
accepted range, so bad input never reaches the C++ core as a crash or a silent NaN."""

from __future__ import annotations

import numbers

import numpy as np


def real_array(value, name: str, shape: tuple, *, positive: bool = False) -> np.ndarray:
    """Return `value` as a C-contiguous float64 array of the given shape.

    `shape` entries may be -1 (any length). Raises ValueError naming `name` for a wrong shape,
    a non-real dtype, NaN or inf, or (with `positive`) an entry <= 0.
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name} must be an array of real numbers, got dtype {arr.dtype}")
    if arr.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, arr.shape)):
        dims = ["N" if s == -1 else str(s) for s in shape]
        want = "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"
        raise ValueError(f"{name} must have shape {want}, got {arr.shape}")
    arr = np.ascontiguousarray(arr, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (found NaN or inf)")
    if positive and arr.size and not np.all(arr > 0):
        raise ValueError(f"{name} must be > 0 everywhere (min is {arr.min()!r})")
    return arr


def is_pair(value) -> bool:
    """True when value is a sequence (or 1-D array) of exactly two entries: a (lo, hi) window
    or an (n_a, n_b) grid. Strings, scalars, None and ragged nestings are not."""
    if isinstance(value, (str, bytes)):
        return False
    try:
        return np.ndim(value) == 1 and len(value) == 2
    except (TypeError, ValueError):
        return False


def as_mask(value, n: int, name: str) -> np.ndarray:
    """Return `value` as a C-contiguous (n,) bool array; ValueError names `name` for any other
    dtype (integers too: an index array is not a mask) or shape."""
    arr = np.asarray(value)
    if arr.dtype != np.bool_:
        raise ValueError(f"{name} must be a bool array of shape ({n},), got dtype {arr.dtype}")
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    return np.ascontiguousarray(arr)


def real_number(value, name: str, *, low=None, high=None, low_open=False, high_open=False) -> float:
    """A finite real number in the interval given; ValueError names the range otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    x = float(value)
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    interval = f"{lo}{'-inf' if low is None else low}, {'inf' if high is None else high}{hi}"
    bad = not np.isfinite(x)
    if low is not None:
        bad |= x <= low if low_open else x < low
    if high is not None:
        bad |= x >= high if high_open else x > high
    if bad:
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return x


def integer(value, name: str, *, low=None, high=None) -> int:
    """An integer in [low, high]; ValueError names the range otherwise."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(f"{name} must be in [{low}, {'inf' if high is None else high}], got {v}")
    return v


def choice(value, name: str, options) -> str:
    """One of `options` (strings); ValueError lists them otherwise."""
    # Only a str can be one of the options: `in` would compare an array elementwise (and
    # then raise, or accept a one-element array), and an unhashable value cannot be looked up.
    if not isinstance(value, str) or value not in options:
        raise ValueError(f"{name} must be one of {sorted(options)}, got {value!r}")
    return value


def as_seed(seed, name: str = "seed") -> int:
    """An explicit seed as the int stored with a result: an int in [0, 2^64), or a
    numpy SeedSequence or Generator, from which one 64-bit integer is drawn (so the stored
    int makes the same result again; a Generator is advanced by the draw)."""
    if isinstance(seed, np.random.SeedSequence):
        return int(seed.generate_state(1, np.uint64)[0])
    if isinstance(seed, np.random.Generator):
        return int(seed.integers(0, 2**63, dtype=np.int64))
    return integer(seed, name, low=0, high=2**64 - 1)
