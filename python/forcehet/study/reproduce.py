"""`forcehet reproduce`: every configuration of the study, then all ten figures and the
summary, from one command. Re-running skips what the store already holds."""

from __future__ import annotations

import contextlib
import logging
import signal
import threading
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from forcehet import __version__
from forcehet.study.costs import CostModel, load_probe_reference
from forcehet.study.plan import jobs as plan_jobs
from forcehet.study.plan import scale as get_scale
from forcehet.study.plan import select
from forcehet.study.sweep import Terminated, run_jobs

log = logging.getLogger(__name__)

STORE_NAME = "study.h5"


def _plain(value):
    """A parameter as plain Python (tuples and arrays as lists, NumPy scalars as numbers), so
    that a job's parameters compare equal to the same parameters read back from a store."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def held(plan, store) -> list:
    """The jobs of plan whose records the store holds.

    Raises:
        StoreError: a record under a job's key was made with other parameters than the job
            asks for (a store of an earlier version of the scale, or of another scale): its
            key, what it holds and what the plan asks for. Skipping it would mix the two
            into one ensemble.
    """
    from forcehet.store.results import StoreError

    out = []
    for job in plan:
        if job.key not in store:
            continue
        stored = _plain(store.metadata_of(job.key).get("params", {}))
        wanted = _plain(dict(job.params))
        if stored != wanted:
            raise StoreError(
                f"{store.path}: {job.key} was made with {stored}, this plan asks for "
                f"{wanted}; write to another --out, or remove that record first"
            )
        out.append(job)
    return out


#: A run predicted to take longer than this (calibration CPU s) runs the speed probe first,
#: so that its progress bar credits running jobs at this machine's speed.
PROBE_ABOVE = 600.0


def _speed(total: float) -> float:
    """This machine's time over the calibration's (study.speed_probe) for a run of `total`
    predicted seconds; 1 for a short run or a calibration without the probe's reference."""
    factor = _probe_factor() if total >= PROBE_ABOVE else None
    if factor is None:
        return 1.0
    log.info("the speed probe takes %.2fx the calibration machine's time here", factor)
    return factor


def _probe_factor() -> float | None:
    """This machine's time over the calibration machine's, by the speed probe run now
    (about 1.5 s, study.speed_probe); None if the calibration holds no probe reference."""
    reference = load_probe_reference()
    if reference is None:
        return None
    from forcehet.study.speed_probe import speed_factor

    return speed_factor(float(reference["seconds"]))


def _progress(total: float, quiet: bool, desc: str):
    from tqdm import tqdm

    # The bar counts predicted CPU seconds (study.costs), so its rate and ETA follow the cost
    # model rather than treating a crystal quench and a sedimentation alike.
    return tqdm(
        total=total, desc=desc, disable=quiet, unit="cost-s", smoothing=0.1,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} predicted s [{elapsed}<{remaining}{postfix}]",
    )  # fmt: skip


class _RunningCredit:
    """Moves the progress bar while jobs run, not only when one ends.

    The bar counts predicted seconds (study.costs). A job still running is credited the wall
    time it has run, converted to the calibration machine's seconds by `speed` (this
    machine's time over the calibration's), up to CAP of its prediction; when it ends, the
    rest of its prediction is added. The running jobs are taken to be the first `slots`
    unfinished ones in the order they were handed out (a process pool starts them in that
    order); with no slots (a Dask cluster, whose schedule is its own) only ends count.
    """

    CAP = 0.95
    TICK = 2.0  # seconds between the bar's updates

    def __init__(self, bar, order: list, predicted: dict, slots: int, speed: float = 1.0):
        self.bar, self.predicted, self.speed = bar, predicted, max(float(speed), 1e-12)
        self.waiting = list(order)
        self.slots = max(0, int(slots))
        self.started: dict = {}
        self.credited: dict = {}
        self.lock = threading.Lock()
        self.stop = threading.Event()
        self._start_next(time.monotonic())
        self.thread = None
        if not getattr(bar, "disable", False):
            self.thread = threading.Thread(target=self._run, name="reproduce-progress", daemon=True)
            self.thread.start()

    def _start_next(self, now: float) -> None:
        while self.waiting and len(self.started) < self.slots:
            self.started[self.waiting.pop(0)] = now

    def _run(self) -> None:
        while not self.stop.wait(self.TICK):
            with self.lock:
                now = time.monotonic()
                for key, t0 in self.started.items():
                    due = min((now - t0) / self.speed, self.CAP * self.predicted[key])
                    step = due - self.credited.get(key, 0.0)
                    if step > 0:
                        self.credited[key] = due
                        self.bar.update(step)

    def finished(self, key: str) -> None:
        """Job `key` has ended: the rest of its prediction goes to the bar."""
        with self.lock:
            self.bar.update(self.predicted[key] - self.credited.pop(key, 0.0))
            self.bar.set_postfix_str(key)
            self.started.pop(key, None)
            if key in self.waiting:  # ended out of the assumed order
                self.waiting.remove(key)
            self._start_next(time.monotonic())

    def close(self) -> None:
        self.stop.set()
        if self.thread is not None:
            self.thread.join()


