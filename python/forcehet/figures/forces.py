"""Figures 4 and 5: stress maps and force distributions.

P(f) of a label is pooled over its realisations (each normalised by its own <F>) separately
for the ordered and the amorphous ones (figures.states). Under gravity (protocol iii, the
records of kind "sediment" and "sediment_amorphous") each force is normalised by the mean
force of its depth slab (analysis.depth_normalised_forces, slabs of SLAB_WIDTH d0), so that
P(f) shows the heterogeneity and not the pressure gradient. Only valid Gaussian peak fits
(analysis.gaussian_peak_fit) are drawn.
"""

from __future__ import annotations

import numpy as np

from forcehet.figures.states import split
from forcehet.figures.style import STATE_STYLE, figure, label_colours, save

#: kinds of record whose forces are normalised per depth slab.
GRAVITY_KINDS = ("sediment", "sediment_amorphous")


def record_forces(rec) -> np.ndarray:
    """The backbone forces of a record normalised as its P(f) is drawn: by the mean of its
    depth slab under gravity, else left as F (pooled_force_distribution divides by <F>)."""
    from forcehet.analysis import depth_normalised_forces
    from forcehet.analysis.force_distribution import SLAB_WIDTH

    if rec.metadata.get("kind") in GRAVITY_KINDS and rec.contacts_arrays is not None:
        return depth_normalised_forces(rec.packing, rec.contacts_arrays, SLAB_WIDTH)["f"]
    return np.asarray(rec.observables["forces"])


def _pooled(recs):
    from forcehet.analysis import pooled_force_distribution

    forces = [f for f in (record_forces(r) for r in recs) if len(f)]
    return pooled_force_distribution(forces) if forces else None


def pooled_pf(data, group: str, label: str):
    """P(f) of all realisations of one label (each normalised by its own <F>, per depth slab
    under gravity): use it only where the label has one state (pooled_pf_states)."""
    return _pooled(data.records(group, label))


def pooled_pf_states(data, group: str, label: str) -> dict:
    """{state: pooled P(f) with its peak fit, "n_realisations"} of one label, per state."""
    out = {}
    for st, recs in split(data, group, label).items():
        pf = _pooled(recs)
        if pf is not None:
            pf["n_realisations"] = len(recs)
            out[st] = pf
    return out


def pf_panel(ax, data, group: str, log: bool, labels=None, extra=()):
    """P(f) of each label and state (ordered solid, amorphous dotted) on linear or
    linear-log axes; `extra` (group, label, style) curves in black."""
    labels = labels or data.labels(group)
    colours = label_colours(labels)
    key = "log" if log else "lin"
    for lab in labels:
        states = pooled_pf_states(data, group, lab)
        total = sum(pf["n_realisations"] for pf in states.values())
        for st, pf in states.items():
            name = lab if len(states) == 1 else f"{lab} {st} ({pf['n_realisations']}/{total})"
            ax.plot(
                pf[f"pf_{key}_centres"],
                pf[f"pf_{key}_density"],
                STATE_STYLE[st],
                color=colours[lab],
                label=name,
            )
    for g, lab, style in extra:
        for st, pf in pooled_pf_states(data, g, lab).items():
            ax.plot(
                pf[f"pf_{key}_centres"],
                pf[f"pf_{key}_density"],
                style,
                ms=3,
                color="k",
                label=lab if st == "amorphous" else f"{lab} {st}",
                mfc="none",
            )
    ax.set_xlabel(r"$f = F / \langle F \rangle$")
    ax.set_ylabel(r"$P(f)$")
    if log:
        ax.set_yscale("log")
        ax.set_xlim(0, 5)
        ax.set_ylim(1e-4, None)
    else:
        ax.set_xlim(0, 2.5)
    ax.legend(ncol=2)


FIT_KEYS = (
    "f_peak",
    "f_peak_err",
    "s",
    "s_err",
    "fit_chi2_red",
    "fit_points",
    "fit_method",
    "fit_valid",
    "fit_reason",
    "f_std",
)


