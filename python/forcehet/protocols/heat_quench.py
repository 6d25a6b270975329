"""Fig. 8 of the study: a soft-sphere glass (a liquid quenched fast to T = 0) and a
partially melted fcc crystal quenched back to T = 0, both at phi = 0.742 in a periodic box.

Temperatures are in k d0^2 (k_B = 1), times in sqrt(m / k). Perfect fcc at phi = 0.742
superheats up to T ~ 0.01 under a Langevin bath and melts at once at T >= 0.013; the liquid
of the glass, T = 0.05, is well above that.

At phi = 0.742 the amorphous packing is far above jamming (phi_J ~ 0.64) while the crystal is
barely compressed, and a melt that touches a crystal recrystallises while it relaxes, even
under steepest descent, unless the crystal is a small isolated seed. ``melted_crystal``
therefore melts everything outside a sphere at the box centre and quenches by minimisation
from the positions (docs/physics.md, "Fig. 8"); its order is the crystal-like fraction of
forcehet.analysis.order.bond_order, checked against a stated band.
"""

from __future__ import annotations

import logging

import numpy as np

from forcehet._validate import as_seed, integer, real_number
from forcehet.analysis.order import bond_order, fcc_order
from forcehet.protocols.registry import protocol
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.relax import DEFAULT_FTOL
from forcehet.relax.md import default_dt, maxwell_boltzmann, quench, run_md
from forcehet.relax.minimizers import minimize
from forcehet.relax.result import model_params
from forcehet.system.lattice import cell_counts, fcc, random_packing
from forcehet.system.model import Model, as_model

#: Liquid temperature of the glass (k d0^2): about 4x the superheating limit of fcc.
GLASS_TEMPERATURE = 0.05
#: Share of the box volume the partially melted crystal keeps crystalline (a central sphere).
CRYSTAL_FRACTION = 0.2
#: Melting time of the partially melted crystal's liquid (sqrt(m / k)).
MELT_TIME = 100.0
#: Crystal-like fractions (bond_order) of a partly ordered result: well above the glass's
#: and below a recrystallised box's (docs/physics.md, "Fig. 8").
ORDER_BAND = (0.2, 0.6)
#: Minimisers the partially melted crystal may be quenched with.
QUENCH_METHODS = ("cg", "fire", "lbfgs")
#: Friction of the Langevin bath while hot (1 / time): weak, so the dynamics stays physical.
BATH_DAMPING = 0.1
#: Damping of the quench from the hot state: amorphous packings relax fastest with weak
#: damping (forcehet.relax.md.DEFAULT_DAMPING).
QUENCH_DAMPING = 0.1
#: Skin of hot runs (d0), whatever the model's: hot, the fastest particles set how often the
#: list is rebuilt, and a wider skin than the cold default pays (measured in
#: docs/tradeoffs.md, "The skin of hot MD").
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


def _band(order_band) -> tuple:
    """(low, high) with 0 <= low < high <= 1, as floats; ValueError names order_band."""
    try:
        low, high = (float(x) for x in order_band)
    except (TypeError, ValueError):
        raise ValueError(
            f"order_band must be two numbers (low, high), 0 <= low < high <= 1, got {order_band!r}"
        ) from None
    if not (0.0 <= low < high <= 1.0):
        raise ValueError(f"order_band must satisfy 0 <= low < high <= 1, got {order_band!r}")
    return (low, high)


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
        (kinetic 2 K / (3 N) at the end of the heating) and order_final (the crystal-like
        fraction of the result, forcehet.analysis.order.bond_order, as melted_crystal's).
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
            "order_final": bond_order(relaxed.packing)["crystalline_fraction"],
        },
    )


