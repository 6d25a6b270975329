"""Run one Job of the plan: make the configuration, measure it, return a storable record.

A record is a plain dict (picklable, so it can come back from a worker process or a Dask
worker): packing, contacts (i, j, force), observables (numbers and arrays), relaxation (the
minimisation or relaxation summary) and metadata (kind, parameters with the seed, timing).
"""

from __future__ import annotations

import time

import numpy as np

from forcehet.protocols.labels import LABELS
from forcehet.study.plan import Job
from forcehet.system.contact_network import contacts as find_contacts


def _measure(packing, params: dict, skip_modes: bool = False) -> tuple:
    """Contacts and observables of one configuration (and its low modes when asked)."""
    from forcehet.analysis import observe

    c = find_contacts(packing)
    obs = observe(packing, c)
    k = int(params.get("modes_k", 0))
    if k > 0 and not skip_modes:
        from forcehet.vibrations.normal_modes import modes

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
        from forcehet.system.evaluation import energy, pressure
        from forcehet.system.lattice import fcc
        from forcehet.vibrations.relative import fcc_frequencies

        p = fcc(kw["cells"])
        # The crystal's spectrum is known exactly: Lanczos may miss copies of its highly
        # degenerate modes, so D(omega) of the reference comes from the dispersion relation.
        omega = fcc_frequencies(p.phi, kw["cells"])[: max(1, int(job.params.get("modes_k", 0)))]
        extra = {"omega": omega, "omega_min": float(omega[0])}
        return p, {"energy": energy(p), "pressure": pressure(p), "converged": True}, extra
    if kind in ("vacancies", "bidisperse", "amorphous"):
        from forcehet.protocols import crystal as protocols

        r = getattr(protocols, kind)(**kw)
        return r.packing, r.minimization.summary(), {"jammed": bool(r.jammed), **r.params}
    if kind in ("sediment", "sediment_amorphous"):
        from forcehet.protocols import sedimentation as sediment

        if kind == "sediment":
            label = kw.pop("label", None)
            if label is not None:
                kw["fraction"] = LABELS[label]
            r = sediment.sediment(**kw)
        else:
            cells = kw.pop("cells")
            # the same lateral box as the crystal of protocol (iii) and as many spheres
            kw.setdefault("n", 4 * int(np.prod(cells)))
            kw.setdefault("width", cells[0] * np.sqrt(2.0))
            r = sediment.sediment_amorphous(**kw)
        extra = {
            **r.params,
            "jammed": bool(r.jammed),
            "phi_bulk": float(r.phi),
            "window": np.asarray(r.window, float),
            "base_z": float(r.base_z),
            "surface_z": float(r.surface_z),
            "profile_z": np.asarray(r.profile_z),
            "profile_phi": np.asarray(r.profile_phi),
            "base_force": float(r.base_force),
        }
        return r.packing, r.minimization.summary(), extra
    if kind in ("glass", "melted_crystal"):
        from forcehet.protocols import heat_quench as glass

        r = getattr(glass, kind)(**kw)
        extra = {
            **r.params,
            "jammed": bool(r.jammed),
            "order_final": float(r.order_final),
            "order_hot": float(r.order_hot),
        }
        return r.packing, r.minimization.summary(), extra
    raise ValueError(f"unknown job kind {kind!r}")


def run_job(job: Job) -> dict:
    """Make, measure and package one job (runs in a worker)."""
    t0 = time.perf_counter()
    packing, relaxation, extra = _make(job)
    c, obs = _measure(packing, job.params, skip_modes="omega" in extra)
    obs.update({k: v for k, v in extra.items() if isinstance(v, (int, float, np.ndarray))})
    metadata = {
        "key": job.key,
        "kind": job.kind,
        "params": dict(job.params),
        "seed": job.params.get("seed"),
        "wall_time": time.perf_counter() - t0,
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
