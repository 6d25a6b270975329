"""The partial scales of the plan: "study" (Figs. 1-6, 9, 10 at the study's sizes) and
"paths" (the bistability study, one job per relaxation path)."""

import dataclasses
from collections import Counter

import pytest

from forcehet.protocols.labels import LABELS
from forcehet.study.plan import (
    ALL_SCALES,
    DESCRIPTIONS,
    PAPER,
    PATHS,
    PATHS_SCALE,
    PILE_FINISH,
    QUENCH_FINISH,
    QUENCH_FINISH_APART,
    SCALES,
    STUDY,
    jobs,
    path_job,
    scale,
)


def test_every_scale_by_name_and_described():
    assert set(ALL_SCALES) == set(SCALES) | {"study", "paths"}
    assert scale("study") is STUDY and scale("paths") is PATHS_SCALE
    assert set(DESCRIPTIONS) == set(ALL_SCALES)
    with pytest.raises(ValueError, match="scale must be one of"):
        scale("bistable")


@pytest.mark.parametrize("name", ALL_SCALES)
def test_keys_unique_and_seeds_integers(name):
    js = jobs(scale(name))
    assert len({j.key for j in js}) == len(js)
    for j in js:
        if j.kind != "fcc":
            assert isinstance(j.params["seed"], int) and j.params["seed"] >= 0


def test_study_scale_is_the_papers_jobs_of_figs_1_to_6_9_10():
    js = jobs(STUDY)
    paper = {j.key: j for j in jobs(PAPER)}
    # each job is the paper scale's job of the same key, unchanged
    for j in js:
        assert j.key in paper and paper[j.key] == j
    kinds = Counter(j.kind for j in js)
    assert kinds == {"fcc": 1, "vacancies": 60, "bidisperse": 60, "amorphous": 10}
    for j in js:
        if j.kind in ("vacancies", "bidisperse", "fcc"):
            assert 4 * j.params["cells"] ** 3 == 16384
        if j.kind == "amorphous":
            assert j.params["n"] == 16384
    for group in ("i", "ii"):
        for label in LABELS:
            seeds = sorted(j.params["seed"] for j in js if j.key.startswith(f"{group}/{label}/"))
            assert seeds == [0, 1, 2, 3, 4]
    for name in ("A1", "A2"):
        seeds = sorted(j.params["seed"] for j in js if j.key.startswith(f"amorphous/{name}/"))
        assert seeds == [0, 1, 2, 3, 4]
    # the low modes of Figs. 9 and 10: seed 0 of every label of protocol (i)
    with_modes = {j.key for j in js if j.params.get("modes_k", 0) > 0}
    assert with_modes == {"fcc/reference"} | {f"i/{lab}/seed0" for lab in LABELS}
    assert not [j for j in js if j.key.split("/")[0] in ("iii", "fig8", "i-md", "ii-md")]


def test_paper_scale_keeps_fig8():
    keys = {j.key for j in jobs(PAPER)}
    assert {"fig8/glass/seed0", "fig8/melted/seed0"} <= keys


def test_paper_scale_finishes_its_quenches_by_cg_with_rattlers_apart():
    md = [j for j in jobs(PAPER) if j.params.get("method") == "md"]
    assert len(md) == 2 * 2 * len(LABELS)
    assert QUENCH_FINISH_APART == {**QUENCH_FINISH, "rattlers": "apart"}
    for j in md:
        finished = {k: j.params[k] for k in QUENCH_FINISH_APART if k in j.params}
        assert finished == QUENCH_FINISH_APART, j.key
    # the scales without MD variants have no finished quench anywhere
    for name in ("tiny", "quick", "study"):
        assert not any("finish" in j.params for j in jobs(scale(name))), name
    assert {j.key.split("/")[0] for j in md} == {"i-md", "ii-md"}


def test_only_the_paper_scale_sediments_at_its_own_time_step():
    piles = [j for j in jobs(PAPER) if j.kind in ("sediment", "sediment_amorphous")]
    assert len(piles) == (len(LABELS) + 1) * PAPER.sediment_seeds
    assert {j.params["dt"] for j in piles} == {PAPER.sediment_dt}
    others = [j for name in SCALES if name != "paper" for j in jobs(scale(name))]
    assert not [j.key for j in others if "dt" in j.params]


def test_paper_scale_finishes_the_amorphous_deposition_by_cg_only():
    piles = [j for j in jobs(PAPER) if j.kind in ("sediment", "sediment_amorphous")]
    finished = [j for j in piles if "finish" in j.params]
    assert {j.key for j in finished} == {f"iii/GA/seed{s}" for s in range(PAPER.sediment_seeds)}
    for j in finished:
        assert {k: j.params[k] for k in PILE_FINISH} == PILE_FINISH
        assert j.params["dt"] == PAPER.sediment_dt  # the damped MD before CG keeps the step
    # protocol (iii)'s piles run their damped MD until static, and no other scale finishes one
    assert not [j.key for j in piles if j.kind == "sediment" and "settle_ftol" in j.params]
    others = [j for name in SCALES if name != "paper" for j in jobs(scale(name))]
    assert not [j.key for j in others if j.kind.startswith("sediment") and "finish" in j.params]


