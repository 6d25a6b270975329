"""Cost of one Store.write and Store.read at the study's size: N = 16,384, ~100,000 contacts,
20 records already stored. Writes JSON to benchmarks/out/store[_LABEL].json.

Run: PYTHONPATH=python python3 benchmarks/benchmark_store.py [--repeat 10] [--label new]
(any forcehet on PYTHONPATH: the Store API is the same across store formats, so an older
checkout can be measured side by side with the same script).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import tempfile
import time

import numpy as np

import forcehet as fh
from forcehet.store import Store


def record(p, c, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    observables = {
        "z_mean": c.z_mean,
        "rattler_fraction": c.rattler_fraction,
        "p_f": {"edges": np.linspace(0, 5, 101), "density": rng.random(100)},
        "p_theta": {"edges": np.linspace(0, 180, 181), "density": rng.random(180)},
        "p_z": np.bincount(c.z, minlength=16),
        "pressure_per_particle": rng.random(p.n),
    }
    relaxation = {"converged": True, "steps": 12345, "energy": 1e-3, "method": "fire"}
    metadata = {"protocol": "vacancies", "parameters": {"label": "C6", "seed": seed}}
    return dict(
        packing=p, contacts=c, observables=observables, relaxation=relaxation, metadata=metadata
    )


def stored_bytes(path: str) -> int:
    """Bytes of the store: the file, plus its records folder when it has one."""
    total = os.path.getsize(path)
    folder = path + ".records"
    if os.path.isdir(folder):
        total += sum(e.stat().st_size for e in os.scandir(folder) if e.is_file())
    return total


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--existing", type=int, default=20)
    ap.add_argument("--label", default="", help="suffix of the output file name")
    args = ap.parse_args()
    p = fh.fcc(16)
    c = fh.contacts(p)
    out = {"n": p.n, "contacts": c.size, "existing": args.existing, "host": platform.node()}
    with tempfile.TemporaryDirectory(dir=os.getcwd()) as tmp:
        for durable in (True, False):
            path = os.path.join(tmp, f"study_{durable}.h5")
            with Store(path, durable=durable) as s:
                for k in range(args.existing):
                    s.write(f"vacancies/C6/seed{k}", **record(p, c, k))
                times = []
                for k in range(args.existing, args.existing + args.repeat):
                    rec = record(p, c, k)
                    t = time.perf_counter()
                    s.write(f"vacancies/C6/seed{k}", **rec)
                    times.append(time.perf_counter() - t)
                reads = []
                for k in range(args.existing, args.existing + args.repeat):
                    t = time.perf_counter()
                    s.read(f"vacancies/C6/seed{k}")
                    reads.append(time.perf_counter() - t)
                t = time.perf_counter()
                s.listing()
                listing_time = time.perf_counter() - t
                size = stored_bytes(path)
            key = "durable" if durable else "not_durable"
            out[key] = {
                "write_median_s": statistics.median(times),
                "write_min_s": min(times),
                "write_max_s": max(times),
                "read_median_s": statistics.median(reads),
                "listing_s": listing_time,
                "file_bytes": size,
                "bytes_per_record": size / (args.existing + args.repeat),
            }
    os.makedirs(os.path.join(os.path.dirname(__file__), "out"), exist_ok=True)
    name = f"store_{args.label}.json" if args.label else "store.json"
    with open(os.path.join(os.path.dirname(__file__), "out", name), "w") as f:
        json.dump(out, f, indent=2)
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
