"""Figures 7 and 8: gravity-sedimented packings, and the glass against the partially melted
crystal."""

from __future__ import annotations

import numpy as np

from forcehet.figures.forces import pf_panel, pooled_pf
from forcehet.figures.structure import _pz_panel, mean_theta
from forcehet.figures.style import figure, save
from forcehet.protocols.labels import LABELS


def sediment_phi_table(data) -> dict:
    """label -> (delta N / N, mean depth-averaged phi, standard error)."""
    return {
        lab: (LABELS[lab], *data.mean("iii", lab, "phi_bulk"))
        for lab in data.labels("iii")
        if lab in LABELS
    }


def fig7(data, out):
    """Fig. 7, protocol (iii): (a) depth-averaged phi against delta N, (b) P(z),
    (c) P(f) linear, (d) linear-log; GA dashed."""
    data.need("iii", ["GA"])
    fig, ax = figure(ncols=2, nrows=2)
    table = sediment_phi_table(data)
    if table:
        x, y, e = np.array(list(table.values())).T
        ax[0, 0].errorbar(x, y, yerr=e, fmt="o", ms=3)
    ga = data.observables("iii", "GA")
    if ga:
        ax[0, 0].axhline(np.mean([o["phi_bulk"] for o in ga]), ls="--", c="k", label="GA")
        ax[0, 0].legend()
    ax[0, 0].set_xlabel(r"$\delta N / N$")
    ax[0, 0].set_ylabel(r"depth-averaged $\phi$")
    ax[0, 0].set_title("(a) protocol (iii)")
    labels = [lab for lab in data.labels("iii") if lab != "GA"]
    _pz_panel(ax[0, 1], data, "iii", [("iii", "GA", "--s")], labels=labels)
    ax[0, 1].set_title("(b)")
    pf_panel(ax[1, 0], data, "iii", log=False, labels=labels, extra=[("iii", "GA", "--")])
    ax[1, 0].set_title("(c)")
    pf_panel(ax[1, 1], data, "iii", log=True, labels=labels, extra=[("iii", "GA", "--")])
    ax[1, 1].set_title("(d)")
    return save(fig, out, "fig07_sediment")


def fig8(data, out):
    """Fig. 8: the soft-sphere glass (solid) against the partially melted crystal (dashed) at
    phi = 0.742: (a) P(f), (b) g(r), (c) P(theta)."""
    data.need("fig8", ["glass", "melted"])
    fig, ax = figure(ncols=3)
    for lab, style, name in (("glass", "-", "glass"), ("melted", "--", "partially melted")):
        obs = data.observables("fig8", lab)
        if not obs:
            continue
        pf = pooled_pf(data, "fig8", lab)
        ax[0, 0].plot(pf["pf_lin_centres"], pf["pf_lin_density"], style, label=name)
        if "g_r" in obs[0]:
            ax[0, 1].plot(
                obs[0]["r_centres"], np.mean([o["g_r"] for o in obs], axis=0), style, label=name
            )
        t, p = mean_theta(obs)
        ax[0, 2].plot(t, p, style, label=name)
    ax[0, 0].set_xlabel(r"$f = F / \langle F \rangle$")
    ax[0, 0].set_ylabel(r"$P(f)$")
    ax[0, 0].set_xlim(0, 3)
    ax[0, 0].set_title("(a)")
    ax[0, 1].set_xlabel(r"$r / d_0$")
    ax[0, 1].set_ylabel(r"$g(r)$")
    ax[0, 1].set_title("(b)")
    ax[0, 2].set_xlabel(r"$\theta$ (degrees)")
    ax[0, 2].set_ylabel(r"$P(\theta)$ (1/degree)")
    ax[0, 2].set_xlim(40, 180)
    ax[0, 2].set_title("(c)")
    for a in ax[0]:
        a.legend()
    return save(fig, out, "fig08_glass_vs_melted")


__all__ = ["fig7", "fig8", "pf_panel"]
