"""Threads inside one engine call (force loop, neighbour list, minimisers' vector work,
Hessian assembly).

The core splits every loop into fixed blocks of particles and adds the blocks' partial sums
in block order, so a result is bitwise the same on any number of threads. The count is, in
order: what :func:`set_num_threads` set; else the environment variable ``OMP_NUM_THREADS``
(read once, when the core first needs it); else the cores this process may run on.

Processes and threads share the cores: ``study.sweep`` gives each of its ``workers``
processes ``max(1, cores // workers)`` threads unless the count was chosen (by
``OMP_NUM_THREADS`` or :func:`set_num_threads`), see docs/performance.md.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from forcehet import _core
from forcehet._validate import integer

#: Largest thread count accepted.
MAX_THREADS = 1024


def set_num_threads(n: int | None) -> None:
    """Run the core's loops on n threads (1 <= n <= 1024), or with None return to the default
    (``OMP_NUM_THREADS``, else the cores this process may use). Results do not depend on it."""
    if n is None:
        _core.set_num_threads(0)
        return
    _core.set_num_threads(integer(n, "n", low=1, high=MAX_THREADS))


def get_num_threads() -> int:
    """Threads the core's loops use now."""
    return int(_core.get_num_threads())


def num_threads_chosen() -> bool:
    """True when the count was chosen, by :func:`set_num_threads` or ``OMP_NUM_THREADS``,
    rather than taken from the number of cores."""
    return bool(_core.num_threads_set()) or bool(os.environ.get("OMP_NUM_THREADS", "").strip())


def cores() -> int:
    """Cores this process may run on (its CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # not Linux
        return os.cpu_count() or 1


@contextlib.contextmanager
def num_threads(n: int | None) -> Iterator[None]:
    """Within the block, the core runs on n threads (None: the default); the previous
    setting is restored after."""
    before = int(_core.get_num_threads()) if _core.num_threads_set() else None
    set_num_threads(n)
    try:
        yield
    finally:
        set_num_threads(before)
