"""Run one Job of the plan: make the configuration, measure it, return a storable record.

A record is a plain dict (picklable, so it can come back from a worker process or a Dask
worker): packing, contacts (i, j, force), observables (numbers and arrays), relaxation (the
minimisation or relaxation summary) and metadata (kind, parameters with the seed, timing).
"""

from __future__ import annotations

import time

import numpy as np

from .contacts import contacts as find_contacts
from .plan import Job


def _measure(packing, params: dict) -> tuple:
    """Contacts and observables of one configuration (and its low modes when asked)."""
    from .analysis import observe

    c = find_contacts(packing)
    obs = observe(packing, c)
    k = int(params.get("modes_k", 0))
    if k > 0:
        from .modes import modes

        m = modes(packing, k=min(k, 3 * (packing.n - c.n_rattlers) - 4))
        obs["omega"] = np.asarray(m.frequencies)
        obs["omega_min"] = float(m.frequencies[0])
        obs["participation_ratio"] = np.asarray(m.participation_ratio)
    return c, obs


def _protocol_kwargs(params: dict) -> dict:
    return {k: v for k, v in params.items() if k != "modes_k"}


def _make(job: Job):
    """The configuration of a job and its relaxation summary."""
    kind, kw = job.kind, _protocol_kwargs(job.params)
    if kind == "fcc":
        from .forces import energy, pressure
        from .lattice import fcc

        p = fcc(kw["cells"])
        return p, {"energy": energy(p), "pressure": pressure(p), "converged": True}, {}
    if kind in ("vacancies", "bidisperse", "amorphous"):
        from . import protocols

        r = getattr(protocols, kind)(**kw)
        return r.packing, r.minimization.summary(), {"jammed": bool(r.jammed), **r.params}
    if kind in ("sediment", "sediment_amorphous"):
        from . import sediment

        r = getattr(sediment, kind)(**kw)
        return r.packing, r.relaxation_summary(), {**r.params, **r.profile()}
    if kind in ("glass", "melted_crystal"):
        from . import glass

        r = getattr(glass, kind)(**kw)
        return r.packing, r.relaxation_summary(), dict(r.params)
    raise ValueError(f"unknown job kind {kind!r}")


def run_job(job: Job) -> dict:
    """Make, measure and package one job (runs in a worker)."""
    t0 = time.perf_counter()
    packing, relaxation, extra = _make(job)
    c, obs = _measure(packing, job.params)
    obs.update({k: v for k, v in extra.items() if isinstance(v, (int, float, np.ndarray))})
    metadata = {"key": job.key, "kind": job.kind, "params": dict(job.params),
                "seed": job.params.get("seed"), "wall_time": time.perf_counter() - t0,
                "protocol_params": {k: v for k, v in extra.items() if not isinstance(v, np.ndarray)}}
    return {"key": job.key, "packing": packing,
            "contacts": {"i": c.i, "j": c.j, "force": c.force},
            "observables": obs, "relaxation": relaxation, "metadata": metadata}
