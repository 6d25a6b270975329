"""Ordered and amorphous realisations: the figures never average a two-state ensemble.

Each record is classified by analysis.order.ordered (crystal-like fraction >= 0.5, stated in
docs/physics.md) from its stored observables, or, for a store written before the order
parameters were stored, from its packing (computed once and cached).
"""

from __future__ import annotations

from forcehet.analysis.order import order_parameters, ordered

STATES = ("ordered", "amorphous")


def order_of(data, rec) -> dict:
    """The order parameters of a record (stored, or computed from its packing)."""
    obs = rec.observables
    if "crystalline_fraction" in obs and "collinear_fraction" in obs:
        return obs
    cache = data.__dict__.setdefault("_order_cache", {})
    if rec.key not in cache:
        cache[rec.key] = order_parameters(rec.packing)
    return cache[rec.key]


def state_of(data, rec) -> str:
    """ "ordered" or "amorphous"."""
    return "ordered" if ordered(order_of(data, rec)) else "amorphous"


def split(data, group: str, label: str) -> dict:
    """{"ordered": [records], "amorphous": [records]} of one group and label (seed order);
    a state without realisations is left out."""
    out = {s: [] for s in STATES}
    for rec in data.records(group, label):
        out[state_of(data, rec)].append(rec)
    return {s: recs for s, recs in out.items() if recs}


def relaxation_path(rec) -> str:
    """The relaxation path of a record: its "method" (metadata params, else the protocol's
    parameters), " x<steps>" when the removal was done in several steps and " + <finish>"
    when a quench was finished by a minimiser ("md + cg")."""
    md = rec.metadata
    params = md.get("params", {}) or {}
    proto = md.get("protocol_params", {}) or {}
    method = params.get("method") or proto.get("method") or "default"
    steps = params.get("steps", proto.get("steps", 1))
    try:
        steps = int(steps)
    except (TypeError, ValueError):
        steps = 1
    finish = params.get("finish") or proto.get("finish")
    path = f"{method} x{steps}" if steps > 1 else str(method)
    return f"{path} + {finish}" if finish else path
