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


#: g(r) beyond this distance (d0) measures the long-range order of Fig. 8 (b).
FAR_R = 3.0
#: Fig. 8's "same P(f)": the KS distance of the two pooled f = F / <F> below SAME_PF_KS and
#: their standard deviations within SAME_PF_STD of each other (relative).
SAME_PF_KS = 0.1
SAME_PF_STD = 0.1
#: Half width (degrees) of the windows around fcc's contact angles 60, 90 and 120 degrees.
ANGLE_WINDOW = 5.0
#: Collinear pairs: theta at least this (degrees), as analysis.order's collinear fraction.
COLLINEAR_FROM = 175.0


def ks_distance(a, b) -> float:
    """Kolmogorov-Smirnov distance sup_x |F_a(x) - F_b(x)| of two samples' empirical CDFs."""
    a, b = np.sort(np.asarray(a, dtype=float)), np.sort(np.asarray(b, dtype=float))
    if a.size == 0 or b.size == 0:
        return float("nan")
    x = np.concatenate([a, b])
    fa = np.searchsorted(a, x, side="right") / a.size
    fb = np.searchsorted(b, x, side="right") / b.size
    return float(np.max(np.abs(fa - fb)))


def _far_amplitude(obs) -> float:
    """rms of g(r) - 1 over r > FAR_R (NaN without g(r) or without bins there)."""
    if "g_r" not in obs:
        return float("nan")
    r, g = np.asarray(obs["r_centres"]), np.asarray(obs["g_r"])
    far = r > FAR_R
    return float(np.sqrt(np.mean((g[far] - 1.0) ** 2))) if np.any(far) else float("nan")


def _crystal_angle_weight(obs) -> float:
    """Weight of P(theta) within ANGLE_WINDOW of 60, 90, 120 degrees or at theta >=
    COLLINEAR_FROM: 1 for fcc, about 0.49 for the glass at phi = 0.742."""
    t, d = np.asarray(obs["theta_centres"]), np.asarray(obs["theta_density"])
    width = float(t[1] - t[0]) if t.size > 1 else 180.0
    near = np.zeros(t.shape, dtype=bool)
    for angle in (60.0, 90.0, 120.0):
        near |= np.abs(t - angle) < ANGLE_WINDOW
    near |= t >= COLLINEAR_FROM
    return float(np.sum(d[near]) * width)


def fig8_measures(data) -> dict:
    """The numbers Fig. 8 states, from the store: per state ("glass", "melted") the pooled
    f = F / <F> (each configuration by its own <F>), its standard deviation "f_std", the g(r)
    amplitude "g_far" (rms of g - 1 beyond FAR_R d0, mean over realisations), the
    crystal-angle weight "angle_weight" of P(theta), the crystal-like fraction
    "crystalline_fraction" (mean); for the melted crystal also "order_final",
    "order_band" and "order_in_band" as its protocol recorded them; and "ks" (KS distance
    between the two pooled f) and "std_ratio" (melted over glass)."""
    out = {}
    for lab in ("glass", "melted"):
        recs = data.records("fig8", lab)
        if not recs:
            continue
        obs = [r.observables for r in recs]
        f = np.concatenate(
            [np.asarray(o["forces"]) / np.mean(o["forces"]) for o in obs if len(o["forces"])]
        )
        m = {
            "f": f,
            "f_std": float(f.std()),
            "g_far": float(np.mean([_far_amplitude(o) for o in obs])),
            "angle_weight": float(np.mean([_crystal_angle_weight(o) for o in obs])),
            "crystalline_fraction": float(np.mean([o["crystalline_fraction"] for o in obs])),
        }
        if lab == "melted" and "order_final" in obs[0]:
            m["order_final"] = [float(o["order_final"]) for o in obs]
            m["order_in_band"] = [int(o.get("order_in_band", 0)) for o in obs]
            m["order_band"] = tuple(np.asarray(obs[0].get("order_band", (np.nan, np.nan))))
        out[lab] = m
    if "glass" in out and "melted" in out:
        out["ks"] = ks_distance(out["glass"]["f"], out["melted"]["f"])
        out["std_ratio"] = out["melted"]["f_std"] / out["glass"]["f_std"]
    return out


