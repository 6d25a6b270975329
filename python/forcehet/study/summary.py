"""summary.json and summary.md: the key numbers of a reproduction, from the store alone."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from forcehet.figures import delta_z_table, peak_table, relative_table, weak_regime_slope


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


def collect(data, fits: dict) -> dict:
    """Every number the summary reports, as a JSON-ready dict."""
    out = {
        "delta_z": {},
        "rattler_fraction": {},
        "pf_peak": {},
        "fig2_slope": {},
        "fig10": {"table": relative_table(data), "fits": fits.get("fig10", {})},
        "convergence": {},
    }
    for group in ("i", "ii", "iii"):
        out["delta_z"][group] = {
            lab: {"delta_N": v[0], "delta_z": v[1], "err": v[2]}
            for lab, v in delta_z_table(data, group).items()
        }
        out["rattler_fraction"][group] = {
            lab: data.mean(group, lab, "rattler_fraction")[0] for lab in data.labels(group)
        }
        out["pf_peak"][group] = peak_table(data, group)
    for group in ("i", "ii"):
        out["fig2_slope"][group] = weak_regime_slope(data, group)
    for lab in data.labels("amorphous"):
        out["rattler_fraction"].setdefault("amorphous", {})[lab] = data.mean(
            "amorphous", lab, "rattler_fraction"
        )[0]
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
        ("iii", "Protocol (iii), sedimented"),
    ):
        rows = []
        for lab, v in s["delta_z"][group].items():
            pk = s["pf_peak"][group].get(lab, {})
            rows.append(
                [
                    lab,
                    _fmt(v["delta_N"], ".3f"),
                    _fmt(v["delta_z"]),
                    _fmt(v["err"]),
                    _fmt(s["rattler_fraction"][group].get(lab)),
                    _fmt(pk.get("f_peak")),
                    _fmt(pk.get("s")),
                ]
            )
        if rows:
            md += [
                f"## {title}",
                "",
                _md_table(rows, ["label", "dN/N", "delta z", "err", "rattlers", "f_peak", "s"]),
                "",
            ]
    for group in ("i", "ii"):
        f = s["fig2_slope"][group]
        md.append(
            f"Fig. 2 ({group}): delta z = {_fmt(f['slope'], '.2f')} delta N/N over "
            f"C1-C7, R^2 = {_fmt(f['r2'])}."
        )
    md += [
        "",
        "## Fig. 10 fits (weak regime)",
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
