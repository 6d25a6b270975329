"""The command line: one-line errors with exit status 2 for bad input."""

import os
import subprocess
import sys

import pytest

from forcehet.cli import main


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "forcehet.cli", *args], capture_output=True, text=True, timeout=300
    )


def test_demo_prints_the_summary(capsys):
    assert main(["demo", "--cells", "3"]) == 0
    out = capsys.readouterr().out
    assert "delta z" in out and "pressure" in out


def test_unknown_scale_exit_2(tmp_path):
    r = run("reproduce", "--scale", "enormous", "--out", str(tmp_path))
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "--scale" in r.stderr


def test_unknown_protocol_and_label_exit_2():
    r = run("run", "crystal")
    assert r.returncode == 2 and "protocol must be one of" in r.stderr
    r = run("run", "vacancies", "--cells", "3", "--label", "C99")
    assert r.returncode == 2 and "--label" in r.stderr


def test_unwritable_output_folder_exit_2(tmp_path):
    if os.geteuid() == 0:
        target = "/proc/forcehet-cannot-write-here"
    else:
        locked = tmp_path / "locked"
        locked.mkdir()
        locked.chmod(0o500)
        target = str(locked / "out")
    r = run("reproduce", "--scale", "tiny", "--out", target)
    assert r.returncode == 2 and "--out" in r.stderr


def test_corrupted_store_exit_2_and_untouched(tmp_path):
    bad = tmp_path / "study.h5"
    bad.write_bytes(b"this is not an HDF5 file")
    for args in (("show", str(bad)), ("figures", str(bad))):
        r = run(*args)
        assert r.returncode == 2, r.stderr
        assert r.stderr.startswith("forcehet: error:")
    assert bad.read_bytes() == b"this is not an HDF5 file"


@pytest.mark.parametrize(
    "argv", [["show", "/nonexistent/store.h5"], ["figures", "/nonexistent/store.h5"]]
)
def test_missing_store_exit_2(argv, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("forcehet: error:") and err.count("\n") == 1
    assert "no such file" in err or "no such store" in err


def test_run_from_scene_file_into_a_store(tmp_path):
    scene = tmp_path / "scene.toml"
    scene.write_text('protocol = "vacancies"\ncells = 3\nlabel = "C6"\nseed = 4\n')
    store = tmp_path / "one.h5"
    r = run("run", "--scene", str(scene), "--store", str(store))
    assert r.returncode == 0, r.stderr
    r = run("show", str(store))
    assert r.returncode == 0 and "vacancies" in r.stdout and "seed=4" in r.stdout


def test_run_offers_registered_protocols_only():
    from forcehet.cli import PROTOCOL_KINDS
    from forcehet.protocols import PROTOCOLS

    assert set(PROTOCOL_KINDS) <= set(PROTOCOLS)
    assert set(PROTOCOLS) - set(PROTOCOL_KINDS) == {"jammed"}
