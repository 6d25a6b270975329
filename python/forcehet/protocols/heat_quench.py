"""Fig. 8 of the study: a soft-sphere glass (a liquid quenched fast to T = 0) and a
partially melted fcc crystal quenched back to T = 0, both at phi = 0.742 in a periodic box.

Temperatures are in k d0^2 (k_B = 1), times in sqrt(m / k). Measured with this code
(Langevin, gamma = 0.1, dt = 0.1, phi = 0.742): perfect fcc superheats up to T ~ 0.01 and
melts within ~100-150 time units at T = 0.011-0.012 (N = 2,048), and at once at T >= 0.013.
The liquid's default T = 0.05 is well above that. Crystallinity is measured by the fcc Bragg
amplitude ``fcc_order`` (1 for the perfect crystal, ~1/sqrt(N) for a liquid, reduced by the
Debye-Waller factor, ~0.72 at T = 0.011, while hot).

Quench: damped MD from the hot positions and velocities (``QUENCH_DAMPING``), an
instantaneous temperature drop.
"""

from __future__ import annotations

from forcehet._validate import as_seed, integer, real_number
from forcehet.analysis.order import fcc_order
from forcehet.protocols.registry import protocol
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.relax import DEFAULT_FTOL
from forcehet.relax.md import default_dt, maxwell_boltzmann, quench, run_md
from forcehet.relax.result import model_params
from forcehet.system.lattice import cell_counts, fcc, random_packing
from forcehet.system.model import Model, as_model

#: Liquid temperature of the glass (k d0^2): about 4x the superheating limit of fcc.
GLASS_TEMPERATURE = 0.05
#: Melting temperature used for the partially melted crystal (k d0^2).
MELT_TEMPERATURE = 0.011
#: Friction of the Langevin bath while hot (1 / time): weak, so the dynamics stays physical.
BATH_DAMPING = 0.1
#: Damping of the quench from the hot state: amorphous packings relax fastest with weak
#: damping (forcehet.dynamics.DEFAULT_DAMPING).
QUENCH_DAMPING = 0.1
#: Skin of hot runs (d0): at T ~ 0.01-0.05 the default 0.1 rebuilds the list every 2 steps.
HOT_SKIN = 0.3


def _check(temperature, time, bath_damping, quench_damping, dt, seed, model):
    temperature = real_number(temperature, "temperature", low=0.0, low_open=True)
    time = real_number(time, "time", low=0.0)
    bath_damping = real_number(bath_damping, "bath_damping", low=0.0, low_open=True)
    quench_damping = real_number(quench_damping, "quench_damping", low=0.0, low_open=True)
    seed = as_seed(seed)
    model = as_model(model)
    model.require_pair_only("a heat-quench protocol")
    dt = default_dt(model) if dt is None else real_number(dt, "dt", low=0.0, low_open=True)
    return temperature, time, bath_damping, quench_damping, dt, seed, model


@protocol("glass")
def glass(
    n: int,
    phi: float = 0.742,
    *,
    temperature: float = GLASS_TEMPERATURE,
    seed=0,
    time: float = 200.0,
    bath_damping: float = BATH_DAMPING,
    quench_damping: float = QUENCH_DAMPING,
    dt: float | None = None,
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    model: Model | None = None,
    progress=None,
) -> ProtocolResult:
    """A soft-sphere glass: a liquid equilibrated at `temperature`, quenched fast to T = 0.

    Args:
        n: particles (d = 1); phi: packing fraction in (0, 1).
        temperature: liquid T > 0 (k d0^2), well above melting (default 0.05).
        seed: seeds the random start (random_packing), the velocities and the bath noise.
        time: equilibration time of the liquid (sqrt(m / k)), from the random start.
        bath_damping: Langevin friction while hot; quench_damping: damping of the quench
            (the quench starts from the hot velocities: a fast, instantaneous quench).
        dt, ftol, max_steps, model: as in forcehet.relax.quench (model: the pair Model).

    Returns:
        ProtocolResult with details hot (the Packing at the end of the heating),
        heating_time (sqrt(m / k)), heating_steps, heating_wall_time (s), hot_temperature
        (kinetic 2 K / (3 N) at the end of the heating), order_hot and order_final (fcc_order;
        NaN for the glass).
    """
    n = integer(n, "n", low=2)
    temperature, time, bath_damping, quench_damping, dt, seed, model = _check(
        temperature, time, bath_damping, quench_damping, dt, seed, model
    )
    start = random_packing(n, phi, seed)
    steps = round(time / dt)
    hot = run_md(
        start,
        steps,
        dt=dt,
        damping=bath_damping,
        temperature=temperature,
        seed=seed + 1,
        velocities=maxwell_boltzmann(n, temperature, seed + 2),
        model=model.replace(skin=HOT_SKIN),
        progress=progress,
    )
    relaxed = quench(
        hot.packing,
        ftol=ftol,
        max_steps=max_steps,
        model=model,
        damping=quench_damping,
        dt=dt,
        velocities=hot.velocities,
        progress=progress,
    )
    params = dict(
        n=n,
        phi=float(start.phi),
        temperature=temperature,
        seed=seed,
        time=time,
        bath_damping=bath_damping,
        quench_damping=quench_damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        skin_hot=HOT_SKIN,
        **model_params(model),
    )
    return ProtocolResult(
        packing=relaxed.packing,
        minimization=relaxed,
        protocol="glass",
        params=params,
        jammed=is_jammed(relaxed, model),
        initial=start,
        details={
            "hot": hot.packing,
            "heating_time": hot.steps * dt,
            "heating_steps": hot.steps,
            "heating_wall_time": hot.wall_time,
            "hot_temperature": hot.kinetic_temperature,
            "order_hot": float("nan"),
            "order_final": float("nan"),
        },
    )


