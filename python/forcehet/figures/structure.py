"""Figures 1, 2, 3 and 6: coordination and contact angles (protocols i and ii).

Strong disorder is bistable (a realisation ends ordered or amorphous): delta z is drawn per
realisation, coloured by its state, and P(theta) per state, never as one mean of both."""

from __future__ import annotations

import numpy as np

from forcehet.figures.states import STATES, split, state_of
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


def delta_z_states(data, group: str) -> dict:
    """label -> {"delta_N", "values": [(delta z, state) per realisation], and per state
    present: {"mean", "err", "n"}} (err the standard error over that state's seeds)."""
    out = {}
    for lab in data.labels(group):
        if lab not in LABELS:
            continue
        values = [
            (float(r.observables["delta_z"]), state_of(data, r)) for r in data.records(group, lab)
        ]
        row = {"delta_N": LABELS[lab], "values": values}
        for st in STATES:
            v = np.array([d for d, s in values if s == st])
            if v.size:
                err = float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else 0.0
                row[st] = {"mean": float(v.mean()), "err": err, "n": int(v.size)}
        out[lab] = row
    return out


def slope_through_zero(x, y) -> tuple:
    """Least-squares slope of y = a x, its standard error and R^2 (about the mean of y)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    a = float(x @ y / (x @ x))
    ss_res = float(np.sum((y - a * x) ** 2))
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    err = float(np.sqrt(ss_res / max(x.size - 1, 1) / (x @ x))) if x.size > 1 else float("nan")
    return a, err, 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0


def weak_regime_slope(data, group: str) -> dict:
    """Fit delta z = a delta N / N through zero over C1..C7 (the study's Eq. 2), on every
    realisation (one point each); "amorphous_points" counts those classified amorphous."""
    table = delta_z_states(data, group)
    pts = [
        (table[lab]["delta_N"], dz, st)
        for lab in WEAK_LABELS
        if lab in table
        for dz, st in table[lab]["values"]
    ]
    labels = sum(1 for lab in WEAK_LABELS if lab in table)
    if labels < 2:
        return {
            "slope": float("nan"),
            "slope_err": float("nan"),
            "r2": float("nan"),
            "labels": labels,
            "points": len(pts),
            "amorphous_points": 0,
        }
    a, err, r2 = slope_through_zero([p[0] for p in pts], [p[1] for p in pts])
    return {
        "slope": a,
        "slope_err": err,
        "r2": r2,
        "labels": labels,
        "points": len(pts),
        "amorphous_points": sum(1 for p in pts if p[2] == "amorphous"),
    }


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
    table = delta_z_states(data, group)
    marks = {"ordered": ("o", "C0"), "amorphous": ("x", "C3")}
    for st in STATES:
        pts = [(row["delta_N"], dz) for row in table.values() for dz, s in row["values"] if s == st]
        if pts:
            x, y = np.array(pts).T
            m, c = marks[st]
            ax.plot(x, y, m, ms=3, color=c, ls="none", label=f"{st} ({len(pts)} realisations)")
    fit = weak_regime_slope(data, group)
    if np.isfinite(fit["slope"]):
        x = np.linspace(0, max(LABELS[lab] for lab in WEAK_LABELS), 20)
        ax.plot(
            x,
            fit["slope"] * x,
            "k--",
            label=(f"C1-C7: delta z = ({fit['slope']:.1f} +- {fit['slope_err']:.1f}) delta N/N"),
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
    """P(theta) of each label, one curve per state (mean over that state's realisations);
    the label's own line style, the state's colour; the legend gives the count per state."""
    colours = {"ordered": "C0", "amorphous": "C3"}
    for lab, style in labels_styles:
        states = split(data, group, lab)
        total = sum(len(v) for v in states.values())
        for st, recs in states.items():
            t, p = mean_theta([r.observables for r in recs])
            ax.plot(t, p, style, color=colours[st], label=f"{lab} {st} ({len(recs)}/{total})")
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


def ordered_fraction_table(data) -> dict:
    """(protocol kind, relaxation path) -> label -> (delta N / N, ordered realisations,
    realisations), over every record of protocols (i) and (ii) the store holds (any group:
    the MD variants too)."""
    from forcehet.figures.states import relaxation_path

    out = {}
    for key in data.keys:
        rec = data._read(key)
        kind = rec.metadata.get("kind")
        if kind not in ("vacancies", "bidisperse"):
            continue
        label = (rec.metadata.get("params", {}) or {}).get("label") or key.split("/")[-2]
        if label not in LABELS:
            continue
        row = out.setdefault((kind, relaxation_path(rec)), {})
        dn, k, n = row.get(label, (LABELS[label], 0, 0))
        row[label] = (dn, k + (state_of(data, rec) == "ordered"), n + 1)
    return {path: dict(sorted(row.items(), key=lambda kv: kv[1][0])) for path, row in out.items()}


def fig_ordered_fraction(data, out):
    """The fraction of realisations that end ordered (analysis.order.ordered) against
    delta N / N: one panel per protocol, one curve per relaxation path (minimiser, removal
    steps), each path shifted a little along delta N / N so that the error bars stay apart;
    ticks at the labels' delta N / N. Ordered: crystal-like fraction >= 0.5."""
    from matplotlib.ticker import FixedLocator, NullLocator

    table = ordered_fraction_table(data)
    if not table:
        raise KeyError("the store holds no configuration of protocols (i) or (ii)")
    names = {"vacancies": "(i)", "bidisperse": "(ii)"}
    kinds = [k for k in names if any(kind == k for kind, _ in table)]
    fig, ax = figure(ncols=len(kinds))
    paths = sorted({path for _, path in table})
    for col, kind in enumerate(kinds):
        a = ax[0, col]
        ticks = {}
        for path in paths:
            row = table.get((kind, path))
            if not row:
                continue
            ticks.update({v[0]: lab for lab, v in row.items()})
            x = np.array([v[0] for v in row.values()])
            k = np.array([v[1] for v in row.values()], float)
            n = np.array([v[2] for v in row.values()], float)
            # binomial standard error, with the (k + 1) / (n + 2) estimate keeping it > 0
            p = (k + 1) / (n + 2)
            shift = 1.0 + 0.015 * (paths.index(path) - (len(paths) - 1) / 2)
            a.errorbar(
                x * shift,
                k / n,
                yerr=np.sqrt(p * (1 - p) / n),
                fmt="-o",
                ms=3,
                capsize=2,
                label=f"{path} (n = {int(n.min())}-{int(n.max())})",
            )
        a.set_xscale("log")
        a.xaxis.set_major_locator(FixedLocator(sorted(ticks)))
        a.xaxis.set_minor_locator(NullLocator())
        a.set_xticklabels([f"{x:g}\n{ticks[x]}" for x in sorted(ticks)], fontsize="small")
        a.set_ylim(-0.05, 1.05)
        a.set_xlabel(r"$\delta N / N$")
        a.set_ylabel("ordered fraction")
        a.set_title(f"protocol {names[kind]}")
        a.legend(fontsize="small")
    return save(fig, out, "fig_ordered_fraction")
