"""Molecular dynamics: NVE, damped quenches to T = 0 and a seeded Langevin bath, each one
call into the core (cpp/include/forcehet/integrate.hpp), GIL released.

Units (physics.md): m = 1, k = 1, d0 = 1, so times are in sqrt(m / k), temperatures in
k d0^2 (k_B = 1), gravity (an acceleration) in k d0 / m.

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
from forcehet._validate import integer, real_array, real_number
from forcehet.relax.result import DEFAULT_FTOL, MinimizeResult, make_result
from forcehet.system.model import DEFAULT_SKIN, check_potential
from forcehet.system.packing import Packing

#: Viscous damping of the quench (1 / time). Weakly disordered packings relax fastest with
#: strong damping, amorphous ones with weak damping (slow modes underdamped). Measured at
#: N = 2,048, dt = 0.1, ftol = 1e-10, steps to static for gamma = 0.1, 0.3, 1:
#: C2: 4523, 1508, 452; C11 (0.24): 12198, 31210, 59346. 0.3 bounds the loss on both sides
#: (docs/performance.md, Dynamics).
DEFAULT_DAMPING = 0.3


def stability_limit(potential: str = "harmonic", k: float = 1.0) -> float:
    """The largest time step accepted, 2 / sqrt(2 kappa z_max / m), z_max = 12."""
    potential, k = check_potential(potential, k)
    return float(_core.md_stability_limit(potential, k))


def default_dt(potential: str = "harmonic", k: float = 1.0) -> float:
    """0.1 sqrt(2 m / kappa): 0.1 sqrt(m / k) for the harmonic potential (about 0.35 of the
    stability limit; omega_max dt <= 0.4 in fcc)."""
    # stability_limit = 2 / sqrt(24 kappa), so 0.1 sqrt(2 / kappa) = 0.05 sqrt(48) * limit
    return stability_limit(potential, k) * 0.05 * np.sqrt(48.0)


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
        ("static", "steps", "interrupted"), max_force, contacts, params (everything asked).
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
    potential,
    k,
):
    """Validated core MdParams; every error names the parameter."""
    limit = stability_limit(potential, k)
    par = _core.MdParams()
    dt = default_dt(potential, k) if dt is None else dt
    par.dt = real_number(dt, "dt", low=0.0, high=limit, low_open=True, high_open=True)
    par.damping = real_number(damping, "damping", low=0.0)
    par.temperature = real_number(temperature, "temperature", low=0.0)
    if par.temperature > 0 and par.damping == 0:
        raise ValueError("temperature > 0 needs damping > 0 (the Langevin friction)")
    par.seed = integer(seed, "seed", low=0, high=2**64 - 1)
    par.max_steps = integer(max_steps, "max_steps", low=0)
    par.stop_when_static = bool(stop_when_static)
    par.ftol = real_number(ftol, "ftol", low=0.0, high=1.0, low_open=True, high_open=True)
    par.force_tol = real_number(force_tol, "force_tol", low=0.0)
    par.ke_tol = 0.0 if ke_tol is None else real_number(ke_tol, "ke_tol", low=0.0, low_open=True)
    par.progress_every = integer(progress_every, "progress_every", low=1)
    par.record_every = integer(record_every, "record_every", low=0)
    return par


def _check_scene(p: Packing, gravity, base_z):
    gravity = real_number(gravity, "gravity", low=0.0)
    if base_z is not None:
        base_z = real_number(base_z, "base_z")
    if gravity > 0 and base_z is None:
        raise ValueError("gravity > 0 needs a base: give base_z (the packing would fall forever)")
    if (gravity > 0 or base_z is not None) and p.periodic[2]:
        raise ValueError("gravity and base_z need z open: Packing periodic=(True, True, False)")
    return gravity, base_z


def md_raw(
    p: Packing,
    velocities,
    par,
    *,
    gravity=0.0,
    base_z=None,
    skin=DEFAULT_SKIN,
    potential="harmonic",
    k=1.0,
    progress=None,
) -> dict:
    """The core's result dict of one MD run (for the modules of this package)."""
    v = np.zeros((p.n, 3)) if velocities is None else real_array(velocities, "velocities", (p.n, 3))
    gravity, base_z = _check_scene(p, gravity, base_z)
    skin = real_number(skin, "skin", low=0.0)
    return _core.md_run(
        p.positions,
        v,
        p.radii,
        p.box,
        p.periodic,
        potential,
        k,
        par,
        gravity,
        base_z,
        skin,
        progress,
    )