@protocol("melted_crystal")
def melted_crystal(
    cells,
    phi: float = 0.742,
    *,
    temperature: float = MELT_TEMPERATURE,
    time: float = 400.0,
    seed=0,
    target_order: float | None = 0.2,
    check_every: float = 2.0,
    bath_damping: float = BATH_DAMPING,
    quench_damping: float = QUENCH_DAMPING,
    dt: float | None = None,
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    model: Model | None = None,
    progress=None,
) -> ProtocolResult:
    """fcc heated (Langevin) until partly melted, then quenched back to T = 0.

    Melting a periodic crystal starts by nucleation, at a random time: heating runs in
    chunks of `check_every` and stops as soon as fcc_order <= target_order (a partly
    melted state: ~0.72 is the hot crystal, ~0 the liquid) or when `time` is used up.
    With target_order None it heats for exactly `time`. The quench may recrystallise
    part of the melt: order_final says how much crystal the result holds (measured with
    target_order = 0.2: 0.23 for 6^3 cells, 0.94 for 8^3 cells, seed 1; at 0.15 and below
    the melt came out amorphous like the glass, at 0.3 it recrystallised to 0.99).

    Args:
        cells: fcc cells (int or 3 ints); N = 4 n_x n_y n_z.
        phi: packing fraction.
        temperature: T > 0 of the bath (k d0^2), near the fcc superheating limit (~0.01).
        time: longest heating time (sqrt(m / k)).
        seed: seeds the initial velocities and the bath noise.
        target_order: stop heating at fcc_order <= target_order, in (0, 1), or None.
        check_every: time between order checks (each chunk is one core call).
        the rest: as in ``glass``.
    """
    temperature, time, bath_damping, quench_damping, dt, seed, model = _check(
        temperature, time, bath_damping, quench_damping, dt, seed, model
    )
    if target_order is not None:
        target_order = real_number(
            target_order, "target_order", low=0.0, high=1.0, low_open=True, high_open=True
        )
    check_every = real_number(check_every, "check_every", low=0.0, low_open=True)
    crystal = fcc(cells, phi)
    total = round(time / dt)
    chunk = total if target_order is None else max(1, round(check_every / dt))
    p, v = crystal, maxwell_boltzmann(crystal.n, temperature, seed)
    done, wall, order, temp, c = 0, 0.0, 1.0, 0.0, 0
    while done < total:
        steps = min(chunk, total - done)
        run = run_md(
            p,
            steps,
            dt=dt,
            damping=bath_damping,
            temperature=temperature,
            seed=seed + 1 + c,
            velocities=v,
            model=model.replace(skin=HOT_SKIN),
            progress=progress,
        )
        p, v, c = run.packing, run.velocities, c + 1
        done += run.steps
        wall += run.wall_time
        temp = run.kinetic_temperature
        order = fcc_order(p, cells)
        if run.stopped_by == "interrupted" or (target_order is not None and order <= target_order):
            break
    relaxed = quench(
        p,
        ftol=ftol,
        max_steps=max_steps,
        model=model,
        damping=quench_damping,
        dt=dt,
        velocities=v,
        progress=progress,
    )
    params = dict(
        cells=cell_counts(cells),
        phi=phi,
        temperature=temperature,
        time=time,
        seed=seed,
        target_order=target_order,
        check_every=check_every,
        bath_damping=bath_damping,
        quench_damping=quench_damping,
        dt=dt,
        ftol=ftol,
        max_steps=max_steps,
        skin_hot=HOT_SKIN,
        **model_params(model),
    )
    return ProtocolResult(
        packing=relaxed.packing,
        minimization=relaxed,
        protocol="melted_crystal",
        params=params,
        jammed=is_jammed(relaxed, model),
        initial=crystal,
        details={
            "hot": p,
            "heating_time": done * dt,
            "heating_steps": done,
            "heating_wall_time": wall,
            "hot_temperature": temp,
            "order_hot": order,
            "order_final": fcc_order(relaxed.packing, cells),
        },
    )
