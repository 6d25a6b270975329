"""Figures 9 and 10: the low-frequency density of states and the lowest mode, pressure and
energy relative to the fcc crystal against delta z."""

from __future__ import annotations

import numpy as np

from forcehet.figures.style import figure, label_colours, save
from forcehet.protocols.labels import WEAK_LABELS


def density_of_states(omega, n_modes_total: int, edges) -> np.ndarray:
    """D(omega) per mode: histogram of the computed frequencies divided by the total number
    of modes 3 N_nr and the bin width (physics.md), so it integrates to the fraction of all
    modes that were computed."""
    counts, _ = np.histogram(omega, edges)
    return counts / (n_modes_total * np.diff(edges))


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
    centres = 0.5 * (edges[1:] + edges[:-1])
    colours = label_colours(recs)
    for lab, o in recs.items():
        n_modes = 3 * (int(o["n"]) - int(o["n_rattlers"]))
        a.plot(
            centres, density_of_states(o["omega"], n_modes, edges), color=colours[lab], label=lab
        )
    if ref is not None and "omega" in ref.observables:
        o = ref.observables
        a.plot(centres, density_of_states(o["omega"], 3 * int(o["n"]), edges), "k--", label="fcc")
    a.set_xlabel(r"$\omega$ ($\sqrt{k/m}$)")
    a.set_ylabel(r"$D(\omega)$ (per mode)")
    a.set_title(r"Protocol (i): low-$\omega$ $D(\omega)$")
    a.legend(ncol=2)
    return save(fig, out, "fig09_dos")


def relative_table(data, group="i") -> dict:
    """label -> delta z, Delta omega, Delta p, Delta epsilon relative to the fcc crystal at the
    same phi and box (the store's fcc reference record)."""
    ref = data.fcc_reference()
    if ref is None:
        return {}
    r = ref.observables
    out = {}
    for lab in data.labels(group):
        obs = data.observables(group, lab)
        dz = np.mean([o["delta_z"] for o in obs])
        row = {
            "delta_z": float(dz),
            "d_p": float(np.mean([o["pressure"] for o in obs]) / r["pressure"] - 1.0),
            "d_epsilon": float(
                np.mean([o["energy_per_particle"] for o in obs]) / r["energy_per_particle"] - 1.0
            ),
        }
        om = [o["omega_min"] for o in obs if "omega_min" in o]
        if om and "omega_min" in r:
            row["d_omega"] = float(np.mean(om) / r["omega_min"] - 1.0)
        out[lab] = row
    return out


def fig10(data, out):
    """Fig. 10: |Delta omega|, |Delta p|, |Delta epsilon| against delta z, with power laws of
    exponents 1 and 2 fitted over the weak regime C1..C7."""
    from forcehet.vibrations.relative import power_law_fit

    table = relative_table(data)
    if not any("d_omega" in t for t in table.values()):
        raise KeyError("the store holds no lowest modes relative to the fcc reference")
    fig, ax = figure()
    a = ax[0, 0]
    fits = {}
    styles = {
        "d_omega": ("o", "none", r"$\Delta\omega$"),
        "d_p": ("s", None, r"$\Delta p$"),
        "d_epsilon": ("o", None, r"$\Delta\epsilon$"),
    }
    for key, (marker, face, name) in styles.items():
        rows = [(t["delta_z"], abs(t[key])) for lab, t in table.items() if key in t]
        if not rows:
            continue
        x, y = np.array(rows).T
        kw = {"mfc": face} if face else {}
        a.loglog(x, y, marker, ms=4, label=name, **kw)
        weak = [
            (t["delta_z"], abs(t[key]))
            for lab, t in table.items()
            if key in t and lab in WEAK_LABELS and t["delta_z"] > 0
        ]
        if len(weak) >= 2:
            wx, wy = np.array(weak).T
            for expo in (1, 2):
                law = power_law_fit(wx, wy, expo)
                fits[f"{key}_exp{expo}"] = law.amplitude
            xs = np.geomspace(x[x > 0].min(), x.max(), 20) if np.any(x > 0) else x
            best = min(
                (1, 2),
                key=lambda e: np.sum((np.log(power_law_fit(wx, wy, e)(wx)) - np.log(wy)) ** 2),
            )
            a.loglog(xs, power_law_fit(wx, wy, best)(xs), "k-", lw=0.8)
            fits[f"{key}_best_exponent"] = best
    a.set_xlabel(r"$\delta z$")
    a.set_ylabel(r"$|\Delta X|$ relative to fcc")
    a.set_title(r"Relative to fcc at $\phi = 0.742$")
    a.legend()
    paths = save(fig, out, "fig10_relative")
    return paths, fits