@protocol("melted_crystal")
def melted_crystal(
    cells,
    phi: float = 0.742,
    *,
    crystal_fraction: float = CRYSTAL_FRACTION,
    temperature: float = GLASS_TEMPERATURE,
    time: float = MELT_TIME,
    seed=0,
    order_band: tuple = ORDER_BAND,
    method: str = "cg",
    bath_damping: float = BATH_DAMPING,
    dt: float | None = None,
    ftol: float = DEFAULT_FTOL,
    max_steps: int = 1_000_000,
    model: Model | None = None,
    progress=None,
) -> ProtocolResult:
    """An fcc crystal melted outside a sphere at the box centre, then quenched to T = 0.

    The region outside the sphere (the share 1 - `crystal_fraction` of the box) is melted:
    its particles are taken from a liquid made by heating the whole crystal (Langevin at
    `temperature` for `time`, from the lattice), the N - m liquid particles farthest from the
    centre, while the m lattice sites inside the sphere are held at T = 0 on their sites.
    The composite is then minimised (`method`, CG by default) from those positions, the
    velocities dropped: the fastest quench. A crystal seed left in a melt at phi = 0.742
    grows while the packing relaxes, and past a seed size, or as a slab spanning the box, it
    takes the whole box (docs/physics.md, "Fig. 8"): the sphere keeps the seed isolated in
    its periodic images, and order_final, the crystal-like
    fraction of the result (forcehet.analysis.order.bond_order), says how much crystal the
    packing holds. order_in_band is 1 when it lies in `order_band` (partly ordered), else 0,
    and order_note says which way it missed: the result never passes for partly melted
    silently.

    Args:
        cells: fcc cells (int or 3 ints); N = 4 n_x n_y n_z.
        phi: packing fraction in (0, 1).
        crystal_fraction: share of the box volume kept crystalline, in (0, 1): a sphere of
            that volume at the box centre, whose diameter must fit the shortest box side
            (at most pi / 6 = 0.5236 of a cubic box).
        temperature: T > 0 of the melt (k d0^2); the default 0.05 is the glass's liquid.
        time: melting time (sqrt(m / k)), long enough that the liquid forgets the lattice.
        seed: seeds the velocities and the bath noise of the melt.
        order_band: (low, high), 0 <= low < high <= 1: the crystal-like fractions of a
            partly ordered result.
        method: the minimiser of the quench (forcehet.relax.minimize: "cg", "fire",
            "lbfgs").
        bath_damping, dt, ftol, max_steps, model: as in ``glass``.

    Returns:
        ProtocolResult with details hot (the composite before the quench), kept_fraction
        (m / N, the particles held on lattice sites), heating_time (sqrt(m / k)),
        heating_steps, heating_wall_time (s), hot_temperature (kinetic, of the liquid at the
        end of the melt), order_final (crystal-like fraction of the result, over its
        non-rattlers), fcc_order_final (its Bragg amplitude), order_band, order_in_band
        (1 or 0) and order_note ("" when in the band). No order is reported for the hot
        composite: its instantaneous contacts leave most particles rattlers, so the
        crystal-like fraction of a hot state means nothing.
    """
    temperature, time, bath_damping, _, dt, seed, model = _check(
        temperature, time, bath_damping, QUENCH_DAMPING, dt, seed, model
    )
    crystal_fraction = real_number(
        crystal_fraction, "crystal_fraction", low=0.0, high=1.0, low_open=True, high_open=True
    )
    band = _band(order_band)
    if method not in QUENCH_METHODS:
        raise ValueError(f"method must be one of {list(QUENCH_METHODS)}, got {method!r}")
    crystal = fcc(cells, phi)
    box = np.asarray(crystal.box, dtype=float)
    radius = (3.0 * crystal_fraction * float(np.prod(box)) / (4.0 * np.pi)) ** (1.0 / 3.0)
    if 2.0 * radius >= float(box.min()):
        top = np.pi / 6.0 * float(box.min()) ** 3 / float(np.prod(box))
        raise ValueError(
            f"crystal_fraction must be in (0, {top:.4f}) for this box (the sphere must fit "
            f"the shortest side), got {crystal_fraction}"
        )
    centre = 0.5 * box
    site = np.linalg.norm(crystal.positions - centre, axis=1)
    keep = site < radius
    m = int(np.count_nonzero(keep))
    if m == 0 or m == crystal.n:
        raise ValueError(
            f"crystal_fraction {crystal_fraction} keeps {m} of {crystal.n} lattice sites: "
            "choose a value that keeps some and melts some"
        )
    hot = run_md(
        crystal,
        round(time / dt),
        dt=dt,
        damping=bath_damping,
        temperature=temperature,
        seed=seed + 1,
        velocities=maxwell_boltzmann(crystal.n, temperature, seed),
        model=model.replace(skin=HOT_SKIN),
        progress=progress,
    )
    liquid = np.mod(hot.packing.positions, box)
    # the melt fills the region outside the sphere: the liquid's particles farthest out
    far = np.argsort(-np.linalg.norm(liquid - centre, axis=1), kind="stable")[: crystal.n - m]
    positions = crystal.positions.copy()
    positions[~keep] = liquid[far]
    start = crystal.with_positions(positions)
    relaxed = minimize(
        start, method, ftol=ftol, max_steps=max_steps, model=model, progress=progress
    )
    order_final = bond_order(relaxed.packing)["crystalline_fraction"]
    in_band = band[0] <= order_final <= band[1]
    note = ""
    if not in_band:
        side = "above" if order_final > band[1] else "below"
        note = f"order_final {order_final:.3f} is {side} the band [{band[0]}, {band[1]}]: " + (
            "the crystal took the box" if side == "above" else "the crystal melted away"
        )
        logging.getLogger(__name__).warning("melted_crystal(seed=%s): %s", seed, note)
    params = dict(
        cells=cell_counts(cells),
        phi=phi,
        crystal_fraction=crystal_fraction,
        temperature=temperature,
        time=time,
        seed=seed,
        order_band=band,
        method=method,
        bath_damping=bath_damping,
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
            "hot": start,
            "kept_fraction": m / crystal.n,
            "heating_time": hot.steps * dt,
            "heating_steps": hot.steps,
            "heating_wall_time": hot.wall_time,
            "hot_temperature": hot.kinetic_temperature,
            "order_final": order_final,
            "fcc_order_final": fcc_order(relaxed.packing, cells),
            "order_band": band,
            "order_in_band": int(in_band),
            "order_note": note,
        },
    )
