"""Does the minimiser set A2's ensemble? A2 (amorphous(n, 0.64, seed), random centres
minimised at phi = 0.64, a few 1e-3 above this protocol's jamming point) made from the same
random starts by each of forcehet's minimisers, on many seeds, and the per-packing figures
compared between the methods.

    PYTHONPATH=python python3 benchmarks/benchmark_minimizer_ensemble.py run --n 2000
        --seeds 0-29 --methods lbfgs fire cg
    PYTHONPATH=python python3 benchmarks/benchmark_minimizer_ensemble.py report --n 2000 FILES

Each run appends one JSON line to --out (default benchmarks/out/minimizer_ensemble.jsonl;
whole lines, so processes on several cores may share the file): the protocol's jammed flag,
the relaxation's evaluations and CPU seconds, and the packing's pressure, energy per
particle, backbone z, rattler fraction and two figures of its backbone force distribution
(the fraction of forces below 0.1 <f>, and <f^2> / <f>^2).

The report compares each method with the reference (--reference, default lbfgs, the
protocols' default near jamming) in two ways that treat packings, not contacts, as the
independent samples (the contacts of one packing are correlated): the paired difference
over the seeds both hold (the same random start relaxed two ways; mean +- standard error
and the paired t-test's p-value), and the two-sample Kolmogorov-Smirnov distance between
the per-packing values. Harmonic spheres just above jamming have p proportional to
phi - phi_J, so a relative pressure difference dp / p between two methods is a jamming
point moved by about (dp / p) (phi - phi_J).

One thread per process (forcehet.set_num_threads(1)).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import ks_2samp, ttest_rel

import forcehet as fh
from benchmark_jamming import ensemble
from forcehet.protocols import amorphous

OUT = Path(__file__).resolve().parent / "out"
PHI = 0.64
METHODS = ("lbfgs", "fire", "cg")
#: the per-packing figures compared, with their headings
FIGURES = {
    "pressure": "pressure",
    "energy_per_particle": "E / N",
    "z_mean": "backbone z",
    "rattler_fraction": "rattler fraction",
    "weak_force_fraction": "f < 0.1 <f>",
    "force_second_moment": "<f^2> / <f>^2",
}


def seeds(text: str) -> list[int]:
    """'7' or '0-29' (both ends included)."""
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def run(n: int, seed: int, method: str, out: Path) -> dict:
    t0 = time.process_time()
    res = amorphous(n, PHI, seed=seed, method=method, max_steps=10_000_000)
    cpu = time.process_time() - t0
    m = res.minimization
    ens, f = ensemble(res.packing)
    record = {
        "n": n,
        "seed": seed,
        "method": method,
        "jammed": bool(res.jammed),
        "converged": bool(m.converged),
        "evaluations": m.evaluations,
        "cpu_seconds": cpu,
        "pressure": m.pressure,
        "energy_per_particle": m.energy / n,
        "z_mean": ens["z_mean"],
        "rattler_fraction": ens["rattler_fraction"],
        "weak_force_fraction": float(np.mean(f < 0.1)) if f.size else float("nan"),
        "force_second_moment": float(np.mean(f**2)) if f.size else float("nan"),
        "version": fh.__version__,
    }
    with open(out, "a") as stream:
        stream.write(json.dumps(record) + "\n")
    return record


def mean_se(values: list[float]) -> str:
    se = statistics.stdev(values) / len(values) ** 0.5 if len(values) > 1 else 0.0
    return f"{statistics.mean(values):.4g} +- {se:.2g}"


def jammed_pairs(runs: dict[int, dict], base: dict[int, dict]) -> list[int]:
    """The seeds on which both methods' packings came out jammed."""
    return [s for s in sorted(runs) if s in base and runs[s]["jammed"] and base[s]["jammed"]]


def report(n: int, reference: str, files: list[Path]) -> None:
    by: dict[str, dict[int, dict]] = defaultdict(dict)
    for path in files:
        for line in path.read_text().splitlines():
            r = json.loads(line)
            if r["n"] == n:
                by[r["method"]][r["seed"]] = r
    if reference not in by:
        raise SystemExit(f"no {reference} runs at n = {n} to compare with")
    print(f"A2 at N = {n:,}: mean +- standard error over the seeds\n")
    print("| method | seeds | jammed | evaluations, median | CPU s, median | "
          + " | ".join(FIGURES.values()) + " |")  # fmt: skip
    print("| --- " * (5 + len(FIGURES)) + "|")
    for method, runs in by.items():
        rows = [runs[s] for s in sorted(runs)]
        jammed = [r for r in rows if r["jammed"]]
        cells = [mean_se([r[k] for r in jammed]) if jammed else "-" for k in FIGURES]
        print(
            f"| {method} | {len(rows)} | {len(jammed)} | "
            f"{statistics.median(r['evaluations'] for r in rows):,.0f} | "
            f"{statistics.median(r['cpu_seconds'] for r in rows):.2f} | " + " | ".join(cells) + " |"
        )
    base = by[reference]
    print(
        f"\nAgainst {reference}, on the seeds where both packings came out jammed: the "
        "reference's and the method's means, their ratio, the paired difference (method "
        "minus reference, mean +- standard error; paired t-test p), the KS distance of the "
        "per-packing values (p), and the correlation r of the pairs (how far the random "
        "start sets the figure)\n"
    )
    print("| method | figure | pairs | reference | method | ratio | paired difference (p) "
          "| KS (p) | r |")  # fmt: skip
    print("| --- " * 9 + "|")
    for method, runs in by.items():
        common = jammed_pairs(runs, base)
        if method == reference or len(common) < 3:
            continue
        for key, heading in FIGURES.items():
            a = np.array([runs[s][key] for s in common])
            b = np.array([base[s][key] for s in common])
            d = a - b
            ks = ks_2samp(a, b)
            print(
                f"| {method} | {heading} | {len(common)} | {mean_se(list(b))} | "
                f"{mean_se(list(a))} | {a.mean() / b.mean():.3f} | "
                f"{d.mean():+.3g} +- {d.std(ddof=1) / len(d) ** 0.5:.2g} "
                f"({ttest_rel(a, b).pvalue:.2g}) | {ks.statistic:.3f} ({ks.pvalue:.2g}) | "
                f"{np.corrcoef(a, b)[0, 1]:+.2f} |"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--n", type=int, default=2000)
    r.add_argument("--seeds", type=seeds, nargs="+", default=[[0, 1, 2]], help="7 or 0-29")
    r.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    r.add_argument("--out", type=Path, default=OUT / "minimizer_ensemble.jsonl")
    rep = sub.add_parser("report")
    rep.add_argument("--n", type=int, default=2000)
    rep.add_argument("--reference", choices=METHODS, default="lbfgs")
    rep.add_argument("files", type=Path, nargs="*", default=[OUT / "minimizer_ensemble.jsonl"])
    a = ap.parse_args()
    if a.command == "run":
        fh.set_num_threads(1)
        a.out.parent.mkdir(parents=True, exist_ok=True)
        for seed in (s for group in a.seeds for s in group):
            for method in a.methods:
                print(json.dumps(run(a.n, seed, method, a.out)), flush=True)
    else:
        report(a.n, a.reference, a.files)


if __name__ == "__main__":
    main()
