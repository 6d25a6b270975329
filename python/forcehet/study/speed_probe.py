"""How fast this machine runs the study's work, against the machine the cost model was
calibrated on.

The cost model (forcehet.study.costs) predicts processor seconds as they were measured on the
calibration's machine; on another machine the same jobs take longer or shorter by a factor
that one short, fixed piece of work measures well enough: the probe. It runs PROBE_STEPS
steps of damped MD (the study's quench, one thread) on a crystal of PROBE_CELLS^3 fcc cells
with PROBE_FRACTION of its particles removed by the seeded removal rule and compressed back
to phi = 0.742, which rearranges the way protocol (i) does. Damped MD is most of the paper
scale's cost, and the size is past the processor's caches, as the study's sizes are. The
work is the same every time (a fixed number of steps, no convergence test), so its processor
time is a measure of the machine alone.

The calibration stores the probe's time on its machine (``costs.json``, key "probe"); the
estimate divides this machine's time by it (speed_factor) and scales its prediction.
"""

from __future__ import annotations

import math
import time

import numpy as np

from forcehet.protocols.selection import select_fraction
from forcehet.relax.md import DEFAULT_DAMPING, run_md
from forcehet.system.lattice import fcc
from forcehet.system.threads import num_threads

#: fcc cells per axis of the probe's crystal (N = 4 PROBE_CELLS^3 = 16,384 before removal).
PROBE_CELLS = 16
#: Fraction of the crystal's particles removed (protocol (i)'s label C6) and its seed.
PROBE_FRACTION = 0.06
PROBE_SEED = 0
#: Damped-MD steps the probe runs.
PROBE_STEPS = 150
#: Repeats of the probe; the least time counts (it is the one least disturbed).
PROBE_REPEATS = 5


def probe_packing():
    """The probe's start: the diluted crystal compressed back to phi = 0.742 (not relaxed)."""
    crystal = fcc(PROBE_CELLS, phi=0.742)
    keep = np.ones(crystal.n, dtype=bool)
    keep[select_fraction(crystal.n, PROBE_FRACTION, PROBE_SEED)] = False
    return crystal.subset(keep).with_phi(0.742)


def probe_seconds(repeats: int = PROBE_REPEATS) -> float:
    """Processor seconds of the probe on this machine, on one thread: the least of `repeats`
    (>= 1) runs."""
    if int(repeats) < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    start = probe_packing()
    best = float("inf")
    with num_threads(1):
        for _ in range(int(repeats)):
            t0 = time.process_time()
            run_md(start, PROBE_STEPS, damping=DEFAULT_DAMPING)
            best = min(best, time.process_time() - t0)
    return best


def speed_factor(reference_seconds: float, seconds: float | None = None) -> float:
    """How many times longer this machine takes than the calibration's: the probe's time
    here (`seconds`; None: measured now) over its time there (`reference_seconds` > 0)."""
    if not 0 < reference_seconds < math.inf:
        raise ValueError(f"reference_seconds must be in (0, inf), got {reference_seconds}")
    here = probe_seconds() if seconds is None else float(seconds)
    if not 0 < here < math.inf:
        raise ValueError(f"seconds must be in (0, inf), got {seconds}")
    return here / float(reference_seconds)
