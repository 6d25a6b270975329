"""Property-based tests of the public API against bad and extreme input (docs/reliability.md,
"Bad input").

The property, for every entry point: a call either returns finite, correctly shaped results or
raises ValueError / TypeError (or the entry point's documented error) whose message names the
offending parameter. Never another exception type, never NaN or inf in a result of finite
input, never a crash. Calls that could crash the interpreter (extreme boxes and radii in the
C++ core) run in a child process, so that a segfault is reported as a failure of one test.

Every callable of ``forcehet.__all__``, ``forcehet.analysis.__all__`` and
``forcehet.interop.__all__`` must have a fuzz test registered with ``@fuzzes(name)`` or be
listed, with the reason, in ``EXEMPT``: ``test_every_public_callable_is_fuzzed`` fails for a
new entry point that has neither. The example counts come from the hypothesis profile loaded
in tests/conftest.py (``ci`` by default).
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import os
import re
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import forcehet as fh
from forcehet import analysis, interop

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(fh.__file__)))  # forcehet under test

# --------------------------------------------------------------------------------------------
# The registry of fuzzed entry points

#: public name -> the fuzz tests that call it.
FUZZED: dict = {}

#: Public callables without a fuzz test here, and why.
EXEMPT = {
    "get_num_threads": "no argument; its count is tested in tests/test_threads.py",
    "set_num_threads": "the core's thread count; tested in tests/test_threads.py",
    # Exception and warning classes: raised, not called with user input.
    "ConvergenceWarning": "a warning class",
    "StoreError": "an exception class",
    # Result types: made by forcehet's engines and protocols, read-only results whose
    # producers are fuzzed below (energy, contacts, minimize, run_md, modes, protocols).
    "Contacts": "result type, made by contacts() (fuzzed)",
    "MdRun": "result type, made by run_md() (fuzzed)",
    "MinimizeResult": "result type, made by minimize() (fuzzed)",
    "Modes": "result type, made by modes() (fuzzed)",
    "ProtocolResult": "result type, made by the protocols (fuzzed)",
    "StoreRecord": "result type, made by Store reads (damaged stores: tests/test_store*.py)",
    "PowerLawFit": "result type, made by power_law_free_fit() (fuzzed)",
    # The readers are fuzzed with damaged files in tests/test_fuzz_readers.py; the Store's
    # damaged files (flipped bytes in every chunk, zeroed blocks, random flips, truncations,
    # kills) are enumerated rather than drawn, in tests/test_store_faults.py.
    "Store": "tests/test_store_faults.py (enumerated damage, not hypothesis)",
    "read_xyz": "tests/test_fuzz_readers.py",
    "read_lammps_data": "tests/test_fuzz_readers.py",
    "read_h5md": "tests/test_fuzz_readers.py",
    # Bridges to other tools' objects: their input is another library's object, exercised
    # against the real tools in tests/test_interop*.py; the packing side is a Packing.
    "from_universe": "takes an MDAnalysis Universe (tests/test_interop.py)",
    "to_universe": "makes an MDAnalysis Universe of a Packing (tests/test_interop.py)",
    "widget": "a k3d view of a Packing (tests/test_interop_views.py)",
    "lammps_input": "text of a LAMMPS input for a Packing (tests/test_interop_tools.py)",
    # Writers: their input is a Packing (fuzzed) and a path; tests/test_fuzz_readers.py
    # writes every file it damages with them.
    "write_xyz": "writer of a Packing; used by tests/test_fuzz_readers.py",
    "write_h5md": "writer of a Packing; used by tests/test_fuzz_readers.py",
    "write_lammps_data": "writer of a Packing; used by tests/test_fuzz_readers.py",
    "write_lammps_bonds": "writer of a Packing's contacts (tests/test_interop_tools.py)",
    # Ensemble bookkeeping over analysis.observe's dicts, and the stress map over a list of
    # packings: not yet fuzzed.
    "ensemble_mean": "not yet fuzzed: averages dicts made by analysis.observe",
    "pooled_force_distribution": "not yet fuzzed: pools force_distribution (fuzzed) inputs",
    "depth_normalised_forces": "not yet fuzzed: sediment forces (tests/test_analysis_forces.py)",
    "particle_pressure": "not yet fuzzed (tests/test_analysis_stress.py)",
    # The two heat-quench protocols run MD for times of order 100 sqrt(m/k) even when small;
    # their argument checks are covered in tests/test_glass.py.
    "glass": "too slow to fuzz (tests/test_glass.py covers its argument checks)",
    "melted_crystal": "too slow to fuzz (tests/test_glass.py covers its argument checks)",
    "jammed": "a bisection over minimisations; too slow to fuzz (tests/test_protocols.py)",
    "sediment_amorphous": "too slow to fuzz (tests/test_sediment.py)",
}


def fuzzes(*names):
    """Register the decorated test as a fuzz test of the public `names`."""

    def mark(fn):
        for name in names:
            FUZZED.setdefault(name, []).append(fn.__name__)
        return fn

    return mark


def _public_callables():
    out = {}
    for module in (fh, analysis, interop):
        for name in module.__all__:
            obj = getattr(module, name)
            if callable(obj) and not inspect.ismodule(obj):
                out[name] = f"{module.__name__}.{name}"
    return out


def test_every_public_callable_is_fuzzed():
    missing = [where for name, where in _public_callables().items() if name not in FUZZED | EXEMPT]
    assert not missing, (
        f"public callables without a fuzz test (@fuzzes) or an entry in EXEMPT: {missing}"
    )
    stale = sorted(set(EXEMPT) - set(_public_callables()))
    assert not stale, f"EXEMPT names no longer public: {stale}"
    both = sorted(set(EXEMPT) & set(FUZZED))
    assert not both, f"fuzzed and exempt at once: {both}"


# --------------------------------------------------------------------------------------------
# The contract


def _names(fn, args, kwargs) -> list:
    try:
        bound = inspect.signature(fn).bind_partial(*args, **kwargs)
        names = list(bound.arguments)
    except (TypeError, ValueError):
        names = list(kwargs)
    out = []
    for value in (*args, *kwargs.values()):
        # an error about a Packing's or a Model's part names that part
        if isinstance(value, fh.Packing):
            out.extend(("positions", "radii", "box", "periodic"))
        elif isinstance(value, fh.Model):
            out.extend(f.name for f in dataclasses.fields(value))
    for name in names:
        kind = inspect.signature(fn).parameters[name].kind
        if kind is inspect.Parameter.VAR_KEYWORD:
            out.extend(bound.arguments[name])
        else:
            out.append(name)
    return out


def check_finite(obj, where: str = "result", nan_ok=(), _depth: int = 0) -> None:
    """AssertionError unless every float in obj (arrays, dicts, dataclasses) is finite."""
    if _depth > 6 or obj is None or isinstance(obj, (bool, str, bytes, np.bool_)):
        return
    if isinstance(obj, (int, np.integer)):
        return
    if isinstance(obj, (float, np.floating)):
        assert np.isfinite(obj), f"{where} = {obj!r}"
        return
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind in "fc":
            assert np.all(np.isfinite(obj)), f"{where} has NaN or inf: {obj!r}"
        return
    if sp.issparse(obj):
        check_finite(obj.data, f"{where}.data", nan_ok, _depth + 1)
        return
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k not in nan_ok:
                check_finite(v, f"{where}[{k!r}]", nan_ok, _depth + 1)
        return
    if isinstance(obj, (list, tuple)):
        for n, v in enumerate(obj):
            check_finite(v, f"{where}[{n}]", nan_ok, _depth + 1)
        return
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            if f.name not in nan_ok:
                check_finite(getattr(obj, f.name), f"{where}.{f.name}", nan_ok, _depth + 1)


def contract(fn, *args, nan_ok=(), documented=(), **kwargs):
    """Call fn(*args, **kwargs) under the error contract; return the result or None when it
    raised an accepted error. ConvergenceWarning is the documented outcome of a step limit
    and is ignored; every other warning is an error (pytest's filter)."""
    names = _names(fn, args, kwargs)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", fh.ConvergenceWarning)
            out = fn(*args, **kwargs)
    except (ValueError, TypeError) as exc:
        msg = str(exc)
        named = [n for n in names if re.search(rf"(?<![A-Za-z_]){re.escape(n)}(?![A-Za-z_])", msg)]
        assert named, (
            f"{type(exc).__name__} from {fn.__name__} names none of the arguments {names}: {msg!r}"
        )
        return None
    except documented:
        return None
    check_finite(out, f"{fn.__name__}(...)", nan_ok)
    return out


# --------------------------------------------------------------------------------------------
# Strategies

ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)
WILD = st.one_of(
    ANY_FLOAT,
    st.integers(-(2**70), 2**70),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.complex_numbers(max_magnitude=1e3),
    st.just([1.0, 2.0]),
    st.just(np.array([1.0, np.nan])),
)


