"""ARCHITECTURE.md's recipes, followed once each as a newcomer would (the potential recipe is
C++: its list of evaluators is checked in tests/cpp)."""

from __future__ import annotations

import numpy as np

import forcehet as fh
from forcehet._validate import as_seed
from forcehet.protocols.registry import PROTOCOLS, protocol, remake
from forcehet.protocols.result import ProtocolResult, is_jammed


def test_a_new_protocol_is_registered_remade_and_a_job_kind():
    name = "recipe_shaken_crystal"

    @protocol(name)
    def shaken_crystal(cells, *, amplitude=0.01, seed, model=None):
        seed = as_seed(seed)
        crystal = fh.fcc(cells)
        rng = np.random.default_rng(seed)
        start = crystal.with_positions(
            crystal.positions + amplitude * rng.normal(size=crystal.positions.shape)
        )
        relaxed = fh.minimize(start, "cg", model=model)
        return ProtocolResult(
            packing=relaxed.packing,
            minimization=relaxed,
            protocol=name,
            params={"seed": seed},
            jammed=is_jammed(relaxed, model),
            initial=start,
        )

    try:
        r = shaken_crystal(2, seed=np.random.SeedSequence(7))
        assert r.params["protocol"] == name and isinstance(r.params["seed"], int)
        again = remake(r.params)
        assert again.packing == r.packing
        from forcehet.study.jobs import run_job
        from forcehet.study.plan import Job

        record = run_job(Job("recipe/seed0", name, {"cells": 2, "seed": 0}))
        assert record["packing"].n == 32
    finally:
        del PROTOCOLS[name]


def test_a_new_observable_against_a_numpy_reference():
    # the mean overlap of the backbone contacts, as analysis functions are written
    def mean_backbone_overlap(contacts) -> float:
        return float(np.mean(contacts.overlap[contacts.backbone]))

    p = fh.protocols.vacancies(3, label="C6", seed=1).packing
    c = fh.contacts(p)
    # independent reference: all pairs by brute force, minimum image
    d = p.positions[:, None, :] - p.positions[None, :, :]
    d -= p.box * np.round(d / p.box)
    r = np.linalg.norm(d, axis=-1)
    dij = p.radii[:, None] + p.radii[None, :]
    iu = np.triu_indices(p.n, 1)
    overlap = (dij - r)[iu]
    keep = ~(c.rattlers[iu[0]] | c.rattlers[iu[1]]) & (overlap > 0)
    assert np.isclose(mean_backbone_overlap(c), overlap[keep].mean(), rtol=1e-12)
