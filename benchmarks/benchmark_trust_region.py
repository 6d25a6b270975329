"""Second-order steps from the random start near jamming: SciPy's trust-region Newton
methods on forcehet's energy, forces and exact sparse Hessian, against forcehet's L-BFGS
(the default near jamming), on A2 = random_packing(n, 0.64, seed) to max |F_i| <= 1e-10 <F>.

    PYTHONPATH=python python3 benchmarks/benchmark_trust_region.py [--n 2000] [--seeds 0 1]
        [--methods trust-krylov trust-ncg] [--max-iter 100000]

trust-krylov solves each trust-region subproblem with the GLTR Lanczos method (trlib), which
follows negative curvature; trust-ncg is Steihaug's truncated CG. Both see the Hessian only
through products H v; the matrix is assembled (forcehet.hessian, rattlers kept) once per
point at which a product is asked. Counted per run: iterations, energy-and-force
evaluations, Hessian assemblies, Hessian-vector products, processor seconds, and the
smallest max |F_i| / <F> reached, and max |F_i| / <F> every TRACE_EVERY iterations. Writes
benchmarks/out/trust_region.json.

This measures the optimisation, not an engine: the trust-region loop runs in Python, so
its seconds are an upper bound; the counts are what a C++ version would have to do.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import scipy.optimize as so

import forcehet as fh

OUT = Path(__file__).resolve().parent / "out"
FTOL = 1e-10
TRACE_EVERY = 50


class Counted:
    """Energy, gradient and Hessian products of a periodic packing's positions (3N,), with
    one force evaluation per new point and one Hessian assembly per new point."""

    def __init__(self, start: fh.Packing):
        self.start = start
        self.counts = {"evaluations": 0, "assemblies": 0, "products": 0}
        self._eval_key = self._hess_key = None

    def _packing(self, x):
        return fh.Packing(x.reshape(-1, 3) % self.start.box, self.start.radii, self.start.box)

    def evaluate(self, x):
        key = x.tobytes()
        if key != self._eval_key:
            self.counts["evaluations"] += 1
            self._eval = fh.evaluate(self._packing(x))
            self._eval_key = key
        return self._eval

    def energy(self, x):
        return float(self.evaluate(x)["energy"])

    def gradient(self, x):
        return -self.evaluate(x)["forces"].ravel()

    def hessp(self, x, v):
        key = x.tobytes()
        if key != self._hess_key:
            self.counts["assemblies"] += 1
            self._hess = fh.hessian(self._packing(x), remove_rattlers=False)
            self._hess_key = key
        self.counts["products"] += 1
        return self._hess @ v

    def ratio(self, x) -> float:
        out = self.evaluate(x)
        mean = out["mean_contact_force"]
        return float(np.abs(out["forces"]).max() / mean) if mean > 0 else 0.0


def trust_region(start: fh.Packing, method: str, max_iter: int) -> dict:
    """One SciPy trust-region run from `start` to max |F_i| <= FTOL <F>."""
    f = Counted(start)
    iterations = [0]
    best = [np.inf]
    trace = []

    def stop_when_converged(intermediate_result):
        iterations[0] += 1
        ratio = f.ratio(intermediate_result.x)
        best[0] = min(best[0], ratio)
        if iterations[0] % TRACE_EVERY == 0:
            trace.append((iterations[0], ratio))
        if best[0] <= FTOL:
            raise StopIteration

    c0 = time.process_time()
    try:
        res = so.minimize(
            f.energy,
            start.positions.ravel().copy(),
            jac=f.gradient,
            hessp=f.hessp,
            method=method,
            callback=stop_when_converged,
            options={"maxiter": max_iter, "gtol": 0.0},
        )
        message = str(res.message)
    except ValueError as err:  # a non-finite trial point from the subproblem solver
        message = f"failed: {err}"
    return {
        "method": method,
        "iterations": iterations[0],
        **f.counts,
        "cpu_seconds": time.process_time() - c0,
        "converged": bool(best[0] <= FTOL),
        "smallest_ratio": best[0],
        "message": message,
        "trace": trace,
    }


def lbfgs(start: fh.Packing) -> dict:
    """forcehet's L-BFGS from the same start (the protocol's default near jamming)."""
    c0 = time.process_time()
    r = fh.minimize(start, "lbfgs", ftol=FTOL)
    return {
        "method": "forcehet lbfgs",
        "iterations": int(r.steps),
        "evaluations": int(r.evaluations),
        "cpu_seconds": time.process_time() - c0,
        "converged": bool(r.converged),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--methods", nargs="+", default=["trust-krylov", "trust-ncg"])
    ap.add_argument("--max-iter", type=int, default=100_000)
    args = ap.parse_args()
    fh.set_num_threads(1)
    rows = []
    for seed in args.seeds:
        start = fh.random_packing(args.n, 0.64, seed)
        for row in [lbfgs(start)] + [trust_region(start, m, args.max_iter) for m in args.methods]:
            row.update(n=args.n, seed=seed)
            rows.append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "trace"}), flush=True)
    OUT.mkdir(exist_ok=True)
    meta = {"n": args.n, "ftol": FTOL, "load": os.getloadavg(), "time_utc": time.asctime()}
    (OUT / "trust_region.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
