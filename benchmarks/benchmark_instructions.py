"""Instructions, not seconds: FIRE on a protocol (i) C6 start (fcc c^3 cells, 6 % vacancies,
back to phi = 0.742) counted by valgrind's callgrind on 1 and on 2 threads, split by the part
of the core that ran them.

On a shared machine whose speed drifts by tens of per cent within minutes, a change of a few
per cent in the threaded loop cannot be timed; instruction counts are the same from one run to
the next whatever else the host does. Under valgrind the threads run one at a time, so the
caller takes most of the work (the pool lets a thread take what the other has left), but
every instruction of the threaded path is counted, on whichever thread it ran: the counts of
the two runs say how much more work two threads do than one, not how long they take (cache
misses, waits and the host's share of each core are not in them).

Needs valgrind (Debian's package) and a core with symbols: pybind11 strips a Release build,
so build one with debug information at the same optimisation, from the repository root:
  cmake -S . -B build/symbols -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \\
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O3 -DNDEBUG -g" -DFORCEHET_INPLACE=ON \\
    -Dpybind11_DIR=$(python3 -m pybind11 --cmakedir) && cmake --build build/symbols

Run: PYTHONPATH=python python3 benchmarks/benchmark_instructions.py [--cells 24] [--threads 1,2]
(about 2 minutes per thread count at c = 24). Writes benchmarks/out/instructions.json.
"""

from __future__ import annotations

import argparse
import collections
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: The parts the counts are split into, by the function (innermost, as callgrind names it)
#: that ran the instruction; the first match wins.
PARTS = [
    ("force loop", ("pair_forces",)),
    ("pool (hand-over, waits)", ("run_blocks", "Pool", "forcehet::detail::worker")),
    ("list build and span plan", ("NeighborList", "for_tasks")),
    ("FIRE update pass", ("fire_update", "FireMethod")),
    ("FIRE sums pass", ("fire_sums", "FireSums")),
]


def child(cells: int, threads: int) -> None:
    """The run that valgrind counts: FIRE to max |F_i| <= 1e-13 on `threads` threads."""
    sys.path.insert(0, str(HERE))
    import forcehet as fh
    from _configs import vacancy_config

    fh.set_num_threads(threads)
    r = fh.minimize(vacancy_config(cells, 0.06, seed=0), "fire", force_tol=1e-13)
    print(json.dumps({"evaluations": int(r.evaluations), "energy": float(r.energy)}))


def part_of(function: str) -> str | None:
    for name, keys in PARTS:
        if any(k in function for k in keys):
            return name
    return None


def counts(files: list[str]) -> dict:
    """Instructions per part, summed over the threads' output files."""
    out: collections.Counter = collections.Counter()
    line = re.compile(r"\s*([\d,]+)\s+\([^)]*\)\s+(\S+?):(.*)$")
    for f in files:
        text = subprocess.run(
            ["callgrind_annotate", "--threshold=100", f], capture_output=True, text=True, check=True
        ).stdout
        for row in text.splitlines():
            m = line.match(row)
            if not m:
                continue
            n = int(m.group(1).replace(",", ""))
            part = part_of(m.group(3)) if "forcehet" in m.group(3) else None
            out[part or ("other forcehet" if "forcehet" in m.group(3) else "outside forcehet")] += n
    return dict(out)


def measure(cells: int, threads: int) -> dict:
    work = tempfile.mkdtemp(prefix="forcehet-callgrind-")
    try:
        run = subprocess.run(
            [
                "valgrind",
                "--tool=callgrind",
                "--separate-threads=yes",
                f"--callgrind-out-file={work}/cg.%p",
                # The interpreter itself: a launcher script (pyenv's shim) would be counted instead.
                os.path.realpath(sys.executable),
                __file__,
                "--child",
                str(cells),
                str(threads),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        result = json.loads(run.stdout.strip().splitlines()[-1])
        result.update(threads=threads, cells=cells, parts=counts(glob.glob(f"{work}/cg.*-*")))
        return result
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cells", type=int, default=24)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--child", nargs=2, type=int, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=str(HERE / "out" / "instructions.json"))
    a = ap.parse_args()
    if a.child:
        child(*a.child)
        return
    if shutil.which("valgrind") is None:
        raise SystemExit("valgrind is needed: apt-get install valgrind")
    import forcehet as fh

    if (
        "debug"
        not in subprocess.run(
            ["readelf", "-S", fh._core.__file__], capture_output=True, text=True
        ).stdout
    ):
        raise SystemExit(
            f"{fh._core.__file__} has no symbols: build it as this script's docstring says"
        )
    runs = [measure(a.cells, int(t)) for t in a.threads.split(",")]
    if len({(r["evaluations"], r["energy"]) for r in runs}) != 1:
        raise SystemExit(f"the runs differ: {runs}")
    names = [p for p, _ in PARTS] + ["other forcehet"]
    print(f"FIRE on C6, c = {a.cells}, {runs[0]['evaluations']} evaluations; instructions (1e6)")
    print(f"{'part':<28}" + "".join(f"{r['threads']:>10} thr" for r in runs) + "   ratio")
    for name in names:
        row = [r["parts"].get(name, 0) for r in runs]
        ratio = f"{row[-1] / row[0]:8.4f}" if row[0] else "       -"
        print(f"{name:<28}" + "".join(f"{v / 1e6:>14,.1f}" for v in row) + ratio)
    total = [sum(r["parts"].get(n, 0) for n in names) for r in runs]
    print(
        f"{'forcehet in all':<28}"
        + "".join(f"{v / 1e6:>14,.1f}" for v in total)
        + f"{total[-1] / total[0]:8.4f}"
    )
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(runs, indent=1))


if __name__ == "__main__":
    main()