def run_md(
    p: Packing,
    steps: int,
    *,
    dt: float | None = None,
    damping: float = 0.0,
    temperature: float = 0.0,
    seed: int = 0,
    velocities=None,
    gravity: float = 0.0,
    base_z: float | None = None,
    record_every: int = 0,
    skin: float = DEFAULT_SKIN,
    potential: str = "harmonic",
    k: float = 1.0,
    progress=None,
    progress_every: int = 1000,
) -> MdRun:
    """Run `steps` MD steps: NVE (damping = 0), damped (temperature = 0) or Langevin.

    Args:
        p: start configuration (not modified).
        steps: number of steps >= 0.
        dt: time step in (0, stability_limit) (sqrt(m / k)); None: default_dt.
        damping: gamma >= 0 (1 / time), friction of the bath or viscous damping.
        temperature: Langevin T >= 0 (k d0^2, k_B = 1); T > 0 needs damping > 0.
        seed: seed of the Langevin noise (>= 0): same seed, same trajectory.
        velocities: (N, 3) initial velocities; None: at rest.
        gravity: g >= 0 along -z (k d0 / m); needs base_z and z open.
        base_z: height of a flat frictionless harmonic base (particles' own k and radius).
        record_every: record energy and kinetic energy every so many steps (0: never).
        skin, potential, k: neighbour-list skin and pair potential.
        progress: callable(dict) every progress_every steps; return False to stop.
    """
    potential, k = check_potential(potential, k)
    par = _md_params(
        dt=dt,
        damping=damping,
        temperature=temperature,
        seed=seed,
        max_steps=steps,
        stop_when_static=False,
        ftol=DEFAULT_FTOL,
        force_tol=0.0,
        ke_tol=None,
        progress_every=progress_every,
        record_every=record_every,
        potential=potential,
        k=k,
    )
    raw = md_raw(
        p,
        velocities,
        par,
        gravity=gravity,
        base_z=base_z,
        skin=skin,
        potential=potential,
        k=k,
        progress=progress,
    )
    params = dict(
        steps=par.max_steps,
        dt=par.dt,
        damping=par.damping,
        temperature=par.temperature,
        seed=par.seed,
        gravity=float(gravity),
        base_z=base_z,
        record_every=par.record_every,
        skin=skin,
        potential=potential,
        k=k,
    )
    return _md_run_result(p, raw, par, params)


def _md_run_result(p: Packing, raw: dict, par, params: dict) -> MdRun:
    step = np.asarray(raw["trace_step"], dtype=np.int64)
    trace = {
        "step": step,
        "time": step * par.dt,
        "energy": np.asarray(raw["trace_energy"]),
        "kinetic": np.asarray(raw["trace_kinetic"]),
    }
    kin = float(raw["kinetic"])
    return MdRun(
        packing=p.with_positions(raw["positions"]),
        velocities=raw["velocities"],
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
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    force_tol: float = 0.0,
    skin: float = DEFAULT_SKIN,
    potential: str = "harmonic",
    k: float = 1.0,
    progress=None,
    damping: float = DEFAULT_DAMPING,
    dt: float | None = None,
    ke_tol: float | None = None,
    velocities=None,
    gravity: float = 0.0,
    base_z: float | None = None,
    progress_every: int = 1000,
    **unknown,
) -> MinimizeResult:
    """Quenched (viscously damped) MD to T = 0, until the static criterion holds.

    This is ``forcehet.minimize(p, method="md", ...)``. The arguments shared with the
    minimisers mean the same; the others:

    Args:
        damping: gamma > 0 (1 / time), viscous force -gamma m v.
        dt: time step (None: default_dt).
        ke_tol: static needs K / N <= ke_tol (k d0^2); None: F_tol^2 / k.
        velocities: (N, 3) initial velocities (None: at rest).
        gravity, base_z: external terms (see run_md), for sedimentation.

    Returns:
        MinimizeResult with method "md", stopped_by "static" when converged (else
        "steps" or "interrupted", with a ConvergenceWarning); extra holds damping, dt,
        kinetic energy, gravity and base_z.
    """
    if unknown:
        raise ValueError(f"unknown options for method 'md': {sorted(unknown)}")
    potential, k = check_potential(potential, k)
    damping = real_number(damping, "damping", low=0.0, low_open=True)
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
        potential=potential,
        k=k,
    )
    if par.max_steps < 1:
        raise ValueError("max_steps must be in [1, inf]")
    t0 = time.perf_counter()
    raw = md_raw(
        p,
        velocities,
        par,
        gravity=gravity,
        base_z=base_z,
        skin=skin,
        potential=potential,
        k=k,
        progress=progress,
    )
    extra = {
        "python_wall_time": time.perf_counter() - t0,
        "damping": par.damping,
        "dt": par.dt,
        "kinetic": float(raw["kinetic"]),
        "ke_tol": ke_tol,
        "gravity": float(gravity),
        "base_z": base_z,
    }
    return make_result(
        p,
        raw,
        method="md",
        potential=potential,
        k=k,
        ftol=par.ftol,
        force_tol=par.force_tol,
        max_steps=par.max_steps,
        extra=extra,
    )