def peak_table(data, group: str) -> dict:
    """label -> state -> Gaussian fit of the pooled primary P(f) peak: f_peak, s, their
    errors, reduced chi^2, points, window (lo, hi), method, validity and reason, and the
    number of realisations in that state."""
    out = {}
    for lab in data.labels(group):
        row = {}
        for st, pf in pooled_pf_states(data, group, lab).items():
            fit = {k: pf[k] for k in FIT_KEYS}
            fit["fit_window"] = [float(w) for w in pf["fit_window"]]
            fit["n_realisations"] = pf["n_realisations"]
            row[st] = fit
        if row:
            out[lab] = row
    return out


def fig5(data, out):
    """Fig. 5: P(f) of protocol (i), (a) linear with the s(f_peak) inset, (b) linear-log."""
    data.need("i", ["C2", "C12"])
    data.need("amorphous", ["A1", "A2"])
    extra = [("amorphous", "A1", "o"), ("amorphous", "A2", "-.")]
    labels = [lab for lab in data.labels("i") if lab != "C1"]
    fig, ax = figure(ncols=2)
    pf_panel(ax[0, 0], data, "i", log=False, labels=labels, extra=extra)
    ax[0, 0].set_title("(a) protocol (i)")
    pf_panel(
        ax[0, 1],
        data,
        "i",
        log=True,
        labels=[lab for lab in ("C2", "C4", "C6", "C8", "C10", "C12") if lab in labels],
        extra=extra,
    )
    ax[0, 1].set_title("(b)")
    table = peak_table(data, "i")
    ax[0, 0].legend(ncol=2, loc="upper left", fontsize=6, framealpha=0.6)
    inset = ax[0, 0].inset_axes([0.64, 0.45, 0.33, 0.33])
    valid = [f for row in table.values() for f in row.values() if f["fit_valid"]]
    rejected = [
        f"{lab} {st}" for lab, row in table.items() for st, f in row.items() if not f["fit_valid"]
    ]
    if valid:
        inset.errorbar(
            [1 - f["f_peak"] for f in valid],
            [f["s"] for f in valid],
            xerr=[f["f_peak_err"] for f in valid],
            yerr=[f["s_err"] for f in valid],
            fmt="o",
            ms=2,
        )
    inset.set_title(f"valid fits: {len(valid)}; rejected: {len(rejected)}", fontsize=5)
    inset.set_xlabel(r"$1 - f_{\rm peak}$", fontsize=6)
    inset.set_ylabel("s", fontsize=6)
    inset.tick_params(labelsize=5)
    return save(fig, out, "fig05_pf")


def fig4(data, out, grid: int = 16):
    """Fig. 4: (p(x) - p_fcc) / p_fcc maps for C2 and C11, averaged over realisations, one
    colour scale for both panels."""
    from forcehet.analysis import fcc_pressure, stress_map

    data.need("i", ["C2", "C11"])
    maps = {}
    for lab in ("C2", "C11"):
        recs = data.records("i", lab)
        if recs:
            packings = [r.packing for r in recs]
            maps[lab] = stress_map(
                packings, axis=2, grid=(grid, grid), p_reference=fcc_pressure(packings[0].phi)
            )
    fig, ax = figure(ncols=2, width=3.2, height=3.0)
    vmax = max((np.abs(m["map"]).max() for m in maps.values()), default=1.0)
    im = None
    for a, (lab, m) in zip(ax[0], maps.items()):
        box = data.records("i", lab)[0].packing.box
        im = a.imshow(
            m["map"].T,
            origin="lower",
            cmap="Greys",
            vmin=-vmax,
            vmax=vmax,
            extent=(0.0, box[0], 0.0, box[1]),
        )
        a.set_title(f"{lab} ({m['n_realisations']} realisations)")
        a.set_xlabel(r"$x / d_0$")
        a.set_ylabel(r"$y / d_0$")
    if im is not None:
        fig.colorbar(
            im,
            ax=ax[0].tolist(),
            shrink=0.8,
            label=r"$(p - p_{\rm fcc}) / p_{\rm fcc}$, averaged through $z$",
        )
    return save(fig, out, "fig04_stress_maps")
