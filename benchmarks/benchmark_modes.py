"""Benchmark of the lowest vibrational modes: forcehet (Spectra shift-invert on Eigen's
SimplicialLDLT or CHOLMOD) against scipy.sparse.linalg.eigsh(sigma=...) (SuperLU) on the same
Hessian of a protocol (i) C6 packing (benchmarks/_c6.py).

Every measurement runs in a fresh subprocess, so that its peak resident memory (ru_maxrss)
is its own; the memory reported is the peak minus the resident size after the Hessian was
built (the solver's own memory). Times are wall clock and processor time of the process
(the machine is shared: processor time is the work, wall time includes the queue). OpenBLAS
and SciPy run single-threaded (OPENBLAS_NUM_THREADS=1, OMP_NUM_THREADS=1): one core.

Usage:
    python benchmarks/benchmark_modes.py run CELLS K SOLVER [--blas openblas|netlib]
        SOLVER: cholmod-metis, ldlt-metis, cholmod-amd, ldlt-amd, scipy
        (appends one JSON line to benchmarks/out/modes.jsonl)
    python benchmarks/benchmark_modes.py table   (prints the Markdown table of modes.jsonl)
"""

from __future__ import annotations

import json
import os
import pathlib
import resource
import subprocess
import sys
import time

OUT = pathlib.Path(__file__).resolve().parent / "out"
OPENBLAS_DIR = "/usr/lib/x86_64-linux-gnu/openblas-serial"


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def measure(cells: int, k: int, solver: str) -> dict:
    """One measurement in this process (called in the child)."""
    import numpy as np
    import scipy
    import scipy.sparse.linalg as sla

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    import forcehet as fh
    from _c6 import c6_packing
    from forcehet import _core
    from forcehet.vibrations.normal_modes import hessian

    p, meta = c6_packing(cells)
    H = hessian(p)
    dim = H.shape[0]
    sigma = -1e-4 * float(H.diagonal().mean())  # forcehet's default shift, for both
    base = _rss_mb()
    t0, c0 = time.perf_counter(), time.process_time()
    out = {
        "cells": cells,
        "n": p.n,
        "rows": dim,
        "nnz": int(H.nnz),
        "k": k,
        "solver": solver,
        "sigma": sigma,
        "packing": meta,
        "scipy": scipy.__version__,
    }
    if solver == "scipy":
        # SciPy does not deflate: ask for the 3 translations as well and drop them.
        lam, U = sla.eigsh(H.tocsc(), k=k + 3, sigma=sigma, which="LM", tol=1e-10)
        lam, U = lam[3:], U[:, 3:]
    else:
        fact, order = solver.split("-")
        r = _core.lowest_modes_csr(
            H.indptr,
            H.indices,
            H.data,
            dim,
            k,
            factorization=fact,
            ordering=order,
            eigenvectors=True,
        )
        lam, U = r["eigenvalues"], r["eigenvectors"]
        out.update(
            {
                key: r[key]
                for key in (
                    "factor_seconds",
                    "solve_seconds",
                    "factor_cpu_seconds",
                    "solve_cpu_seconds",
                    "factor_nonzeros",
                    "operations",
                    "iterations",
                    "ncv",
                )
            }
        )
    out["wall_seconds"] = time.perf_counter() - t0
    out["cpu_seconds"] = time.process_time() - c0
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out["solver_memory_mb"] = out["peak_rss_mb"] - base
    out["residual_max"] = float(np.max(np.linalg.norm(H @ U - U * lam, axis=0)))
    out["eigenvalues"] = [float(x) for x in lam]
    out["omega_min"] = float(np.sqrt(lam[0]))
    out["load_average"] = os.getloadavg()
    out["forcehet_have_cholmod"] = bool(fh._core.have_cholmod)
    out["blas_loaded"] = _core.blas_vendor()
    return out


def run(cells: int, k: int, solver: str, blas: str) -> dict:
    """Run `measure` in a fresh subprocess and append its JSON line to out/modes.jsonl."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    if blas == "openblas":
        env["LD_LIBRARY_PATH"] = OPENBLAS_DIR + ":" + env.get("LD_LIBRARY_PATH", "")
    code = (
        f"import json, benchmark_modes as b; print(json.dumps(b.measure({cells}, {k}, {solver!r})))"
    )
    here = pathlib.Path(__file__).resolve().parent
    env["PYTHONPATH"] = f"{here}:{here.parent / 'python'}:" + env.get("PYTHONPATH", "")
    res = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    out = json.loads(res.stdout.strip().splitlines()[-1])
    out["blas"] = blas if solver.startswith("cholmod") else "none"
    if solver == "scipy":
        out["blas"] = "scipy's own OpenBLAS, 1 thread"
    OUT.mkdir(exist_ok=True)
    with open(OUT / "modes.jsonl", "a") as f:
        f.write(json.dumps(out) + "\n")
    return out


def table() -> str:
    rows = [json.loads(line) for line in open(OUT / "modes.jsonl")]
    lines = [
        "| N | rows | k | solver | BLAS | factor nnz | factor CPU s | total CPU s | "
        "total wall s | solver memory MB | max residual | omega_min |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['rows']} | {r['k']} | {r['solver']} | {r['blas']} | "
            f"{r.get('factor_nonzeros', '-')} | {r.get('factor_cpu_seconds', float('nan')):.1f} | "
            f"{r['cpu_seconds']:.1f} | {r['wall_seconds']:.1f} | {r['solver_memory_mb']:.0f} | "
            f"{r['residual_max']:.1e} | {r['omega_min']:.6f} |"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1] == "run":
        blas = "openblas"
        if "--blas" in sys.argv:
            blas = sys.argv[sys.argv.index("--blas") + 1]
        r = run(int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], blas)
        print(json.dumps({key: r[key] for key in r if key != "eigenvalues"}))
    else:
        print(table())
