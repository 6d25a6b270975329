"""Preconditioned L-BFGS near jamming: does a sparse preconditioner built from the contact
network cut the evaluations L-BFGS needs on A2 = random_packing(n, 0.64, seed) to
max |F_i| <= 1e-10 <F>?

    PYTHONPATH=python python3 benchmarks/benchmark_preconditioned_lbfgs.py [--n 2000]
        [--seeds 0 1 2] [--variants none stretch:1e-2:50 hessian:1e-2:50] [--max-steps 100000]

Every variant is L-BFGS with forcehet's rules (memory 5, no particle moves more than 0.05 d0
in a step, a first step 0.02 F / k, a step accepted when the energy does not rise, halved up
to 30 times with the memory cleared, a restart when the direction is not a descent), with
the two-loop recursion's initial matrix gamma P^-1 in place of gamma I (gamma = s.y / y.P^-1 y
of the newest pair). P is refactorised every `refresh` steps from the current contacts:

- none: P = I (the same loop without a preconditioner, to isolate its effect);
- stretch:EPS:REFRESH: the stretching part of the contact Hessian, sum over contacts of
  n n^T blocks, plus EPS mean(diag) I: positive definite whatever the contacts do, its soft
  directions those of the contact network;
- hessian:EPS:REFRESH: the exact Hessian (forcehet.hessian, rattlers kept) plus EPS
  mean(diag) I; where that is not positive definite the direction may not descend, and the
  loop restarts as above.

forcehet's own L-BFGS (fh.minimize(..., "lbfgs")) runs from the same start as the reference.
The loop is Python over forcehet's force evaluation and SciPy's SuperLU, so its seconds
overstate a C++ version's; the evaluation and factorisation counts are what one would do.
Writes benchmarks/out/preconditioned_lbfgs.json (or --out) after every run.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import forcehet as fh
from forcehet.system.contact_network import contacts

OUT = Path(__file__).resolve().parent / "out"
PHI = 0.64
FTOL = 1e-10
MEMORY, MAX_MOVE, INITIAL_STEP, MAX_BACKTRACKS = 5, 0.05, 0.02, 30


def stretch_matrix(p: fh.Packing) -> sp.csc_matrix:
    """(3N, 3N) sum over the contacts ij of the blocks n n^T at ii and jj and -n n^T at ij
    and ji (n the unit normal): the Hessian's stretching term at unit stiffness."""
    c = contacts(p)
    n3 = 3 * p.positions.shape[0]
    nn = c.normal[:, :, None] * c.normal[:, None, :]  # (contacts, 3, 3)
    a, b = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    rows, cols, vals = [], [], []
    for u, v, sign in ((c.i, c.j, -1.0), (c.j, c.i, -1.0), (c.i, c.i, 1.0), (c.j, c.j, 1.0)):
        rows.append((3 * u[:, None, None] + a).ravel())
        cols.append((3 * v[:, None, None] + b).ravel())
        vals.append((sign * nn).ravel())
    return sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n3, n3)
    ).tocsc()


class Preconditioner:
    """P^-1 q for q of shape (N, 3), P refactorised (SuperLU, symmetric ordering) on refresh."""

    def __init__(self, kind: str, eps: float):
        self.kind, self.eps, self.factorizations, self.failures = kind, eps, 0, 0
        self._lu = None

    def refresh(self, p: fh.Packing) -> None:
        if self.kind == "stretch":
            m = stretch_matrix(p)
        else:
            m = fh.hessian(p, remove_rattlers=False).tocsc()
        diag = m.diagonal()
        shift = self.eps * diag[diag > 0].mean()
        self.factorizations += 1
        try:
            self._lu = sla.splu(
                (m + shift * sp.identity(m.shape[0])).tocsc(),
                permc_spec="MMD_AT_PLUS_A",
                options={"SymmetricMode": True},
            )
        except RuntimeError:  # exactly singular: keep the old factor (or none)
            self.failures += 1

    def __call__(self, q: np.ndarray) -> np.ndarray:
        return self._lu.solve(q.ravel()).reshape(q.shape)

    @property
    def ready(self) -> bool:
        return self._lu is not None


