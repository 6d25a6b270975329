"""`forcehet reproduce` end to end at the tiny scale: all ten figures and the summary from
the store; a second run recomputes nothing; `forcehet figures` redraws from the store."""

import json

import pytest

from forcehet.cli import main
from forcehet.study.reproduce import STORE_NAME, reproduce

FIGURES = [
    "fig01_pz",
    "fig02_delta_z",
    "fig03_ptheta",
    "fig04_stress_maps",
    "fig05_pf",
    "fig06_protocol_ii",
    "fig07_sediment",
    "fig08_glass_vs_melted",
    "fig09_dos",
    "fig10_relative",
]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny")
    summary = reproduce("tiny", out, workers=2, quiet=True)
    return out, summary


def test_all_ten_figures_and_the_summary(tiny_run):
    out, summary = tiny_run
    assert summary["skipped"] == []
    for name in FIGURES:
        for ext in ("png", "pdf"):
            path = out / "figures" / f"{name}.{ext}"
            assert path.is_file() and path.stat().st_size > 1000, path
    s = json.loads((out / "summary.json").read_text())
    assert set(s["delta_z"]["i"]) == {f"C{k}" for k in range(1, 13)}
    assert s["convergence"]["configurations"] == s["convergence"]["converged"]
    assert "fig2_slope" in s and "fig10" in s
    assert (out / "summary.md").read_text().startswith("# forcehet reproduction")


def test_second_run_skips_what_is_done(tiny_run):
    out, _ = tiny_run
    again = reproduce("tiny", out, workers=1, quiet=True)
    assert again["run"]["computed_now"] == 0


def test_figures_redrawn_from_the_store_alone(tiny_run, tmp_path):
    out, _ = tiny_run
    assert main(["--quiet", "figures", str(out / STORE_NAME), "--out", str(tmp_path)]) == 0
    assert (tmp_path / "figures" / "fig05_pf.png").is_file()


def test_a_partial_store_draws_its_figures_and_lists_the_others(tmp_path, capsys):
    # one record of protocol (i): the ordered fraction can be drawn, Figs. 1-10 cannot
    from forcehet.study.reproduce import draw

    store = tmp_path / "one.h5"
    argv = ["--quiet", "run", "vacancies", "--cells", "3", "--label", "C11", "--seed", "0"]
    assert main([*argv, "--method", "lbfgs", "--store", str(store)]) == 0
    # the default key names every parameter given, so another method gets another key
    assert "stored as run/vacancies/C11-cells3-methodlbfgs/seed0" in capsys.readouterr().out
    assert main(["--quiet", "figures", str(store), "--out", str(tmp_path / "all")]) == 0
    err = capsys.readouterr().err
    assert "fig1 not drawn" in err and "fig_ordered_fraction" not in err
    assert (tmp_path / "all" / "figures" / "fig_ordered_fraction.png").is_file()
    # a scale's own figures only: the paths scale's one figure is drawn, none is skipped
    s = draw(store, tmp_path / "paths", {"scale": "paths"}, ("fig_ordered_fraction",))
    assert s["skipped"] == [] and len(s["figures"]) == 2


def test_a_store_with_no_figure_data_exits_1(tmp_path, capsys):
    store = tmp_path / "sediment.h5"
    argv = ["--quiet", "run", "amorphous", "--n", "64", "--phi", "0.64", "--seed", "1"]
    assert main([*argv, "--store", str(store)]) == 0
    # without a label the default key names the parameters given
    assert "stored as run/amorphous/n64-phi0.64/seed1" in capsys.readouterr().out
    assert main(["--quiet", "figures", str(store), "--out", str(tmp_path)]) == 1
    assert "fig1 not drawn" in capsys.readouterr().err


def test_only_runs_the_jobs_with_those_key_prefixes(tmp_path, capsys):
    out = tmp_path / "part"
    argv = ["--quiet", "reproduce", "--scale", "tiny", "--out", str(out), "--workers", "1"]
    assert main([*argv, "--only", "i/C11/", "fcc/"]) == 0  # the figures it has data for
    from forcehet.store import Store

    with Store(out / STORE_NAME, mode="r") as store:
        keys = sorted(store.keys())
    assert keys == ["fcc/reference", "i/C11/seed0", "i/C11/seed1"]
    assert (out / "figures" / "fig_ordered_fraction.png").is_file()
    assert "fig1 not drawn" in capsys.readouterr().err
    assert main([*argv, "--only", "i/C13"]) == 2
    assert "--only: no job has a key under ['i/C13'] of scale 'tiny'" in capsys.readouterr().err
    assert main([*argv, "--estimate", "--only", "i/C13"]) == 2


