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
