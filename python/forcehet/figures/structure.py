"""Figures 1, 2, 3 and 6: coordination and contact angles (protocols i and ii)."""

from __future__ import annotations

import numpy as np

from forcehet.figures.style import figure, label_colours, save
from forcehet.protocols.labels import LABELS, WEAK_LABELS


def pooled_pz(observables: list) -> tuple:
    """P(z) averaged over realisations on the integers 0..max z (each realisation weighs
    the same)."""
    zmax = max(int(np.max(o["pz_values"])) for o in observables if len(o["pz_values"]))
    z = np.arange(zmax + 1)
    prob = np.zeros(zmax + 1)
    for o in observables:
        prob[np.asarray(o["pz_values"], int)] += np.asarray(o["pz_prob"]) / len(observables)
    return z, prob


def delta_z_table(data, group: str) -> dict:
    """delta N / N -> (mean delta z, standard error) over seeds, per label."""
    return {
        lab: (LABELS[lab], *data.mean(group, lab, "delta_z"))
        for lab in data.labels(group)
        if lab in LABELS
    }


def slope_through_zero(x, y) -> tuple:
    """Least-squares slope of y = a x and its R^2 (about the mean of y)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    a = float(x @ y / (x @ x))
    ss_res = float(np.sum((y - a * x) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    return a, 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0


def weak_regime_slope(data, group: str) -> dict:
    """Fit delta z = a delta N / N through zero over C1..C7 (the study's Eq. 2)."""
    table = delta_z_table(data, group)
    weak = [table[lab] for lab in WEAK_LABELS if lab in table]
    if len(weak) < 2:
        return {"slope": float("nan"), "r2": float("nan"), "labels": 0}
    a, r2 = slope_through_zero([w[0] for w in weak], [w[1] for w in weak])
    return {"slope": a, "r2": r2, "labels": len(weak)}


def _pz_panel(ax, data, group, extra_groups=(), labels=None):
    labels = data.labels(group) if labels is None else labels
    colours = label_colours(labels)
    for lab in labels:
        z, p = pooled_pz(data.observables(group, lab))
        ax.plot(z, p, "-o", ms=2.5, color=colours[lab], label=lab)
    for g, lab, style in extra_groups:
        obs = data.observables(g, lab)
        if obs:
            z, p = pooled_pz(obs)
            ax.plot(z, p, style, ms=3, color="k", label=lab)
    ax.set_xlabel("z")
    ax.set_ylabel(r"$P(z)$")
    ax.set_xlim(3, 14)
    ax.legend(ncol=2)


def fig1(data, out):
    """Fig. 1: P(z) of protocol (i) for C1..C12, A1 and A2."""
    data.need("i")
    data.need("amorphous", ["A1", "A2"])
    fig, ax = figure()
    _pz_panel(ax[0, 0], data, "i", [("amorphous", "A1", "--s"), ("amorphous", "A2", ":^")])
    ax[0, 0].set_title("Protocol (i): P(z)")
    return save(fig, out, "fig01_pz")


def _dz_panel(ax, data, group):
    table = delta_z_table(data, group)
    dn = np.array([t[0] for t in table.values()])
    dz = np.array([t[1] for t in table.values()])
    err = np.array([t[2] for t in table.values()])
    ax.errorbar(dn, dz, yerr=err, fmt="o", ms=3, label="mean over realisations")
    fit = weak_regime_slope(data, group)
    if np.isfinite(fit["slope"]):
        x = np.linspace(0, max(LABELS[lab] for lab in WEAK_LABELS), 20)
        ax.plot(
            x,
            fit["slope"] * x,
            "k--",
            label=f"C1-C7: delta z = {fit['slope']:.1f} delta N/N (R^2 = {fit['r2']:.3f})",
        )
    ax.set_xlabel(r"$\delta N / N$")
    ax.set_ylabel(r"$\delta z = 12 - z$")
    ax.legend()
    return fit


def fig2(data, out):
    """Fig. 2: delta z against delta N (protocol i), with the weak-regime line."""
    data.need("i", ["C1", "C7"])
    fig, ax = figure()
    _dz_panel(ax[0, 0], data, "i")
    ax[0, 0].set_title("Protocol (i)")
    return save(fig, out, "fig02_delta_z")


def mean_theta(observables: list) -> tuple:
    """P(theta) averaged over realisations (degrees, 1/degree)."""
    centres = observables[0]["theta_centres"]
    return centres, np.mean([o["theta_density"] for o in observables], axis=0)


def _theta_panel(ax, data, group, labels_styles):
    for lab, style in labels_styles:
        obs = data.observables(group, lab)
        if obs:
            t, p = mean_theta(obs)
            ax.plot(t, p, style, label=lab)
    ax.set_xlabel(r"$\theta$ (degrees)")
    ax.set_ylabel(r"$P(\theta)$ (1/degree)")
    ax.set_xlim(40, 180)
    ax.legend()


def fig3(data, out):
    """Fig. 3: P(theta) for C2 and C6 (top), C11 and C12 (bottom), protocol (i)."""
    data.need("i", ["C2", "C6", "C11", "C12"])
    fig, ax = figure(nrows=2)
    _theta_panel(ax[0, 0], data, "i", [("C2", "--"), ("C6", "-")])
    _theta_panel(ax[1, 0], data, "i", [("C11", "--"), ("C12", "-")])
    ax[0, 0].set_title("Protocol (i): contact angles")
    return save(fig, out, "fig03_ptheta")


def fig6(data, out):
    """Fig. 6, protocol (ii): delta z, P(z), P(theta) for C6 and C10/C12, P(f)."""
    from forcehet.figures.forces import pf_panel

    data.need("ii", ["C2", "C6", "C10", "C12"])
    fig, ax = figure(ncols=3, nrows=2)
    _dz_panel(ax[0, 0], data, "ii")
    ax[0, 0].set_title("(a) protocol (ii)")
    _pz_panel(ax[0, 1], data, "ii")
    ax[0, 1].set_title("(b)")
    _theta_panel(ax[0, 2], data, "ii", [("C6", "-")])
    ax[0, 2].set_title("(c)")
    _theta_panel(ax[1, 0], data, "ii", [("C10", "-"), ("C12", "--")])
    ax[1, 0].set_title("(d)")
    pf_panel(ax[1, 1], data, "ii", log=False)
    ax[1, 1].set_title("(e)")
    pf_panel(ax[1, 2], data, "ii", log=True)
    ax[1, 2].set_title("(e) linear-log")
    return save(fig, out, "fig06_protocol_ii")
