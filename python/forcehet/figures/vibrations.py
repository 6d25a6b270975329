"""Figures 9 and 10: the low-frequency density of states and the lowest mode, pressure and
energy relative to the fcc crystal against delta z."""

from __future__ import annotations

import numpy as np

from forcehet.figures.style import figure, label_colours, save
from forcehet.protocols.labels import WEAK_LABELS


def stored_density_of_states(obs, edges) -> tuple:
    """(bin centres, D(omega)) of the frequencies a record stores ("omega", zero modes
    excluded), by the one function vibrations.density_of_states (normalised per mode over
    all 3 N_nr modes)."""
    from forcehet.vibrations import density_of_states

    n_nr = int(obs["n"]) - int(obs.get("n_rattlers", 0))
    edges = np.asarray(edges, dtype=float)
    centres = 0.5 * (edges[1:] + edges[:-1])
    return centres, density_of_states(np.asarray(obs["omega"], dtype=float), 3 * n_nr, edges)


def _modes_records(data, group="i"):
    out = {}
    for lab in data.labels(group):
        for rec in data.records(group, lab):
            if "omega" in rec.observables:
                out[lab] = rec.observables
                break
    return out


def fig9(data, out, bins: int = 24):
    """Fig. 9: low-omega D(omega) of protocol (i), with the fcc crystal's."""
    recs = _modes_records(data)
    ref = data.fcc_reference()
    if not recs or ref is None or "omega" not in ref.observables:
        raise KeyError("the store holds no modes of protocol (i) and of the fcc reference")
    fig, ax = figure()
    a = ax[0, 0]
    all_omega = [o["omega"] for o in recs.values()]
    if ref is not None and "omega" in ref.observables:
        all_omega.append(ref.observables["omega"])
    if not all_omega:
        a.text(0.5, 0.5, "no modes in the store", ha="center", transform=a.transAxes)
        return save(fig, out, "fig09_dos")
    # Only the range every configuration covers completely is shown: above the smallest
    # "largest computed frequency", a histogram of the lowest k modes would be truncated.
    top = min(float(np.max(w)) for w in all_omega)
    edges = np.linspace(0.0, top, bins + 1)
    colours = label_colours(recs)
    for lab, o in recs.items():
        a.plot(*stored_density_of_states(o, edges), color=colours[lab], label=lab)
    if ref is not None and "omega" in ref.observables:
        o = {**ref.observables, "n_rattlers": 0}
        a.plot(*stored_density_of_states(o, edges), "k--", label="fcc")
    a.set_xlabel(r"$\omega$ ($\sqrt{k/m}$)")
    a.set_ylabel(r"$D(\omega)$ (per mode)")
    a.set_title(r"Protocol (i): low-$\omega$ $D(\omega)$")
    a.legend(ncol=2)
    return save(fig, out, "fig09_dos")


def relative_table(data, group="i") -> dict:
    """label -> state -> delta z, Delta omega, Delta p, Delta epsilon relative to the fcc
    crystal at the same phi and box (the store's fcc reference record), means over that
    state's realisations with standard errors ("*_err", 0 for one realisation) and "n"."""
    from forcehet.figures.states import split

    ref = data.fcc_reference()
    if ref is None:
        return {}
    r = ref.observables

    def mean_err(v):
        v = np.asarray(v, float)
        return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else 0.0

    out = {}
    for lab in data.labels(group):
        out[lab] = {}
        for st, recs in split(data, group, lab).items():
            obs = [rec.observables for rec in recs]
            row = {"n": len(obs)}
            row["delta_z"], row["delta_z_err"] = mean_err([o["delta_z"] for o in obs])
            row["d_p"], row["d_p_err"] = mean_err(
                [o["pressure"] / r["pressure"] - 1.0 for o in obs]
            )
            row["d_epsilon"], row["d_epsilon_err"] = mean_err(
                [o["energy_per_particle"] / r["energy_per_particle"] - 1.0 for o in obs]
            )
            om = [o["omega_min"] / r["omega_min"] - 1.0 for o in obs if "omega_min" in o]
            if om and "omega_min" in r:
                row["d_omega"], row["d_omega_err"] = mean_err(om)
            out[lab][st] = row
    return out


