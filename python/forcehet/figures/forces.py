"""Figures 4 and 5: stress maps and force distributions."""

from __future__ import annotations

import numpy as np

from forcehet.figures.style import figure, label_colours, save


def pooled_pf(data, group: str, label: str):
    """P(f) of all realisations of one label (each normalised by its own <F>)."""
    from forcehet.analysis import pooled_force_distribution

    forces = [o["forces"] for o in data.observables(group, label) if len(o["forces"])]
    return pooled_force_distribution(forces) if forces else None


def pf_panel(ax, data, group: str, log: bool, labels=None, extra=()):
    labels = labels or data.labels(group)
    colours = label_colours(labels)
    for lab in labels:
        pf = pooled_pf(data, group, lab)
        if pf is None:
            continue
        key = "log" if log else "lin"
        ax.plot(pf[f"pf_{key}_centres"], pf[f"pf_{key}_density"], color=colours[lab], label=lab)
    for g, lab, style in extra:
        pf = pooled_pf(data, g, lab)
        if pf is not None:
            key = "log" if log else "lin"
            ax.plot(
                pf[f"pf_{key}_centres"],
                pf[f"pf_{key}_density"],
                style,
                ms=3,
                color="k",
                label=lab,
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


def peak_table(data, group: str) -> dict:
    """label -> Gaussian fit of the pooled primary P(f) peak: f_peak, s and errors."""
    out = {}
    for lab in data.labels(group):
        pf = pooled_pf(data, group, lab)
        if pf is not None:
            out[lab] = {k: float(pf[k]) for k in ("f_peak", "f_peak_err", "s", "s_err")}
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
    fp = np.array([t["f_peak"] for t in table.values()])
    s = np.array([t["s"] for t in table.values()])
    inset.errorbar(
        1 - fp,
        s,
        xerr=[t["f_peak_err"] for t in table.values()],
        yerr=[t["s_err"] for t in table.values()],
        fmt="o",
        ms=2,
    )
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
