"""Figures of docs/tradeoffs.md from benchmarks/out/tradeoffs_part1.json (written by
benchmark_tradeoffs.py): for each configuration, the error of each observable against
wall time and against force evaluations, one curve per minimiser.

Run: python benchmarks/plot_tradeoffs.py [json ...]. Every tradeoffs_part1*.json in
benchmarks/out/ by default (their sweeps are merged). Writes docs/figures/tradeoffs_*.png.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

HERE = Path(__file__).resolve().parent
ERRORS = [
    ("err_z", "relative error of z"),
    ("ks_pf", "KS distance of P(f)"),
    ("err_pressure", "relative error of p"),
    ("err_energy", "relative error of E"),
]
COLORS = {"fire": "tab:blue", "cg": "tab:orange", "lbfgs": "tab:green"}
FLOOR = 1e-17  # zero errors are drawn at this floor on the log axis


def main():
    srcs = [Path(a) for a in sys.argv[1:]] or sorted((HERE / "out").glob("tradeoffs_part1*.json"))
    outdir = HERE.parent / "docs" / "figures"
    outdir.mkdir(parents=True, exist_ok=True)
    rows = [r for src in srcs for r in json.loads(src.read_text())["part1"]["sweep"]]
    labels = sorted(
        {r["label"] for r in rows}, key=lambda s: (s[0], int(s[1:]) if s[1:].isdigit() else 0)
    )
    for xkey, xname in (("wall_time", "wall time (s)"), ("evaluations", "force evaluations")):
        fig, axes = plt.subplots(
            len(ERRORS), len(labels), figsize=(3.2 * len(labels), 9), squeeze=False, sharex="col"
        )
        for col, label in enumerate(labels):
            for method in ("fire", "cg", "lbfgs"):
                sel = sorted(
                    (r for r in rows if r["label"] == label and r["method"] == method),
                    key=lambda r: r["ftol"],
                    reverse=True,
                )
                if not sel:
                    continue
                for row, (key, name) in enumerate(ERRORS):
                    ax = axes[row][col]
                    ax.loglog(
                        [r[xkey] for r in sel],
                        [max(r[key], FLOOR) for r in sel],
                        "o-",
                        color=COLORS[method],
                        ms=3,
                    )
                    if col == 0:
                        ax.set_ylabel(name)
            n = next(r["n"] for r in rows if r["label"] == label)
            axes[0][col].set_title(f"{label} (N = {n})")
            axes[-1][col].set_xlabel(xname)
        for method, color in COLORS.items():
            axes[0][0].plot([], [], "o-", color=color, label=method)
        axes[0][0].legend()
        fig.tight_layout()
        fig.savefig(outdir / f"tradeoffs_{xkey}.png", dpi=90)
        plt.close(fig)
        print(outdir / f"tradeoffs_{xkey}.png")


if __name__ == "__main__":
    main()
