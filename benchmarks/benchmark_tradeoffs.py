"""The speed / accuracy trade: wall time against the error of the observables.

Part 1 (protocol (i) at N = 16,384): C2, C6, C10 (fcc 16^3, a fraction 0.012, 0.06, 0.18
removed with default_rng(seed), back to phi = 0.742) and A1 (random_packing(16384, 0.742,
seed)); each minimised by FIRE, CG, L-BFGS and the MD quench from the same start to a max net force
force_tol = 1e-4 .. 1e-13 (absolute, k d0; as the core benchmark's "max net force of 1e-13").
The relative ftol = force_tol / <F> is recorded too (<F> is 9e-3 for C2 and 4e-2 for C6
after the compression back to phi = 0.742). A relative ftol far below the round-off floor
2 eps L / <F> (forces carry ~eps L of round-off, L ~ 25 the box) cannot be met, which is why
the sweep is in absolute force. The error of each run is measured
against the tightest run (force_tol = 1e-13) of the same method: z (backbone), number of
backbone contacts, P(f) (Kolmogorov-Smirnov distance of f = F / <F> over backbone
contacts), pressure, energy, and with --modes the lowest mode (forcehet.modes.modes(p,
k=1); one sparse solve per run, so off by default: the column is None then).
Then the neighbour-list skin is swept at the default ftol.

Part 2 (N = 2,000, or --part2-n, e.g. 16384): A2 (phi = 0.64, near jamming) and A1
(phi = 0.742): FIRE with a few parameter settings, CG and L-BFGS with a few memories, time
to the default ftol.

Run: python benchmarks/benchmark_tradeoffs.py [--quick] [--part 1|2|all]. Writes
benchmarks/out/tradeoffs.json and prints markdown tables for docs/tradeoffs.md.
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings
from pathlib import Path

import numpy as np

import forcehet as fh
from _configs import vacancy_config

FTOLS = [1e-4, 1e-6, 1e-8, 1e-10, 1e-11, 1e-12, 1e-13]  # force_tol, k d0
#: Step limits per method in the sweep: a run that hits one is recorded as not converged.
#: Compute the lowest mode of every run (--modes): one sparse shift-invert solve each.
WITH_MODES = False
#: Sweep the skin too (off with --no-skin).
WITH_SKIN = True
SWEEP_STEPS = {"fire": 60_000, "cg": 20_000, "lbfgs": 20_000, "md": 300_000}
#: Tighter limits (--short-steps), for a loaded machine: a run that needs more is slower than
#: any converged one anyway, and is recorded as not converged.
SHORT_STEPS = {"fire": 15_000, "cg": 5_000, "lbfgs": 5_000, "md": 60_000}
METHODS = ("fire", "cg", "lbfgs", "md")  # md: the quench (damped MD, forcehet.dynamics)
LABELS = {"C2": 0.012, "C6": 0.06, "C10": 0.18}
SKINS = [0.02, 0.05, 0.1, 0.2, 0.3, 0.5]


def configuration(label: str, cells: int, seed: int) -> fh.Packing:
    """Protocol (i) start for a C label, or A1 / A2 (random centres)."""
    if label in LABELS:
        return vacancy_config(cells, LABELS[label], seed=seed)
    phi = {"A1": 0.742, "A2": 0.64}[label]
    return fh.random_packing(4 * cells**3, phi, seed)


def ks_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sample Kolmogorov-Smirnov distance sup |F_a - F_b| (empirical CDFs)."""
    a, b = np.sort(a), np.sort(b)
    grid = np.concatenate([a, b])
    fa = np.searchsorted(a, grid, side="right") / a.size
    fb = np.searchsorted(b, grid, side="right") / b.size
    return float(np.max(np.abs(fa - fb)))


def lowest_mode(p: fh.Packing):
    """Lowest nonzero frequency (forcehet.modes), when WITH_MODES is set; None otherwise."""
    if not WITH_MODES:
        return None
    from forcehet.vibrations.normal_modes import modes

    try:
        return modes(p, k=1).lowest_frequency
    except RuntimeError as exc:  # a loose run may stop short of a minimum (a negative mode)
        print(f"  no lowest mode: {exc}", flush=True)
        return float("nan")


def observe(res) -> dict:
    c = fh.contacts(res.packing)
    b = c.backbone
    f = c.force[b]
    return {
        "wall_time": res.wall_time,
        "steps": res.steps,
        "evaluations": res.evaluations,
        "converged": res.converged,
        "z": c.z_mean,
        "contacts": int(np.count_nonzero(b)),
        "rattler_fraction": c.rattler_fraction,
        "pressure": res.pressure,
        "energy": res.energy,
        "small_overlaps": res.small_overlaps,
        "lowest_mode": lowest_mode(res.packing),
        "_f": f / f.mean() if f.size else f,
    }


