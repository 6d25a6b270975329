"""Molecular dynamics: NVE conservation and its dt^2 scaling, gravity on the base, quenched MD
against FIRE, the Langevin temperature and seeds, and argument checks."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet import _core
from forcehet.relax.md import (
    default_dt,
    maxwell_boltzmann,
    quench,
    run_md,
    stability_limit,
)


def c2_start(cells: int, seed: int = 0) -> fh.Packing:
    """C2: fcc(cells), round(0.012 N) removed with default_rng(seed), back to phi = 0.742."""
    p = fh.fcc(cells)
    keep = np.ones(p.n, dtype=bool)
    keep[np.random.default_rng(seed).choice(p.n, size=round(0.012 * p.n), replace=False)] = False
    return p.subset(keep).with_phi(0.742)


def total_energy_drift(p, dt, time, temperature=1e-6):
    """max_t |H(t) - H(0)| / H(0) of an NVE run of the given length."""
    steps = round(time / dt)
    run = run_md(
        p,
        steps,
        dt=dt,
        velocities=maxwell_boltzmann(p.n, temperature, 3),
        record_every=max(1, steps // 2000),
    )
    h = run.trace["energy"] + run.trace["kinetic"]
    return np.max(np.abs(h - h[0])) / h[0], run


def test_time_step_choice():
    # harmonic V'' = 2k: dt_limit = 2 / sqrt(2 * 2k * 12), default 0.1 / sqrt(k)
    assert stability_limit() == pytest.approx(2.0 / np.sqrt(48.0), rel=1e-14)
    assert stability_limit(fh.Model(k=4.0)) == pytest.approx(2.0 / np.sqrt(48.0), rel=1e-14)
    assert default_dt() == pytest.approx(0.1, rel=1e-14)
    assert default_dt(fh.Model(k=4.0)) == pytest.approx(0.1, rel=1e-14)


def test_nve_energy_drift_and_dt_squared():
    # fcc at phi = 0.742 with small thermal velocities: contacts never open, H is smooth.
    p = c2_start(3)
    drift_1, run = total_energy_drift(p, 0.1, 1000.0)  # 10^4 steps
    assert run.steps == 10_000
    assert drift_1 < 5e-4  # stated bound at the default dt (measured 2.5e-4)
    drift_2, _ = total_energy_drift(p, 0.05, 1000.0)
    drift_4, _ = total_energy_drift(p, 0.025, 1000.0)
    # velocity Verlet: the energy error is O(dt^2)
    assert 3.0 < drift_1 / drift_2 < 5.0
    assert 3.0 < drift_2 / drift_4 < 5.0


def test_nve_conserves_momentum():
    p = c2_start(3)
    v = maxwell_boltzmann(p.n, 1e-4, 5)
    run = run_md(p, 2000, velocities=v)
    assert np.allclose(run.velocities.sum(axis=0), v.sum(axis=0), atol=1e-13)


def test_single_particle_on_base_overlap():
    g = 1e-3
    p = fh.Packing([[1.0, 1.0, 0.7]], [0.5], [3.0, 3.0, 3.0], (True, True, False))
    r = quench(p, model=fh.Model(gravity=g, base_z=0.0), force_tol=1e-14, ke_tol=1e-30, damping=1.0)
    assert r.converged and r.stopped_by == "static"
    overlap = 0.5 - r.packing.positions[0, 2]
    assert overlap == pytest.approx(g / 2.0, rel=1e-9)  # m g / (2 k), V = k delta^2
    # twice as stiff under the same weight m g (the model's gravity is m g d0 / k, so g / 2):
    # half the overlap
    r2 = quench(
        p,
        model=fh.Model(k=2.0, gravity=g / 2.0, base_z=0.0),
        force_tol=1e-14,
        ke_tol=1e-30,
        damping=1.0,
    )
    assert 0.5 - r2.packing.positions[0, 2] == pytest.approx(g / 4.0, rel=1e-9)


@pytest.mark.parametrize("potential", ["harmonic", "hertzian"])
def test_scene_forces_are_minus_energy_gradient(potential):
    rng = np.random.default_rng(2)
    x = rng.uniform(0, 3, size=(20, 3))
    x[:, 2] = rng.uniform(0.2, 2.0, size=20)  # some below the radius: on the base
    radii = rng.uniform(0.4, 0.6, size=20)
    box = np.array([3.0, 3.0, 3.0])
    per = (True, True, False)
    ev = _core.scene_evaluate(x, radii, box, per, potential, 1.3, 0.01, 0.0)
    h = 1e-6
    fd = np.zeros_like(x)
    for i in range(x.shape[0]):
        for a in range(3):
            xp, xm = x.copy(), x.copy()
            xp[i, a] += h
            xm[i, a] -= h
            ep = _core.scene_evaluate(xp, radii, box, per, potential, 1.3, 0.01, 0.0)["energy"]
            em = _core.scene_evaluate(xm, radii, box, per, potential, 1.3, 0.01, 0.0)["energy"]
            fd[i, a] = -(ep - em) / (2 * h)
    assert np.allclose(ev["forces"], fd, atol=1e-7)
    touching = np.count_nonzero(x[:, 2] < radii)
    assert ev["base_contacts"] == touching > 0


def test_quench_matches_fire_from_c2():
    p = c2_start(4, seed=0)
    fire = fh.minimize(p, method="fire")
    md = fh.minimize(p, method="md")
    assert md.method == "md" and md.converged and md.stopped_by == "static"
    assert md.energy == pytest.approx(fire.energy, rel=1e-9)
    assert md.contacts == fire.contacts
    assert md.pressure == pytest.approx(fire.pressure, rel=1e-9)
    assert md.extra["damping"] == 0.3
    # the same result through quench directly, with a different damping
    md2 = quench(p, damping=1.0)
    assert md2.energy == pytest.approx(fire.energy, rel=1e-9)


def test_quench_finished_by_cg_lands_on_the_quench_backbone():
    # protocol (ii) strong: shrunk particles rattle, so only the backbone is determined
    quenched = fh.protocols.bidisperse(4, label="C11", seed=0, method="md")
    finished = fh.protocols.bidisperse(
        4, label="C11", seed=0, method="md", finish="cg", settle_ftol=1e-3
    )
    md, fin = quenched.minimization, finished.minimization
    assert fin.method == "md" and fin.converged and fin.stopped_by == "force"
    assert fin.max_force <= 1e-10 * fin.mean_contact_force
    assert (fin.extra["finish"], fin.extra["settle_ftol"]) == ("cg", 1e-3)
    assert fin.steps == fin.extra["md_steps"] + fin.extra["finish_steps"]
    assert fin.extra["finish_steps"] > 0 and fin.steps < md.steps
    a, b = fh.contacts(quenched.packing), fh.contacts(finished.packing)
    assert np.array_equal(a.rattlers, b.rattlers) and a.n_rattlers > 0
    d = finished.packing.positions - quenched.packing.positions
    d -= np.round(d / quenched.packing.box) * quenched.packing.box
    assert np.abs(d[~a.rattlers]).max() < 1e-7
    assert fin.energy == pytest.approx(md.energy, rel=1e-12)
    assert np.count_nonzero(b.backbone) == np.count_nonzero(a.backbone)


def test_finished_quench_bad_input_names_the_parameter():
    p = c2_start(3)
    with pytest.raises(ValueError, match="finish must be one of"):
        fh.minimize(p, method="md", finish="newton", settle_ftol=1e-3)
    with pytest.raises(ValueError, match="finish must be one of"):
        fh.minimize(p, method="md", settle_ftol=1e-3)
    with pytest.raises(ValueError, match="settle_ftol must be given"):
        fh.minimize(p, method="md", finish="cg")
    for bad in (1e-12, 1.0, float("nan")):
        with pytest.raises(ValueError, match="settle_ftol"):
            fh.minimize(p, method="md", finish="cg", settle_ftol=bad)
    with pytest.raises(ValueError, match="unknown options"):
        fh.minimize(p, method="cg", finish="cg", settle_ftol=1e-3)


def test_quench_not_static_warns():
    p = c2_start(3)
    with pytest.warns(fh.ConvergenceWarning):
        r = fh.minimize(p, method="md", max_steps=5)
    assert not r.converged and r.stopped_by == "max_steps"  # the minimisers' word for it


def test_langevin_temperature_and_seed():
    p = fh.fcc(3)
    temperature = 1e-4
    run = run_md(p, 40_000, dt=0.05, damping=1.0, temperature=temperature, seed=11, record_every=10)
    kin = run.trace["kinetic"][400:]  # after 20 time units (relaxation time 1 / gamma = 1)
    t_kin = 2.0 * kin.mean() / (3 * p.n)
    # 3600 samples, correlation time ~ 1/(2 gamma): statistical error ~ 0.5 %
    assert t_kin == pytest.approx(temperature, rel=0.03)
    a = run_md(p, 500, damping=1.0, temperature=temperature, seed=5)
    b = run_md(p, 500, damping=1.0, temperature=temperature, seed=5)
    c = run_md(p, 500, damping=1.0, temperature=temperature, seed=6)
    assert np.array_equal(a.packing.positions, b.packing.positions)
    assert np.array_equal(a.velocities, b.velocities)
    assert not np.allclose(a.packing.positions, c.packing.positions)
    assert a.params["seed"] == 5


def test_bad_input_names_the_parameter():
    p = fh.fcc(2)
    with pytest.raises(ValueError, match="damping"):
        run_md(p, 10, damping=-1.0)
    with pytest.raises(ValueError, match="temperature"):
        run_md(p, 10, damping=1.0, temperature=-1e-3)
    with pytest.raises(ValueError, match="dt"):
        run_md(p, 10, dt=0.0)
    with pytest.raises(ValueError, match="dt"):
        run_md(p, 10, dt=-0.1)
    with pytest.raises(ValueError, match="dt"):
        run_md(p, 10, dt=1.01 * stability_limit())
    open_z = fh.Packing(p.positions, p.radii, p.box, (True, True, False))
    with pytest.raises(ValueError, match="gravity"):
        run_md(open_z, 10, model=fh.Model(gravity=1e-4))
    with pytest.raises(ValueError, match="gravity"):
        run_md(open_z, 10, model=fh.Model(gravity=-1e-4, base_z=0.0))
    with pytest.raises(ValueError, match="periodic"):
        run_md(p, 10, model=fh.Model(gravity=1e-4, base_z=0.0))  # z periodic
    with pytest.raises(ValueError, match="temperature"):
        run_md(p, 10, temperature=1e-3)  # no friction
    with pytest.raises(ValueError, match="damping"):
        quench(p, damping=0.0)
    with pytest.raises(ValueError, match="velocities"):
        run_md(p, 10, velocities=np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"md_nonsense|unknown"):
        fh.minimize(p, method="md", md_nonsense=1)
    # values whose conversion to the core's units would overflow float64 at a stiff k
    stiff = fh.Model(k=1e16)
    with pytest.raises(ValueError, match=r"damping must be in \[0.0, 1e\+100\]"):
        run_md(p, 0, model=stiff, damping=1.8e300)
    with pytest.raises(ValueError, match=r"damping must be in \(0.0, 1e\+100\]"):
        quench(p, model=stiff, damping=1.8e300)
    with pytest.raises(ValueError, match=r"temperature must be in \[0.0, 1e\+100\]"):
        run_md(p, 1, model=stiff, damping=1.0, temperature=1e300)
    with pytest.raises(ValueError, match=r"ke_tol must be in \(0.0, 1e\+100\]"):
        quench(p, model=stiff, ke_tol=1e300)
    with pytest.raises(ValueError, match=r"velocities must be in \[-1e\+100, 1e\+100\]"):
        run_md(p, 1, model=stiff, velocities=np.full((p.n, 3), 1e300))
    # the core checks too, naming the parameter
    par = _core.MdParams()
    par.dt = 1.0
    with pytest.raises(ValueError, match="dt"):
        _core.md_run(
            p.positions,
            np.zeros_like(p.positions),
            p.radii,
            p.box,
            p.periodic,
            "harmonic",
            1.0,
            par,
        )


def test_progress_and_interrupt():
    p = c2_start(3)
    seen = []

    def stop_at_second(info):
        seen.append(info["step"])
        return len(seen) < 2

    run = run_md(p, 1000, progress=stop_at_second, progress_every=100)
    assert seen == [100, 200] and run.stopped_by == "interrupted" and run.steps == 200


@pytest.mark.slow
def test_quench_matches_fire_from_c2_at_study_size():
    p = c2_start(16, seed=1)  # N = 16,384 - 197
    fire = fh.minimize(p, method="fire")
    md = fh.minimize(p, method="md")
    assert md.converged
    assert md.energy == pytest.approx(fire.energy, rel=1e-8)
    assert abs(md.contacts - fire.contacts) <= md.small_overlaps + fire.small_overlaps
