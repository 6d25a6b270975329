"""The contact-network observables on protocol (i)'s C6 start at N = 240,640 (fcc 40^3
cells, 6 % vacancies, back to phi = 0.742): contact_angles (the core's angle histogram),
collinear_fraction and bond_order, best of 3 each, wall seconds, one line of JSON.

To compare two versions, run it alternately with each on PYTHONPATH, for example an
installed release and the checkout:
  python3 benchmarks/benchmark_observables.py
  PYTHONPATH=python python3 benchmarks/benchmark_observables.py
"""

from __future__ import annotations

import json
import time

import forcehet as fh
from _configs import vacancy_config
from forcehet import analysis


def best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def main() -> None:
    p = vacancy_config(40, 0.06, seed=0)
    c = fh.contacts(p)
    out = {"forcehet": fh.__file__, "n": p.n}
    out["contact_angles"] = best_of(lambda: analysis.contact_angles(c))
    out["collinear_fraction"] = best_of(lambda: analysis.collinear_fraction(c))
    out["bond_order"] = best_of(lambda: analysis.bond_order(p, c))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
