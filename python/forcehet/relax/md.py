"""Molecular dynamics: NVE, damped quenches to T = 0 and a seeded Langevin bath, each one
call into the core (cpp/include/forcehet/integrate.hpp), GIL released.

Units (physics.md): m = 1, d0 = 1 and the model's k set the scales, so that a run is the same
for every k: times and time steps are in sqrt(m / k), damping rates in sqrt(k / m),
temperatures and kinetic energies in k d0^2 (k_B = 1), velocities in d0 sqrt(k / m), and the
model's gravity is the dimensionless m g d0 / k. The conversion to the core's absolute units
happens here, once.

Time step: the contact stiffness kappa = V'' (2 k for the harmonic potential) sets it.
``default_dt`` is 0.1 sqrt(2 m / kappa) (0.1 for k = 1). Steps at or above the stability
limit 2 / sqrt(2 kappa z_max / m), z_max = 12 (Gershgorin bound on the dynamical matrix:
0.289 for k = 1), raise ValueError.

Static criterion (the end of a quench or of a sedimentation): max_i |F_i| <= ftol <F>
(or <= force_tol when an absolute force_tol > 0 is given) and kinetic energy per particle
K / N <= ke_tol (k d0^2; the default ke_tol = None means F_tol^2 / k, the scale of the
kinetic energy a residual force F_tol gives a unit mass over a time sqrt(m / k)).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from forcehet import _core
from forcehet._validate import as_seed, integer, real_array, real_number
from forcehet.relax.result import (
    DEFAULT_FTOL,
    MinimizeResult,
    make_result,
    model_params,
    progress_callback,
)
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing

#: Viscous damping of the quench (sqrt(k / m)). Weakly disordered packings relax fastest with
#: strong damping, amorphous ones with weak damping (their slow modes are underdamped); 0.3
#: bounds the loss on both sides (the sweep is in docs/performance.md, "Dynamics").
DEFAULT_DAMPING = 0.3

#: Upper bound on damping, temperature, ke_tol and |velocity| in the model's units. With k in
#: K_RANGE = [1e-100, 1e100] it keeps their values in the core's absolute units finite (a
#: damping of 1e300 sqrt(k / m) would overflow float64 there); any such value is far outside
#: physics anyway (a damping above ~1e3 / dt already stops every particle in one step).
MAX_MODEL_UNITS = 1e100


def stability_limit(model: Model | None = None) -> float:
    """The largest time step accepted, 2 / sqrt(2 kappa z_max / m), z_max = 12, in units of
    sqrt(m / k) (0.289 for the harmonic potential)."""
    model = as_model(model)
    return float(_core.md_stability_limit(model.potential, model.k)) * np.sqrt(model.k)


def default_dt(model: Model | None = None) -> float:
    """0.1 sqrt(2 m / kappa): 0.1 sqrt(m / k) for the harmonic potential (about 0.35 of the
    stability limit; omega_max dt <= 0.4 in fcc)."""
    # stability_limit = 2 / sqrt(24 kappa), so 0.1 sqrt(2 / kappa) = 0.05 sqrt(48) * limit
    return stability_limit(model) * 0.05 * np.sqrt(48.0)


def maxwell_boltzmann(n: int, temperature: float, seed: int) -> np.ndarray:
    """(n, 3) velocities drawn at temperature T (unit masses), centre-of-mass velocity
    removed and rescaled so that the kinetic temperature 2 K / (3 (n - 1)) is exactly T."""
    n = integer(n, "n", low=1)
    temperature = real_number(temperature, "temperature", low=0.0)
    seed = integer(seed, "seed", low=0)
    v = np.random.default_rng(seed).normal(0.0, np.sqrt(temperature), size=(n, 3))
    if n > 1:
        v -= v.mean(axis=0)
        k2 = np.sum(v * v)
        if k2 > 0:
            v *= np.sqrt(temperature * 3 * (n - 1) / k2)
    return np.ascontiguousarray(v)


@dataclass(frozen=True, eq=False)
class MdRun:
    """The outcome of one MD run.

    Attributes:
        packing: final Packing; velocities: (N, 3) final velocities.
        energy: potential energy (pairs + gravity + base), kinetic: K = sum v^2 / 2.
        kinetic_temperature: 2 K / (3 N).
        trace: dict of arrays "step", "time", "energy", "kinetic" every record_every steps
            (empty arrays when record_every = 0).
        steps, evaluations, list_builds, wall_time (s in the core), converged / stopped_by
        ("static", "round_off", "steps", "interrupted"), max_force, contacts, params
        (everything asked).
    """

    packing: Packing
    velocities: np.ndarray
    energy: float
    kinetic: float
    kinetic_temperature: float
    max_force: float
    contacts: int
    steps: int
    evaluations: int
    list_builds: int
    converged: bool
    stopped_by: str
    wall_time: float
    trace: dict
    params: dict = field(default_factory=dict)
    raw: dict = field(default_factory=dict, repr=False)


def _md_params(
    *,
    dt,
    damping,
    temperature,
    seed,
    max_steps,
    stop_when_static,
    ftol,
    force_tol,
    ke_tol,
    progress_every,
    record_every,
    model: Model,
):
    """Validated core MdParams in the core's absolute units (the arguments are in the
    model's units, module docstring); every error names the parameter."""
    limit = stability_limit(model)
    par = _core.MdParams()
    dt = default_dt(model) if dt is None else dt
    time_unit = 1.0 / np.sqrt(model.k)
    par.dt = real_number(dt, "dt", low=0.0, high=limit, low_open=True, high_open=True) * time_unit
    par.damping = real_number(damping, "damping", low=0.0, high=MAX_MODEL_UNITS) / time_unit
    par.temperature = (
        real_number(temperature, "temperature", low=0.0, high=MAX_MODEL_UNITS) * model.k
    )
    if par.temperature > 0 and par.damping == 0:
        raise ValueError("temperature > 0 needs damping > 0 (the Langevin friction)")
    par.seed = integer(seed, "seed", low=0, high=2**64 - 1)
    par.max_steps = integer(max_steps, "max_steps", low=0, high=2**62)
    par.stop_when_static = bool(stop_when_static)
    par.ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    par.force_tol = real_number(force_tol, "force_tol", low=0.0)
    par.ke_tol = (
        0.0
        if ke_tol is None
        else real_number(ke_tol, "ke_tol", low=0.0, high=MAX_MODEL_UNITS, low_open=True) * model.k
    )
    par.progress_every = integer(progress_every, "progress_every", low=1)
    par.record_every = integer(record_every, "record_every", low=0)
    return par