def preconditioned_lbfgs(
    start: fh.Packing, kind: str, eps: float, refresh: int, max_steps: int
) -> dict:
    """L-BFGS with forcehet's rules and the initial matrix gamma P^-1, from start to FTOL or
    max_steps."""
    box, radii = start.box, start.radii

    def evaluate(x):
        e = fh.evaluate(fh.Packing(x % box, radii, box))
        return float(e["energy"]), e["forces"], float(e["mean_contact_force"])

    precon = None if kind == "none" else Preconditioner(kind, eps)
    x = start.positions.copy()
    energy, force, mean_force = evaluate(x)
    evaluations, pairs, last_refresh, steps = 1, [], None, 0
    c0 = time.process_time()
    stopped = "steps"
    for steps in range(max_steps + 1):
        if steps == max_steps:
            break
        fmax = np.linalg.norm(force, axis=1).max()
        if mean_force > 0 and fmax <= FTOL * mean_force:
            stopped = "force"
            break
        if precon is not None and (last_refresh is None or steps - last_refresh >= refresh):
            precon.refresh(fh.Packing(x % box, radii, box))
            last_refresh = steps
        d = None
        if pairs:
            q, alphas = force.copy(), []
            for s, y, rho in reversed(pairs):
                alphas.append(rho * np.vdot(s, q))
                q -= alphas[-1] * y
            s_new, y_new, _ = pairs[-1]
            if precon is not None and precon.ready:
                r = precon(q)
                r *= np.vdot(s_new, y_new) / np.vdot(y_new, precon(y_new))
            else:
                r = q * (np.vdot(s_new, y_new) / np.vdot(y_new, y_new))
            for (s, y, rho), alpha in zip(pairs, reversed(alphas)):
                r += (alpha - rho * np.vdot(y, r)) * s
            if np.vdot(r, force) > 0:
                d = r
            else:  # not a descent direction: forget and restart
                pairs = []
        if d is None:
            d = INITIAL_STEP * force
        dmax = np.linalg.norm(d, axis=1).max()
        if dmax > MAX_MOVE:
            d *= MAX_MOVE / dmax
        step = 1.0
        for _ in range(MAX_BACKTRACKS + 1):
            trial = evaluate(x + step * d)
            evaluations += 1
            if np.isfinite(trial[0]) and trial[0] <= energy + 1e-12 * abs(energy):
                break
            step *= 0.5
            pairs = []
        else:
            stopped = "stalled"
            break
        s, y = step * d, force - trial[1]  # y = g_new - g_old with g = -F
        if np.vdot(s, y) > 0:
            pairs = [*pairs, (s, y, 1.0 / np.vdot(y, s))][-MEMORY:]
        x = x + s
        energy, force, mean_force = trial
    cpu = time.process_time() - c0
    final = fh.Packing(x % box, radii, box)
    return {
        "variant": kind if precon is None else f"{kind}:{eps:g}:{refresh}",
        "stopped_by": stopped,
        "steps": steps,
        "evaluations": evaluations,
        "factorizations": precon.factorizations if precon else 0,
        "failed_factorizations": precon.failures if precon else 0,
        "cpu_seconds": cpu,
        "energy": energy,
        "z_mean": contacts(final).z_mean,
        "max_force_ratio": float(np.linalg.norm(force, axis=1).max() / mean_force),
    }


def forcehet_lbfgs(start: fh.Packing) -> dict:
    c0 = time.process_time()
    r = fh.minimize(start, "lbfgs", ftol=FTOL, max_steps=10_000_000)
    return {
        "variant": "forcehet lbfgs",
        "stopped_by": r.stopped_by,
        "steps": int(r.steps),
        "evaluations": int(r.evaluations),
        "cpu_seconds": time.process_time() - c0,
        "energy": float(r.energy),
        "z_mean": contacts(r.packing).z_mean,
    }


def parse_variant(text: str) -> tuple[str, float, int]:
    kind, *rest = text.split(":")
    if kind == "none":
        return kind, 0.0, 0
    if kind not in ("stretch", "hessian") or len(rest) != 2:
        raise SystemExit(f"variant {text!r}: none, stretch:EPS:REFRESH or hessian:EPS:REFRESH")
    return kind, float(rest[0]), int(rest[1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--variants", nargs="+", default=["none", "stretch:1e-2:50"])
    ap.add_argument("--max-steps", type=int, default=100_000, help="per preconditioned run")
    ap.add_argument("--out", default=str(OUT / "preconditioned_lbfgs.json"))
    args = ap.parse_args()
    variants = [parse_variant(v) for v in args.variants]
    fh.set_num_threads(1)
    rows = []
    for seed in args.seeds:
        start = fh.random_packing(args.n, PHI, seed)
        for variant in [None, *variants]:
            if variant is None:
                row = forcehet_lbfgs(start)
            else:
                row = preconditioned_lbfgs(start, *variant, args.max_steps)
            row.update(n=args.n, seed=seed)
            rows.append(row)
            print(json.dumps(row), flush=True)
            _write(Path(args.out), {"n": args.n, "ftol": FTOL, "rows": rows})


def _write(out: Path, record: dict) -> None:
    """The rows so far, replacing the file whole (a killed run keeps its finished rows)."""
    out.parent.mkdir(exist_ok=True)
    record = {**record, "load": os.getloadavg(), "time_utc": time.asctime()}
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps(record, indent=1))
    tmp.replace(out)


if __name__ == "__main__":
    main()