def errors(run: dict, ref: dict) -> dict:
    def rel(key):
        return abs(run[key] - ref[key]) / abs(ref[key]) if ref[key] else abs(run[key])

    out = {
        "err_z": rel("z"),
        "err_contacts": abs(run["contacts"] - ref["contacts"]),
        "ks_pf": ks_distance(run["_f"], ref["_f"]) if run["_f"].size else 1.0,
        "err_pressure": rel("pressure"),
        "err_energy": rel("energy"),
        "err_lowest_mode": None,
    }
    if run["lowest_mode"] is not None and ref["lowest_mode"]:
        out["err_lowest_mode"] = abs(run["lowest_mode"] / ref["lowest_mode"] - 1.0)
    return out


def minimise(p, method, force_tol, max_steps, **kw):
    """Minimise to max |F_i| <= force_tol (absolute), or to the default relative ftol when
    force_tol is None."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", fh.ConvergenceWarning)
        if force_tol is None:
            return fh.minimize(p, method=method, max_steps=max_steps, **kw)
        return fh.minimize(p, method=method, force_tol=force_tol, max_steps=max_steps, **kw)


def knee(rows, ks=1e-3, pressure=1e-6, energy=1e-9):
    """Loosest force_tol at which the run, and every tighter one, has the backbone contact
    count exact, P(f) within KS distance `ks`, pressure and energy within the relative errors
    given, all against the tightest run."""
    ok = None
    for r in sorted(rows, key=lambda r: r["ftol"]):  # tight to loose
        good = (
            r["err_contacts"] == 0
            and r["ks_pf"] <= ks
            and r["err_pressure"] <= pressure
            and r["err_energy"] <= energy
        )
        if not good:
            break
        ok = r["ftol"]
    return ok


def part1(cells, labels, methods, ftols, seed, max_steps, save):
    out = {"sweep": [], "skin": [], "knees": {}}
    for label in labels:
        p = configuration(label, cells, seed)
        for method in methods:
            runs = {}
            for ftol in sorted(ftols):  # tightest first: it is the reference
                res = minimise(p, method, ftol, min(max_steps, SWEEP_STEPS[method]))
                runs[ftol] = observe(res)
                runs[ftol]["relative_ftol"] = ftol / res.mean_contact_force
                print(
                    f"{label} {method} ftol={ftol:g} t={runs[ftol]['wall_time']:.2f}s", flush=True
                )
            # Reference: the tightest run that converged (round-off may forbid 1e-13).
            done = [t for t in runs if runs[t]["converged"]]
            ref = runs[min(done)] if done else runs[min(ftols)]
            rows = []
            for ftol, run in runs.items():
                row = {"label": label, "n": p.n, "method": method, "force_tol": ftol, "ftol": ftol}
                row.update({k: v for k, v in run.items() if not k.startswith("_")})
                row.update(errors(run, ref))
                row["reference_force_tol"] = min(done) if done else None
                rows.append(row)
            out["sweep"].extend(rows)
            out["knees"][f"{label}/{method}"] = knee(rows)
        for skin in SKINS if WITH_SKIN else ():  # the skin at the default tolerance, CG
            res = minimise(p, "cg", None, max_steps, skin=skin)
            out["skin"].append(
                {
                    "label": label,
                    "skin": skin,
                    "wall_time": res.wall_time,
                    "list_builds": res.list_builds,
                    "evaluations": res.evaluations,
                    "energy": res.energy,
                    "converged": res.converged,
                }
            )
            print(f"{label} skin={skin} t={res.wall_time:.2f}s", flush=True)
        save(out)
    return out


VARIANTS = [
    ("fire", "fire default", {}),
    ("fire", "fire dt_max=1", {"fire": {"dt_max": 1.0}}),
    ("fire", "fire dt_max=0.25", {"fire": {"dt_max": 0.25}}),
    ("fire", "fire n_delay=5 alpha=0.1", {"fire": {"n_delay": 5, "alpha_start": 0.1}}),
    ("cg", "cg default", {}),
    ("cg", "cg line_tol=0.3", {"cg": {"line_tol": 0.3}}),
    ("lbfgs", "lbfgs m=5", {"lbfgs": {"memory": 5}}),
    ("lbfgs", "lbfgs m=10", {"lbfgs": {"memory": 10}}),
    ("lbfgs", "lbfgs m=20", {"lbfgs": {"memory": 20}}),
]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="N = 2,048 / 500 and fewer ftols")
    ap.add_argument("--part", default="all", choices=["1", "2", "all"])
    ap.add_argument("--labels", default="C2,C6,C10,A1")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--ftols", default=None, help="comma-separated force_tol list (part 1)")
    ap.add_argument("--seeds", type=int, default=1, help="realisations in part 2")
    ap.add_argument("--methods", default=",".join(METHODS), help="part 1 minimisers")
    ap.add_argument("--no-skin", action="store_true", help="skip the skin sweep (part 1)")
    ap.add_argument("--modes", action="store_true", help="lowest mode of every run (part 1)")
    ap.add_argument("--short-steps", action="store_true", help="SHORT_STEPS limits, part 1")
    ap.add_argument("--fire-steps", type=int, default=100_000, help="step limit, part 2")
    ap.add_argument("--part2-n", type=int, default=None, help="N in part 2 (2,000; 500 quick)")
    ap.add_argument("--part2-labels", default="A2,A1", help="part 2 configurations")
    ap.add_argument("--variants", default=None, help="comma-separated part 2 variant names")
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "tradeoffs.json"))
    args = ap.parse_args()
    out = {
        "forcehet": fh.__version__,
        "load_average_start": os.getloadavg(),
        "cpu_count": os.cpu_count(),
        "started": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)

    def save(part1_so_far=None):
        if part1_so_far is not None:
            out["part1"] = part1_so_far
        out["load_average_end"] = os.getloadavg()
        Path(args.out).write_text(json.dumps(out, indent=1, default=float))

    if args.part in ("1", "all"):
        cells = 8 if args.quick else 16
        ftols = FTOLS[::2] if args.quick else FTOLS
        if args.ftols:
            ftols = [float(t) for t in args.ftols.split(",")]
        labels = args.labels.split(",")
        global WITH_MODES, WITH_SKIN
        WITH_MODES, WITH_SKIN = args.modes, not args.no_skin
        if args.short_steps:
            SWEEP_STEPS.update(SHORT_STEPS)
        methods = args.methods.split(",")
        out["part1"] = part1(cells, labels, methods, ftols, args.seed, 300_000, save)
    if args.part in ("2", "all"):
        out["part2"] = part2(
            args.part2_n or (500 if args.quick else 2000),
            list(range(args.seed, args.seed + args.seeds)),
            fh.DEFAULT_FTOL,
            args.fire_steps,
            labels=args.part2_labels.split(","),
            variants=args.variants.split(",") if args.variants else None,
        )
    save()
    print_tables(out)


def part2(n, seeds, ftol, max_steps, labels=("A2", "A1"), variants=None):
    rows = []
    for label, phi in (("A2", 0.64), ("A1", 0.742)):
        if label not in labels:
            continue
        for seed in seeds:
            p = fh.random_packing(n, phi, seed)
            for method, name, kw in VARIANTS:
                if variants and name not in variants:
                    continue
                cpu0 = time.process_time()  # CPU time: robust where the load varies
                res = minimise(p, method, None, max_steps, **kw)
                cpu = time.process_time() - cpu0
                rows.append(
                    {
                        "cpu_time": cpu,
                        "label": label,
                        "n": p.n,
                        "seed": seed,
                        "variant": name,
                        "wall_time": res.wall_time,
                        "steps": res.steps,
                        "evaluations": res.evaluations,
                        "converged": res.converged,
                        "max_force": res.max_force,
                        "relative_force": res.max_force / res.mean_contact_force,
                        "energy": res.energy,
                        "pressure": res.pressure,
                        "z": fh.contacts(res.packing).z_mean,
                    }
                )
                print(
                    f"{label} seed={seed} {name}: {res.wall_time:.2f}s (cpu {cpu:.2f}s) "
                    f"{res.steps} steps conv={res.converged}",
                    flush=True,
                )
    return rows


def print_tables(out):
    if "part1" in out:
        print(
            "\n| config | method | force_tol | rel. ftol | time (s) | evals | err z "
            "| d contacts | KS P(f) | err p | err E | err omega_min |"
        )
        print("|---|---|---|---|---|---|---|---|---|---|---|---|")
        for r in out["part1"]["sweep"]:
            lm = "n/a" if r["err_lowest_mode"] is None else f"{r['err_lowest_mode']:.1e}"
            print(
                f"| {r['label']} | {r['method']} | {r['ftol']:.0e} | {r['relative_ftol']:.0e} "
                f"| {r['wall_time']:.2f} "
                f"| {r['evaluations']} | {r['err_z']:.1e} | {r['err_contacts']} "
                f"| {r['ks_pf']:.1e} | {r['err_pressure']:.1e} | {r['err_energy']:.1e} "
                f"| {lm} |"
            )
        print("\nknees:", json.dumps(out["part1"]["knees"]))
        print("\n| config | skin | time (s) | list builds | evals |")
        print("|---|---|---|---|---|")
        for r in out["part1"]["skin"]:
            print(
                f"| {r['label']} | {r['skin']} | {r['wall_time']:.2f} | {r['list_builds']} "
                f"| {r['evaluations']} |"
            )
    if "part2" in out:
        print("\n| config | seed | variant | time (s) | steps | evals | converged | z |")
        print("|---|---|---|---|---|---|---|---|")
        for r in out["part2"]:
            print(
                f"| {r['label']} | {r['seed']} | {r['variant']} | {r['wall_time']:.2f} "
                f"| {r['steps']} | {r['evaluations']} | {r['converged']} | {r['z']:.3f} |"
            )


if __name__ == "__main__":
    main()
