"""The cost model of the study's jobs and `reproduce --estimate`."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from forcehet.study.costs import (
    CostModel,
    fit_law,
    format_estimate,
    job_class,
    job_size,
    load_calibration,
    load_probe_reference,
    matched_times,
)
from forcehet.study.plan import Job, jobs, scale


def test_power_law_fit_recovers_the_exponent():
    n = np.array([100.0, 1000.0, 10000.0])
    a, alpha = fit_law(list(zip(n, 3e-4 * n**1.5)))
    assert alpha == pytest.approx(1.5, rel=1e-12) and a == pytest.approx(3e-4, rel=1e-10)
    # one size only: linear in N
    assert fit_law([(200.0, 2.0), (200.0, 4.0)]) == pytest.approx((3.0 / 200.0, 1.0))
    with pytest.raises(ValueError):
        fit_law([(0.0, 1.0)])


def test_job_classes_and_sizes():
    assert job_class(Job("k", "vacancies", {"cells": 4, "label": "C2"})) == "i-min-weak"
    assert job_class(Job("k", "bidisperse", {"cells": 4, "label": "C11", "method": "md"})) == (
        "ii-md-strong"
    )
    assert job_class(Job("k", "amorphous", {"n": 10, "phi": 0.64})) == "A2"
    # the lowest modes are priced apart: they can cost more than the packing
    assert job_class(Job("k", "vacancies", {"cells": 4, "label": "C2", "modes_k": 96})) == (
        "i-min-weak+modes"
    )
    assert job_class(Job("k", "fcc", {"cells": 4, "modes_k": 0})) == "fcc"
    model = CostModel({"i-min-weak": [(100, 0.1), (1000, 1.0)]})
    with_modes = Job("k", "vacancies", {"cells": 4, "label": "C2", "modes_k": 96})
    assert model.law("i-min-weak+modes")[2] == "i-min-weak"  # unmeasured: the base class
    assert model.predict(with_modes) == pytest.approx(0.256)
    # removal in steps, borrowed from the single-step law: one minimisation per step
    steps = Job("k", "vacancies", {"cells": 4, "label": "C2", "steps": 4, "modes_k": 96})
    assert model.predict(steps) == pytest.approx(4 * 0.256)
    measured = CostModel({"i-min-weak-steps4": [(256, 2.0)]})
    assert measured.predict(steps) == pytest.approx(2.0)  # its own class: no factor
    assert CostModel({"i-md-weak": [(256, 1.0)]}).law("i-md-strong+modes")[2] == "i-md-weak"
    both = CostModel({"i-md-weak": [(256, 1.0)], "i-md-weak+modes": [(256, 5.0)]})
    assert both.law("i-md-strong+modes")[2] == "i-md-weak+modes"  # keeps the modes' cost
    finished = Job("k", "sediment", {"cells": (2, 2, 4), "label": "C2", "finish": "fire"})
    assert job_class(finished) == "sediment-weak-finish-fire@C2"
    weak = CostModel({"sediment-weak": [(64, 1.0)]})
    assert weak.law("sediment-weak-finish-fire@C2")[2] == "sediment-weak"
    assert job_class(Job("k", "sediment", {"cells": (2, 2, 4), "label": "C9"})) == (
        "sediment-strong@C9"
    )
    assert weak.law("sediment-strong@C9")[2] == "sediment-weak"  # until a strong one is measured
    assert job_class(Job("k", "sediment_amorphous", {"cells": (2, 2, 4)})) == "sediment_amorphous"
    # a pile relaxed otherwise than by the default damped MD is a class of its own
    by_fire = Job("k", "sediment", {"cells": (2, 2, 4), "label": "C9", "method": "fire"})
    assert job_class(by_fire) == "sediment-strong-by-fire@C9"
    longer_dt = Job("k", "sediment_amorphous", {"cells": (2, 2, 4), "dt": 0.2, "finish": "cg"})
    assert job_class(longer_dt) == "sediment_amorphous-dt0.2-finish-cg"
    md = Job("k", "sediment", {"cells": (2, 2, 4), "label": "C9", "method": "md", "dt": None})
    assert job_class(md) == "sediment-strong@C9"
    strong = CostModel({"sediment-strong": [(64, 1.0)], "sediment_amorphous": [(64, 2.0)]})
    assert strong.law("sediment-strong-by-fire@C9")[2] == "sediment-strong"  # until measured
    assert strong.law("sediment_amorphous-dt0.2-finish-cg")[2] == "sediment_amorphous"
    assert CostModel({"sediment-strong-by-fire": [(64, 0.5)]}).predict(by_fire) == 0.5
    # a label measured on its own takes its own law; the others the regime's
    piles = CostModel({"sediment-strong": [(64, 1.0)], "sediment-strong@C8": [(64, 0.1)]})
    c8 = Job("k", "sediment", {"cells": (2, 2, 4), "label": "C8"})
    c11 = Job("k", "sediment", {"cells": (2, 2, 4), "label": "C11"})
    assert piles.predict(c8) == pytest.approx(0.1 * 64 / 64) and piles.predict(c11) == 1.0
    assert piles.law("sediment-strong@C11+modes")[2] == "sediment-strong"
    assert job_size(Job("k", "sediment", {"cells": (2, 3, 4)})) == 96
    assert job_size(Job("k", "amorphous", {"n": 77, "phi": 0.742})) == 77


def test_estimate_grows_with_the_scale_and_bounds_the_wall_time():
    model = CostModel({"i-min-weak": [(100, 0.1), (1000, 1.0)]})
    small = model.estimate([Job("a", "vacancies", {"cells": 3, "label": "C2"})] * 4, workers=2)
    big = model.estimate([Job("a", "vacancies", {"cells": 9, "label": "C2"})] * 4, workers=2)
    assert big["cpu_seconds"] > small["cpu_seconds"] > 0
    assert big["wall_seconds"] == pytest.approx(big["cpu_seconds"] / 2)
    assert big["classes"]["i-min-weak"]["alpha"] == pytest.approx(1.0)


def test_the_shipped_calibration_covers_every_class_of_the_paper_scale():
    calibration = load_calibration()
    classes = {job_class(j) for j in jobs(scale("paper"))}
    assert classes <= set(calibration), classes - set(calibration)


def test_cli_estimate_runs_nothing(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "forcehet.cli", "reproduce", "--scale", "paper", "--estimate",
         "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "total" in r.stdout and "A2" in r.stdout
    assert not any(tmp_path.iterdir())


def test_the_speed_factor_scales_both_totals_and_says_so():
    model = CostModel({"i-min-weak": [(100, 0.1), (1000, 1.0)]})
    work = [Job("a", "vacancies", {"cells": 9, "label": "C2"})] * 4
    plain = model.estimate(work, workers=2)
    slow = model.estimate(work, workers=2, speed_factor=2.5)
    assert slow["cpu_seconds"] == plain["cpu_seconds"]  # the calibration's speed unchanged
    assert slow["cpu_seconds_here"] == pytest.approx(2.5 * plain["cpu_seconds"], rel=1e-14)
    assert slow["wall_seconds_here"] == pytest.approx(2.5 * plain["wall_seconds"], rel=1e-14)
    assert "on this machine" in format_estimate(slow)
    assert "on this machine" not in format_estimate(plain)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="speed_factor"):
            model.estimate(work, speed_factor=bad)


def test_matched_times_pairs_medians_of_the_same_class_and_size():
    here = {"A1": [(2048, 2.0), (2048, 4.0), (128, 1.0)], "glass": [(2048, 5.0)]}
    there = {"A1": [(2048, 1.0), (2048, 1.0), (2048, 2.0), (16384, 9.0)]}
    assert matched_times(here, there) == [("A1", 2048, 1.0, 3.0)]


def test_the_probe_does_fixed_work_and_times_it():
    from forcehet.relax.md import DEFAULT_DAMPING, run_md
    from forcehet.study import speed_probe

    start = speed_probe.probe_packing()
    assert start.n == 15401 and start.phi == pytest.approx(0.742, rel=1e-12)
    a = run_md(start, 5, damping=DEFAULT_DAMPING).packing
    b = run_md(start, 5, damping=DEFAULT_DAMPING).packing
    assert a == b and a != start  # the same work each time, and it moves the particles
    assert speed_probe.probe_seconds(repeats=1) > 0
    assert speed_probe.speed_factor(2.0, seconds=3.0) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="repeats"):
        speed_probe.probe_seconds(repeats=0)
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="reference_seconds"):
            speed_probe.speed_factor(bad, seconds=1.0)
        with pytest.raises(ValueError, match="seconds"):
            speed_probe.speed_factor(1.0, seconds=bad)


def test_cli_estimate_probes_the_machine_unless_told_not_to(tmp_path):
    argv = [sys.executable, "-m", "forcehet.cli", "reproduce", "--scale", "tiny", "--estimate",
            "--out", str(tmp_path)]  # fmt: skip
    probed = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    plain = subprocess.run([*argv, "--no-probe"], capture_output=True, text=True, timeout=120)
    assert probed.returncode == 0 and plain.returncode == 0, probed.stderr + plain.stderr
    assert load_probe_reference() is not None  # the shipped calibration has its reference
    assert "on this machine" in probed.stdout and "calibration machine's speed" in probed.stdout
    assert "on this machine" not in plain.stdout
    assert not any(tmp_path.iterdir())
