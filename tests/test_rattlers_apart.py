"""Pinned particles and relaxing the rattlers apart from the backbone.

Pinned particles must not move by a single bit, the free ones must pass the force test when
their forces are recomputed with a fresh list, and the energy must fall. A relaxation with
the rattlers apart must end on the same backbone as the relaxation of all particles
together, and pass the same force test over every particle.
"""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import _core
from forcehet.errors import ConvergenceWarning
from forcehet.system.model import Model
from forcehet.system.packing import Packing

FTOL = 1e-10


@pytest.fixture(scope="module")
def loose():
    """A bidisperse random packing at phi = 0.66, partly relaxed (max |F| = 1e-3 <F>)."""
    n = 600
    radii = np.where(np.arange(n) % 2 == 0, 0.5, 0.7)
    start = fh.random_packing(n, 0.66, seed=3, radii=radii)
    return fh.minimize(start, method="cg", ftol=1e-3).packing


@pytest.fixture(scope="module")
def settled():
    """Protocol (ii) at strong disorder, quenched by damped MD to 1e-3 <F>: the state the
    paper scale's quenches are finished from (rattlers ~10 % of the particles)."""
    return fh.bidisperse(6, label="C11", seed=0, method="md", ftol=1e-3).packing


def free_force_test(p: Packing, pinned: np.ndarray) -> float:
    """max |F_i| / <F> over the free particles, from a fresh evaluation."""
    f = np.linalg.norm(fh.forces(p), axis=1)
    return float(f[~pinned].max() / fh.contacts(p).force.mean())


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs"])
def test_pinned_particles_stay_and_the_free_ones_relax(loose, method):
    pinned = np.zeros(loose.n, bool)
    pinned[::3] = True
    r = fh.minimize(loose, method=method, ftol=FTOL, pinned=pinned)
    assert r.converged and r.stopped_by == "force"
    assert np.array_equal(r.packing.positions[pinned], loose.positions[pinned])
    assert not np.array_equal(r.packing.positions[~pinned], loose.positions[~pinned])
    assert free_force_test(r.packing, pinned) <= FTOL * 1.01
    assert r.energy < fh.energy(loose)
    assert r.extra["pinned"] == int(pinned.sum())
    # the held particles still feel their neighbours: the minimum is not the free one
    assert free_force_test(r.packing, np.zeros(loose.n, bool)) > 1e-6


def test_pinning_every_particle_is_a_minimum_at_once(loose):
    r = fh.minimize(loose, method="cg", ftol=FTOL, pinned=np.ones(loose.n, bool))
    assert r.converged and r.steps == 0
    assert np.array_equal(r.packing.positions, loose.positions)


def test_pinned_under_gravity_holds_them_over_the_base():
    crystal = fh.fcc((3, 3, 3), phi=0.7)
    x = crystal.positions.copy()
    x[:, 2] += 0.5 - x[:, 2].min()
    box = crystal.box.copy()
    box[2] *= 3
    column = Packing(x, crystal.radii, box, (True, True, False))
    model = Model(gravity=1e-3, base_z=0.0)
    pinned = x[:, 2] > x[:, 2].max() - 0.1  # the top layer hangs where it is
    r = fh.minimize(column, method="fire", ftol=1e-8, model=model, pinned=pinned)
    assert r.converged
    assert np.array_equal(r.packing.positions[pinned], x[pinned])
    ev = _core.scene_evaluate(
        r.packing.positions, r.packing.radii, box, column.periodic, "harmonic", 1.0, 1e-3, 0.0
    )
    f = np.linalg.norm(ev["forces"], axis=1)
    assert f[~pinned].max() <= 1e-8 * r.mean_contact_force * 1.01
    assert f[pinned].max() > 1e-4  # they carry the weight they are held against


@pytest.mark.parametrize(
    "pinned, message",
    [
        (np.zeros(5, bool), r"pinned must have shape \(600,\)"),
        (np.zeros(600, int), "pinned must be a bool array"),
        (np.zeros((600, 1), bool), r"pinned must have shape \(600,\)"),
        ([True] * 600, None),  # a list of bools is a mask too
    ],
)
def test_pinned_checked(loose, pinned, message):
    if message is None:
        assert fh.minimize(loose, method="cg", pinned=pinned, max_steps=5).steps == 0
        return
    with pytest.raises(ValueError, match=message):
        fh.minimize(loose, method="cg", pinned=pinned)


@pytest.mark.parametrize("method", ["newton", "md"])
def test_pinned_refused_where_it_does_not_hold(loose, method):
    with pytest.raises(ValueError, match="pinned takes method 'fire', 'cg' or 'lbfgs'"):
        fh.minimize(loose, method=method, pinned=np.zeros(loose.n, bool))


