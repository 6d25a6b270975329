"""Bad input: a ValueError that names the parameter, from the Python API; TypeError or
ValueError (never a crash or a silent wrong answer) from the raw forcehet._core functions."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet
from forcehet import Packing, _core

X = np.random.default_rng(0).uniform(0.0, 3.0, (10, 3))
R = np.full(10, 0.5)
BOX = np.full(3, 3.0)
PER = (True, True, True)


def bad(value, where, index=0):
    """A copy of X (or R, BOX) with `value` at one entry."""
    a = {"x": X, "r": R, "box": BOX}[where].astype(float).copy()
    a.flat[index] = value
    return a


PACKING_CASES = [
    # (positions, radii, box, periodic, parameter named in the message)
    (X[:, :2], R, BOX, PER, "positions"),
    (X[0], R, BOX, PER, "positions"),
    (X[..., None], R, BOX, PER, "positions"),
    (X.astype(complex), R, BOX, PER, "positions"),
    (X.astype(str), R, BOX, PER, "positions"),
    (np.array(X, dtype=object), R, BOX, PER, "positions"),
    (bad(np.nan, "x"), R, BOX, PER, "positions"),
    (bad(np.inf, "x", 7), R, BOX, PER, "positions"),
    (bad(-np.inf, "x", 29), R, BOX, PER, "positions"),
    (np.zeros((0, 3)), np.zeros(0), BOX, PER, "positions"),  # empty packing
    (X, R[:-1], BOX, PER, "radii"),
    (X, R[:, None], BOX, PER, "radii"),
    (X, R.astype(bool), BOX, PER, "radii"),
    (X, bad(np.nan, "r", 3), BOX, PER, "radii"),
    (X, bad(np.inf, "r", 3), BOX, PER, "radii"),
    (X, bad(0.0, "r", 3), BOX, PER, "radii"),
    (X, bad(-0.5, "r", 9), BOX, PER, "radii"),
    (X, R, BOX[:2], PER, "box"),
    (X, R, np.full((3, 1), 3.0), PER, "box"),
    (X, R, bad(0.0, "box", 1), PER, "box"),
    (X, R, bad(-3.0, "box", 2), PER, "box"),
    (X, R, bad(np.nan, "box", 0), PER, "box"),
    (X, R, bad(np.inf, "box", 0), PER, "box"),
    (X, R, BOX, (True, False), "periodic"),
    (X, R, BOX, "xyz", "periodic"),
]


@pytest.mark.parametrize("x, r, box, per, name", PACKING_CASES)
def test_packing_rejects(x, r, box, per, name):
    with pytest.raises(ValueError, match=name):
        Packing(x, r, box, per)


def test_packing_is_read_only_and_copied():
    x = X.copy()
    p = Packing(x, R, BOX)
    x[0, 0] = 99.0
    assert p.positions[0, 0] != 99.0
    with pytest.raises(ValueError):
        p.positions[0, 0] = 1.0


@pytest.mark.parametrize("phi", [0.0, -0.1, 1.0, 1.5, np.nan, np.inf, "0.5", None, True])
def test_phi_range(phi):
    p = Packing(X, R, BOX)
    with pytest.raises(ValueError, match="phi"):
        p.with_phi(phi)
    with pytest.raises(ValueError, match="phi"):
        forcehet.fcc(2, phi=phi)
    with pytest.raises(ValueError, match="phi"):
        forcehet.random_packing(10, phi, seed=1)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: forcehet.fcc(0), "cells"),
        (lambda: forcehet.fcc(-2), "cells"),
        (lambda: forcehet.fcc(2.5), "cells"),
        (lambda: forcehet.fcc((1, 2)), "cells"),
        (lambda: forcehet.fcc(2, diameter=0.0), "diameter"),
        (lambda: forcehet.fcc(2, diameter=np.nan), "diameter"),
        (lambda: forcehet.random_packing(0, 0.5, seed=1), "n"),
        (lambda: forcehet.random_packing(10, 0.5, seed=-1), "seed"),
        (lambda: forcehet.random_packing(10, 0.5, seed=1.5), "seed"),
        (lambda: forcehet.random_packing(10, 0.5, seed=1, radii=np.ones(3)), "radii"),
        (lambda: forcehet.random_packing(3, 0.5, seed=1, radii=[0.5, 0.0, 0.5]), "radii"),
    ],
)
def test_lattice_rejects(call, name):
    with pytest.raises(ValueError, match=name):
        call()


P = forcehet.fcc(1)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(method="bfgs"), "method"),
        (dict(method=None), "method"),
        (dict(ftol=0.0), "ftol"),
        (dict(ftol=-1e-10), "ftol"),
        (dict(ftol=1.0), "ftol"),
        (dict(ftol=np.nan), "ftol"),
        (dict(max_steps=0), "max_steps"),
        (dict(max_steps=2.5), "max_steps"),
        (dict(force_tol=-1.0), "force_tol"),
        (dict(force_tol=np.inf), "force_tol"),
        (dict(progress_every=0), "progress_every"),
        (dict(fire={"dt_maximum": 1.0}), "fire"),
        (dict(cg={"line_tol": 0.0}), "cg"),
        (dict(unknown_option=1), "unknown"),
    ],
)
def test_minimize_rejects(kwargs, name):
    with pytest.raises(ValueError, match=name):
        forcehet.minimize(P, **kwargs)


@pytest.mark.parametrize(
    "func",
    [
        forcehet.energy,
        forcehet.forces,
        forcehet.stress,
        forcehet.pressure,
        forcehet.evaluate,
        forcehet.contacts,
    ],
)
def test_evaluators_reject(func):
    with pytest.raises(TypeError, match="model"):
        func(P, "morse")
    if func is not forcehet.contacts:  # contacts are pairs whatever else the scene has
        with pytest.raises(ValueError, match="external terms"):
            func(P, forcehet.Model(gravity=1e-3, base_z=0.0))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(skin=-0.1), "skin"),
        (dict(skin=np.nan), "skin"),
        (dict(potential="lennard-jones"), "potential"),
        (dict(k=0.0), "k"),
        (dict(k=-1.0), "k"),
        (dict(k=np.nan), "k"),
        (dict(k=1e-300), "k"),
        (dict(k=1e300), "k"),
        (dict(gravity=-1.0, base_z=0.0), "gravity"),
        (dict(gravity=1e-3), "base"),
        (dict(base_z=np.inf), "base_z"),
    ],
)
def test_model_rejects(kwargs, name):
    with pytest.raises(ValueError, match=name):
        forcehet.Model(**kwargs)


def test_contacts_rejects():
    with pytest.raises(ValueError, match="min_contacts"):
        forcehet.contacts(P, min_contacts=-1)


# ---- the raw core: every array is checked for dtype, layout, shape and finiteness ----------


def core_calls(x, r, box):
    """Each raw entry point applied to (x, r, box)."""
    stop = _core.StopCriteria()
    return [
        lambda: _core.evaluate(x, r, box, PER, "harmonic", 1.0),
        lambda: _core.neighbor_pairs(x, r, box, PER, 0.1, False),
        lambda: _core.neighbor_pairs(x, r, box, PER, 0.1, True),
        lambda: _core.contacts(x, r, box, PER, "harmonic", 1.0),
        lambda: _core.minimize(
            x, r, box, PER, "fire", "harmonic", 1.0, stop, 0.1, _core.FireParams(), _core.CgParams()
        ),
        lambda: _core.minimize(
            x, r, box, PER, "cg", "harmonic", 1.0, stop, 0.1, _core.FireParams(), _core.CgParams()
        ),
    ]


RAW_BAD = {
    "float32 positions": (X.astype(np.float32), R, BOX),
    "int positions": (X.astype(np.int64), R, BOX),
    "fortran positions": (np.asfortranarray(X), R, BOX),
    "strided positions": (np.repeat(X, 2, axis=0)[::2], R, BOX),
    "list positions": (X.tolist(), R, BOX),
    "positions (N, 2)": (np.ascontiguousarray(X[:, :2]), R, BOX),
    "positions (3N,)": (X.ravel().copy(), R, BOX),
    "NaN positions": (bad(np.nan, "x", 4), R, BOX),
    "inf positions": (bad(np.inf, "x", 4), R, BOX),
    "float32 radii": (X, R.astype(np.float32), BOX),
    "radii too short": (X, R[:5].copy(), BOX),
    "zero radius": (X, bad(0.0, "r", 2), BOX),
    "negative radius": (X, bad(-1.0, "r", 2), BOX),
    "NaN radius": (X, bad(np.nan, "r", 2), BOX),
    "box (2,)": (X, R, BOX[:2].copy()),
    "zero box": (X, R, bad(0.0, "box", 2)),
    "negative box": (X, R, bad(-1.0, "box", 2)),
    "NaN box": (X, R, bad(np.nan, "box", 2)),
    "int box": (X, R, BOX.astype(np.int64)),
}


@pytest.mark.parametrize("case", list(RAW_BAD))
def test_raw_core_rejects(case):
    x, r, box = RAW_BAD[case]
    for call in core_calls(x, r, box):
        with pytest.raises((TypeError, ValueError)):
            call()


def test_raw_core_other_arguments():
    stop = _core.StopCriteria()
    fp, cp = _core.FireParams(), _core.CgParams()
    with pytest.raises(ValueError, match="potential"):
        _core.evaluate(X, R, BOX, PER, "lj", 1.0)
    with pytest.raises(ValueError, match="k"):
        _core.evaluate(X, R, BOX, PER, "harmonic", 0.0)
    with pytest.raises(ValueError, match="skin"):
        _core.neighbor_pairs(X, R, BOX, PER, -1.0, False)
    with pytest.raises(ValueError, match="skin"):
        _core.neighbor_pairs(X, R, BOX, PER, np.nan, False)
    with pytest.raises(ValueError, match="method"):
        _core.minimize(X, R, BOX, PER, "sd", "harmonic", 1.0, stop, 0.1, fp, cp)
    with pytest.raises(TypeError):
        _core.evaluate(X, R, BOX, (True, True), "harmonic", 1.0)
    for field, value in [
        ("ftol", 0.0),
        ("ftol", 2.0),
        ("max_steps", 0),
        ("force_tol", -1.0),
        ("progress_every", 0),
        ("etol", -1.0),
    ]:
        s = _core.StopCriteria()
        setattr(s, field, value)
        with pytest.raises(ValueError, match=field):
            _core.minimize(X, R, BOX, PER, "fire", "harmonic", 1.0, s, 0.1, fp, cp)
    f = _core.FireParams()
    f.dt_max = 0.01  # below dt_start
    with pytest.raises(ValueError, match="fire"):
        _core.minimize(X, R, BOX, PER, "fire", "harmonic", 1.0, stop, 0.1, f, cp)
    c = _core.CgParams()
    c.max_move = 0.0
    with pytest.raises(ValueError, match="cg"):
        _core.minimize(X, R, BOX, PER, "cg", "harmonic", 1.0, stop, 0.1, fp, c)


def test_raw_contact_graph_functions():
    i = np.array([0, 1, 2], dtype=np.int64)
    j = np.array([1, 2, 0], dtype=np.int64)
    np.testing.assert_array_equal(_core.coordination(i, j, 3), [2, 2, 2])
    with pytest.raises(TypeError):
        _core.rattlers(i.astype(np.int32), j.astype(np.int32), 3)
    with pytest.raises(TypeError):
        _core.rattlers(i.astype(float), j, 3)
    with pytest.raises(ValueError):
        _core.rattlers(i, j, 2)  # index 2 outside [0, 2)
    with pytest.raises(ValueError):
        _core.rattlers(np.array([0, -1]), np.array([1, 2]), 3)
    with pytest.raises(ValueError):
        _core.rattlers(i, j, -1)
    with pytest.raises(ValueError):
        _core.rattlers(i, j, 3, -1)
    # Lengths that differ, and indices beyond the range of a C int: rejected, not read past.
    with pytest.raises(ValueError):
        _core.rattlers(i, j[:2].copy(), 3)
    with pytest.raises(ValueError):
        _core.coordination(i, j[:2].copy(), 3)
    with pytest.raises(ValueError):
        _core.coordination(np.array([0, 2**32]), np.array([1, 2]), 3)
    with pytest.raises(ValueError):
        _core.rattlers(np.array([0, 2**32 + 1]), np.array([1, 2]), 3)
    with pytest.raises((TypeError, ValueError)):
        _core.rattlers(i[:, None].copy(), j[:, None].copy(), 3)


def test_empty_arrays_in_the_core_do_not_crash():
    """N = 0 is refused by Packing, but the core itself handles it without a crash."""
    x, r = np.zeros((0, 3)), np.zeros(0)
    assert _core.evaluate(x, r, BOX, PER, "harmonic", 1.0)["energy"] == 0.0
    assert len(_core.neighbor_pairs(x, r, BOX, PER, 0.1, False)[0]) == 0
    assert len(_core.contacts(x, r, BOX, PER, "harmonic", 1.0)["i"]) == 0
    assert _core.rattlers(np.zeros(0, np.int64), np.zeros(0, np.int64), 0).size == 0
