"""The validation report: each claim of the study, forcehet's number and a verdict.

`write_report(store_path, out_path)` reads a store made by `forcehet reproduce` and writes a
Markdown page (docs/validation.md): for every claim, the study's statement, the number
forcehet measures with its standard error over realisations (per state, ordered or
amorphous by analysis.order.ordered, where the ensemble is bimodal), the rule that decides
the verdict, and the verdict: one of VERDICTS. A claim whose data the store lacks, or has
too few realisations or points for its rule, is "not measurable at this scale".
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from forcehet.analysis.order import ordered
from forcehet.figures.data import StudyData
from forcehet.figures.dynamics import SAME_PF_KS, SAME_PF_STD, fig8_measures
from forcehet.figures.forces import pooled_pf_states, record_forces
from forcehet.figures.states import order_of, split
from forcehet.figures.structure import weak_regime_slope
from forcehet.figures.vibrations import relative_fits, relative_table
from forcehet.protocols.labels import LABELS

HOLDS = "holds"
FAILS = "does not hold"
UNMEASURABLE = "not measurable at this scale"
VERDICTS = (HOLDS, FAILS, UNMEASURABLE)

#: Thresholds of the rules (stated in each row of the report).
R2_LINEAR = 0.95
KS_SAME = 0.05
COLLINEAR_RATIO = 3.0
EXPONENT_TOL = 0.15


def _mean_err(v):
    v = np.asarray(v, dtype=float)
    if v.size == 0:
        return float("nan"), float("nan")
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)) if v.size > 1 else 0.0


def _pm(m, e, spec=".3g"):
    return "n/a" if not np.isfinite(m) else f"{format(m, spec)} +- {format(e, spec)}"


def _ks(a, b) -> float:
    from scipy.stats import ks_2samp

    return float(ks_2samp(a, b).statistic)


def _row(claim, study, value, rule, verdict) -> dict:
    assert verdict in VERDICTS
    return {"claim": claim, "study": study, "forcehet": value, "rule": rule, "verdict": verdict}


def _obs(data, group, label, name, state=None):
    recs = data.records(group, label)
    if state is not None:
        recs = split(data, group, label).get(state, [])
    return [float(r.observables[name]) for r in recs if name in r.observables]


def _collinear(data, group, label):
    return [float(order_of(data, r)["collinear_fraction"]) for r in data.records(group, label)]


def _states_text(data, group, label) -> str:
    s = split(data, group, label)
    n = sum(len(v) for v in s.values())
    return ", ".join(f"{len(v)}/{n} {k}" for k, v in s.items()) or "none"


def claim_eq2(data):
    study = "delta z proportional to delta N over C1..C7 (protocol i, Fig. 2, Eq. 2)"
    rule = f"through-zero fit over every C1..C7 realisation: holds if R^2 >= {R2_LINEAR}"
    f = weak_regime_slope(data, "i")
    if not np.isfinite(f["slope"]) or f["labels"] < 3:
        return _row("Eq. 2", study, "n/a", rule, UNMEASURABLE)
    value = (
        f"delta z = ({f['slope']:.2f} +- {f['slope_err']:.2f}) delta N/N, R^2 = {f['r2']:.4f}, "
        f"{f['points']} realisations of {f['labels']} labels ({f['amorphous_points']} amorphous)"
    )
    return _row("Eq. 2", study, value, rule, HOLDS if f["r2"] >= R2_LINEAR else FAILS)


def claim_broadening(data):
    study = (
        "up to C6 the P(f) peak broadens (Gaussian); s grows linearly as f_peak moves below 1 "
        "(Fig. 5 inset)"
    )
    rule = (
        "valid Gaussian peak fits (analysis.gaussian_peak_fit) for >= 4 of C1..C6 (ordered); "
        f"holds if s rises with the label and a line s = a + b (1 - f_peak) has R^2 >= {R2_LINEAR}"
    )
    pts = []
    for lab in ("C1", "C2", "C3", "C4", "C5", "C6"):
        pf = pooled_pf_states(data, "i", lab).get("ordered")
        if pf is not None and pf["fit_valid"]:
            pts.append((lab, 1.0 - pf["f_peak"], pf["s"], pf["s_err"]))
    if len(pts) < 4:
        return _row("Fig. 5 broadening", study, f"{len(pts)} valid fits", rule, UNMEASURABLE)
    x = np.array([p[1] for p in pts])
    s = np.array([p[2] for p in pts])
    b, a = np.polyfit(x, s, 1)
    r2 = 1.0 - np.sum((s - (a + b * x)) ** 2) / np.sum((s - s.mean()) ** 2)
    rising = bool(np.all(np.diff(s) > 0))
    value = (
        "; ".join(f"{p[0]}: 1-f_peak = {p[1]:.4f}, s = {p[2]:.4f} +- {p[3]:.4f}" for p in pts)
        + f"; slope ds/d(1-f_peak) = {b:.2f}, R^2 = {r2:.3f}"
    )
    return _row(
        "Fig. 5 broadening", study, value, rule, HOLDS if rising and r2 >= R2_LINEAR else FAILS
    )


def _tail(f, lo=1.5, hi=4.0):
    """Decay length f0 and R^2 of log P(f) = c - f / f0 on linear bins over [lo, hi]."""
    edges = np.arange(lo, hi + 1e-9, 0.25)
    counts, _ = np.histogram(f, edges)
    if np.count_nonzero(counts >= 10) < 6:
        return None
    c = 0.5 * (edges[1:] + edges[:-1])
    ok = counts >= 10
    y = np.log(counts[ok])
    slope, icpt = np.polyfit(c[ok], y, 1)
    r2 = 1.0 - np.sum((y - (icpt + slope * c[ok])) ** 2) / np.sum((y - y.mean()) ** 2)
    return -1.0 / slope, float(r2)


def claim_tails(data):
    study = "with disorder the high-f tail of P(f) becomes exponential (C8..C12, A1)"
    rule = (
        "pooled P(f) of C12 (i) and A1, bins of 0.25 over 1.5 <= f <= 4 with >= 10 counts "
        f"(>= 6 bins): holds if log P is linear in f with R^2 >= {R2_LINEAR} for both"
    )
    parts, ok = [], []
    for group, lab in (("i", "C12"), ("amorphous", "A1")):
        for st, pf in pooled_pf_states(data, group, lab).items():
            t = _tail(pf["f"])
            if t is None:
                parts.append(f"{lab} {st}: too few tail forces")
                continue
            parts.append(f"{lab} {st}: f0 = {t[0]:.3f}, R^2 = {t[1]:.4f}")
            ok.append(t[1] >= R2_LINEAR)
    if len(ok) < 2:
        return _row("exponential tails", study, "; ".join(parts) or "n/a", rule, UNMEASURABLE)
    return _row("exponential tails", study, "; ".join(parts), rule, HOLDS if all(ok) else FAILS)


def _forces(data, group, label):
    return [f for f in (record_forces(r) for r in data.records(group, label)) if len(f)]


def claim_c12_a1(data):
    study = "P(f) of C12 sits on top of the amorphous A1 (Fig. 5b)"
    rule = (
        "two-sample Kolmogorov-Smirnov distance D between the pooled f = F/<F> of C12 (i) "
        f"and A1 (each realisation by its own <F>): holds if D < {KS_SAME}"
    )
    a, b = _forces(data, "i", "C12"), _forces(data, "amorphous", "A1")
    if not a or not b:
        return _row("C12 = A1", study, "n/a", rule, UNMEASURABLE)
    fa = np.concatenate([x / x.mean() for x in a])
    fb = np.concatenate([x / x.mean() for x in b])
    d = _ks(fa, fb)
    value = f"D = {d:.4f} ({fa.size} and {fb.size} forces); C12 states: " + _states_text(
        data, "i", "C12"
    )
    return _row("C12 = A1", study, value, rule, HOLDS if d < KS_SAME else FAILS)


def claim_collinear(data):
    study = "up to C11 a significant fraction of collinear triplets survives (Fig. 3)"
    rule = (
        "collinear fraction (theta >= 175 deg) of each C11 (i) realisation against the mean "
        f"of A1: holds if at least half the realisations exceed it {COLLINEAR_RATIO:g}-fold"
    )
    c11 = _collinear(data, "i", "C11")
    a1 = _collinear(data, "amorphous", "A1")
    if not c11 or not a1:
        return _row("collinearity to C11", study, "n/a", rule, UNMEASURABLE)
    m_a1, e_a1 = _mean_err(a1)
    keep = sum(1 for v in c11 if v >= COLLINEAR_RATIO * m_a1)
    per_state = []
    for st in ("ordered", "amorphous"):
        v = [
            float(order_of(data, r)["collinear_fraction"])
            for r in split(data, "i", "C11").get(st, [])
        ]
        if v:
            per_state.append(f"{st} ({len(v)}): {_pm(*_mean_err(v))}")
    value = (
        f"C11 per realisation {', '.join(f'{v:.4f}' for v in c11)}; "
        + "; ".join(per_state)
        + f"; A1 {_pm(m_a1, e_a1)}; fcc 0.0909; {keep}/{len(c11)} above {COLLINEAR_RATIO:g} x A1"
    )
    return _row("collinearity to C11", study, value, rule, HOLDS if 2 * keep >= len(c11) else FAILS)


def claim_gradual(data):
    study = "protocol (ii) changes the structure more gradually than (i) between C10 and C12"
    rule = (
        "drop of the mean collinear fraction from C10 to C12: holds if the drop of (i) exceeds "
        "that of (ii) by more than 2 combined standard errors"
    )
    drops = {}
    for group in ("i", "ii"):
        a, b = _collinear(data, group, "C10"), _collinear(data, group, "C12")
        if not a or not b:
            return _row("(ii) more gradual", study, "n/a", rule, UNMEASURABLE)
        (ma, ea), (mb, eb) = _mean_err(a), _mean_err(b)
        drops[group] = (ma - mb, float(np.hypot(ea, eb)))
    (di, ei), (dii, eii) = drops["i"], drops["ii"]
    value = (
        f"drop (i) {_pm(di, ei)}, (ii) {_pm(dii, eii)}; C12 states (i): "
        f"{_states_text(data, 'i', 'C12')}, (ii): {_states_text(data, 'ii', 'C12')}"
    )
    verdict = HOLDS if di - dii > 2 * np.hypot(ei, eii) else FAILS
    return _row("(ii) more gradual", study, value, rule, verdict)


def claim_a2(data):
    study = "A2 (phi = 0.64) is near random close packing: jammed, z a little above 6"
    rule = "holds if every A2 realisation has pressure > 0 and 6 < z <= 6.5 (non-rattlers)"
    z = _obs(data, "amorphous", "A2", "z_mean")
    p = _obs(data, "amorphous", "A2", "pressure")
    if not z:
        return _row("A2 isostatic", study, "n/a", rule, UNMEASURABLE)
    m, e = _mean_err(z)
    value = f"z = {_pm(m, e, '.4f')} ({len(z)} realisations), pressure {_pm(*_mean_err(p))}"
    ok = all(6.0 < v <= 6.5 for v in z) and all(v > 0 for v in p)
    return _row("A2 isostatic", study, value, rule, HOLDS if ok else FAILS)


def claim_density(data):
    study = "under gravity the depth-averaged phi falls as particles are removed (Fig. 7a)"
    rule = (
        "linear fit of phi_bulk against delta N / N over the (iii) labels: holds if the slope "
        "is negative by more than 2 standard errors (>= 3 labels)"
    )
    pts = []
    for lab in data.labels("iii"):
        if lab in LABELS:
            v = _obs(data, "iii", lab, "phi_bulk")
            v = [x for x in v if np.isfinite(x)]
            if v:
                pts.append((LABELS[lab], *_mean_err(v)))
    if len(pts) < 3:
        return _row("Fig. 7 density", study, f"{len(pts)} labels", rule, UNMEASURABLE)
    x = np.array([p[0] for p in pts])
    y = np.array([p[1] for p in pts])
    from scipy.stats import linregress

    fit = linregress(x, y)
    slope, se = float(fit.slope), float(fit.stderr)
    ga = _obs(data, "iii", "GA", "phi_bulk")
    value = (
        ", ".join(f"{lab} {m:.4f}" for lab, (dn, m, e) in zip(data.labels("iii"), pts))
        + f"; slope d phi / d(dN/N) = {_pm(slope, se, '.3f')}"
        + (f"; GA {np.mean(ga):.4f}" if ga else "")
    )
    return _row("Fig. 7 density", study, value, rule, HOLDS if slope < -2 * se else FAILS)


def claim_fig8(data):
    study = "the glass and the partially melted crystal have the same P(f), different structure"
    rule = (
        f"holds if the KS distance between their P(f) is below {SAME_PF_KS} and their std of "
        f"f agree within {SAME_PF_STD:.0%}, while the melted crystal keeps order (its final "
        "crystal-like fraction in its protocol's band, g(r) - 1 beyond 3 d0 over 1.5x the "
        "glass's, more P(theta) weight at fcc's angles)"
    )
    m = fig8_measures(data)
    if "ks" not in m:
        return _row("Fig. 8", study, "n/a", rule, UNMEASURABLE)
    g, melted = m["glass"], m["melted"]
    same = m["ks"] < SAME_PF_KS and abs(m["std_ratio"] - 1.0) <= SAME_PF_STD
    ordered = (
        all(melted.get("order_in_band", [0]))
        and melted["g_far"] > 1.5 * g["g_far"]
        and melted["angle_weight"] > g["angle_weight"]
    )
    value = (
        f"KS D = {m['ks']:.4f}, std ratio {m['std_ratio']:.3f}; crystal-like fraction glass "
        f"{g['crystalline_fraction']:.3f}, melted {melted['crystalline_fraction']:.3f}; "
        f"g far {g['g_far']:.3f} / {melted['g_far']:.3f}; angle weight "
        f"{g['angle_weight']:.3f} / {melted['angle_weight']:.3f}"
    )
    return _row("Fig. 8", study, value, rule, HOLDS if same and ordered else FAILS)


def claim_dos(data):
    study = "disorder populates the low-omega D(omega) relative to fcc (Fig. 9)"
    rule = (
        "fraction of all 3 N_nr modes below the fcc crystal's lowest frequency, per label with "
        "modes (i, seed 0): holds if its Spearman rank correlation with delta N is >= 0.8 and "
        "it is > 0 from C6 on"
    )
    ref = data.fcc_reference()
    if ref is None or "omega_min" not in ref.observables:
        return _row("Fig. 9 low-omega", study, "n/a", rule, UNMEASURABLE)
    w0 = float(ref.observables["omega_min"])
    pts = []
    for lab in data.labels("i"):
        for r in data.records("i", lab):
            o = r.observables
            if "omega" in o:
                n_modes = 3 * (int(o["n"]) - int(o["n_rattlers"]))
                pts.append((lab, np.count_nonzero(np.asarray(o["omega"]) < w0) / n_modes))
                break
    if len(pts) < 4:
        return _row("Fig. 9 low-omega", study, f"{len(pts)} labels", rule, UNMEASURABLE)
    from scipy.stats import spearmanr

    rho = float(spearmanr([LABELS[p[0]] for p in pts], [p[1] for p in pts]).statistic)
    strong = [v for lab, v in pts if LABELS[lab] >= LABELS["C6"]]
    value = ", ".join(f"{lab} {v:.2e}" for lab, v in pts) + f"; Spearman {rho:.3f}"
    ok = rho >= 0.8 and all(v > 0 for v in strong)
    return _row("Fig. 9 low-omega", study, value, rule, HOLDS if ok else FAILS)


def claims_fig10(data):
    rows = []
    table = relative_table(data)
    fits = relative_fits(table) if table else {}
    spec = (
        ("d_omega", "Delta omega", "the lowest mode varies about linearly with delta z", (1,)),
        ("d_p", "Delta p", "Delta p follows a power law of exponent 1 or 2 in delta z", (1, 2)),
        (
            "d_epsilon",
            "Delta epsilon",
            "Delta epsilon follows a power law of exponent 1 or 2 in delta z",
            (1, 2),
        ),
    )
    for key, name, study, expos in spec:
        rule = (
            "free power-law fit over C1..C7 (ordered realisations; C1..C5 shown too): holds if "
            f"the exponent is within max(2 SE, {EXPONENT_TOL}) of "
            + " or ".join(str(e) for e in expos)
        )
        f = fits.get(key, {})
        f7, f5 = f.get("C1-C7", {}), f.get("C1-C5", {})
        if "exponent" not in f7:
            rows.append(_row(f"Fig. 10 {name}", study, "n/a", rule, UNMEASURABLE))
            continue
        b, se = f7["exponent"], f7["exponent_err"]
        value = f"C1..C7: b = {b:.3f} +- {se:.3f} ({f7['points']} labels)" + (
            f"; C1..C5: b = {f5['exponent']:.3f} +- {f5['exponent_err']:.3f}"
            if "exponent" in f5
            else ""
        )
        tol = max(2 * se, EXPONENT_TOL)
        ok = any(abs(b - e) <= tol for e in expos)
        rows.append(_row(f"Fig. 10 {name}", study, value, rule, HOLDS if ok else FAILS))
    return rows


def _ordered_counts(data) -> list:
    lines = []
    for group in ("i", "ii"):
        parts = []
        for lab in data.labels(group):
            recs = data.records(group, lab)
            k = sum(1 for r in recs if ordered(order_of(data, r)))
            parts.append(f"{lab} {k}/{len(recs)}")
        if parts:
            lines.append(f"- ({group}) ordered realisations: " + ", ".join(parts))
    return lines


def validate(store) -> dict:
    """Every claim row (dicts with claim, study, forcehet, rule, verdict) of an open Store."""
    data = StudyData(store)
    rows = [
        claim_eq2(data),
        claim_broadening(data),
        claim_tails(data),
        claim_c12_a1(data),
        claim_collinear(data),
        claim_gradual(data),
        claim_a2(data),
        claim_density(data),
        claim_fig8(data),
        claim_dos(data),
        *claims_fig10(data),
    ]
    return {"claims": rows, "ordered": _ordered_counts(data)}


def _cell(text) -> str:
    return str(text).replace("|", "/").replace("\n", " ")


def write_report(store_path, out_path, command: str | None = None) -> dict:
    """Validate the store at store_path and write the Markdown report to out_path.

    Args:
        store_path: a forcehet store (study.h5 of `forcehet reproduce`), or a list of them:
            read as one (store.union.StoreUnion), each group of records from the first
            store that holds it.
        out_path: the Markdown file to write (its folder is created).
        command: the command that made the store, written at the top.

    Returns:
        {"claims": [...], "ordered": [...], "store": str, "scale": ..., "sources": [...]};
        out_path also gets a JSON twin (same name, .json).
    """
    from contextlib import ExitStack

    from forcehet.store.results import Store
    from forcehet.store.union import StoreUnion

    paths = [Path(store_path)] if isinstance(store_path, (str, Path)) else list(store_path)
    paths = [Path(p) for p in paths]
    out_path = Path(out_path)
    with ExitStack() as stack:
        stores = [stack.enter_context(Store(p, mode="r")) for p in paths]
        union = StoreUnion(stores)
        result = validate(union)
        keys = list(union.keys())
        sources = []
        for path, store in zip(paths, stores):
            mine = [k for k in keys if union.source(k) is store]
            groups = sorted({k.split("/", 1)[0] for k in mine})
            scale = store.metadata_of(mine[0]).get("scale") if mine else None
            sources.append(
                {"store": str(path), "scale": scale, "configurations": len(mine), "groups": groups}
            )
    scales = [s["scale"] for s in sources if s["configurations"] and s["scale"] is not None]
    scale = " + ".join(dict.fromkeys(map(str, scales))) or None
    result.update(
        store=" + ".join(str(p) for p in paths),
        scale=scale,
        configurations=len(keys),
        sources=sources,
    )
    md = ["# forcehet against the study's claims", ""]
    if command:
        md += [f"Made by: `{command}`", ""]
    if len(paths) > 1:
        md += [
            "Stores, read as one (each group of records from the first store that holds it):",
            "",
            *(
                f"- {s['store']}: scale {s['scale']}, {s['configurations']} configurations, "
                f"groups {', '.join(s['groups']) or 'none'}"
                for s in sources
            ),
            "",
        ]
    md += [
        f"Store: {len(keys)} configurations, scale {scale}. Verdicts: "
        + ", ".join(f'"{v}"' for v in VERDICTS)
        + ". Each rule is stated in its row; errors are standard errors over realisations. "
        "Ordered / amorphous: crystal-like fraction >= 0.5 (analysis.order.ordered).",
        "",
        "| claim | the study | forcehet | rule | verdict |",
        "|---|---|---|---|---|",
    ]
    md += [
        f"| {_cell(r['claim'])} | {_cell(r['study'])} | {_cell(r['forcehet'])} | "
        f"{_cell(r['rule'])} | **{r['verdict']}** |"
        for r in result["claims"]
    ]
    md += ["", "## States of the realisations", "", *result["ordered"], ""]
    out_path.parent.mkdir(parents=True, exist_ok=True)
    out_path.write_text("\n".join(md))
    out_path.with_suffix(".json").write_text(json.dumps(result, indent=1, default=str))
    return result
