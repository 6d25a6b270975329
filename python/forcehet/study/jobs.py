"""Run one Job of the plan: make the configuration, measure it, return a storable record.

A record is a plain dict (picklable, so it can come back from a worker process or a Dask
worker): packing, contacts (i, j, force), observables (numbers and arrays), relaxation (the
minimisation or relaxation summary) and metadata (kind, parameters with the seed, timing).
"""

from __future__ import annotations

import time

import numpy as np

from forcehet.protocols import PROTOCOLS
from forcehet.study.plan import Job
from forcehet.system import energy, fcc, pressure
from forcehet.system.contact_network import contacts as find_contacts
from forcehet.vibrations.relative import fcc_frequencies


def _measure(packing, params: dict, skip_modes: bool = False) -> tuple:
    """Contacts and observables of one configuration (and its low modes when asked)."""
    from forcehet.analysis import observe

    c = find_contacts(packing)
    obs = observe(packing, c)
    k = int(params.get("modes_k", 0))
    if k > 0 and not skip_modes:
        from forcehet.vibrations.normal_modes import modes

        m = modes(packing, min(k, 3 * (packing.n - c.n_rattlers) - 4))
        obs["omega"] = np.asarray(m.frequencies)
        obs["omega_min"] = float(m.frequencies[0])
        obs["participation_ratio"] = np.asarray(m.participation_ratio)
    return c, obs


def _protocol_kwargs(params: dict) -> dict:
    return {k: v for k, v in params.items() if k != "modes_k"}


def _fcc_reference(job: Job):
    """The perfect crystal: its spectrum is known exactly (Lanczos may miss copies of its
    highly degenerate modes), so D(omega) of the reference comes from the dispersion."""
    cells = job.params["cells"]
    p = fcc(cells)
    omega = fcc_frequencies(p.phi, cells)[: max(1, int(job.params.get("modes_k", 0)))]
    extra = {"omega": omega, "omega_min": float(omega[0])}
    return p, {"energy": energy(p), "pressure": pressure(p), "converged": True}, extra


#: Jobs that are not protocols (kind -> maker); every other kind is a registered protocol.
REFERENCE_KINDS = {"fcc": _fcc_reference}


def _storable(value):
    """A detail of a protocol as an observable (number or array), or None if it is not one."""
    if isinstance(value, (bool, np.bool_)):
        return None
    if isinstance(value, (int, float, np.integer, np.floating)):
        return value
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return value
    if isinstance(value, tuple) and value and all(isinstance(v, (int, float)) for v in value):
        return np.asarray(value, dtype=float)
    return None


def _make(job: Job):
    """The configuration of a job, its relaxation summary and what else it measured."""
    if job.kind in REFERENCE_KINDS:
        return REFERENCE_KINDS[job.kind](job)
    if job.kind not in PROTOCOLS:
        raise ValueError(f"job kind must be one of {sorted([*REFERENCE_KINDS, *PROTOCOLS])}")
    r = PROTOCOLS[job.kind](**_protocol_kwargs(job.params))
    details = {k: _storable(v) for k, v in r.details.items()}
    extra = {**r.params, "jammed": bool(r.jammed)}
    extra.update({k: v for k, v in details.items() if v is not None})
    return r.packing, r.minimization.summary(), extra


def run_job(job: Job) -> dict:
    """Make, measure and package one job (runs in a worker)."""
    t0, cpu0 = time.perf_counter(), time.process_time()
    packing, relaxation, extra = _make(job)
    c, obs = _measure(packing, job.params, skip_modes="omega" in extra)
    obs.update({k: v for k, v in extra.items() if isinstance(v, (int, float, np.ndarray))})
    metadata = {
        "key": job.key,
        "kind": job.kind,
        "params": dict(job.params),
        "seed": job.params.get("seed"),
        "wall_time": time.perf_counter() - t0,
        "cpu_time": time.process_time() - cpu0,
        "protocol_params": {k: v for k, v in extra.items() if not isinstance(v, np.ndarray)},
    }
    return {
        "key": job.key,
        "packing": packing,
        "contacts": {"i": c.i, "j": c.j, "force": c.force},
        "observables": obs,
        "relaxation": relaxation,
        "metadata": metadata,
    }
