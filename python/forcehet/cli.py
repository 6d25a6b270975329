"""The `forcehet` command line."""

from __future__ import annotations

import argparse
import sys


def _cmd_demo(args) -> int:
    from .demo import demo

    r = demo(cells=args.cells, fraction=args.fraction, seed=args.seed, method=args.method)
    print(f"fcc {args.cells}^3 cells, {r['removed']} of {r['n'] + r['removed']} removed "
          f"(seed {r['seed']}), back to phi = 0.742, {r['method']}: {r['stopped_by']} after "
          f"{r['steps']} steps, max |F| = {r['max_force']:.2e}, {r['wall_time']:.2f} s")
    print(f"z = {r['z_mean']:.4f}  delta z = {r['delta_z']:.4f}  "
          f"rattlers = {100 * r['rattler_fraction']:.2f}%")
    print(f"pressure = {r['pressure']:.6e}  energy/N = {r['energy_per_particle']:.6e}")
    q = "  ".join(f"{k}: {v:.3f}" for k, v in r["f_quantiles"].items())
    print(f"P(f), f = F/<F>: std {r['f_std']:.3f}; quantiles {q}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="forcehet", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="an fcc crystal with vacancies, minimised, summarised")
    d.add_argument("--cells", type=int, default=6)
    d.add_argument("--fraction", type=float, default=0.03)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--method", default="fire", choices=["fire", "cg"])
    d.set_defaults(func=_cmd_demo)
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as err:
        print(f"forcehet: error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
