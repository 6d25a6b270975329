"""`forcehet reproduce`: every configuration of the study, then all ten figures and the
summary, from one command. Re-running skips what the store already holds."""

from __future__ import annotations

import logging
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from forcehet import __version__
from forcehet.study.plan import jobs as plan_jobs
from forcehet.study.plan import scale as get_scale
from forcehet.study.sweep import run_jobs

log = logging.getLogger(__name__)

STORE_NAME = "study.h5"


def _progress(total: int, quiet: bool, desc: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=quiet, unit="config", smoothing=0.1)


#: Rough relative cost per particle of a job kind (measured on the quick scale): the dynamics
#: runs and the amorphous packings near jamming take far longer than a crystal quench.
_KIND_COST = {
    "sediment_amorphous": 40.0,
    "sediment": 10.0,
    "glass": 10.0,
    "melted_crystal": 10.0,
    "amorphous": 5.0,
}


def _cost_estimate(job) -> float:
    p = job.params
    cells = p.get("cells", 1)
    n = p.get("n") or 4 * int(np.prod(np.broadcast_to(cells, (3,))))
    return _KIND_COST.get(job.kind, 1.0) * n


def compute(
    store_path: Path,
    scale_name: str,
    *,
    workers: int = 1,
    scheduler=None,
    quiet: bool = False,
    only=None,
) -> int:
    """Run the jobs of the scale that the store does not hold yet; returns how many ran."""
    from forcehet.store.results import Store

    todo = plan_jobs(get_scale(scale_name))
    if only:
        todo = [j for j in todo if any(j.key.startswith(p) for p in only)]
    with Store(store_path, mode="a") as store:
        todo = [j for j in todo if j.key not in store]
    # Longest first, so that the pool does not end waiting on one slow job.
    todo.sort(key=_cost_estimate, reverse=True)
    log.info("%d configurations to compute", len(todo))
    bar = _progress(len(todo), quiet, f"reproduce {scale_name}")
    done = 0
    for job, rec in run_jobs(todo, workers=workers, scheduler=scheduler):
        with Store(store_path, mode="a") as store:
            store.write(
                job.key,
                packing=rec["packing"],
                contacts=rec["contacts"],
                observables=rec["observables"],
                relaxation=rec["relaxation"],
                metadata={**rec["metadata"], "scale": scale_name},
            )
        done += 1
        bar.update(1)
        bar.set_postfix_str(job.key)
    bar.close()
    return done


def draw(store_path: Path, out: Path, header: dict) -> dict:
    """All figures and the summary from the store alone."""
    from forcehet.figures import draw_all
    from forcehet.store.results import Store
    from forcehet.study import summary

    with Store(store_path, mode="r") as store:
        drawn = draw_all(store, out / "figures")
        header = {**header, "configurations": len(list(store.keys()))}
        s = summary.write(drawn["data"], drawn["fits"], out, header)
    s["figures"] = [str(p) for p in drawn["paths"]]
    s["skipped"] = drawn["skipped"]
    return s


def reproduce(
    scale_name: str, out, *, workers: int = 1, scheduler=None, quiet: bool = False
) -> dict:
    """Compute what is missing, then draw. Returns the summary dict."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    n = compute(out / STORE_NAME, scale_name, workers=workers, scheduler=scheduler, quiet=quiet)
    header = {
        "scale": scale_name,
        "version": __version__,
        "computed_now": n,
        "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "wall_time": time.perf_counter() - t0,
        "workers": workers,
    }
    return draw(out / STORE_NAME, out, header)
