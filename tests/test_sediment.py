"""Protocol (iii): the fcc column under gravity (pressure at depth = weight above per area),
the phi(z) profile, the base load, and the amorphous sedimented packing GA."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import forcehet as fh
from forcehet.protocols.sedimentation import (
    SEDIMENT_MAX_STEPS,
    in_window,
    normal_stress_profile,
    phi_profile,
    sediment,
    sediment_amorphous,
    volume_between,
    window_statistics,
)

G = 1e-3  # stronger than the default, so the small column test is quick and loaded


@pytest.fixture(scope="module")
def column():
    return sediment((3, 3, 6), 0.0, gravity=G, seed=0, window=(1.0, 1.0))


def test_column_is_static_and_base_carries_the_weight(column):
    r = column
    assert r.protocol == "sediment" and r.jammed and r.minimization.stopped_by == "static"
    assert r.packing.periodic == (True, True, False)
    assert r.base_z == 0.0
    assert r.base_force == pytest.approx(r.packing.n * G, rel=1e-6)
    assert r.base_contacts == 18  # the bottom [001] layer of 3 x 3 cells
    assert r.params["seed"] == 0 and r.params["gravity"] == G


def test_observables_of_a_pile_give_no_box_packing_fraction(column):
    from forcehet.analysis import observe

    # the box is the column the pile was made from, with the room above it: its packing
    # fraction is not the pile's, which is phi_bulk in the depth window
    obs = observe(column.packing, column.contacts)
    assert "phi" not in obs and obs["n"] == column.packing.n
    assert "phi" in observe(fh.fcc(2))


def test_pressure_at_depth_is_weight_above_per_area(column):
    p = column.packing
    z = np.sort(p.positions[:, 2])
    layers = np.unique(np.round(z, 2))
    planes = 0.5 * (layers[1:] + layers[:-1])  # between consecutive [001] layers
    sigma = normal_stress_profile(p, planes)
    above = np.array([np.count_nonzero(p.positions[:, 2] > h) for h in planes])
    weight = G * above / (p.box[0] * p.box[1])
    # static equilibrium of the part above each plane: equal up to the residual forces
    assert np.allclose(sigma, weight, rtol=1e-6)
    # and the deepest contacts carry about L m g / (2 sqrt 2) each (L layers above)
    assert sigma[0] > sigma[-1] > 0


def test_phi_profile_integrates_to_the_particle_volume(column):
    p = column.packing
    # from below the base: the bottom spheres overlap it a little (their caps lie below z = 0)
    _, prof = phi_profile(p, -0.5, 0.25)
    area = p.box[0] * p.box[1]
    assert np.sum(prof) * area * 0.25 == pytest.approx(p.n * np.pi / 6.0, rel=1e-12)
    assert volume_between(p, -1.0, 100.0) == pytest.approx(p.n * np.pi / 6.0, rel=1e-12)
    # one sphere cut by a plane through its centre: half its volume below
    one = fh.Packing([[0.0, 0.0, 2.0]], [0.5], [1.0, 1.0, 1.0], (True, True, False))
    assert volume_between(one, 0.0, 2.0) == pytest.approx(np.pi / 12.0, rel=1e-14)


def test_window_phi_of_the_crystal_column():
    r = sediment((3, 3, 10), 0.0, gravity=G, seed=0, window=(2.0, 2.0))
    # fcc at phi_fcc, compressed by gravity by overlaps < 1e-2: phi a little above phi_fcc
    assert fh.PHI_FCC < r.phi_bulk < fh.PHI_FCC * 1.01
    lo, hi = r.window
    assert lo == 2.0 and hi == pytest.approx(r.surface_z - 2.0)
    # bulk of a crystal column: 12 contacts each; forces grow with depth around their mean
    stats = window_statistics(r)
    assert stats["z"].size == np.count_nonzero(in_window(r)) > 0
    assert np.all(stats["z"] >= 8)
    assert np.mean(stats["f"]) == pytest.approx(1.0, rel=1e-12)


def test_removal_is_seeded_and_counted():
    a = sediment((3, 3, 4), 0.06, gravity=G, seed=3, window=(1.0, 1.0))
    b = sediment((3, 3, 4), 0.06, gravity=G, seed=3, window=(1.0, 1.0))
    assert a.params["removed"] == round(0.06 * 144)
    assert a.initial.n == 144 - round(0.06 * 144)
    assert np.array_equal(a.packing.positions, b.packing.positions)
    assert a.base_force == pytest.approx(a.packing.n * G, rel=1e-6)


def test_bad_input():
    with pytest.raises(ValueError, match="fraction"):
        sediment((2, 2, 2), 1.0)
    with pytest.raises(ValueError, match="gravity"):
        sediment((2, 2, 2), 0.0, gravity=0.0)
    with pytest.raises(ValueError, match="window"):
        sediment((2, 2, 2), 0.0, gravity=G, window=(5.0, 5.0))
    with pytest.raises(ValueError, match="phi_initial"):
        sediment_amorphous(10, phi_initial=0.7)


def test_amorphous_sediment_small():
    r = sediment_amorphous(600, width=6.0, gravity=G, seed=1, window=(2.0, 2.0))
    assert r.protocol == "sediment_amorphous" and r.jammed
    assert r.base_force == pytest.approx(r.packing.n * G, rel=1e-6)
    # random deposition of frictionless spheres: near random close packing, well below fcc
    assert 0.60 < r.phi_bulk < 0.68


@pytest.mark.slow
def test_amorphous_sediment_near_064():
    r = sediment_amorphous(4000, width=12.0, seed=2)
    assert r.jammed and 0.62 < r.phi_bulk < 0.66


@pytest.mark.parametrize("method", ["fire", "cg", "lbfgs"])
def test_minimisers_under_gravity_reach_the_static_column(method):
    # A column lifted 0.3 d0 off the base, minimised under gravity: the base carries the
    # whole weight N m g and every net force (pair + gravity + base) vanishes.
    p = fh.fcc((3, 3, 4))
    x = p.positions.copy()
    x[:, 2] += 0.8 - x[:, 2].min()
    lifted = fh.Packing(x, p.radii, p.box * [1, 1, 2], (True, True, False))
    model = fh.Model(gravity=G, base_z=0.0)
    r = fh.minimize(lifted, method=method, model=model, ftol=1e-10)
    assert r.converged and r.extra["gravity"] == G
    load = fh._core.scene_evaluate(
        r.packing.positions, r.packing.radii, r.packing.box, r.packing.periodic,
        "harmonic", 1.0, G, 0.0,
    )  # fmt: skip
    assert load["base_force"] == pytest.approx(lifted.n * G, rel=1e-9)
    assert np.abs(load["forces"]).max() <= 1e-10 * r.mean_contact_force * 10
    assert r.energy == pytest.approx(load["energy"], rel=1e-12)  # the scene's energy
    # the same column by damped MD ends in the same minimum (a crystal under its weight)
    md = fh.minimize(lifted, method="md", model=model, ftol=1e-10)
    assert r.energy == pytest.approx(md.energy, rel=1e-9)


def test_newton_and_periodic_z_refuse_gravity():
    p = fh.fcc(2)
    open_z = fh.Packing(p.positions, p.radii, p.box, (True, True, False))
    with pytest.raises(ValueError, match="newton"):
        fh.minimize(open_z, method="newton", model=fh.Model(gravity=G, base_z=0.0))
    with pytest.raises(ValueError, match="newton"):  # a base alone is an external term too
        fh.minimize(open_z, method="newton", model=fh.Model(base_z=0.0))
    with pytest.raises(ValueError, match="z open"):
        fh.minimize(p, method="fire", model=fh.Model(gravity=G, base_z=0.0))


def test_a_sedimentation_finished_by_a_minimiser():
    md = sediment((3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0))
    fin = sediment((3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0), finish="fire")
    assert fin.jammed and fin.minimization.converged
    assert (fin.minimization.method, fin.minimization.extra["finish"]) == ("md", "fire")
    assert fin.params["finish"] == "fire" and "finish" not in md.params
    assert fin.details["md_steps"] < md.details["md_steps"] and fin.details["finish_steps"] > 0
    assert md.details["finish_steps"] == 0
    assert fin.base_force == pytest.approx(fin.packing.n * G, rel=1e-6)
    assert fin.phi_bulk == pytest.approx(md.phi_bulk, abs=0.01)
    with pytest.warns(fh.ConvergenceWarning, match="md stopped by max_steps"):
        short = sediment(
            (3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0), finish="fire", max_steps=50
        )
    assert not short.minimization.converged and short.details["finish_steps"] == 0
    assert short.details["md_steps"] == 50
    with pytest.raises(ValueError, match="finish must be one of"):
        sediment((3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0), finish="md")
    with pytest.raises(ValueError, match="settle_ftol"):
        sediment((3, 3, 6), gravity=G, seed=1, window=(1.0, 1.0), finish="fire", settle_ftol=2)
    with pytest.raises(ValueError, match="settle_ftol"):  # below ftol: nothing left to finish
        sediment((3, 3, 6), gravity=G, seed=1, finish="fire", ftol=1e-8, settle_ftol=1e-9)
    with pytest.raises(ValueError, match="settle_ftol"):  # checked without finish too
        sediment((3, 3, 6), gravity=G, seed=1, settle_ftol="x")


def test_a_sedimentation_by_a_minimiser_alone():
    md = sediment((3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0))
    fire = sediment((3, 3, 6), label="C6", gravity=G, seed=1, window=(1.0, 1.0), method="fire")
    assert fire.jammed and fire.minimization.converged and fire.minimization.method == "fire"
    assert fire.details["md_steps"] == 0 and fire.details["finish_steps"] == fire.minimization.steps
    assert fire.params["method"] == "fire" and "method" not in md.params
    assert np.array_equal(fire.initial.positions, md.initial.positions)  # the same pile
    assert fire.base_force == pytest.approx(fire.packing.n * G, rel=1e-6)
    assert fire.phi_bulk == pytest.approx(md.phi_bulk, abs=0.01)
    with pytest.raises(ValueError, match="needs method='md'"):
        sediment((3, 3, 6), label="C6", gravity=G, seed=1, method="fire", finish="cg")
    with pytest.raises(ValueError, match="method must be one of"):
        sediment((3, 3, 6), label="C6", gravity=G, seed=1, method="newton")


def test_the_step_bound_covers_the_slow_collapses():
    # strong piles outlast the old bound of 1e6 steps (docs/performance.md, the paper scale)
    for protocol in (sediment, sediment_amorphous):
        bound = inspect.signature(protocol).parameters["max_steps"].default
        assert bound == SEDIMENT_MAX_STEPS >= 5_000_000, protocol