def md_raw(p: Packing, velocities, par, model: Model, progress=None) -> dict:
    """The core's result dict of one MD run (velocities in the model's units, module
    docstring; the dict's are the core's absolute ones)."""
    model.check_packing(p.periodic)
    v = np.zeros((p.n, 3))
    if velocities is not None:
        v = real_array(velocities, "velocities", (p.n, 3))
        if v.size and np.abs(v).max() > MAX_MODEL_UNITS:
            raise ValueError(
                f"velocities must be in [-{MAX_MODEL_UNITS:g}, {MAX_MODEL_UNITS:g}] "
                f"(d0 sqrt(k / m)), got max |v| = {np.abs(v).max():g}"
            )
        v = v * np.sqrt(model.k)
    return _core.md_run(
        p.positions,
        v,
        p.radii,
        p.box,
        p.periodic,
        model.potential,
        model.k,
        par,
        model.gravity * model.k,
        model.base_z,
        model.skin,
        progress_callback(progress, "md"),
    )


def run_md(
    p: Packing,
    steps: int,
    *,
    model: Model | None = None,
    dt: float | None = None,
    damping: float = 0.0,
    temperature: float = 0.0,
    seed=0,
    velocities=None,
    record_every: int = 0,
    progress=None,
    progress_every: int = 1000,
) -> MdRun:
    """Run `steps` MD steps: NVE (damping = 0), damped (temperature = 0) or Langevin.

    Args:
        p: start configuration (not modified).
        steps: number of steps >= 0.
        model: the Model (potential, k, skin, and gravity with a base for sedimentation:
            those need a packing with z open); None: the study's harmonic spheres.
        dt: time step in (0, stability_limit(model)) (sqrt(m / k)); None: default_dt.
        damping: 0 <= gamma <= MAX_MODEL_UNITS (sqrt(k / m)), friction of the bath or
            viscous damping.
        temperature: Langevin 0 <= T <= MAX_MODEL_UNITS (k d0^2, k_B = 1); T > 0 needs
            damping > 0.
        seed: seed of the Langevin noise (an int >= 0, a SeedSequence or a Generator, stored
            as the int it gives): same seed, same trajectory.
        velocities: (N, 3) initial velocities (d0 sqrt(k / m)), each component within
            +-MAX_MODEL_UNITS; None: at rest.
        record_every: record energy and kinetic energy every so many steps (0: never).
        progress: True (log progress), or a callable(dict) every progress_every steps
            that may return False to stop.
    """
    model = as_model(model)
    steps = integer(steps, "steps", low=0, high=2**62)
    par = _md_params(
        dt=dt,
        damping=damping,
        temperature=temperature,
        seed=as_seed(seed),
        max_steps=steps,
        stop_when_static=False,
        ftol=DEFAULT_FTOL,
        force_tol=0.0,
        ke_tol=None,
        progress_every=progress_every,
        record_every=record_every,
        model=model,
    )
    raw = md_raw(p, velocities, par, model, progress)
    time_unit = 1.0 / np.sqrt(model.k)
    params = dict(
        steps=par.max_steps,
        dt=par.dt / time_unit,
        damping=par.damping * time_unit,
        temperature=par.temperature / model.k,
        seed=par.seed,
        record_every=par.record_every,
        **model_params(model),
    )
    return _md_run_result(p, raw, params, model)


