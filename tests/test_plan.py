"""The study plan: scales, job keys, seeds."""

import pytest

from forcehet.protocols.labels import LABELS
from forcehet.study.plan import PAPER, QUICK, SCALES, jobs, scale


def test_scales_by_name():
    assert scale("quick") is QUICK and scale("paper") is PAPER
    assert set(SCALES) == {"tiny", "quick", "paper"}
    with pytest.raises(ValueError, match="scale must be one of"):
        scale("huge")


def test_paper_scale_uses_the_study_sizes():
    assert PAPER.n == 16384 and PAPER.seeds == 5
    assert PAPER.sediment_cells == (20, 20, 20)  # N = 32,000
    # Fig. 8 at N = 32,000: the size at which its claim was measured (docs/physics.md)
    assert PAPER.glass_n == 32000 and 4 * PAPER.melt_cells**3 == 32000


@pytest.mark.parametrize("name", SCALES)
def test_job_keys_are_unique_and_seeded(name):
    js = jobs(scale(name))
    keys = [j.key for j in js]
    assert len(keys) == len(set(keys))
    for j in js:
        if j.kind != "fcc":
            assert isinstance(j.params["seed"], int)
    labels_i = {j.params["label"] for j in js if j.kind == "vacancies"}
    assert labels_i == set(LABELS)