@pytest.mark.parametrize("pinned", [np.zeros(3, bool), np.zeros(32, np.int64), [True] * 32])
def test_core_names_pinned(pinned):
    p = fh.fcc(2)
    with pytest.raises(ValueError, match="pinned must be None or a bool array of shape"):
        _core.minimize(
            p.positions,
            p.radii,
            p.box,
            p.periodic,
            "cg",
            "harmonic",
            1.0,
            _core.StopCriteria(),
            0.1,
            _core.FireParams(),
            _core.CgParams(),
            pinned=pinned,
        )


@pytest.mark.parametrize("method", ["cg", "fire", "lbfgs"])
def test_apart_ends_on_the_same_backbone(settled, method):
    together = fh.minimize(settled, method=method, ftol=FTOL)
    apart = fh.minimize(settled, method=method, ftol=FTOL, rattlers="apart")
    assert together.converged and apart.converged
    # the same test over every particle, recomputed
    f = np.linalg.norm(fh.forces(apart.packing), axis=1)
    c = fh.contacts(apart.packing)
    assert f.max() <= FTOL * c.force.mean() * 1.01
    # the same backbone: rattlers, contacts between non-rattlers and positions
    ct = fh.contacts(together.packing)
    assert np.array_equal(c.rattlers, ct.rattlers)
    assert 0 < c.rattlers.sum() < settled.n
    d = apart.packing.positions - together.packing.positions
    d -= settled.box * np.round(d / settled.box)
    assert np.abs(d[~c.rattlers]).max() < 1e-6
    assert apart.energy == pytest.approx(together.energy, rel=1e-12)
    extra = apart.extra
    assert extra["rattlers"] == "apart" and extra["rounds"] >= 1 and extra["rattlers_out"] > 0
    parts = ("together_steps", "backbone_steps", "cage_steps", "whole_steps")
    assert sum(extra[k] for k in parts) == apart.steps


def test_apart_through_a_finished_quench_and_a_protocol(settled):
    r = fh.bidisperse(
        6, label="C11", seed=0, method="md", finish="cg", settle_ftol=1e-3, rattlers="apart"
    )
    assert r.minimization.converged
    assert r.minimization.extra["finish"] == "cg" and r.minimization.extra["rattlers"] == "apart"
    # the MD part is the same quench as the settled fixture: the finish starts from it
    plain = fh.minimize(settled, method="cg", ftol=fh.DEFAULT_FTOL, rattlers="apart")
    assert np.array_equal(r.packing.positions, plain.packing.positions)


def test_apart_at_a_loose_test_is_the_relaxation_together(loose):
    a = fh.minimize(loose, method="cg", ftol=1e-4, rattlers="apart")
    b = fh.minimize(loose, method="cg", ftol=1e-4)
    assert np.array_equal(a.packing.positions, b.packing.positions)
    assert a.extra["rounds"] == 0 and a.steps == b.steps


def test_apart_out_of_steps_warns_once(settled):
    with pytest.warns(ConvergenceWarning) as caught:
        r = fh.minimize(settled, method="cg", ftol=FTOL, rattlers="apart", max_steps=3)
    assert not r.converged and r.stopped_by == "max_steps" and r.max_steps == 3
    assert len([w for w in caught if issubclass(w.category, ConvergenceWarning)]) == 1


def test_apart_out_of_steps_on_the_backbone_reports_the_whole_packing(settled):
    near = fh.minimize(settled, method="cg", ftol=1e-6).packing  # the switch holds at once
    with pytest.warns(ConvergenceWarning):
        r = fh.minimize(near, method="cg", ftol=FTOL, rattlers="apart", max_steps=3)
    assert not r.converged and r.stopped_by == "max_steps"
    assert r.extra["together_steps"] == 0 and r.extra["backbone_steps"] == 3
    assert r.packing.n == settled.n  # not the backbone's packing
    f = np.linalg.norm(fh.forces(r.packing), axis=1)
    assert r.max_force == pytest.approx(f.max(), rel=1e-6)  # over every particle
    assert r.energy == pytest.approx(fh.energy(r.packing), rel=1e-12)


def test_apart_refused_where_it_does_not_hold(loose):
    with pytest.raises(ValueError, match="rattlers must be one of"):
        fh.minimize(loose, method="cg", rattlers="out")
    with pytest.raises(ValueError, match="rattlers='apart' takes method"):
        fh.minimize(loose, method="newton", rattlers="apart")
    with pytest.raises(ValueError, match="rattlers='apart' with method 'md' needs finish"):
        fh.minimize(loose, method="md", rattlers="apart")
    with pytest.raises(ValueError, match="pins particles itself"):
        fh.minimize(loose, method="cg", rattlers="apart", pinned=np.zeros(loose.n, bool))
    lifted = loose.positions + np.array([0, 0, 1.0])
    column = Packing(lifted, loose.radii, loose.box, (True, True, False))
    with pytest.raises(ValueError, match="needs a scene without gravity"):
        fh.minimize(column, method="fire", model=Model(gravity=1e-4, base_z=0.0), rattlers="apart")
