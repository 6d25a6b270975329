"""Minimisers near jamming: A2 (amorphous, phi = 0.64) to max |F| <= 1e-10 <F>.

Each run makes `forcehet.protocols.amorphous(n, 0.64, seed=s, method=m)` (the same random
start per seed for every method) and records its evaluations, steps, processor seconds of
this process (time.process_time, one core: BLAS pinned to one thread), the Newton
method's factorisations, and the ensemble of the minimum it reached: mean backbone
coordination z, pressure, rattler fraction, and the contact forces f / <f> of the backbone
for P(f). LAMMPS (min_style fire, FIRE 2.0 with forcehet's parameters, as in
benchmark_peers.py) runs from the same start with the absolute test max |F| <= 1e-10 <F>,
<F> taken from forcehet's minimum of that seed.

    python benchmarks/benchmark_jamming.py run --method newton --seeds 0 1 2 3 4
    python benchmarks/benchmark_jamming.py run --method lbfgs --seeds 0 1 2
    python benchmarks/benchmark_jamming.py lammps --seed 0
    python benchmarks/benchmark_jamming.py report

`run` appends to benchmarks/out/jamming.json (one record per method, n and seed, replaced
when rerun; runs in parallel processes keep each other's) and keeps the force samples in
benchmarks/out/jamming_forces.npz; `report` prints the table of docs/tradeoffs.md: per method
the mean over seeds, and per pair of methods the Kolmogorov-Smirnov distance of the pooled
P(f / <f>). Every command takes --records PATH to keep another set of records (for
example of another version of the core) apart from jamming.json; the force samples go
beside it.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before numpy or _core load BLAS
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

import forcehet as fh
from forcehet.protocols import amorphous
from forcehet.system.contact_network import contacts

OUT = Path(__file__).resolve().parent / "out"
RECORDS = OUT / "jamming.json"
FORCES = OUT / "jamming_forces.npz"
PHI = 0.64
NEWTON_KEYS = (
    "descent_steps",
    "newton_steps",
    "factorizations",
    "failed_factorizations",
    "analyses",
    "cg_iterations",
    "fallbacks",
    "hessian_seconds",
    "factor_seconds",
    "solve_seconds",
    "factorization",
)


def _use_records(path: Path) -> None:
    """Keep the records in path (and the force samples beside it) instead of jamming.json."""
    global RECORDS, FORCES
    RECORDS = path
    FORCES = path.with_name(path.stem + "_forces.npz")


def _load() -> tuple[list, dict]:
    records = json.loads(RECORDS.read_text()) if RECORDS.exists() else []
    forces = dict(np.load(FORCES)) if FORCES.exists() else {}
    return records, forces


def _save(records: list, forces: dict) -> None:
    RECORDS.parent.mkdir(exist_ok=True)
    tmp = RECORDS.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(records, indent=1))
    tmp.replace(RECORDS)
    tmp = FORCES.with_name(FORCES.stem + ".tmp.npz")
    np.savez_compressed(tmp, **forces)
    tmp.replace(FORCES)


def ensemble(p: fh.Packing) -> tuple[dict, np.ndarray]:
    """The minimum's ensemble figures (backbone z, rattler fraction, contacts, backbone <f>)
    and its backbone contact forces f / <f>, shape (backbone contacts,)."""
    c = contacts(p)
    f = c.force[c.backbone]
    return {
        "z_mean": c.z_mean,
        "rattler_fraction": c.rattler_fraction,
        "contacts": c.size,
        "mean_force": float(f.mean()) if f.size else 0.0,
    }, (f / f.mean() if f.size else f)


def _store(record: dict, f_norm: np.ndarray) -> None:
    """Add one run's record, replacing that method's, n's and seed's. Read, change and write
    happen under an exclusive lock so that runs in parallel processes keep each other's."""
    RECORDS.parent.mkdir(exist_ok=True)
    with open(RECORDS.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        records, forces = _load()
        key = f"{record['method']}_{record['n']}_{record['seed']}"
        records = [r for r in records if f"{r['method']}_{r['n']}_{r['seed']}" != key]
        records.append(record)
        forces[key] = f_norm
        _save(records, forces)


def run(method: str, n: int, seed: int) -> dict:
    t0, w0 = time.process_time(), time.perf_counter()
    res = amorphous(n, PHI, seed=seed, method=method, max_steps=10_000_000)
    cpu, wall = time.process_time() - t0, time.perf_counter() - w0
    m = res.minimization
    ens, f_norm = ensemble(res.packing)
    record = {
        "method": method,
        "n": n,
        "seed": seed,
        "converged": m.converged,
        "stopped_by": m.stopped_by,
        "steps": m.steps,
        "evaluations": m.evaluations,
        "cpu_seconds": cpu,
        "wall_seconds": wall,
        "energy": m.energy,
        "pressure": m.pressure,
        "max_force_ratio": m.max_force / m.mean_contact_force,
        "jammed": bool(res.jammed),
        **ens,
        **{k: m.extra[k] for k in NEWTON_KEYS if k in m.extra},
    }
    _store(record, f_norm)
    return record


def run_lammps(n: int, seed: int) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from benchmark_peers import Lammps

    records, _ = _load()
    ref = [r for r in records if r["n"] == n and r["seed"] == seed and r["method"] != "lammps_fire"]
    if not ref:
        raise SystemExit(f"run a forcehet method on n={n}, seed={seed} first (for <F>)")
    mean_force = ref[0]["mean_force"]  # backbone <f>: the contact forces' scale
    p = fh.random_packing(n, PHI, seed)
    lmp = Lammps(p)
    t0 = time.process_time()
    out = lmp.minimize("fire", 1e-10 * mean_force, max_iter=10_000_000)
    cpu = time.process_time() - t0
    final = p.with_positions(lmp.positions())
    ens, f_norm = ensemble(final)
    ev = fh.evaluate(final)
    record = {
        "method": "lammps_fire",
        "n": n,
        "seed": seed,
        "converged": out["stopping"] is not None and "force" in out["stopping"],
        "stopped_by": out["stopping"],
        "steps": out["steps"],
        "evaluations": out["evaluations"],
        "cpu_seconds": cpu,
        "wall_seconds": out["wall_time"],
        "energy": out["energy"],
        "pressure": fh.pressure(final),
        "max_force_ratio": float(
            np.linalg.norm(ev["forces"], axis=1).max() / ev["mean_contact_force"]
        ),
        "jammed": None,
        **ens,
    }
    _store(record, f_norm)
    return record


def _ks(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    return float(
        np.max(
            np.abs(
                np.searchsorted(a, grid, "right") / a.size
                - np.searchsorted(b, grid, "right") / b.size
            )
        )
    )


def report(n: int) -> None:
    records, forces = _load()
    rows = [r for r in records if r["n"] == n]
    methods = sorted({r["method"] for r in rows})
    print(f"A2, phi = {PHI}, N = {n}, to max |F| <= 1e-10 <F> (means over seeds, [min, max])")
    cols = ("evaluations", "cpu_seconds", "factorizations", "z_mean", "pressure")
    for m in methods:
        rs = [r for r in rows if r["method"] == m]
        seeds = [r["seed"] for r in rs]
        line = [f"{m:12s} seeds {seeds} converged {sum(r['converged'] for r in rs)}/{len(rs)}"]
        for c in cols:
            v = [r[c] for r in rs if r.get(c) is not None]
            if v:
                line.append(f"{c} {np.mean(v):.6g} [{min(v):.4g}, {max(v):.4g}]")
        print("  " + "; ".join(line))
    pooled = {
        m: np.concatenate([forces[f"{m}_{n}_{r['seed']}"] for r in rows if r["method"] == m])
        for m in methods
    }
    for a in methods:
        for b in methods:
            if a < b:
                print(
                    f"  KS distance of P(f/<f>) {a} vs {b}: {_ks(pooled[a], pooled[b]):.4f} "
                    f"({pooled[a].size} and {pooled[b].size} contacts)"
                )
    # Per seed, for the record.
    for r in sorted(rows, key=lambda r: (r["method"], r["seed"])):
        print(
            "  ",
            json.dumps({k: (round(v, 6) if isinstance(v, float) else v) for k, v in r.items()}),
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("run")
    a.add_argument("--method", required=True, choices=("fire", "cg", "lbfgs", "newton"))
    a.add_argument("--seeds", type=int, nargs="+", default=[0])
    a.add_argument("--n", type=int, default=16384)
    b = sub.add_parser("lammps")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--n", type=int, default=16384)
    c = sub.add_parser("report")
    c.add_argument("--n", type=int, default=16384)
    for parser in (a, b, c):
        parser.add_argument("--records", type=Path, default=RECORDS, help="records file")
    args = ap.parse_args()
    _use_records(args.records)
    if args.cmd == "run":
        for s in args.seeds:
            print(json.dumps(run(args.method, args.n, s)), flush=True)
    elif args.cmd == "lammps":
        print(json.dumps(run_lammps(args.n, args.seed)), flush=True)
    else:
        report(args.n)


if __name__ == "__main__":
    main()
