"""FIRE first, then L-BFGS, near jamming: does starting A2 = random_packing(n, 0.64, seed) with
FIRE (whose steps are cheaper and which leaves the random start faster) and handing over
to L-BFGS at max |F_i| <= X <F> bring it to max |F_i| <= 1e-10 <F> for less than L-BFGS
alone (the protocols' default near jamming)?

    PYTHONPATH=python python3 benchmarks/benchmark_descent_switch.py run --n 2000
        --seeds 0 2 4 --variants lbfgs fire:1e-1 fire:1e-2 fire:1e-3 fire
    PYTHONPATH=python python3 benchmarks/benchmark_descent_switch.py report --n 2000

A variant is `lbfgs` (L-BFGS alone), `fire` (FIRE alone), `fire:X` (FIRE to X <F>, then
L-BFGS from FIRE's final positions, with fresh memory) or `lbfgs@M` (L-BFGS alone with its
largest move per step, LbfgsParams.max_move, M d0 instead of 0.05). Each run appends one JSON
line to --out (default benchmarks/out/descent_switch.jsonl; appends are whole lines, so
several processes may share the file, one per core): evaluations of both phases, CPU seconds
of the process, energy, pressure, backbone z and rattler fraction. The backbone's contact
forces f / <f> go to benchmarks/out/descent_switch_forces/ for the report's
Kolmogorov-Smirnov distances between the variants' pooled force distributions (the minima
may differ; the ensembles should not), and the report fits evaluations ~ pressure^b over the
runs. One thread each (forcehet.set_num_threads(1)). --order drawn starts from the centres
numbered as drawn (random_packing's order="drawn") instead of in space order.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import ks_2samp

import forcehet as fh
from benchmark_jamming import ensemble

OUT = Path(__file__).resolve().parent / "out"
PHI = 0.64
MAX_STEPS = 2_000_000


def relax(p: fh.Packing, variant: str) -> tuple[fh.MinimizeResult, int, int]:
    """The final result, the evaluations of the FIRE phase and those of the whole run."""
    if variant == "lbfgs":
        r = fh.minimize(p, "lbfgs", max_steps=MAX_STEPS)
        return r, 0, r.evaluations
    if variant == "fire":
        r = fh.minimize(p, "fire", max_steps=MAX_STEPS)
        return r, r.evaluations, r.evaluations
    if variant.startswith("lbfgs@"):
        move = float(variant.partition("@")[2])
        r = fh.minimize(p, "lbfgs", max_steps=MAX_STEPS, lbfgs={"max_move": move})
        return r, 0, r.evaluations
    name, _, switch = variant.partition(":")
    if name != "fire" or not switch:
        raise SystemExit(f"variant must be lbfgs, lbfgs@M, fire or fire:X, got {variant!r}")
    first = fh.minimize(p, "fire", ftol=float(switch), max_steps=MAX_STEPS)
    r = fh.minimize(first.packing, "lbfgs", max_steps=MAX_STEPS)
    return r, first.evaluations, first.evaluations + r.evaluations


def run(n: int, seed: int, variant: str, out: Path, order: str) -> dict:
    p = fh.random_packing(n, PHI, seed, order=order)
    t0 = time.process_time()
    r, fire_evaluations, evaluations = relax(p, variant)
    cpu = time.process_time() - t0
    ens, f_norm = ensemble(r.packing)
    record = {
        "n": n,
        "seed": seed,
        "variant": variant,
        "order": order,
        "converged": bool(r.converged),
        "evaluations": evaluations,
        "fire_evaluations": fire_evaluations,
        "cpu_seconds": cpu,
        "energy": r.energy,
        "pressure": r.pressure,
        **ens,
        "max_force_ratio": r.max_force / r.mean_contact_force,
        "version": fh.__version__,
    }
    forces = OUT / "descent_switch_forces"
    forces.mkdir(parents=True, exist_ok=True)
    np.save(forces / f"{variant}_{order}_{n}_{seed}.npy", f_norm)
    with open(out, "a") as fh_out:
        fh_out.write(json.dumps(record) + "\n")
    return record


def report(n: int, order: str, files: list[Path]) -> None:
    rows = [json.loads(line) for path in files for line in path.read_text().splitlines()]
    by = defaultdict(dict)
    for r in rows:
        if r["n"] == n and r.get("order", "drawn") == order:
            by[r["variant"]][r["seed"]] = r
    if "lbfgs" not in by:
        raise SystemExit(f"no lbfgs runs at n = {n} to compare with")
    base = by["lbfgs"]
    pooled = {}

    def mean_sd(runs: dict, key: str) -> str:
        v = [r[key] for r in runs.values()]
        sd = statistics.stdev(v) if len(v) > 1 else 0.0
        return f"{statistics.mean(v):.4g} +- {sd / len(v) ** 0.5:.2g}"

    print(
        "| variant | seeds | evaluations, median [min, max] | CPU s, median | CPU over L-BFGS's, "
        "median [min, max] | z | pressure | energy |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for variant, runs in by.items():
        seeds = sorted(runs)
        ev = [runs[s]["evaluations"] for s in seeds]
        cpu = [runs[s]["cpu_seconds"] for s in seeds]
        ratio = [runs[s]["cpu_seconds"] / base[s]["cpu_seconds"] for s in seeds if s in base]

        print(
            f"| {variant} | {len(seeds)} | {statistics.median(ev):,.0f} [{min(ev):,}, {max(ev):,}] "
            f"| {statistics.median(cpu):.2f} | {statistics.median(ratio):.2f} "
            f"[{min(ratio):.2f}, {max(ratio):.2f}] | {mean_sd(runs, 'z_mean')} | "
            f"{mean_sd(runs, 'pressure')} | {mean_sd(runs, 'energy')} |"
        )
        forces = OUT / "descent_switch_forces"
        pooled[variant] = np.concatenate(
            [np.load(forces / f"{variant}_{order}_{n}_{s}.npy") for s in seeds]
        )
    print("\n(mean +- standard error over the seeds)\n")
    # Near jamming a run's length follows the pressure of the minimum it lands in (the
    # slowest relaxation time grows as the packing nears unjamming): the power law
    # evaluations ~ pressure^b over every run at this n, and per variant.
    groups = {"all variants": [r for runs in by.values() for r in runs.values()]}
    groups.update({v: list(runs.values()) for v, runs in by.items()})
    for name, runs in groups.items():
        lp = np.log([r["pressure"] for r in runs])
        le = np.log([r["evaluations"] for r in runs])
        if len(runs) > 2 and np.ptp(lp) > 0:
            b = np.polyfit(lp, le, 1)[0]
            print(
                f"evaluations ~ pressure^b, {name}: b = {b:.2f}, correlation of the logs "
                f"{np.corrcoef(lp, le)[0, 1]:.2f} ({len(runs)} runs)"
            )
    print()
    for variant, f in pooled.items():
        if variant != "lbfgs":
            ks = ks_2samp(pooled["lbfgs"], f)
            print(
                f"KS distance of pooled f/<f>, lbfgs against {variant}: {ks.statistic:.4f} "
                f"(p = {ks.pvalue:.2g}; {pooled['lbfgs'].size} and {f.size} contacts)"
            )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--n", type=int, default=2000)
    r.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    r.add_argument("--variants", nargs="+", default=["lbfgs", "fire:1e-2", "fire"])
    r.add_argument("--out", type=Path, default=OUT / "descent_switch.jsonl")
    r.add_argument("--order", choices=("space", "drawn"), default="space",
                   help="random_packing's numbering of the centres")  # fmt: skip
    rep = sub.add_parser("report")
    rep.add_argument("--n", type=int, default=2000)
    rep.add_argument("--order", choices=("space", "drawn"), default="space")
    rep.add_argument("files", type=Path, nargs="*", default=[OUT / "descent_switch.jsonl"])
    a = ap.parse_args()
    if a.command == "run":
        fh.set_num_threads(1)
        a.out.parent.mkdir(parents=True, exist_ok=True)
        for seed in a.seeds:
            for variant in a.variants:
                print(json.dumps(run(a.n, seed, variant, a.out, a.order)), flush=True)
    else:
        report(a.n, a.order, a.files)


if __name__ == "__main__":
    main()