def _md_run_result(p: Packing, raw: dict, params: dict, model: Model) -> MdRun:
    step = np.asarray(raw["trace_step"], dtype=np.int64)
    trace = {
        "step": step,
        "time": step * params["dt"],
        "energy": np.asarray(raw["trace_energy"]),
        "kinetic": np.asarray(raw["trace_kinetic"]),
    }
    kin = float(raw["kinetic"])
    return MdRun(
        packing=p.with_positions(raw["positions"]),
        velocities=np.asarray(raw["velocities"]) / np.sqrt(model.k),
        energy=float(raw["energy"]),
        kinetic=kin,
        kinetic_temperature=2.0 * kin / (3.0 * p.n),
        max_force=float(raw["max_force"]),
        contacts=int(raw["contacts"]),
        steps=int(raw["steps"]),
        evaluations=int(raw["evaluations"]),
        list_builds=int(raw["list_builds"]),
        converged=bool(raw["converged"]),
        stopped_by=str(raw["stopped_by"]),
        wall_time=float(raw["wall_time"]),
        trace=trace,
        params=params,
        raw={"dt_limit": float(raw["dt_limit"])},
    )


def quench(
    p: Packing,
    *,
    model: Model | None = None,
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    force_tol: float = 0.0,
    progress=None,
    progress_every: int = 1000,
    damping: float = DEFAULT_DAMPING,
    dt: float | None = None,
    ke_tol: float | None = None,
    velocities=None,
    **unknown,
) -> MinimizeResult:
    """Quenched (viscously damped) MD to T = 0, until the static criterion holds.

    This is ``forcehet.minimize(p, method="md", ...)``. The arguments shared with the
    minimisers mean the same; the others (in the model's units, module docstring):

    Args:
        model: as in run_md; gravity and a base make this a sedimentation.
        damping: 0 < gamma <= MAX_MODEL_UNITS (sqrt(k / m)), viscous force -gamma m v.
        dt: time step (None: default_dt).
        ke_tol: static needs K / N <= ke_tol (k d0^2), 0 < ke_tol <= MAX_MODEL_UNITS;
            None: F_tol^2 / k.
        velocities: (N, 3) initial velocities, components within +-MAX_MODEL_UNITS (None:
            at rest).

    Returns:
        MinimizeResult with method "md", stopped_by "static" when converged, or
        "round_off" (converged) when the force tolerance asked lies below the quench's
        round-off floor 4 * 2 k eps X (X the box's longest side or the largest coordinate)
        and max |F_i| has come down to it with K / N at most the floor squared over k (an
        unjammed packing's last overlaps); else "max_steps" or "interrupted", as the
        minimisers say it, with a ConvergenceWarning;
        extra holds damping, dt, kinetic energy, gravity and base_z.
    """
    if unknown:
        raise ValueError(f"unknown options for method 'md': {sorted(unknown)}")
    model = as_model(model)
    damping = real_number(damping, "damping", low=0.0, high=MAX_MODEL_UNITS, low_open=True)
    par = _md_params(
        dt=dt,
        damping=damping,
        temperature=0.0,
        seed=0,
        max_steps=max_steps,
        stop_when_static=True,
        ftol=ftol,
        force_tol=force_tol,
        ke_tol=ke_tol,
        progress_every=progress_every,
        record_every=0,
        model=model,
    )
    if par.max_steps < 1:
        raise ValueError("max_steps must be in [1, inf]")
    t0 = time.perf_counter()
    raw = md_raw(p, velocities, par, model, progress)
    if raw["stopped_by"] == "steps":  # the core's run of its steps: a minimiser's step limit
        raw["stopped_by"] = "max_steps"
    time_unit = 1.0 / np.sqrt(model.k)
    extra = {
        "python_wall_time": time.perf_counter() - t0,
        "damping": par.damping * time_unit,
        "dt": par.dt / time_unit,
        "kinetic": float(raw["kinetic"]),
        "ke_tol": ke_tol,
        "gravity": model.gravity,
        "base_z": model.base_z,
    }
    return make_result(
        p,
        raw,
        method="md",
        model=model.pair,
        ftol=par.ftol,
        force_tol=par.force_tol,
        max_steps=par.max_steps,
        extra=extra,
    )