def log_uniform(lo: float, hi: float):
    return st.floats(np.log10(lo), np.log10(hi)).map(lambda e: float(10.0**e))


def wild_arrays(max_dims: int = 3):
    dtypes = st.one_of(
        hnp.floating_dtypes(sizes=(32, 64)),
        hnp.integer_dtypes(),
        hnp.unsigned_integer_dtypes(),
        hnp.boolean_dtypes(),
        hnp.complex_number_dtypes(),
        st.just(np.dtype("U2")),
    )
    return hnp.arrays(
        dtype=dtypes, shape=hnp.array_shapes(min_dims=0, max_dims=max_dims, min_side=0, max_side=5)
    )


@st.composite
def packings(draw, n_max: int = 10, ratio_max: float = 1e4, periodic=None):
    """A valid Packing: box lengths from 1e-3 to 1e12 d0, radii from 1e-4 to 30 box lengths
    relative to the box's scale, box / diameter at most ratio_max (beyond it the core's
    neighbour grid is tested in a child process)."""
    n = draw(st.integers(1, n_max))
    scale = draw(log_uniform(1e-3, 1e12))
    box = scale * np.array(draw(st.lists(st.floats(0.5, 2.0), min_size=3, max_size=3)))
    rel = draw(log_uniform(max(1.0 / ratio_max, 1e-4), 30.0))
    spread = draw(st.sampled_from([0.0, 0.1, 0.5]))
    radii = (
        scale
        * rel
        * (1.0 - spread * np.array(draw(st.lists(st.floats(0, 1), min_size=n, max_size=n))))
    )
    assume(np.all(box / (2 * radii.max()) <= ratio_max))
    frac = np.array(draw(st.lists(st.floats(-0.5, 1.5), min_size=3 * n, max_size=3 * n)))
    positions = frac.reshape(n, 3) * box
    # Centres at one point are drawn now and then (every function must refuse them or give a
    # finite answer); otherwise all distinct, also as periodic images, so that most examples
    # reach the checks beyond the engines' refusal.
    if n >= 2 and draw(st.integers(0, 9)) == 0:
        positions[1] = positions[0]
    else:
        assume(np.unique(np.round(np.mod(frac.reshape(n, 3), 1.0), 9), axis=0).shape[0] == n)
    if periodic is None:
        periodic = tuple(draw(st.lists(st.booleans(), min_size=3, max_size=3)))
    form = draw(st.sampled_from(["lengths", "scalar", "cell"]))
    if form == "scalar":
        box = float(box[0])
    elif form == "cell":
        box = np.diag(box)
    return fh.Packing(positions, radii, box, periodic)