def test_paths_scale_every_protocol_label_path_and_seed():
    js = jobs(PATHS_SCALE)
    assert len(js) == 2 * 7 * 6 * 10
    assert PATHS_SCALE.labels == tuple(f"C{k}" for k in range(6, 13))
    seen = Counter()
    for j in js:
        top, proto, path, label, seed = j.key.split("/")
        assert top == "paths" and seed == f"seed{j.params['seed']}"
        assert j.kind == {"i": "vacancies", "ii": "bidisperse"}[proto]
        assert 4 * j.params["cells"] ** 3 == 16384
        assert j.params["label"] == label
        method, steps, options = PATHS[path]
        assert (j.params["method"], j.params["steps"]) == (method, steps)
        assert {k: j.params[k] for k in options} == options
        assert j.params["modes_k"] == 0
        seen[(proto, path, label)] += 1
        assert 0 <= j.params["seed"] < 10
    assert set(seen.values()) == {10}
    assert {k[1] for k in seen} == {"cg", "fire", "lbfgs", "md", "cg-x4", "md-cg"}


def test_paths_scale_lists_jobs_in_priority_order():
    keys = [j.key for j in jobs(PATHS_SCALE)]
    fast, slow = ("cg", "fire", "lbfgs"), ("md", "cg-x4")

    def where(pred):
        return [n for n, k in enumerate(keys) if pred(k.split("/"))]

    fast_i = where(lambda s: s[1] == "i" and s[2] in fast)
    fast_ii = where(lambda s: s[1] == "ii" and s[2] in fast)
    slow_first = where(lambda s: s[2] in slow and int(s[4][4:]) < 5)
    slow_rest = where(lambda s: s[2] in slow and int(s[4][4:]) >= 5)
    assert max(fast_i) < min(fast_ii) and max(fast_ii) < min(slow_first)
    assert max(slow_first) < min(slow_rest)
    assert len(slow_first) == len(slow_rest) == 2 * 7 * 2 * 5
    # within a block seed by seed: a run cut short holds the same seeds for every path
    seeds = [int(keys[n].rsplit("seed", 1)[1]) for n in fast_i]
    assert seeds == sorted(seeds)


def test_path_job_rejects_unknown_protocol_and_path():
    with pytest.raises(ValueError, match="proto must be one of"):
        path_job(PATHS_SCALE, "iii", "cg", "C8", 0)
    with pytest.raises(ValueError, match="path must be one of"):
        path_job(PATHS_SCALE, "i", "sd", "C8", 0)


def test_paths_jobs_reach_the_ordered_fraction_figure_by_path(tmp_path):
    """A small box through run_job, the store and the figure's table: each path is named by
    its method, removal steps and finishing minimiser."""
    from forcehet.figures import StudyData, fig_ordered_fraction, ordered_fraction_table
    from forcehet.figures.style import style
    from forcehet.store.results import Store
    from forcehet.study.jobs import run_job

    small = dataclasses.replace(PATHS_SCALE, cells=3)
    with Store(tmp_path / "s.h5", mode="a") as store:
        for proto, path in (("i", "cg"), ("i", "cg-x4"), ("ii", "md"), ("ii", "md-cg")):
            rec = run_job(path_job(small, proto, path, "C6", 0))
            store.write(
                rec["key"],
                packing=rec["packing"],
                contacts=rec["contacts"],
                observables=rec["observables"],
                relaxation=rec["relaxation"],
                metadata=rec["metadata"],
            )
        table = ordered_fraction_table(StudyData(store))
        with style():
            drawn = fig_ordered_fraction(StudyData(store), tmp_path / "figures")
    assert [p.name for p in drawn] == ["fig_ordered_fraction.png", "fig_ordered_fraction.pdf"]
    assert all(p.stat().st_size > 0 for p in drawn)
    assert set(table) == {
        ("vacancies", "cg"),
        ("vacancies", "cg x4"),
        ("bidisperse", "md"),
        ("bidisperse", "md + cg"),
    }
    for row in table.values():
        assert set(row) == {"C6"} and row["C6"][0] == LABELS["C6"] and row["C6"][2] == 1


def test_each_scale_names_the_figures_its_jobs_feed():
    from forcehet.figures import FIGURES
    from forcehet.study.plan import ALL_FIGURES

    assert ALL_FIGURES == FIGURES
    for name in SCALES:
        assert scale(name).figures == FIGURES
    assert set(FIGURES) - set(STUDY.figures) == {"fig7", "fig8"}
    assert PATHS_SCALE.figures == ("fig_ordered_fraction",)


def test_the_paths_scale_runs_in_priority_order_the_others_longest_first():
    from forcehet.study.reproduce import run_order

    js = jobs(PATHS_SCALE)
    predicted = {j.key: float(i) for i, j in enumerate(js)}  # later jobs "cost" more
    assert run_order(PATHS_SCALE, js, predicted) == js
    study = jobs(STUDY)
    cost = {j.key: float(len(j.key)) for j in study}
    ordered = run_order(STUDY, study, cost)
    assert [cost[j.key] for j in ordered] == sorted(cost.values(), reverse=True)


def test_only_selects_whole_key_segments():
    from forcehet.study.plan import key_matches, select

    assert key_matches("i/C1/seed0", "i/C1") and key_matches("i/C1/seed0", "i/C1/")
    assert not key_matches("i/C10/seed0", "i/C1")
    assert key_matches("fcc/reference", "fcc/reference")
    plan = jobs(scale("tiny"))
    picked = select(plan, ["i/C1", "fig8"])
    assert {j.key for j in picked} == {j.key for j in plan if j.key.startswith(("i/C1/", "fig8/"))}
    assert not any(j.key.startswith("i/C10/") for j in picked)
    with pytest.raises(ValueError, match=r"no job has a key under \['i/C13'\]"):
        select(plan, ["i/C1", "i/C13"])
    with pytest.raises(ValueError, match="at least one"):
        select(plan, [])