#: The ranges of the free power-law fits of Fig. 10.
FIT_RANGES = {"C1-C5": WEAK_LABELS[:5], "C1-C7": WEAK_LABELS}


def relative_fits(table) -> dict:
    """Free power-law fits |Delta X| = A delta z^b over C1..C5 and C1..C7 (ordered
    realisations; the weak regime), with standard errors (analysis.power_law_free_fit), and
    the amplitudes of the study's fixed exponents 1 and 2 over C1..C7.

    The points weigh the same and the standard errors come from the residuals: the scatter
    between labels is far larger than the standard errors over a few realisations (some of
    which are near zero), which would otherwise let one point set the fit."""
    from forcehet.analysis import power_law_free_fit
    from forcehet.vibrations.relative import power_law_fit

    fits = {}
    for key in ("d_omega", "d_p", "d_epsilon"):
        out = {}
        for name, labels in FIT_RANGES.items():
            rows = [
                table[lab]["ordered"]
                for lab in labels
                if lab in table and key in table[lab].get("ordered", {})
            ]
            rows = [t for t in rows if t["delta_z"] > 0 and t[key] != 0]
            x = np.array([t["delta_z"] for t in rows])
            y = np.array([abs(t[key]) for t in rows])
            try:
                out[name] = power_law_free_fit(x, y).as_dict()
            except ValueError as err:
                out[name] = {"error": str(err), "points": len(rows)}
            if name == "C1-C7" and len(rows) >= 1:
                for expo in (1, 2):
                    out[f"exp{expo}_amplitude"] = power_law_fit(x, y, expo).amplitude
        fits[key] = out
    return fits


def fig10(data, out):
    """Fig. 10: |Delta omega|, |Delta p|, |Delta epsilon| against delta z per label and state
    (amorphous realisations as crosses), with free power-law fits over C1..C5 and C1..C7
    (exponents with standard errors in the legend) beside the study's exponents 1 and 2."""
    from forcehet.vibrations.relative import PowerLaw

    table = relative_table(data)
    if not any("d_omega" in row for t in table.values() for row in t.values()):
        raise KeyError("the store holds no lowest modes relative to the fcc reference")
    fits = relative_fits(table)
    fig, ax = figure(ncols=3, width=3.2)
    names = {
        "d_omega": r"$|\Delta\omega|$",
        "d_p": r"$|\Delta p|$",
        "d_epsilon": r"$|\Delta\epsilon|$",
    }
    for a, (key, name) in zip(ax[0], names.items()):
        for st, marker in (("ordered", "o"), ("amorphous", "x")):
            pts = [
                (t[st]["delta_z"], abs(t[st][key]), t[st][f"{key}_err"])
                for t in table.values()
                if key in t.get(st, {}) and t[st]["delta_z"] > 0 and t[st][key] != 0
            ]
            if pts:
                x, y, e = np.array(pts).T
                a.errorbar(x, y, yerr=e, fmt=marker, ms=3, mfc="none", ls="none", label=st)
        f = fits[key]
        xs = np.geomspace(0.05, 12.0, 30)
        for expo, ls in ((1, ":"), (2, "-.")):
            if f"exp{expo}_amplitude" in f:
                a.loglog(
                    xs,
                    PowerLaw(f[f"exp{expo}_amplitude"], expo)(xs),
                    ls,
                    color="0.5",
                    lw=0.8,
                    label=f"exponent {expo}",
                )
        for rng, ls in (("C1-C5", "-"), ("C1-C7", "--")):
            fr = f.get(rng, {})
            if "exponent" in fr:
                xr = np.geomspace(fr["x_lo"], fr["x_hi"], 10)
                a.loglog(
                    xr,
                    PowerLaw(fr["amplitude"], fr["exponent"])(xr),
                    ls,
                    color="k",
                    lw=1.0,
                    label=f"{rng}: b = {fr['exponent']:.2f} +- {fr['exponent_err']:.2f}",
                )
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel(r"$\delta z$")
        a.set_ylabel(name + " relative to fcc")
        a.legend(fontsize=5)
    ax[0, 0].set_title(r"Relative to fcc at $\phi = 0.742$")
    paths = save(fig, out, "fig10_relative")
    return paths, fits