def models(pair_only: bool = True):
    return st.builds(
        fh.Model,
        potential=st.sampled_from(fh.POTENTIALS),
        k=log_uniform(1e-100, 1e100),
        skin=st.sampled_from([0.0, 0.05, 0.3, 2.0]),
    )


def jammed_small(seed: int, cells: int = 1, fraction: float = 0.0, phi: float = 0.742):
    """A small minimised packing (fcc with vacancies), for modes and analysis."""
    p = fh.fcc(cells, phi=phi)
    if fraction:
        keep = np.ones(p.n, bool)
        keep[np.random.default_rng(seed).choice(p.n, max(1, round(fraction * p.n)), False)] = 0
        p = p.subset(keep).with_phi(phi)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        return fh.minimize(p, method="cg", max_steps=20_000).packing


# --------------------------------------------------------------------------------------------
# Packing and Model


@fuzzes("Packing")
@given(
    positions=st.one_of(wild_arrays(), WILD),
    radii=st.one_of(wild_arrays(2), WILD),
    box=st.one_of(wild_arrays(2), WILD),
    periodic=st.one_of(st.booleans(), wild_arrays(1), WILD),
)
def test_packing_rejects_bad_parts(positions, radii, box, periodic):
    p = contract(fh.Packing, positions, radii, box, periodic)
    if p is not None:
        assert p.positions.shape == (p.n, 3) and p.radii.shape == (p.n,) and p.box.shape == (3,)
        assert np.all(p.radii > 0) and np.all(p.box > 0)


@fuzzes("Packing")
@given(
    p=packings(),
    part=st.sampled_from(["positions", "radii", "box"]),
    bad=st.sampled_from([np.nan, np.inf, -np.inf, -1.0, 0.0]),
)
def test_packing_one_bad_entry_is_named(p, part, bad):
    parts = {"positions": p.positions.copy(), "radii": p.radii.copy(), "box": p.box.copy()}
    parts[part].flat[0] = bad
    if part == "positions" and np.isfinite(bad):
        return  # any finite position is allowed
    with pytest.raises(ValueError, match=part):
        fh.Packing(parts["positions"], parts["radii"], parts["box"], p.periodic)


@fuzzes("Packing")
@given(p=packings(), data=st.data())
def test_packing_values_and_subsets(p, data):
    check_finite(p.phi, "phi")
    check_finite(p.volume, "volume")
    assert p == fh.Packing(p.positions.copy(), p.radii.copy(), p.box.copy(), p.periodic)
    assert hash(p) == hash(fh.Packing(p.positions, p.radii, p.box, p.periodic))
    keep = data.draw(
        st.one_of(
            st.builds(
                slice,
                st.none() | st.integers(-15, 15),
                st.none() | st.integers(-15, 15),
                st.none() | st.integers(-3, 3),
            ),
            hnp.arrays(bool, p.n),
            st.lists(st.integers(-2 * p.n, 2 * p.n), max_size=8),
            hnp.arrays(
                np.int64,
                hnp.array_shapes(min_dims=0, max_dims=2, max_side=4),
                elements=st.integers(-p.n, p.n - 1),
            ),
            wild_arrays(1),
            WILD,
        )
    )
    sub = contract(p.subset, keep)
    if sub is not None:
        ref_pos = p.positions[keep if isinstance(keep, slice) else np.asarray(keep)]
        assert np.array_equal(sub.positions, ref_pos)
    phi = data.draw(st.one_of(st.floats(1e-6, 0.99), WILD))
    q = contract(p.with_phi, phi)
    if q is not None:
        assert q.phi == pytest.approx(phi, rel=1e-9)


@fuzzes("Model")
@given(
    potential=st.one_of(st.sampled_from(fh.POTENTIALS), WILD, st.just(np.array(["harmonic"]))),
    k=st.one_of(log_uniform(1e-120, 1e120), WILD),
    skin=st.one_of(st.floats(0, 5), WILD),
    gravity=st.one_of(st.floats(0, 1), WILD),
    base_z=st.one_of(st.none(), st.floats(-10, 10), WILD),
)
def test_model_validates_every_field(potential, k, skin, gravity, base_z):
    m = contract(fh.Model, potential, k, skin, gravity, base_z)
    if m is not None:
        assert 1e-100 <= m.k <= 1e100 and m.skin >= 0 and m.gravity >= 0
        assert m.potential in fh.POTENTIALS