class Interrupted(BaseException):
    """A reproduction stopped by SIGINT or SIGTERM; what was stored is kept.

    Attributes: signum (the signal), stored and total (configurations of the plan in the store
    and in the plan), path (the store), drawing (stopped while drawing the figures).
    """

    def __init__(self, signum: int, stored: int, total: int, path, drawing: bool = False):
        self.signum, self.stored, self.total, self.path = signum, stored, total, Path(path)
        self.drawing = drawing
        if drawing:
            msg = (
                f"interrupted while drawing: {stored} of {total} configurations stored in "
                f"{path}; forcehet figures {path} draws them"
            )
        else:
            msg = (
                f"interrupted: {stored} of {total} configurations stored in {path}; "
                "run again to continue"
            )
        super().__init__(msg)


class WriteFailed(ValueError):
    """A record could not be written (full disk, permissions, a damaged store): the run
    stopped at once; what was stored before is kept."""


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


def _root_cause(err: BaseException) -> BaseException:
    """The first OSError or ValueError down the chain of causes (HDF5 wraps an OSError of its
    file driver in SystemErrors), else err itself."""
    seen, e = set(), err
    found = None
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        if isinstance(e, (OSError, ValueError)):
            found = e
        e = e.__cause__ or e.__context__
    return found if found is not None else err