def test_a_record_made_with_other_parameters_is_refused_not_skipped(tmp_path, capsys):
    # A store written by another version of the scale holds the key with other parameters:
    # skipping it would put that configuration into this scale's ensemble unannounced.
    from forcehet.store import Store
    from forcehet.study.jobs import run_job
    from forcehet.study.plan import Job
    from forcehet.study.reproduce import estimate

    out = tmp_path / "mixed"
    out.mkdir()
    other = Job("i/C11/seed0", "vacancies", {"cells": 3, "label": "C11", "seed": 5, "modes_k": 0})
    rec = run_job(other)
    with Store(out / STORE_NAME, mode="a") as store:
        store.write(
            other.key,
            packing=rec["packing"],
            contacts=rec["contacts"],
            observables=rec["observables"],
            relaxation=rec["relaxation"],
            metadata=rec["metadata"],
        )
    argv = ["--quiet", "reproduce", "--scale", "tiny", "--out", str(out), "--workers", "1"]
    assert main([*argv, "--only", "i/C11/"]) != 0
    err = capsys.readouterr().err
    assert "i/C11/seed0 was made with" in err and "'seed': 5" in err and "'seed': 0" in err
    with pytest.raises(Exception, match="i/C11/seed0 was made with"):
        estimate("tiny", out / STORE_NAME)
    with Store(out / STORE_NAME, mode="r") as store:
        assert sorted(store.keys()) == ["i/C11/seed0"]  # nothing computed, nothing replaced


def test_a_record_made_with_the_same_parameters_is_skipped(tiny_run):
    from forcehet.store import Store
    from forcehet.study.plan import jobs, scale
    from forcehet.study.reproduce import held

    out, _ = tiny_run
    plan = jobs(scale("tiny"))
    with Store(out / STORE_NAME, mode="r") as store:
        assert [j.key for j in held(plan, store)] == [j.key for j in plan]


class _Bar:
    """A progress bar that keeps what it was told."""

    disable = False

    def __init__(self):
        self.steps, self.postfix = [], None

    def update(self, step):
        self.steps.append(step)

    def set_postfix_str(self, text):
        self.postfix = text


def test_the_bar_credits_a_running_job_up_to_its_prediction_and_the_rest_when_it_ends(
    monkeypatch,
):
    import time

    from forcehet.study.reproduce import _RunningCredit

    monkeypatch.setattr(_RunningCredit, "TICK", 0.005)
    bar = _Bar()
    # a very fast machine: each running job reaches its cap within a tick
    running = _RunningCredit(bar, ["a", "b"], {"a": 10.0, "b": 100.0}, slots=1, speed=1e-9)
    try:
        deadline = time.monotonic() + 10
        while sum(bar.steps) < 9.5 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sum(bar.steps) == pytest.approx(9.5)  # a, capped; b has not started
        running.finished("a")
        assert sum(bar.steps) == pytest.approx(10.0) and bar.postfix == "a"
        while sum(bar.steps) < 105.0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert sum(bar.steps) == pytest.approx(10.0 + 95.0)
        running.finished("b")
    finally:
        running.close()
    assert sum(bar.steps) == pytest.approx(110.0)  # every prediction counted once
    assert min(bar.steps) > 0


def test_without_slots_only_ends_move_the_bar(monkeypatch):
    import time

    from forcehet.study.reproduce import _RunningCredit

    monkeypatch.setattr(_RunningCredit, "TICK", 0.005)
    bar = _Bar()
    running = _RunningCredit(bar, ["a"], {"a": 10.0}, slots=0, speed=1e-9)
    time.sleep(0.05)
    assert bar.steps == []
    running.finished("a")
    running.close()
    assert bar.steps == [10.0]


def test_a_signal_during_a_write_counts_the_record_it_lets_finish(tmp_path, monkeypatch):
    # SIGINT arriving while a record is written acts once it is stored: the record is kept and
    # the interruption counts it, so the one line the user reads matches the store.
    import signal

    from forcehet.store.results import Store
    from forcehet.study.reproduce import Interrupted, compute

    write = Store.write

    def write_then_signal(self, key, **record):
        signal.raise_signal(signal.SIGINT)  # deferred by the write's block
        return write(self, key, **record)

    monkeypatch.setattr(Store, "write", write_then_signal)
    store = tmp_path / STORE_NAME
    with pytest.raises(Interrupted) as stop:
        compute(store, "tiny", workers=1, quiet=True, only=["i/C11/", "fcc/"])
    assert stop.value.signum == signal.SIGINT
    with Store(store, mode="r") as s:
        assert len(s) == 1
    assert (stop.value.stored, stop.value.total) == (1, 3)
    assert "interrupted: 1 of 3 configurations stored" in str(stop.value)