# --------------------------------------------------------------------------------------------
# Evaluation and contacts


@fuzzes("energy", "forces", "stress", "pressure", "evaluate", "contacts")
@given(p=packings(), model=models(), min_contacts=st.one_of(st.integers(-2, 13), WILD))
def test_evaluation_is_finite_or_refused(p, model, min_contacts):
    out = contract(fh.evaluate, p, model)
    if out is None:
        return
    assert out["forces"].shape == (p.n, 3) and out["virial"].shape == (3, 3)
    assert out["energy"] >= 0
    assert contract(fh.energy, p, model) == out["energy"]
    assert contract(fh.forces, p, model).shape == (p.n, 3)
    assert contract(fh.stress, p, model).shape == (3, 3)
    contract(fh.pressure, p, model)
    c = contract(fh.contacts, p, model, min_contacts)
    if c is not None:
        assert c.z.shape == (p.n,) and c.rattlers.shape == (p.n,)
        assert np.all(c.force > 0) and np.all(c.overlap > 0)
        check_finite(c.z_mean, "z_mean")


@fuzzes("energy", "evaluate", "contacts")
@given(p=packings(n_max=4), model=st.one_of(WILD, st.just(fh.Model(gravity=0.1, base_z=0.0))))
def test_evaluation_rejects_bad_models(p, model):
    contract(fh.evaluate, p, model)
    contract(fh.contacts, p, model)


# --------------------------------------------------------------------------------------------
# Relaxation

METHODS = st.sampled_from(["fire", "cg", "lbfgs", "md"])