@contextlib.contextmanager
def _signals_deferred():
    """SIGINT and SIGTERM received within the block act at its end (a record is stored whole
    and counted, or not at all)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got = []
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    for s in old:
        signal.signal(s, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if got:
            signal.raise_signal(got[0])  # now, with the handler that was in force


def run_order(s, todo: list, predicted: dict) -> list:
    """The order to hand the jobs `todo` of scale s to the workers: longest first by the
    predicted cost, so that the pool does not end waiting on one slow job; a scale whose
    plan is in priority order (the paths scale) keeps it, so that a run cut short holds the
    most important jobs."""
    if getattr(s, "priority_order", False):
        return list(todo)
    return sorted(todo, key=lambda j: predicted[j.key], reverse=True)


def compute(
    store_path: Path,
    scale_name: str,
    *,
    workers: int = 1,
    scheduler=None,
    quiet: bool = False,
    only=None,
) -> int:
    """Run the jobs of the scale that the store does not hold yet; returns how many ran.

    Raises:
        Interrupted: SIGINT (KeyboardInterrupt) or SIGTERM (:class:`Terminated`, with
            :func:`forcehet.study.sweep.raise_on_sigterm`) stopped the run: jobs not started
            are cancelled, running workers terminated, every record written is kept.
        WriteFailed: a record could not be written; the run stopped at once.
        StoreError: the store cannot be opened (before anything is computed).
    """
    from forcehet.store.results import Store

    plan = plan_jobs(get_scale(scale_name))
    if only is not None:
        plan = select(plan, only)
    with Store(store_path, mode="a") as store:
        done_keys = {j.key for j in held(plan, store)}
        todo = [j for j in plan if j.key not in done_keys]
        before = len(plan) - len(todo)
        costs = CostModel()
        predicted = {j.key: costs.predict(j) for j in todo}
        todo = run_order(get_scale(scale_name), todo, predicted)
        total = sum(predicted.values())
        speed = _speed(total) if not quiet else 1.0
        log.info(
            "%d configurations to compute, about %.0f CPU s by the cost model%s",
            len(todo),
            total,
            f" ({total * speed:.0f} s at this machine's speed)" if speed != 1.0 else "",
        )
        bar = _progress(total, quiet, f"reproduce {scale_name}")
        running = _RunningCredit(
            bar,
            [j.key for j in todo],
            predicted,
            slots=0 if scheduler is not None else min(workers, len(todo)),
            speed=speed,
        )
        done = 0
        try:
            with contextlib.closing(
                run_jobs(todo, workers=workers, scheduler=scheduler)
            ) as results:
                for job, rec in results:
                    try:
                        with _signals_deferred():
                            store.write(
                                job.key,
                                packing=rec["packing"],
                                contacts=rec["contacts"],
                                observables=rec["observables"],
                                relaxation=rec["relaxation"],
                                metadata={**rec["metadata"], "scale": scale_name},
                            )
                            # counted inside the block: a signal deferred by it acts after
                            # the record is both stored and counted
                            done += 1
                    except Exception as err:
                        raise WriteFailed(
                            f"{store_path}: cannot store {job.key}: "
                            f"{_one_line(_root_cause(err))}; "
                            f"{before + done} of {len(plan)} configurations stored, the run "
                            "stopped"
                        ) from err
                    running.finished(job.key)
        except (KeyboardInterrupt, Terminated) as stop:
            signum = getattr(stop, "signum", signal.SIGINT)
            raise Interrupted(signum, before + done, len(plan), store_path) from None
        finally:
            running.close()
            bar.close()
    return done


def draw(store_path: Path, out: Path, header: dict, figures=None) -> dict:
    """The figures named (None: every one, figures.FIGURES) and the summary from the store
    alone; "skipped" in the result lists the figures named that the store has no data for."""
    from forcehet.figures import draw_all
    from forcehet.store.results import Store
    from forcehet.study import summary

    with Store(store_path, mode="r") as store:
        drawn = draw_all(store, out / "figures", only=figures)
        header = {**header, "configurations": len(list(store.keys()))}
        s = summary.write(drawn["data"], drawn["fits"], out, header)
    s["figures"] = [str(p) for p in drawn["paths"]]
    s["skipped"] = drawn["skipped"]
    return s


def reproduce(
    scale_name: str, out, *, workers: int = 1, scheduler=None, quiet: bool = False, only=None
) -> dict:
    """Compute what is missing, then draw. Returns the summary dict.

    only: key prefixes of whole segments (e.g. ["iii/C2", "fig8"], plan.key_matches): run
    only the scale's jobs under them (ValueError naming a prefix that matches none); None:
    every job. Then the scale's figures are drawn; "skipped" lists those the store has no
    data for."""
    out = Path(out)
    if only is not None:
        only = [str(p) for p in only]
        select(plan_jobs(get_scale(scale_name)), only)  # refuse a bad prefix before any work
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    n = compute(
        out / STORE_NAME,
        scale_name,
        workers=workers,
        scheduler=scheduler,
        quiet=quiet,
        only=only,
    )
    header = {
        "scale": scale_name,
        "version": __version__,
        "computed_now": n,
        "time": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "wall_time": time.perf_counter() - t0,
        "workers": workers,
        "only": only,
    }
    try:
        return draw(out / STORE_NAME, out, header, get_scale(scale_name).figures)
    except (KeyboardInterrupt, Terminated) as stop:
        total = len(plan_jobs(get_scale(scale_name)))
        signum = getattr(stop, "signum", signal.SIGINT)
        raise Interrupted(signum, total, total, out / STORE_NAME, drawing=True) from None


def estimate(
    scale_name: str, store_path=None, *, workers: int = 1, only=None, probe: bool = True
) -> dict:
    """The cost model's prediction for the jobs of a scale (those under the key prefixes
    `only`, if given: plan.select) that the store (if given and present) does not hold
    yet, before anything runs (study.costs.CostModel.estimate). With `probe` and a
    calibration that holds the speed probe's reference time, the probe runs here (about 1.5
    s, study.speed_probe) and the totals are also given at this machine's speed."""
    from forcehet.store.results import Store

    plan = plan_jobs(get_scale(scale_name))
    if only is not None:
        plan = select(plan, only)
    if store_path is not None and Path(store_path).exists():
        with Store(store_path, mode="r") as store:
            done_keys = {j.key for j in held(plan, store)}
        plan = [j for j in plan if j.key not in done_keys]
    factor = _probe_factor() if probe else None
    return CostModel().estimate(plan, workers=workers, speed_factor=factor)
