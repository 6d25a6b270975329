"""A cost model of the study's jobs: the CPU seconds a job will take, predicted from
configurations measured at smaller sizes, so that a reproduction says what it will cost before
anything runs (``forcehet reproduce --estimate``) and its progress bar counts predicted
seconds rather than configurations.

Each job falls into a class (the protocol, the regime of disorder, the relaxation path, the
removal steps, and whether it computes lowest modes; for a sedimented pile also its label,
whose collapse costs differ many times over within one regime).
Within a class the cost is modelled as a power law in the particle number, t = a N^alpha,
fitted in log-log to the measured (N, CPU s) points of that class (the calibration:
``costs.json`` beside this module, made by ``benchmarks/benchmark_costs.py`` from stores of
the smaller scales, each record of which keeps its CPU time). A class measured at one size
only scales linearly in N; a class never measured borrows the nearest class's law (the class
without its modes, then without its steps, then FALLBACK) and the estimate says so.
Predictions beyond the measured sizes are extrapolations: the estimate reports the largest N
each class was measured at. The seconds are the calibration machine's; the speed probe
(forcehet.study.speed_probe) converts the totals to the machine the estimate runs on.
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from forcehet.protocols.labels import WEAK_LABELS
from forcehet.study.plan import Job

CALIBRATION = Path(__file__).with_name("costs.json")
#: The class whose law stands in for a class without measurements.
FALLBACK = {
    "i-md-strong": "i-md-weak",
    "ii-md-strong": "ii-md-weak",
    "ii-md-weak": "i-md-weak",
    "sediment-strong": "sediment-weak",
    "sediment-weak-finish-fire": "sediment-weak",
    "sediment-strong-finish-fire": "sediment-strong",
    "sediment_amorphous-finish-fire": "sediment_amorphous",
}


def job_size(job: Job) -> int:
    """The number of particles N of a job (before any removal)."""
    p = job.params
    if "n" in p:
        return int(p["n"])
    cells = np.broadcast_to(np.asarray(p.get("cells", 1)), (3,))
    return 4 * int(np.prod(cells))


def job_class(job: Job) -> str:
    """The cost class of a job: protocol, regime and relaxation path, and "+modes" when it
    also computes lowest modes (which can cost more than the packing: the scales ask for 96
    modes at N = 2,048 and 256 at N = 16,384, so the class's law in N includes that growth)."""
    p = job.params
    modes = "+modes" if int(p.get("modes_k", 0) or 0) > 0 else ""
    if job.kind in ("vacancies", "bidisperse"):
        proto = "i" if job.kind == "vacancies" else "ii"
        regime = "weak" if p.get("label") in WEAK_LABELS else "strong"
        path = p.get("method", "default")
        path = "md" if path == "md" else "min"
        steps = int(p.get("steps", 1))
        finish = f"-finish-{p['finish']}" if p.get("finish") else ""
        return f"{proto}-{path}-{regime}" + (f"-steps{steps}" if steps > 1 else "") + finish + modes
    if job.kind == "amorphous":
        return ("A1" if float(p.get("phi", 0.0)) >= 0.70 else "A2") + modes
    if job.kind == "sediment":  # a diluted crystal's pile collapses for longer
        regime = "weak" if p.get("label") in WEAK_LABELS else "strong"
        # One label's piles, "@C11": within a regime the labels' piles differ in cost many
        # times over (docs/performance.md); an unmeasured label takes the regime's law.
        label = f"@{p['label']}" if p.get("label") else ""
        return f"sediment-{regime}" + _pile_relaxation(p) + label + modes
    if job.kind == "sediment_amorphous":
        return job.kind + _pile_relaxation(p) + modes
    if p.get("finish"):
        return f"{job.kind}-finish-{p['finish']}" + modes
    return job.kind + modes


def _pile_relaxation(p: dict) -> str:
    """The class suffix of a pile's relaxation when it is not the default damped MD: a
    minimiser from the start ("-by-fire"), another MD time step ("-dt0.2"), a finishing
    minimiser ("-finish-fire"); each costs differently."""
    out = ""
    if p.get("method") not in (None, "md"):
        out += f"-by-{p['method']}"
    if p.get("dt") is not None:
        out += f"-dt{float(p['dt']):g}"
    if p.get("finish"):
        out += f"-finish-{p['finish']}"
    return out


def load_probe_reference(path=CALIBRATION) -> dict | None:
    """The speed probe's record on the calibration's machine (forcehet.study.speed_probe):
    {"seconds": processor seconds, "how": how it was measured}, or None if the calibration
    has none."""
    path = Path(path)
    if not path.is_file():
        return None
    probe = json.loads(path.read_text()).get("probe")
    return dict(probe) if probe else None


def load_calibration(path=CALIBRATION) -> dict:
    """{class: [(N, cpu seconds), ...]} from a calibration file (empty if there is none)."""
    path = Path(path)
    if not path.is_file():
        return {}
    data = json.loads(path.read_text())
    return {k: [tuple(map(float, point)) for point in v] for k, v in data["classes"].items()}


def fit_law(points) -> tuple:
    """(a, alpha) of t = a N^alpha through the (N, t) points: least squares in log-log over
    distinct sizes (per-size medians), alpha = 1 when only one size was measured."""
    by_n = defaultdict(list)
    for n, t in points:
        if n > 0 and t > 0:
            by_n[n].append(t)
    if not by_n:
        raise ValueError("fit_law: no (N > 0, t > 0) point")
    ns = np.array(sorted(by_n), dtype=float)
    ts = np.array([np.median(by_n[n]) for n in sorted(by_n)])
    if ns.size == 1:
        return float(ts[0] / ns[0]), 1.0
    alpha, log_a = np.polyfit(np.log(ns), np.log(ts), 1)
    return float(np.exp(log_a)), float(alpha)


class CostModel:
    """Predicted CPU seconds of jobs from a calibration ({class: [(N, seconds), ...]})."""

    def __init__(self, calibration: dict | None = None):
        self.calibration = load_calibration() if calibration is None else dict(calibration)
        self.laws = {k: fit_law(v) for k, v in self.calibration.items() if v}

    def law(self, cls: str) -> tuple:
        """(a, alpha, source class) for a class (a fallback's when the class is unmeasured)."""
        # Unmeasured: the class without its modes, then without its removal steps, then
        # without its finishing minimiser, its MD time step or its pile minimiser, then the
        # FALLBACK chain, the first one measured.
        modes = "+modes" if cls.endswith("+modes") else ""
        base = cls.removesuffix("+modes")
        candidates = [cls]
        if "@" in base:  # one label's class: else the law of the class over all labels
            base = base.split("@")[0]
            candidates.append(base + modes)
        if modes and base in FALLBACK:  # the fallback's law with modes before without
            candidates.append(FALLBACK[base] + modes)
        candidates += [base, base.split("-steps")[0], base.split("-finish")[0]]
        candidates += [base.split("-dt")[0], base.split("-by-")[0]]
        seen = None
        for c in candidates:
            while c not in self.laws and c in FALLBACK:
                c = FALLBACK[c]
            if c in self.laws:
                seen = c
                break
        if seen is None:
            return 1e-4, 1.0, None  # no data at all: 0.1 ms per particle, marked unmeasured
        a, alpha = self.laws[seen]
        return a, alpha, seen

    def predict(self, job: Job) -> float:
        """CPU seconds of one job."""
        cls = job_class(job)
        a, alpha, source = self.law(cls)
        # a law borrowed from a single-step class: one minimisation per removal step
        borrowed = source is not None and "-steps" not in source
        factor = int(job.params.get("steps", 1)) if "-steps" in cls and borrowed else 1
        return float(a * job_size(job) ** alpha * factor)

    def estimate(self, jobs, workers: int = 1, speed_factor: float | None = None) -> dict:
        """Per class: jobs, N, seconds each (median), total; and the totals: CPU seconds and a
        wall-time bound on `workers` cores, max(total / workers, the longest job), all at the
        calibration machine's speed. With `speed_factor` (> 0, this machine's time over the
        calibration's: forcehet.study.speed_probe) also the two totals on this machine
        ("cpu_seconds_here", "wall_seconds_here")."""
        rows = defaultdict(lambda: {"jobs": 0, "n": set(), "seconds": []})
        for job in jobs:
            row = rows[job_class(job)]
            row["jobs"] += 1
            row["n"].add(job_size(job))
            row["seconds"].append(self.predict(job))
        table = {}
        for cls, row in sorted(rows.items()):
            _, alpha, source = self.law(cls)
            measured = [n for n, _ in self.calibration.get(source, [])] if source else []
            table[cls] = {
                "jobs": row["jobs"],
                "n": sorted(row["n"]),
                "seconds_each": float(np.median(row["seconds"])),
                "seconds": float(np.sum(row["seconds"])),
                "alpha": alpha,
                "law_from": source,
                "measured_up_to_n": int(max(measured)) if measured else None,
            }
        total = float(sum(r["seconds"] for r in table.values()))
        longest = max((max(r["seconds"]) for r in rows.values()), default=0.0)
        out = {
            "classes": table,
            "cpu_seconds": total,
            "workers": int(workers),
            "wall_seconds": max(total / max(1, workers), longest),
            "longest_job_seconds": float(longest),
        }
        if speed_factor is not None:
            if not 0 < speed_factor < np.inf:
                raise ValueError(f"speed_factor must be in (0, inf), got {speed_factor}")
            out["speed_factor"] = float(speed_factor)
            out["cpu_seconds_here"] = total * speed_factor
            out["wall_seconds_here"] = out["wall_seconds"] * speed_factor
        return out


def calibrate(stores) -> dict:
    """{class: [(N, cpu seconds), ...]} from the records of finished stores (their metadata
    keeps each job's kind, parameters and CPU time). A record whose relaxation ran out of
    steps is left out: its time is the bound's, not the job's."""
    from forcehet.store.results import Store

    out = defaultdict(list)
    for path in stores:
        with Store(path, mode="r") as store:
            for key in store.keys():
                meta = store.metadata_of(key)
                seconds = meta.get("cpu_time", meta.get("wall_time"))
                if seconds is None:
                    continue
                relaxation = store.relaxation_of(key) or {}
                if relaxation.get("stopped_by") in ("steps", "max_steps"):
                    continue
                job = Job(key, str(meta["kind"]), dict(meta.get("params") or {}))
                out[job_class(job)].append((job_size(job), float(seconds)))
    return dict(out)


def matched_times(here: dict, calibration: dict) -> list:
    """(class, N, the calibration's median CPU s, this machine's median CPU s) for every class
    and size that both {class: [(N, s), ...]} hold."""
    rows = []
    for cls, points in sorted(here.items()):
        for n in sorted({n for n, _ in points}):
            there = [t for m, t in calibration.get(cls, []) if m == n]
            if there:
                mine = [t for m, t in points if m == n]
                rows.append((cls, int(n), float(np.median(there)), float(np.median(mine))))
    return rows


def format_estimate(est: dict) -> str:
    """The estimate as a table for the terminal."""
    width = max([20, *(len(cls) for cls in est["classes"])])
    lines = [
        f"{'class':<{width}} {'jobs':>5} {'N':>16} {'each':>10} {'total':>10}  "
        "law (measured up to N)",
    ]
    for cls, r in est["classes"].items():
        ns = "/".join(str(n) for n in r["n"][:3])
        src = r["law_from"] or "unmeasured"
        src += f", N <= {r['measured_up_to_n']}" if r["measured_up_to_n"] else ""
        lines.append(
            f"{cls:<{width}} {r['jobs']:>5} {ns:>16} {_hms(r['seconds_each']):>10} "
            f"{_hms(r['seconds']):>10}  N^{r['alpha']:.2f} from {src}"
        )
    lines.append(
        f"total {_hms(est['cpu_seconds'])} CPU; on {est['workers']} worker(s) at least "
        f"{_hms(est['wall_seconds'])} (longest job {_hms(est['longest_job_seconds'])})"
        + (", at the calibration machine's speed" if "speed_factor" in est else "")
    )
    if "speed_factor" in est:
        lines.append(
            f"on this machine (the speed probe takes {est['speed_factor']:.2f}x the "
            f"calibration machine's time): total {_hms(est['cpu_seconds_here'])} CPU; on "
            f"{est['workers']} worker(s) at least {_hms(est['wall_seconds_here'])}"
        )
    return "\n".join(lines)


def _hms(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"
