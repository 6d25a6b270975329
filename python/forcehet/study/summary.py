"""summary.json and summary.md: the key numbers of a reproduction, from the store alone."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from forcehet.figures import (
    delta_z_states,
    ordered_fraction_table,
    peak_table,
    relative_table,
    weak_regime_slope,
)
from forcehet.figures.states import split


def _clean(x):
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not np.isfinite(x) else float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def _state_means(data, group: str, label: str, names) -> dict:
    """state -> {name: (mean, standard error)} over that state's realisations, and "n"."""
    out = {}
    for st, recs in split(data, group, label).items():
        row = {"n": len(recs)}
        for name in names:
            v = np.array([r.observables[name] for r in recs if name in r.observables], float)
            if v.size:
                err = v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else 0.0
                row[name] = (float(v.mean()), float(err))
        out[st] = row
    return out


def collect(data, fits: dict) -> dict:
    """Every number the summary reports, as a JSON-ready dict. Bimodal labels are reported
    per state (ordered / amorphous, analysis.order.ordered); peak fits only when valid, the
    rejected ones listed with their reason."""
    out = {
        "delta_z": {},
        "states": {},
        "pf_peak": {},
        "pf_peak_rejected": {},
        "fig2_slope": {},
        "fig10": {"table": relative_table(data), "fits": fits.get("fig10", {})},
        "ordered_fraction": {
            f"{kind} {path}": {
                lab: {"delta_N": v[0], "ordered": v[1], "n": v[2]} for lab, v in row.items()
            }
            for (kind, path), row in ordered_fraction_table(data).items()
        },
        "convergence": {},
    }
    names = (
        "delta_z",
        "rattler_fraction",
        "collinear_fraction",
        "crystalline_fraction",
        "q6_global",
    )
    for group in ("i", "ii", "iii", "amorphous"):
        out["delta_z"][group] = {
            lab: {
                "delta_N": row["delta_N"],
                **{st: row[st] for st in ("ordered", "amorphous") if st in row},
            }
            for lab, row in delta_z_states(data, group).items()
        }
        out["states"][group] = {
            lab: _state_means(data, group, lab, names) for lab in data.labels(group)
        }
        table = peak_table(data, group)
        out["pf_peak"][group] = {
            lab: {st: f for st, f in row.items() if f["fit_valid"]} for lab, row in table.items()
        }
        out["pf_peak_rejected"][group] = {
            f"{lab} {st}": {
                "reason": f["fit_reason"],
                "chi2_red": f["fit_chi2_red"],
                "s": f["s"],
                "f_std": f["f_std"],
            }
            for lab, row in table.items()
            for st, f in row.items()
            if not f["fit_valid"]
        }
    for group in ("i", "ii"):
        out["fig2_slope"][group] = weak_regime_slope(data, group)
    for lab in data.labels("amorphous"):
        out.setdefault("amorphous", {})[lab] = {
            "z_mean": data.mean("amorphous", lab, "z_mean"),
            "pressure": data.mean("amorphous", lab, "pressure"),
            "jammed": [
                bool(r.metadata.get("protocol_params", {}).get("jammed", False))
                for r in data.records("amorphous", lab)
            ],
        }
    conv = {"configurations": 0, "converged": 0, "not_converged": []}
    for key in data.keys:
        rec = data._read(key)
        conv["configurations"] += 1
        if bool(rec.relaxation.get("converged", True)):
            conv["converged"] += 1
        else:
            conv["not_converged"].append(key)
    out["convergence"] = conv
    return _clean(out)


def _md_table(rows, header) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _fmt(x, spec=".4f"):
    return "n/a" if x is None else format(x, spec)


def _pm(v, spec=".4f"):
    """'mean +- err' of a (mean, err) pair, or n/a."""
    if v is None or v[0] is None:
        return "n/a"
    return f"{format(v[0], spec)} +- {_fmt(v[1], spec)}"


def write(data, fits: dict, out: Path, header: dict) -> dict:
    """Write out/summary.json and out/summary.md; return the summary dict."""
    s = collect(data, fits)
    s["run"] = _clean(header)
    out = Path(out)
    (out / "summary.json").write_text(json.dumps(s, indent=2))
    md = [
        f"# forcehet reproduction: scale {header.get('scale')}",
        "",
        f"forcehet {header.get('version')}, {header.get('time')}, "
        f"{header.get('configurations')} configurations, {header.get('wall_time', 0):.0f} s.",
        "",
    ]
    for group, title in (
        ("i", "Protocol (i), vacancies"),
        ("ii", "Protocol (ii), bidisperse"),
        ("iii", "Protocol (iii), sedimented (P(f) per depth slab)"),
        ("amorphous", "Amorphous A1, A2"),
    ):
        rows = []
        for lab, states in s["states"][group].items():
            total = sum(v["n"] for v in states.values())
            for st, v in states.items():
                pk = s["pf_peak"][group].get(lab, {}).get(st)
                rows.append(
                    [
                        lab,
                        f"{st} ({v['n']}/{total})",
                        _pm(v.get("delta_z")),
                        _pm(v.get("rattler_fraction")),
                        _pm(v.get("collinear_fraction")),
                        _pm(v.get("crystalline_fraction")),
                        _pm((pk["f_peak"], pk["f_peak_err"])) if pk else "no valid fit",
                        _pm((pk["s"], pk["s_err"])) if pk else "",
                        _fmt(pk["fit_chi2_red"], ".2f") if pk else "",
                    ]
                )
        if rows:
            header = [
                "label",
                "state (n)",
                "delta z",
                "rattlers",
                "collinear",
                "crystal-like",
                "f_peak",
                "s",
                "chi2_red",
            ]
            md += [f"## {title}", "", _md_table(rows, header), ""]
        rej = s["pf_peak_rejected"][group]
        if rej:
            md += [
                "Rejected peak fits (not shown in the figures):",
                "",
                *[f"- {k}: {v['reason']}" for k, v in rej.items()],
                "",
            ]
    for group in ("i", "ii"):
        f = s["fig2_slope"][group]
        md.append(
            f"Fig. 2 ({group}): delta z = ({_fmt(f['slope'], '.2f')} +- "
            f"{_fmt(f['slope_err'], '.2f')}) delta N/N over C1-C7 ({f['points']} realisations, "
            f"{f['amorphous_points']} amorphous), R^2 = {_fmt(f['r2'])}."
        )
    md += ["", "## Ordered fraction of realisations", ""]
    for path, row in s["ordered_fraction"].items():
        md.append(
            f"- {path}: " + ", ".join(f"{lab} {v['ordered']}/{v['n']}" for lab, v in row.items())
        )
    md += [
        "",
        "## Fig. 10 free power-law fits (ordered realisations, weak regime)",
        "",
        "```",
        json.dumps(s["fig10"]["fits"], indent=1),
        "```",
        "",
        f"Convergence: {s['convergence']['converged']} of "
        f"{s['convergence']['configurations']} converged; not converged: "
        f"{s['convergence']['not_converged'] or 'none'}.",
    ]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    return s
