"""The neighbour-list skin of hot MD (the glass's and the melted crystal's Langevin runs):
time per step and list builds per step against the skin, from one hot state.

    PYTHONPATH=python python3 benchmarks/benchmark_hot_skin.py [--n 16384] [--phi 0.742]
        [--temperature 0.05] [--skins 0.2 0.3 0.4 0.5 0.7] [--steps 300] [--pairs 6]

The start is random_packing(n, phi, seed 0) run hot for --warm steps with the protocols' skin
(heat_quench.HOT_SKIN); from that state (positions and velocities) each skin runs --steps
Langevin steps (the protocols' bath damping, noise seed 1), the skins taking turns within one
process --pairs times, so that a host whose speed drifts over minutes slows every skin of a
round alike. Reported per skin: list builds per step, the median time per step, and the
median over the rounds of its time over HOT_SKIN's in the same round. One thread
(forcehet.set_num_threads(1)) unless --threads. Writes benchmarks/out/hot_skin.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import forcehet as fh
from forcehet.protocols.heat_quench import BATH_DAMPING, HOT_SKIN
from forcehet.relax.md import maxwell_boltzmann, run_md
from forcehet.system.model import Model

OUT = Path(__file__).resolve().parent / "out"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=16384)
    ap.add_argument("--phi", type=float, default=0.742)
    ap.add_argument("--temperature", type=float, default=0.05)
    ap.add_argument("--skins", type=float, nargs="+", default=[0.2, 0.3, 0.4, 0.5, 0.7])
    ap.add_argument("--warm", type=int, default=500)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=OUT / "hot_skin.json")
    a = ap.parse_args()
    skins = sorted(set(a.skins) | {HOT_SKIN})
    fh.set_num_threads(a.threads)
    model = Model()
    t = a.temperature
    start = fh.random_packing(a.n, a.phi, 0)
    hot = run_md(
        start,
        a.warm,
        damping=BATH_DAMPING,
        temperature=t,
        seed=1,
        velocities=maxwell_boltzmann(a.n, t, 2),
        model=model.replace(skin=HOT_SKIN),
    )
    per_step = {s: [] for s in skins}
    builds = {}
    for _ in range(a.pairs):
        for skin in skins:
            t0 = time.perf_counter()
            r = run_md(
                hot.packing,
                a.steps,
                damping=BATH_DAMPING,
                temperature=t,
                seed=1,
                velocities=hot.velocities,
                model=model.replace(skin=skin),
            )
            per_step[skin].append((time.perf_counter() - t0) / a.steps)
            builds[skin] = r.list_builds
    rows = []
    for skin in skins:
        ratio = [x / y for x, y in zip(per_step[skin], per_step[HOT_SKIN], strict=True)]
        rows.append(
            {
                "skin": skin,
                "builds_per_step": builds[skin] / a.steps,
                "ms_per_step_median": 1e3 * statistics.median(per_step[skin]),
                "ms_per_step": [1e3 * x for x in per_step[skin]],
                "over_hot_skin_median": statistics.median(ratio),
                "over_hot_skin": ratio,
            }
        )
    out = {"args": {k: str(v) for k, v in vars(a).items()}, "hot_skin": HOT_SKIN, "rows": rows}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1))
    print(f"N = {a.n}, phi = {a.phi}, T = {t}, {a.steps} steps, {a.pairs} rounds")
    print(f"\n| skin (d0) | list builds per step | ms per step, median | over skin {HOT_SKIN} |")
    print("| --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['skin']} | {r['builds_per_step']:.3f} | {r['ms_per_step_median']:.3f} "
            f"| {r['over_hot_skin_median']:.3f} [{min(r['over_hot_skin']):.3f}, "
            f"{max(r['over_hot_skin']):.3f}] |"
        )


if __name__ == "__main__":
    main()