def fig8(data, out):
    """Fig. 8: the soft-sphere glass (solid) against the partially melted crystal (dashed) at
    phi = 0.742: (a) P(f) with the KS distance, the ratio of the standard deviations of f and
    each curve's peak height (the crystal's uniform contact forces sharpen the peak), (b) g(r)
    with its amplitude beyond FAR_R d0, (c) P(theta) with its weight at the crystal's angles;
    the suptitle gives the melted crystal's final crystal-like fraction and says whether it
    lies in its protocol's band."""
    data.need("fig8", ["glass", "melted"])
    meas = fig8_measures(data)
    fig, ax = figure(ncols=3)
    for lab, style, name in (("glass", "-", "glass"), ("melted", "--", "partially melted")):
        obs = data.observables("fig8", lab)
        if not obs:
            continue
        m = meas[lab]
        pf = pooled_pf(data, "fig8", lab)
        peak = float(np.max(pf["pf_lin_density"]))
        ax[0, 0].plot(
            pf["pf_lin_centres"],
            pf["pf_lin_density"],
            style,
            label=rf"{name}, std $f$ = {m['f_std']:.3f}, max $P$ = {peak:.2f}",
        )
        if "g_r" in obs[0]:
            ax[0, 1].plot(
                obs[0]["r_centres"],
                np.mean([o["g_r"] for o in obs], axis=0),
                style,
                label=rf"{name}, rms($g-1$, $r>{FAR_R:g}$) = {m['g_far']:.3f}",
            )
        t, p = mean_theta(obs)
        ax[0, 2].plot(t, p, style, label=f"{name}, W = {m['angle_weight']:.3f}")
    ax[0, 0].set_xlabel(r"$f = F / \langle F \rangle$")
    ax[0, 0].set_ylabel(r"$P(f)$")
    ax[0, 0].set_xlim(0, 3)
    ax[0, 0].set_title(
        f"(a) KS = {meas.get('ks', np.nan):.3f}, std ratio = {meas.get('std_ratio', np.nan):.3f}"
    )
    ax[0, 1].set_xlabel(r"$r / d_0$")
    ax[0, 1].set_ylabel(r"$g(r)$")
    ax[0, 1].set_title("(b)")
    ax[0, 2].set_xlabel(r"$\theta$ (degrees)")
    ax[0, 2].set_ylabel(r"$P(\theta)$ (1/degree)")
    ax[0, 2].set_xlim(40, 180)
    ax[0, 2].set_title(
        rf"(c) W: weight within {ANGLE_WINDOW:g}$^\circ$ of 60, 90, 120, or $\geq$"
        rf"{COLLINEAR_FROM:g}$^\circ$",
        fontsize="small",
    )
    melted = meas.get("melted", {})
    if "order_final" in melted:
        low, high = melted["order_band"]
        inside = all(melted["order_in_band"])
        orders = ", ".join(f"{x:.3f}" for x in melted["order_final"])
        verdict = "in" if inside else "OUTSIDE"
        fig.suptitle(
            f"partially melted crystal: crystal-like fraction {orders} ({verdict} the band "
            f"[{low:g}, {high:g}]); glass {meas['glass']['crystalline_fraction']:.3f}"
            if "glass" in meas
            else f"partially melted crystal: crystal-like fraction {orders}",
            fontsize="small",
        )
    for a in ax[0]:
        a.legend(fontsize="x-small")
    return save(fig, out, "fig08_glass_vs_melted")


__all__ = ["fig7", "fig8", "fig8_measures", "ks_distance", "pf_panel"]
