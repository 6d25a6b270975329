"""Protocol (iii) relaxed by damped MD until static (the default) against damped MD until the
pile has formed and FIRE under gravity after it (sediment(finish="fire", settle_ftol=...)):
steps, processor seconds, and the packing each gives (phi in the depth window, mean contact
number and the std of f = F / <F> of its bulk), seed by seed, so that the difference between
the two relaxations can be set against the spread over seeds.

    PYTHONPATH=python python3 benchmarks/benchmark_sediment_finish.py [--cells 8 8 12]
        [--labels C9 C12 GA] [--seeds 0 1 2] [--settle 0.1 ...] [--finish fire] [--from-start]
        [--dt 0.05 0.2] [--md-dt 0.2] [--summarise FILE ...]

With --from-start the second relaxation is the minimiser alone under gravity from the start
(sediment(method=...)), with no damped MD; with --dt DT [DT ...] it is the same damped MD at
each time step DT (sqrt(m/k)) besides the default, every one from the same removal and
start. --md-dt sets the damped MD's time step of every relaxation (the reference and the
finished ones; default: the MD's default step), and several --settle values finish the same
start at each of them. A summary per label ends the output (means and spreads over the
seeds, and paired tests between every two relaxations).

Label GA is the amorphous deposition (sediment_amorphous of the same column). Each finished
row also says whether it ends in MD's own minimum: the largest displacement of a particle
that is not a rattler in either packing (laterally periodic, minimum image) and whether the
rattlers are the same. Writes benchmarks/out/sediment_finish.json (one row per label, seed
and relaxation).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
from scipy.stats import ks_2samp, ttest_rel, wilcoxon
from scipy.stats import t as t_dist

from _compare import same_minimum
from forcehet.protocols.sedimentation import sediment, sediment_amorphous, window_statistics

OUT = Path(__file__).resolve().parent / "out"


def one(
    cells,
    label: str,
    seed: int,
    settle: float | None,
    finish: str = "fire",
    start=False,
    dt: float | None = None,
) -> tuple:
    """(row, f, packing) of one sedimentation: by MD alone (settle None; time step dt, None
    for the default), finished, or (start) by the minimiser `finish` alone from the start."""
    if start:
        kw = {"method": finish}
    else:
        kw = {} if settle is None else {"finish": finish, "settle_ftol": settle}
    if dt is not None:
        kw["dt"] = dt
    c0 = time.process_time()
    if label == "GA":
        r = sediment_amorphous(cells=tuple(cells), seed=seed, **kw)
    else:
        r = sediment(tuple(cells), label=label, seed=seed, **kw)
    cpu = time.process_time() - c0
    w = window_statistics(r)
    row = {
        "label": label,
        "seed": seed,
        "relaxation": (
            f"{finish} from the start"
            if start
            else ("md" if dt is None else f"md, dt {dt:g}")
            if settle is None
            else f"md{'' if dt is None else f' (dt {dt:g})'} to {settle:g} <F>, then {finish}"
        ),
        "dt": dt,
        "n": int(r.packing.n),
        "md_steps": r.details["md_steps"],
        "finish_steps": r.details["finish_steps"],
        "cpu_seconds": cpu,
        **pile_statistics(r, w),
    }
    return row, w["f"], r.packing


def pile_statistics(r, w=None) -> dict:
    """Whether the relaxation of sedimentation result r converged, phi in its depth window,
    and the mean contact number, std of f = F / <F> and rattler fraction of its bulk (w: its
    window_statistics, computed when None)."""
    w = window_statistics(r) if w is None else w
    return {
        "converged": bool(r.minimization.converged),
        "phi_bulk": r.details["phi_bulk"],
        "z_mean": float(w["z"].mean()),
        "f_std": float(np.std(w["f"])),
        "rattler_fraction": float(w["rattler_fraction"]),
    }


def summary(rows) -> str:
    """Markdown: per label, each relaxation's mean +- std over seeds of phi, z, std of f and
    the rattler fraction, and the paired tests (t and Wilcoxon) of the second against MD."""
    lines = [
        "| label | relaxation | seeds | phi (window) | z (bulk) | std of f | rattler fraction | "
        "processor s (sum) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    tests = []
    for label in dict.fromkeys(r["label"] for r in rows):
        mine = [r for r in rows if r["label"] == label]
        paths = list(dict.fromkeys(r["relaxation"] for r in mine))
        by = {
            p: sorted((r for r in mine if r["relaxation"] == p), key=lambda r: r["seed"])
            for p in paths
        }
        for path, rs in by.items():
            # one seed has no spread: its value alone
            cells = [
                f"{np.mean([r[k] for r in rs]):.4f}"
                + (f" +- {np.std([r[k] for r in rs], ddof=1):.4f}" if len(rs) > 1 else "")
                for k in ("phi_bulk", "z_mean", "f_std", "rattler_fraction")
            ]
            cpu = sum(r["cpu_seconds"] for r in rs)
            lines.append(
                f"| {label} | {path} | {len(rs)} | " + " | ".join(cells) + f" | {cpu:.0f} |"
            )
        for i, first in enumerate(paths):
            for second in paths[i + 1 :]:
                # paired over the seeds both relaxations have (a run cut short has fewer)
                one_a = {r["seed"]: r for r in by[first]}
                one_b = {r["seed"]: r for r in by[second]}
                both = sorted(one_a.keys() & one_b.keys())
                if len(both) < 2:
                    continue
                for k in ("phi_bulk", "z_mean", "f_std", "rattler_fraction"):
                    a = np.array([one_a[seed][k] for seed in both])
                    b = np.array([one_b[seed][k] for seed in both])
                    d = b - a
                    se = np.std(d, ddof=1) / np.sqrt(len(d))
                    half = t_dist.ppf(0.975, len(d) - 1) * se
                    tests.append(
                        f"{label} {k}, {second} minus {first} ({len(both)} seeds): mean difference "
                        f"{np.mean(d):+.4f} (standard error {se:.4f}, 95 % interval "
                        f"{np.mean(d) - half:+.4f} to {np.mean(d) + half:+.4f}), paired t p = "
                        f"{ttest_rel(b, a).pvalue:.2f}, Wilcoxon p = {wilcoxon(b, a).pvalue:.2f}"
                    )
    return "\n".join([*lines, "", *tests])


def read_rows(files) -> list:
    """The rows of earlier runs: each file is this script's JSON output or a log of its
    printed lines (one JSON row a line; other lines are skipped). A (label, seed, relaxation)
    seen twice keeps its first row."""
    rows, seen = [], set()
    for name in files:
        text = Path(name).read_text()
        try:
            found = json.loads(text)["rows"]
        except (json.JSONDecodeError, KeyError, TypeError):
            found = [json.loads(line) for line in text.splitlines() if line.startswith('{"label"')]
        for r in found:
            key = (r["label"], r["seed"], r["relaxation"])
            if key not in seen:
                seen.add(key)
                rows.append(r)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", nargs=3, type=int, default=[8, 8, 12])
    ap.add_argument("--labels", nargs="+", default=["C9", "C12"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument(
        "--settle",
        type=float,
        nargs="+",
        default=[0.1],
        help="settle_ftol of the finished relaxations, one each",
    )
    ap.add_argument("--finish", default="fire", help="the minimiser after the MD")
    ap.add_argument(
        "--from-start",
        action="store_true",
        help="compare with the minimiser alone from the start (sediment(method=FINISH))",
    )
    ap.add_argument(
        "--dt",
        type=float,
        nargs="+",
        default=None,
        help="compare with damped MD alone at each of these time steps (sqrt(m/k))",
    )
    ap.add_argument(
        "--md-dt",
        type=float,
        default=None,
        help="the damped MD's time step (sqrt(m/k)) in every relaxation (default: the MD's own)",
    )
    ap.add_argument(
        "--summarise",
        nargs="+",
        metavar="FILE",
        help="run nothing: the summary of the rows in these files (this script's JSON output, "
        "or its printed JSON lines, e.g. several runs' logs over other seeds)",
    )
    args = ap.parse_args()
    if args.summarise:
        print(summary(read_rows(args.summarise)))
        return
    rows = []
    for label in args.labels:
        for seed in args.seeds:
            md, f_md, p_md = one(args.cells, label, seed, None, dt=args.md_dt)
            rows.append(md)
            print(json.dumps(md), flush=True)
            if args.dt is not None:
                others = [one(args.cells, label, seed, None, dt=dt) for dt in args.dt]
            elif args.from_start:
                others = [one(args.cells, label, seed, None, args.finish, start=True)]
            else:
                others = [
                    one(args.cells, label, seed, settle, args.finish, dt=args.md_dt)
                    for settle in args.settle
                ]
            for fin, f_fin, p_fin in others:
                fin["ks_to_md"] = float(ks_2samp(f_md, f_fin).statistic)
                fin.update(same_minimum(p_md, p_fin))
                rows.append(fin)
                print(json.dumps(fin), flush=True)
    OUT.mkdir(exist_ok=True)
    meta = {
        "cells": args.cells,
        "settle": args.settle,
        "finish": args.finish,
        "from_start": args.from_start,
        "dt": args.dt,
        "md_dt": args.md_dt,
        "load": os.getloadavg(),
    }
    name = (
        "sediment_dt" + "-".join(f"{dt:g}" for dt in args.dt) + ".json"
        if args.dt is not None
        else "sediment_from_start.json"
        if args.from_start
        else "sediment_finish.json"
    )
    (OUT / name).write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    print(summary(rows))


if __name__ == "__main__":
    main()