@fuzzes("minimize")
@given(
    p=packings(n_max=8, ratio_max=50.0),
    method=st.one_of(METHODS, WILD),
    model=models(),
    ftol=st.one_of(log_uniform(1e-14, 0.9), WILD),
    force_tol=st.one_of(st.just(0.0), log_uniform(1e-14, 1.0), WILD),
    max_steps=st.one_of(st.integers(1, 300), st.integers(-5, 0), st.just(10**30), WILD),
    progress=st.one_of(st.none(), st.booleans(), st.just(lambda info: None), WILD),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_minimize_is_finite_or_refused(p, method, model, ftol, force_tol, max_steps, progress):
    r = contract(
        fh.minimize,
        p,
        method,
        ftol,
        max_steps,
        model=model,
        force_tol=force_tol,
        progress=progress,
        progress_every=50,
    )
    if r is not None:
        assert r.packing.positions.shape == p.positions.shape
        assert r.stress.shape == (3, 3) and r.energy >= 0
        assert r.stopped_by in (
            "force",
            "energy",
            "round_off",
            "max_steps",
            "stalled",
            "interrupted",
            "static",
            "steps",
        )


@fuzzes("run_md", "quench")
@given(
    p=packings(n_max=6, ratio_max=50.0),
    model=models(),
    steps=st.one_of(st.integers(0, 200), WILD),
    dt=st.one_of(st.none(), st.floats(1e-4, 0.4), WILD),
    damping=st.one_of(st.floats(0, 2), WILD),
    temperature=st.one_of(st.floats(0, 2), WILD),
    seed=st.one_of(
        st.integers(0, 2**64 - 1),
        st.just(np.random.SeedSequence(3)),
        st.builds(np.random.default_rng, st.integers(0, 9)),
        WILD,
    ),
    record_every=st.one_of(st.integers(0, 50), WILD),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_md_is_finite_or_refused(p, model, steps, dt, damping, temperature, seed, record_every):
    run = contract(
        fh.run_md,
        p,
        steps,
        model=model,
        dt=dt,
        damping=damping,
        temperature=temperature,
        seed=seed,
        record_every=record_every,
    )
    if run is not None:
        assert run.velocities.shape == (p.n, 3)
        assert run.trace["energy"].shape == run.trace["step"].shape
    r = contract(fh.quench, p, model=model, max_steps=steps, dt=dt, damping=damping)
    if r is not None:
        assert r.method == "md"


# --------------------------------------------------------------------------------------------
# Vibrations


@fuzzes("hessian", "modes")
@given(
    seed=st.integers(0, 50),
    fraction=st.sampled_from([0.0, 0.1, 0.3]),
    n_modes=st.one_of(st.none(), st.integers(-2, 40), WILD),
    solver=st.one_of(st.sampled_from(["auto", "dense", "sparse"]), WILD),
    remove_rattlers=st.booleans(),
    sigma=st.one_of(st.none(), st.floats(-1.0, -1e-8), WILD),
    zero_tol=st.one_of(st.just(1e-8), WILD),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_modes_are_finite_or_refused(
    seed, fraction, n_modes, solver, remove_rattlers, sigma, zero_tol
):
    p = jammed_small(seed, cells=2, fraction=fraction)
    H = contract(fh.hessian, p, remove_rattlers=remove_rattlers)
    if H is not None:
        assert H.shape[0] == H.shape[1] and H.shape[0] % 3 == 0
        assert abs(H - H.T).max() <= 1e-12 * abs(H).max()
    m = contract(
        fh.modes,
        p,
        n_modes,
        solver=solver,
        remove_rattlers=remove_rattlers,
        sigma=sigma,
        zero_tol=zero_tol,
        # documented: a packing not at a minimum (negative eigenvalues) or no convergence
        documented=(RuntimeError,),
    )
    if m is not None:
        assert np.all(m.frequencies >= 0)
        if n_modes is not None:
            assert m.frequencies.size <= n_modes


# --------------------------------------------------------------------------------------------
# Analysis


POSITIVE_FORCES = hnp.arrays(
    np.float64,
    st.integers(0, 300),
    elements=st.one_of(log_uniform(1e-12, 1e12), st.floats(0.5, 1.5)),
)


@fuzzes("force_distribution")
@given(
    forces=st.one_of(POSITIVE_FORCES, wild_arrays(2), WILD),
    mean=st.one_of(st.none(), log_uniform(1e-6, 1e6), WILD),
    lin_width=st.one_of(st.just(0.05), log_uniform(1e-3, 10.0), WILD),
    log_bins_per_decade=st.one_of(st.integers(1, 30), WILD),
    log_min=st.one_of(st.none(), log_uniform(1e-12, 1.0), WILD),
)
def test_force_distribution(forces, mean, lin_width, log_bins_per_decade, log_min):
    out = contract(
        analysis.force_distribution,
        forces,
        mean,
        lin_width=lin_width,
        log_bins_per_decade=log_bins_per_decade,
        log_min=log_min,
    )
    if out is not None:
        n = np.asarray(forces).size
        assert out["pf_lin_counts"].sum() == n
        assert out["pf_lin_density"].shape == out["pf_lin_centres"].shape


@fuzzes("gaussian_peak_fit")
@given(
    f=st.one_of(
        POSITIVE_FORCES,
        hnp.arrays(np.float64, st.integers(2, 400), elements=st.floats(0.2, 3.0)),
        wild_arrays(1),
        WILD,
    ),
    window=st.one_of(st.none(), st.tuples(st.floats(0, 3), st.floats(0, 3)), WILD),
)
def test_gaussian_peak_fit(f, window):
    # documented: reduced chi^2 is NaN for the moments of a window (no fit)
    out = contract(analysis.gaussian_peak_fit, f, window, nan_ok=("fit_chi2_red",))
    if out is not None:
        assert out["fit_window"].shape == (2,)
        assert out["fit_valid"] in (0, 1)


@fuzzes("power_law_free_fit")
@given(
    x=st.one_of(
        hnp.arrays(np.float64, st.integers(0, 8), elements=log_uniform(1e-3, 1e3)),
        wild_arrays(1),
        WILD,
    ),
    y=st.one_of(
        hnp.arrays(np.float64, st.integers(0, 8), elements=log_uniform(1e-3, 1e3)),
        wild_arrays(1),
        WILD,
    ),
)
def test_power_law_free_fit(x, y):
    contract(analysis.power_law_free_fit, x, y)


@given(
    p=packings(n_max=12, ratio_max=50.0, periodic=(True, True, True)),
    r_max=st.one_of(st.none(), st.floats(0.1, 1.2), WILD),
    nbins=st.one_of(st.none(), st.integers(-1, 500), WILD),
    keep=st.one_of(st.none(), hnp.arrays(bool, st.integers(0, 14)), wild_arrays(1), WILD),
)
def check_radial_distribution(p, r_max, nbins, keep):
    # r_max relative to half the box, so that the histogram has pairs to count; boxes far
    # larger than r_max are test_huge_and_tiny_boxes_never_crash_or_hang's
    if isinstance(r_max, float) and 0.1 <= r_max <= 1.2:
        r_max *= 0.5 * float(np.min(p.box))
    print(
        "CASE",
        repr(p.positions.tolist()),
        p.radii.tolist(),
        p.box.tolist(),
        repr(r_max),
        repr(nbins),
        flush=True,
    )
    out = contract(analysis.radial_distribution, p, r_max, nbins, keep)
    if out is not None:
        assert out["g_r"].shape == out["r_centres"].shape == out["pair_counts"].shape


@fuzzes("radial_distribution")
def test_radial_distribution_in_a_child_process():
    # The examples run in a child so that a crash of the core's pair histogram is reported
    # as a failure (its last CASE line is the input) instead of ending the suite.
    # conftest first: it loads the suite's Hypothesis profile (fixed examples, no deadline),
    # which a bare child process would not.
    code = "import conftest, test_fuzz_api as t; t.check_radial_distribution()"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([PYTHON_DIR, os.path.dirname(__file__)]))
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        preexec_fn=_limit_memory,
    )
    last = [ln for ln in proc.stdout.splitlines() if ln.startswith("CASE")][-1:]
    assert proc.returncode == 0, (proc.returncode, last, proc.stderr[-1500:])


@fuzzes(
    "contact_angles",
    "coordination",
    "collinear_fraction",
    "bond_order",
    "fcc_order",
    "order_parameters",
    "ordered",
    "observe",
    "particle_stress",
    "fcc_pressure",
)
@given(
    seed=st.integers(0, 30),
    fraction=st.sampled_from([0.0, 0.05, 0.3]),
    nbins=st.one_of(st.integers(-1, 400), WILD),
    threshold=st.one_of(st.floats(80, 185), WILD),
    cutoff=st.one_of(st.floats(0.0, 3.0), WILD),
    cells=st.one_of(st.integers(-1, 4), WILD),
    wrong=st.one_of(WILD, st.just(fh.fcc(1))),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_contact_and_order_observables(seed, fraction, nbins, threshold, cutoff, cells, wrong):
    p = jammed_small(seed, cells=2, fraction=fraction)
    c = fh.contacts(p)
    for obj in (p, c):
        out = contract(analysis.contact_angles, obj, nbins=nbins)
        if out is not None:
            assert out["theta_counts"].shape == (nbins,)
        out = contract(analysis.coordination, obj)
        assert out["z"].shape == (p.n,)
        contract(analysis.collinear_fraction, obj, threshold_degrees=threshold)
    contract(analysis.bond_order, p, cutoff=cutoff)
    contract(analysis.fcc_order, p, cells)
    obs = contract(analysis.order_parameters, p)
    assert contract(analysis.ordered, obs) in (True, False)
    # documented: reduced chi^2 is NaN when the peak is summarised by moments
    contract(analysis.observe, p, c, nan_ok=("fit_chi2_red",))
    contract(analysis.particle_stress, p, c)
    contract(analysis.fcc_pressure, 0.75)
    # a wrong object where a Packing or Contacts is expected
    contract(analysis.coordination, wrong if not isinstance(wrong, fh.Packing) else c, wrong)
    contract(analysis.contact_angles, p, wrong)


@fuzzes("contact_angles", "coordination", "bond_order", "observe", "particle_stress", "stress_map")
@given(p=packings(n_max=8, ratio_max=50.0), model=models())
@settings(max_examples=max(10, settings().max_examples // 2))
def test_observables_of_any_packing_are_finite_or_refused(p, model):
    # The observables on packings straight from the strategy: not minimised, with overlaps up
    # to whole diameters, a single particle, boxes of any scale and centres at one point.
    c = contract(fh.contacts, p, model)
    if c is None:
        return
    # The angle and collinearity counts grow as the square of the contacts per particle;
    # spheres far wider than the box (thousands of images each) are tests/test_core_interrupt.py's
    # and tests/test_refusal_regressions.py's, which need no minutes per example.
    assume(c.size <= 20_000)
    for obj in (p, c):
        contract(analysis.contact_angles, obj)
        contract(analysis.coordination, obj)
    contract(analysis.bond_order, p, c)
    contract(analysis.particle_stress, p, c)
    contract(analysis.stress_map, p)
    # documented: the peak fit's figures are NaN (fit_valid 0) without a contact force, and
    # fcc_bragg where no fcc cell count fits the box
    fit = ("f_peak", "f_peak_err", "s", "s_err", "fit_window", "f_std")
    obs = contract(analysis.observe, p, c, nan_ok=("fit_chi2_red", "fcc_bragg", *fit))
    if obs is not None:
        if obs["fit_valid"] or obs["forces"].size:
            check_finite({k: obs[k] for k in fit}, "observe(...) fit")
        else:
            assert obs["fit_reason"] == "no contact force"
    H = contract(fh.hessian, p, model=model)
    if H is not None:
        assert H.shape[0] == H.shape[1] <= 3 * p.n and H.shape[0] % 3 == 0


# --------------------------------------------------------------------------------------------
# Lattices and protocols

SEEDS = st.one_of(
    st.integers(0, 2**64 - 1),
    st.integers(0, 1000).map(np.random.SeedSequence),
    st.integers(0, 1000).map(np.random.default_rng),
    WILD,
)


@fuzzes("fcc", "random_packing")
@given(
    cells=st.one_of(
        st.integers(-1, 3), st.tuples(st.integers(0, 2), st.integers(1, 2), st.integers(1, 2)), WILD
    ),
    phi=st.one_of(log_uniform(1e-20, 0.99), WILD),
    diameter=st.one_of(log_uniform(1e-3, 1e3), WILD),
    n=st.one_of(st.integers(-1, 20), WILD),
    seed=st.one_of(st.integers(0, 2**32), WILD),
)
def test_lattices(cells, phi, diameter, n, seed):
    p = contract(fh.fcc, cells, phi, diameter)
    if p is not None:
        assert p.phi == pytest.approx(phi, rel=1e-9)
    q = contract(fh.random_packing, n, phi, seed)
    if q is not None:
        assert q.n == n


@fuzzes("vacancies", "bidisperse")
@given(
    protocol=st.sampled_from(["vacancies", "bidisperse"]),
    cells=st.one_of(
        st.integers(1, 2), st.tuples(st.integers(1, 2), st.integers(1, 2), st.integers(1, 2)), WILD
    ),
    fraction=st.one_of(st.none(), st.sampled_from([0.0, 0.02, 0.1, 0.3, 0.99]), WILD),
    label=st.one_of(st.none(), st.sampled_from(sorted(fh.LABELS)), WILD),
    seed=SEEDS,
    steps=st.one_of(st.integers(1, 4), WILD),
    phi=st.one_of(st.floats(0.6, 0.9), WILD),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_crystal_protocols(protocol, cells, fraction, label, seed, steps, phi):
    fn = getattr(fh, protocol)
    r = contract(fn, cells, fraction, label=label, seed=seed, steps=steps, phi=phi, max_steps=2000)
    if r is not None:
        assert isinstance(r.params["seed"], int)
        assert r.params["arguments"]["seed"] == r.params["seed"]
        assert r.packing.n == r.minimization.packing.n


@fuzzes("amorphous")
@given(
    n=st.one_of(st.integers(0, 16), WILD),
    phi=st.one_of(st.floats(0.3, 0.95), WILD),
    seed=SEEDS,
    method=st.one_of(st.none(), METHODS, WILD),
)
@settings(max_examples=max(10, settings().max_examples // 2))
def test_amorphous(n, phi, seed, method):
    r = contract(fh.amorphous, n, phi, seed=seed, method=method, max_steps=500)
    if r is not None:
        assert r.packing.n == n and isinstance(r.params["seed"], int)


@fuzzes("sediment")
@given(
    gravity=st.one_of(log_uniform(1e-5, 20.0), WILD),
    fraction=st.one_of(st.none(), st.sampled_from([0.0, 0.06]), WILD),
    seed=SEEDS,
    window=st.one_of(st.just((0.5, 0.5)), st.tuples(st.floats(0, 3), st.floats(0, 3)), WILD),
)
@settings(max_examples=max(5, settings().max_examples // 5))
def test_sediment(gravity, fraction, seed, window):
    r = contract(
        fh.sediment,
        (2, 2, 3),
        fraction,
        gravity=gravity,
        seed=seed,
        window=window,
        max_steps=3000,
    )
    if r is not None:
        assert 0 < r.details["phi_bulk"] < 1
        assert r.details["surface_z"] > r.details["base_z"]


# --------------------------------------------------------------------------------------------
# The core with extreme boxes and radii, in a child process

_CHILD = textwrap.dedent(
    """
    import json, sys, warnings
    import numpy as np
    import forcehet as fh
    warnings.simplefilter("ignore", fh.ConvergenceWarning)
    cases = json.load(sys.stdin)
    for case in cases:
        print("START", json.dumps(case), flush=True)
        L, r, n, what = case["box"], case["radius"], case["n"], case["call"]
        try:
            if what == "fcc":
                out = fh.energy(fh.fcc(1, phi=case["phi"]))
            else:
                rng = np.random.default_rng(n)
                p = fh.Packing(rng.uniform(0, L, (n, 3)), np.full(n, r), L)
                if what == "energy":
                    out = fh.energy(p)
                elif what == "contacts":
                    out = float(fh.contacts(p).size)
                elif what == "rdf":
                    g = fh.analysis.radial_distribution(p, r_max=L * 1e-6, nbins=10)
                    out = float(g["pair_counts"].sum())
                else:
                    out = fh.minimize(p, method=what, max_steps=50).energy
            ok = bool(np.isfinite(out))
            print("RESULT", json.dumps({"finite": ok, "value": repr(out)}), flush=True)
        except (ValueError, TypeError) as e:
            print("REFUSED", json.dumps({"type": type(e).__name__, "msg": str(e)}), flush=True)
        except Exception as e:
            print("OTHER", json.dumps({"type": type(e).__name__, "msg": str(e)}), flush=True)
    """
)


#: Address space of a child (bytes): a runaway allocation fails there instead of taking the
#: machine's memory.
CHILD_MEMORY = 4 * 2**30


def _limit_memory():
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY, CHILD_MEMORY))


def run_child(cases: list, timeout: float = 20.0) -> list:
    """Run the cases in child interpreters: [(case, outcome, info)] for every case.

    A case after whose START line the child died is a "CRASH"; one that ran past `timeout`
    seconds is a "HANG"; a new child then takes the cases left."""
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    outcomes, todo = [], list(cases)
    while todo:
        proc = subprocess.Popen(
            [sys.executable, "-c", _CHILD],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
            preexec_fn=_limit_memory,
        )
        try:
            out, err = proc.communicate(json.dumps(todo), timeout=timeout + 0.5 * len(todo))
            hung = False
        except subprocess.TimeoutExpired:
            proc.kill()
            out, err = proc.communicate()
            hung = True
        current, done = None, 0
        for line in out.splitlines():
            tag, _, rest = line.partition(" ")
            if tag == "START":
                current = json.loads(rest)
            elif tag in ("RESULT", "REFUSED", "OTHER"):
                outcomes.append((current, tag, json.loads(rest)))
                current, done = None, done + 1
        if current is None and not hung and done == len(todo):
            break
        what = "HANG" if hung else "CRASH"
        outcomes.append(
            (current or todo[done], what, {"returncode": proc.returncode, "stderr": err[-300:]})
        )
        todo = todo[done + 1 :]
    return outcomes


def _violations(outcomes) -> list:
    bad = []
    for case, tag, info in outcomes:
        if tag == "RESULT" and not info["finite"]:
            bad.append((case, "non-finite", info))
        elif tag == "REFUSED" and not re.search(r"\b(box|radii|positions|phi)\b", info["msg"]):
            bad.append((case, "error names no parameter", info))
        elif tag in ("OTHER", "CRASH", "HANG"):
            bad.append((case, tag, info))
    return bad


EXTREME_CASES = [
    {"box": L, "radius": r, "n": n, "call": call}
    for L in (1e-3, 1.0, 1e3, 1e6, 1e9, 1e12)
    for r in (1e-6, 1e-3, 0.5, 1e3, 1e6)
    for n, call in ((5, "energy"), (5, "contacts"), (4, "fire"))
    # box / d and d / box up to about 1e6: the range the core handles today (beyond: below)
    if L / (2 * r) <= 1e6 and 2 * r / L <= 2e6
]


def test_extreme_boxes_and_radii_in_a_child_process():
    outcomes = run_child(EXTREME_CASES)
    assert len(outcomes) == len(EXTREME_CASES)
    bad = _violations(outcomes)
    assert not bad, bad[:3]


# The C++ core's neighbour grid for boxes far larger than the particles, and its image count
# for boxes far smaller: each call must return a finite result or a clear error, never crash
# or hang (fh.energy(fh.fcc(1, phi=1e-23)) once segfaulted, box / d = 5e8 ran out of memory
# and d / box = 2e9 did not return). Child processes keep the suite alive if one regresses.
HUGE_BOX_CASES = (
    [
        {"box": 0, "radius": 0, "n": 0, "call": "fcc", "phi": phi}
        for phi in (1e-20, 1e-21, 1e-23, 1e-30, 1e-60)
    ]
    + [
        {"box": L, "radius": r, "n": 5, "call": call}
        for L, r in (
            (1e6, 1e-3),
            (1e9, 1e-3),
            (1e12, 1e-3),
            (1e12, 1e-6),
            (1e9, 0.5),
            (1e12, 0.5),
        )
        for call in ("energy", "contacts", "fire")
    ]
    # d / box of 2e9 and beyond
    + [{"box": L, "radius": r, "n": 5, "call": "energy"} for L, r in ((1e-3, 1e6), (1.0, 1e9))]
    + [{"box": L, "radius": 0.05 * L, "n": 5, "call": "rdf"} for L in (1.0, 1e3, 1e9)]
)


def test_huge_and_tiny_boxes_never_crash_or_hang():
    outcomes = run_child(HUGE_BOX_CASES, timeout=10.0)
    bad = _violations(outcomes)
    assert len(outcomes) == len(HUGE_BOX_CASES) and not bad, bad[:3]


def test_core_refuses_k_outside_the_range():
    # Model refuses k outside K_RANGE; the core, called directly, must refuse it too (the
    # range is where energies and forces of a unit overlap stay representable).
    code = textwrap.dedent(
        """
        import numpy as np
        from forcehet import _core
        import forcehet as fh
        p = fh.fcc(1, phi=0.8)
        for k in (1e-300, 1e-101, 1e101, 1e300):
            try:
                _core.evaluate(p.positions, p.radii, p.box, p.periodic, "harmonic", k)
                print("ACCEPTED", k)
            except ValueError as e:
                print("REFUSED", k, "k" in str(e))
        """
    )
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env
    )
    assert proc.returncode == 0, proc.stderr[-500:]
    lines = proc.stdout.split("\n")
    assert [ln for ln in lines if ln.startswith("REFUSED")] == [ln for ln in lines if ln], (
        proc.stdout
    )
    assert all(ln.endswith("True") for ln in lines if ln), proc.stdout


def test_coincident_centres_are_refused_by_every_engine():
    # Two particles at one centre: every engine (evaluate, the minimisers, MD) and everything
    # built on the contact network (the Hessian and its modes, per-particle stresses, stress
    # maps, bond order) refuses them with a ValueError naming the positions, rather than
    # dropping the pair, whose overlap is a whole contact distance.
    code = textwrap.dedent(
        """
        import warnings
        import numpy as np
        import forcehet as fh
        from forcehet import analysis
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        p = fh.Packing(np.zeros((2, 3)), np.ones(2), 1.0, False)
        q = fh.fcc(2, phi=0.742)
        x = q.positions.copy()
        x[5] = x[3]
        q = fh.Packing(x, q.radii, q.box, q.periodic)
        calls = {m: (lambda m=m: fh.minimize(p, m, max_steps=5).energy) for m in
                 ("fire", "cg", "lbfgs", "md")}
        calls["run_md"] = lambda: fh.run_md(p, 1).max_force
        calls["contacts"] = lambda: fh.contacts(q).z_mean
        calls["hessian"] = lambda: fh.hessian(q).nnz
        calls["modes"] = lambda: fh.modes(q, 3).frequencies[0]
        calls["particle_stress"] = lambda: analysis.particle_stress(q).sum()
        calls["stress_map"] = lambda: analysis.stress_map(q)["map"].sum()
        calls["bond_order"] = lambda: analysis.bond_order(q)["q6_mean"]
        calls["observe"] = lambda: len(analysis.observe(q))
        for name, call in calls.items():
            try:
                print(name, "RESULT", call())
            except ValueError as e:
                print(name, "REFUSED", "positions" in str(e))
            except Exception as e:
                print(name, "OTHER", type(e).__name__)
        """
    )
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, env=env
    )
    assert proc.returncode == 0, proc.stderr[-500:]
    lines = [ln.split() for ln in proc.stdout.splitlines()]
    assert len(lines) == 12 and all(ln[1:] == ["REFUSED", "True"] for ln in lines), proc.stdout
