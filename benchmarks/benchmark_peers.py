"""forcehet against LAMMPS and jax-md, side by side in one run.

Same configuration, either C6 (--config c6, the default: protocol (i), fcc 16^3 cells, 6%
vacancies, back to phi = 0.742, N = 15,401, as benchmarks/benchmark_core.py) or A2 (--config
a2: N uniformly random unit spheres at phi = 0.64, near jamming, --n 16384 by default; expect
minutes per run, so use --repeats 1 there), same potential V = k (d - r)^2 (k = 1, d = 1),
same stopping rule: max over particles of |F_i| <= force_tol (absolute, 1e-13 by default;
LAMMPS: `min_modify norm max`, etol = 0; jax-md: the same test in its while loop).

- LAMMPS (PyPI `lammps`): `pair_style harmonic/cut` (E = k (rc - r)^2 for r < rc, exactly
  the model; no table, so no interpolation error), `min_style fire` (FIRE 2.0, parameters
  set to forcehet's) and `min_style cg`, serial, neighbour skin = forcehet's DEFAULT_SKIN, rebuilt
  when needed (`neigh_modify delay 0 every 1 check yes`).
- jax-md on the CPU, 64-bit: `energy.soft_sphere_neighbor_list(alpha=2, epsilon=2,
  sigma=1)` (epsilon / alpha (1 - r / sigma)^alpha = (1 - r)^2), `minimize.fire_descent`
  (original FIRE; dt_start and dt_max as forcehet's, its other defaults), one jitted loop;
  compile time reported apart.
- Energies of the identical input (the unminimised configuration and forcehet's minimum)
  are compared with LAMMPS's to 1e-10 relative.

The PyPI lammps wheel links libmpi.so.12, which the PyPI `mpich` wheel provides under
sys.prefix/lib; it is preloaded here so that no LD_LIBRARY_PATH is needed.

forcehet and LAMMPS run interleaved, one run of each program per round, --repeats rounds
(default 7), in this one process; each program's time is its best run, with the median
kept too: this machine's timings scatter by 10-40% from run to run at these durations.
jax-md (4 s a run) follows with its own --jax-repeats runs.

Every final state is rechecked with fh.forces (the largest net force is reported per run).
pele (pele-python) is not on PyPI and is not built here; its FIRE is not part of this script.

Run: python benchmarks/benchmark_peers.py [--config c6|a2] [--n N] [--quick] [--repeats N]
[--skip-jax] [--skip-lammps]. Writes benchmarks/out/peers_<config>.json.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import re
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

import numpy as np

import forcehet as fh
from _configs import jamming_config, vacancy_config


def _version(pkg):
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


# ----------------------------------------------------------------------------- LAMMPS
def _load_lammps():
    for lib in Path(sys.prefix, "lib").glob("libmpi.so.12*"):
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
        break
    from lammps import lammps

    return lammps


class Lammps:
    """One LAMMPS instance holding the packing p (monodisperse, d = 1)."""

    def __init__(self, p: fh.Packing):
        lammps = _load_lammps()
        self.log = tempfile.NamedTemporaryFile(suffix=".lammps.log", delete=False).name
        self.lmp = lammps(cmdargs=["-log", self.log, "-screen", "none", "-nocite"])
        self.p = p
        d = 2.0 * float(p.radii[0])
        assert np.all(p.radii == p.radii[0]), "the LAMMPS set-up here is monodisperse"
        L = [float(v) for v in p.box]
        for c in (
            "units lj",
            "atom_style atomic",
            "atom_modify map array",
            "boundary p p p",
            f"region box block 0 {L[0]!r} 0 {L[1]!r} 0 {L[2]!r}",
            "create_box 1 box",
            "mass 1 1.0",
            "pair_style harmonic/cut",
            f"pair_coeff 1 1 1.0 {d!r}",
            f"neighbor {fh.DEFAULT_SKIN!r} bin",  # the same skin as forcehet
            "neigh_modify delay 0 every 1 check yes",
            "thermo_style custom step pe fmax fnorm",
            "thermo_modify norm no",  # after thermo_style, which resets it (lj: per atom)
        ):
            self.lmp.command(c)
        x = np.mod(p.positions, L)  # LAMMPS wants the atoms inside the box
        n = p.n
        self.lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, x.ravel().tolist())

    def set_positions(self, x):
        x = np.mod(np.asarray(x), self.p.box)
        n = self.lmp.extract_global("nlocal")
        pos = self.lmp.numpy.extract_atom("x")[:n]
        ids = self.lmp.numpy.extract_atom("id")[:n]
        pos[:] = x[ids - 1]

    def energy(self, x=None):
        if x is not None:
            self.set_positions(x)
        self.lmp.command("run 0 post no")
        return float(self.lmp.get_thermo("pe"))

    def positions(self):
        n = self.lmp.extract_global("nlocal")
        pos = np.array(self.lmp.numpy.extract_atom("x")[:n])
        ids = np.array(self.lmp.numpy.extract_atom("id")[:n])
        out = np.empty_like(pos)
        out[ids - 1] = pos
        return out

    def minimize(self, style: str, force_tol: float, max_iter: int = 1_000_000):
        self.set_positions(self.p.positions)
        self.lmp.command(f"min_style {style}")
        if style == "fire":  # forcehet's FIRE 2.0 parameters (minimize.hpp FireParams)
            fp = fh._core.FireParams()
            self.lmp.command(f"timestep {fp.dt_start!r}")  # LAMMPS: tmax, tmin in timesteps
            self.lmp.command(
                f"min_modify norm max integrator eulerimplicit tmax {fp.dt_max / fp.dt_start!r} "
                f"tmin {fp.dt_min / fp.dt_start!r} delaystep {fp.n_delay} dtgrow {fp.f_inc!r} "
                f"dtshrink {fp.f_dec!r} alpha0 {fp.alpha_start!r} alphashrink {fp.f_alpha!r} "
                "halfstepback yes initialdelay " + ("yes" if fp.initial_delay else "no")
            )
        else:
            self.lmp.command("min_modify norm max")
        Path(self.log).write_text("")
        self.lmp.command(f"log {self.log}")
        t0 = time.perf_counter()
        self.lmp.command(f"minimize 0.0 {force_tol!r} {max_iter} {10 * max_iter}")
        wall = time.perf_counter() - t0
        self.lmp.command("log none")
        text = Path(self.log).read_text()
        m = re.search(r"Iterations, force evaluations\s*=\s*(\d+)\s+(\d+)", text)
        stop = re.search(r"Stopping criterion\s*=\s*(.*)", text)
        return {
            "wall_time": wall,
            "steps": int(m.group(1)) if m else None,
            "evaluations": int(m.group(2)) if m else None,
            "stopping": stop.group(1).strip() if stop else None,
            "energy": float(self.lmp.get_thermo("pe")),
            "fmax_lammps": float(self.lmp.get_thermo("fmax")),
        }


def interleaved(runners: dict, repeats: int) -> dict:
    """Run every runner once per round, `repeats` rounds, so that a noisy spell of this
    shared machine falls on all programs alike; keep each one's fastest run, with all its
    times and their median."""
    runs = {name: [] for name in runners}
    for _ in range(repeats):
        for name, run in runners.items():
            runs[name].append(run())
            print(f"{name}: {runs[name][-1]['wall_time']:.3f} s", flush=True)
    out = {}
    for name, rs in runs.items():
        best = dict(min(rs, key=lambda r: r["wall_time"]))
        best["wall_times"] = [r["wall_time"] for r in rs]
        best["median_wall_time"] = float(np.median(best["wall_times"]))
        out[name] = best
    return out


def lammps_runners(p, force_tol, out) -> dict:
    """Energy agreement on identical input (into out), then one runner per min_style."""
    lmp = Lammps(p)
    e_fh, e_lmp = fh.energy(p), lmp.energy(p.positions)
    relaxed = fh.minimize(p, "cg", force_tol=force_tol).packing
    e_fh2, e_lmp2 = fh.energy(relaxed), lmp.energy(relaxed.positions)
    out["energy_agreement"] = {
        "start": {"forcehet": e_fh, "lammps": e_lmp, "relative": abs(e_fh - e_lmp) / e_fh},
        "minimum": {"forcehet": e_fh2, "lammps": e_lmp2, "relative": abs(e_fh2 - e_lmp2) / e_fh2},
    }

    def runner(style):
        def run():
            r = lmp.minimize(style, force_tol)
            # The stopping rule checked independently on LAMMPS's final positions.
            f = fh.forces(p.with_positions(lmp.positions()))
            r["fmax_forcehet"] = float(np.linalg.norm(f, axis=1).max())
            return r

        return run

    return {"lammps_fire": runner("fire"), "lammps_cg": runner("cg")}


# ----------------------------------------------------------------------------- jax-md
def run_jax(p, force_tol, out, max_steps, repeats):
    import jax

    jax.config.update("jax_enable_x64", True)
    jax.config.update("jax_platforms", "cpu")
    import jax.numpy as jnp
    from jax_md import energy, minimize, space

    box = jnp.asarray(p.box)
    disp, shift = space.periodic(box)
    neighbor_fn, energy_fn = energy.soft_sphere_neighbor_list(
        disp, box, sigma=1.0, epsilon=2.0, alpha=2.0, dr_threshold=0.1
    )
    x0 = jnp.asarray(np.mod(p.positions, p.box))
    nbrs = neighbor_fn.allocate(x0)
    e_jax = float(energy_fn(x0, nbrs))
    out["jax_energy_start"] = {
        "jax_md": e_jax,
        "forcehet": fh.energy(p),
        "relative": abs(e_jax - fh.energy(p)) / fh.energy(p),
    }
    fp = fh._core.FireParams()  # the same time steps as forcehet's FIRE
    init_fn, apply_fn = minimize.fire_descent(
        energy_fn, shift, dt_start=fp.dt_start, dt_max=fp.dt_max
    )

    def fmax(force):
        return jnp.max(jnp.sqrt(jnp.sum(force**2, axis=1)))

    @jax.jit
    def relax(x, nbrs, limit):
        state = init_fn(x, neighbor=nbrs)

        def cond(c):
            state, nbrs, i = c
            return (fmax(state.force) > force_tol) & (i < limit) & (nbrs.did_buffer_overflow == 0)

        def body(c):
            state, nbrs, i = c
            nbrs = nbrs.update(state.position)
            return apply_fn(state, neighbor=nbrs), nbrs, i + 1

        return jax.lax.while_loop(cond, body, (state, nbrs, 0))

    t0 = time.perf_counter()
    jax.block_until_ready(relax(x0, nbrs, 1))  # compile
    compile_time = time.perf_counter() - t0
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        state, nbrs2, steps = jax.block_until_ready(relax(x0, nbrs, max_steps))
        walls.append(time.perf_counter() - t0)
    wall = min(walls)
    x = np.asarray(state.position)
    f = fh.forces(p.with_positions(x))
    out["jax_fire"] = {
        "wall_time": wall,
        "wall_times": walls,
        "median_wall_time": float(np.median(walls)),
        "compile_time": compile_time,
        "steps": int(steps),
        "evaluations": int(steps) + 1,
        "overflow": bool(nbrs2.did_buffer_overflow),
        "energy": float(energy_fn(state.position, nbrs2)),
        "fmax_forcehet": float(np.linalg.norm(f, axis=1).max()),
        "converged": float(fmax(state.force)) <= force_tol,
    }
    print(f"jax-md fire: {out['jax_fire']}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--config", choices=("c6", "a2"), default="c6")
    ap.add_argument("--n", type=int, default=16384, help="particles of the a2 configuration")
    ap.add_argument("--quick", action="store_true", help="c6 with cells = 8 (N = 1,925)")
    ap.add_argument("--force-tol", type=float, default=1e-13)
    ap.add_argument("--skip-jax", action="store_true")
    ap.add_argument("--skip-lammps", action="store_true")
    ap.add_argument("--jax-max-steps", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=7, help="rounds of forcehet and LAMMPS")
    ap.add_argument("--jax-repeats", type=int, default=3, help="runs of jax-md")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    if args.out is None:
        args.out = str(Path(__file__).parent / "out" / f"peers_{args.config}.json")
    if args.config == "a2":
        p = jamming_config(args.n, seed=0)
    else:
        p = vacancy_config(8 if args.quick else 16, 0.06, seed=0)
    out = {
        "config": args.config,
        "n": p.n,
        "force_tol": args.force_tol,
        "repeats": args.repeats,
        "jax_repeats": args.jax_repeats,
        "load_average_start": os.getloadavg(),
        "versions": {
            "forcehet": fh.__version__,
            "lammps": _version("lammps"),
            "jax": _version("jax"),
            "jax-md": _version("jax-md"),
            "numpy": np.__version__,
        },
    }
    # forcehet's FIRE also with jax-md fire_descent's parameters (its n_min = 5 and
    # alpha_start = 0.1), for a like-for-like ratio; the step rules still differ (FIRE 2.0's
    # half step back and initial delay against the original FIRE).
    jax_like = {"n_delay": 5, "alpha_start": 0.1, "initial_delay": False}
    runners = {}
    for name, method, kw in (
        ("fire", "fire", {}),
        ("cg", "cg", {}),
        ("lbfgs", "lbfgs", {}),
        ("fire_jax_parameters", "fire", {"fire": jax_like}),
    ):

        def run(method=method, kw=kw):
            r = fh.minimize(p, method, force_tol=args.force_tol, **kw)
            return {
                "rechecked_max_force": float(np.linalg.norm(fh.forces(r.packing), axis=1).max()),
                "wall_time": r.wall_time,
                "steps": r.steps,
                "evaluations": r.evaluations,
                "energy": r.energy,
                "converged": r.converged,
                "max_force": r.max_force,
            }

        runners[f"forcehet_{name}"] = run
    if not args.skip_lammps:
        try:
            runners.update(lammps_runners(p, args.force_tol, out))
        except (ImportError, OSError) as exc:
            out["lammps_error"] = repr(exc)
    out.update(interleaved(runners, args.repeats))
    if not args.skip_jax:
        try:
            run_jax(p, args.force_tol, out, args.jax_max_steps, args.jax_repeats)
        except ImportError as exc:
            out["jax_error"] = repr(exc)
    ratios = {}
    for peer, ours in (
        ("lammps_fire", "forcehet_fire"),
        ("lammps_cg", "forcehet_cg"),
        ("jax_fire", "forcehet_fire"),
        ("jax_fire", "forcehet_fire_jax_parameters"),
    ):
        if peer in out:
            ratios[f"{peer} / {ours}"] = out[peer]["wall_time"] / out[ours]["wall_time"]
            ratios[f"{peer} / {ours}, medians"] = (
                out[peer]["median_wall_time"] / out[ours]["median_wall_time"]
            )
            if out[peer].get("evaluations"):
                ratios[f"{peer} / {ours} per evaluation"] = (
                    out[peer]["wall_time"] / out[peer]["evaluations"]
                ) / (out[ours]["wall_time"] / out[ours]["evaluations"])
    # Each tool's fastest minimiser to the same tolerance (jax-md offers FIRE only).
    best_ours = min(out[f"forcehet_{m}"]["wall_time"] for m in ("fire", "cg", "lbfgs"))
    for peer, keys in (("lammps", ("lammps_fire", "lammps_cg")), ("jax_md", ("jax_fire",))):
        times = [out[k]["wall_time"] for k in keys if k in out]
        if times:
            ratios[f"fastest {peer} / fastest forcehet"] = min(times) / best_ours
    out["ratios"] = ratios
    out["load_average_end"] = os.getloadavg()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1, default=float))
    print(json.dumps({"ratios": ratios, "energy": out.get("energy_agreement")}, indent=1))


if __name__ == "__main__":
    main()
