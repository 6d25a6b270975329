"""Protocol (iii) relaxed by damped MD until static (the default) against damped MD until the
pile has formed and FIRE under gravity after it (sediment(finish="fire", settle_ftol=...)):
steps, processor seconds, and the packing each gives (phi in the depth window, mean contact
number and the std of f = F / <F> of its bulk), seed by seed, so that the difference between
the two relaxations can be set against the spread over seeds.

    PYTHONPATH=python python3 benchmarks/benchmark_sediment_finish.py [--cells 8 8 12]
        [--labels C9 C12 GA] [--seeds 0 1 2] [--settle 0.1] [--finish fire]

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
from scipy.stats import ks_2samp

from _compare import same_minimum
from forcehet.protocols.sedimentation import sediment, sediment_amorphous, window_statistics

OUT = Path(__file__).resolve().parent / "out"


def one(cells, label: str, seed: int, settle: float | None, finish: str = "fire") -> tuple:
    """(row, f, packing) of one sedimentation: by MD alone (settle None) or finished."""
    kw = {} if settle is None else {"finish": finish, "settle_ftol": settle}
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
        "relaxation": "md" if settle is None else f"md to {settle:g} <F>, then {finish}",
        "n": int(r.packing.n),
        "md_steps": r.details["md_steps"],
        "finish_steps": r.details["finish_steps"],
        "cpu_seconds": cpu,
        "converged": bool(r.minimization.converged),
        "phi_bulk": r.details["phi_bulk"],
        "z_mean": float(w["z"].mean()),
        "f_std": float(np.std(w["f"])),
    }
    return row, w["f"], r.packing


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", nargs=3, type=int, default=[8, 8, 12])
    ap.add_argument("--labels", nargs="+", default=["C9", "C12"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--settle", type=float, default=0.1)
    ap.add_argument("--finish", default="fire", help="the minimiser after the MD")
    args = ap.parse_args()
    rows = []
    for label in args.labels:
        for seed in args.seeds:
            md, f_md, p_md = one(args.cells, label, seed, None)
            fin, f_fin, p_fin = one(args.cells, label, seed, args.settle, args.finish)
            fin["ks_to_md"] = float(ks_2samp(f_md, f_fin).statistic)
            fin.update(same_minimum(p_md, p_fin))
            for row in (md, fin):
                rows.append(row)
                print(json.dumps(row), flush=True)
    OUT.mkdir(exist_ok=True)
    meta = {
        "cells": args.cells,
        "settle": args.settle,
        "finish": args.finish,
        "load": os.getloadavg(),
    }
    (OUT / "sediment_finish.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
