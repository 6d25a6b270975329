"""The validation report on a tiny-scale reproduction: every claim row, allowed verdicts;
and the figures drawn from the same store without touching the global matplotlib backend."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import forcehet
from forcehet.study.validation import VERDICTS, write_report

CLAIMS = (
    "Eq. 2",
    "Fig. 5 broadening",
    "exponential tails",
    "C12 = A1",
    "collinearity to C11",
    "(ii) more gradual",
    "A2 isostatic",
    "Fig. 7 density",
    "Fig. 8",
    "Fig. 9 low-omega",
    "Fig. 10 Delta omega",
    "Fig. 10 Delta p",
    "Fig. 10 Delta epsilon",
)


@pytest.fixture(scope="session")
def tiny_store(tmp_path_factory):
    from forcehet.study.reproduce import STORE_NAME, compute

    out = tmp_path_factory.mktemp("tiny")
    compute(out / STORE_NAME, "tiny", workers=1, quiet=True)
    return out / STORE_NAME


def test_every_claim_has_a_row_and_a_verdict(tiny_store, tmp_path):
    out = tmp_path / "validation.md"
    result = write_report(tiny_store, out, command="forcehet reproduce --scale tiny")
    assert [r["claim"] for r in result["claims"]] == list(CLAIMS)
    assert all(r["verdict"] in VERDICTS for r in result["claims"])
    text = out.read_text()
    assert text.startswith("# forcehet against the study's claims")
    assert "`forcehet reproduce --scale tiny`" in text
    for claim in CLAIMS:
        assert f"| {claim} |" in text
    assert json.loads(out.with_suffix(".json").read_text())["configurations"] > 0


def test_figures_and_summary_from_the_tiny_store(tiny_store, tmp_path):
    from forcehet.figures import draw_all
    from forcehet.store.results import Store
    from forcehet.study import summary

    with Store(tiny_store, mode="r") as store:
        drawn = draw_all(store, tmp_path / "figures")
        s = summary.write(drawn["data"], drawn["fits"], tmp_path, {"scale": "tiny"})
    assert drawn["skipped"] == []
    assert (tmp_path / "figures" / "fig_ordered_fraction.png").is_file()
    for rng in ("C1-C5", "C1-C7"):
        assert "exponent_err" in drawn["fits"]["fig10"]["d_p"][rng]
    # only valid peak fits are summarised; the rejected ones say why
    for group in s["pf_peak"].values():
        for row in group.values():
            assert all(fit["fit_valid"] == 1 for fit in row.values())
    for group in s["pf_peak_rejected"].values():
        assert all(v["reason"] for v in group.values())
    assert "Ordered fraction of realisations" in (tmp_path / "summary.md").read_text()


def test_importing_the_figures_leaves_the_backend_alone():
    code = (
        "import matplotlib; matplotlib.use('svg'); import forcehet.figures; "
        "print(matplotlib.get_backend())"
    )
    env_path = str(Path(forcehet.__file__).resolve().parents[1])  # the forcehet under test
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        check=True,
        env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"},
    )
    assert out.stdout.strip() == "svg"
