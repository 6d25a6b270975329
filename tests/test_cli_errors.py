"""The command line's errors are one line with exit status 2, found before anything is
computed; a closed stdout ends quietly; --quiet goes before or after the subcommand; --scale
names its choices."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import forcehet
from forcehet.cli import build_parser
from forcehet.store import Store
from forcehet.study.plan import DESCRIPTIONS as SCALE_HELP
from forcehet.system.lattice import fcc

PYTHON_DIR = str(Path(forcehet.__file__).resolve().parents[1])  # the forcehet under test


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (PYTHON_DIR, env.get("PYTHONPATH")) if p)
    return env


def run(*args, prelude: str = "", **kw):
    """`python -m forcehet.cli ARGS`, or with `prelude` run first in the same interpreter."""
    if prelude:
        code = f"{prelude}\nimport sys\nfrom forcehet.cli import main\nsys.exit(main(sys.argv[1:]))"
        cmd = [sys.executable, "-c", code, *args]
    else:
        cmd = [sys.executable, "-m", "forcehet.cli", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, env=_env(), **kw)


def one_line_error(r, *words):
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("forcehet: error:") or lines[0].startswith("forcehet"), lines[0]
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture
def store(tmp_path):
    path = tmp_path / "s.h5"
    with Store(path, mode="a") as s:
        for seed in range(3):
            s.write(f"fcc/seed{seed}", packing=fcc(2), metadata={"kind": "fcc", "seed": seed})
    return path


# -- scene files -----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "words"),
    [
        ('protocol = "vacancies"\nlabel = "C6"\n', ["cells", "required", "vacancies"]),
        ('protocol = "amorphous"\nn = 128\n', ["phi", "required"]),
        ('protocol = "vacancies"\ncells = 3\nlabel = ["C6"]\n', ["label", "string"]),
        ('protocol = ["vacancies"]\ncells = 3\n', ["protocol", "string"]),
        ('protocol = "vacancies"\ncells = "three"\nlabel = "C6"\n', ["cells", "integer"]),
        ('protocol = "vacancies"\ncells = 3\nlabel = "C6"\nseed = 1.5\n', ["seed", "integer"]),
        ('protocol = "vacancies"\ncells = 3\nlabel = "C6"\ncolour = "red"\n', ["colour"]),
        ('cells = 3\nlabel = "C6"\n', ["protocol"]),
        ('protocol = "vacancies"\ncells = 3\nlabel = "C6"\n[extra\n', ["--scene"]),
    ],
    ids=[
        "missing-cells",
        "missing-phi",
        "list-for-label",
        "list-for-protocol",
        "string-for-cells",
        "float-for-seed",
        "unknown-key",
        "no-protocol",
        "bad-toml",
    ],
)
def test_bad_scene_is_one_line(tmp_path, text, words):
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    store = tmp_path / "out.h5"
    r = run("run", "--scene", str(scene), "--store", str(store))
    one_line_error(r, *words)
    assert r.stdout == ""  # nothing computed
    assert not store.exists()


def test_missing_option_of_run_is_one_line():
    r = run("run", "vacancies", "--label", "C6")
    one_line_error(r, "--cells", "required")


# -- --scheduler without distributed ---------------------------------------------------------
def test_scheduler_without_distributed_is_one_line(tmp_path):
    block = "import sys\nsys.modules['distributed'] = None  # import distributed fails"
    out = tmp_path / "out"
    args = ("reproduce", "--scale", "tiny", "--out", str(out), "--scheduler", "tcp://x:1")
    r = run(*args, prelude=block)
    one_line_error(r, "--scheduler", "distributed")
    assert not (out / "study.h5").exists()  # refused before the store was touched


# -- stores ----------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["no-folder", "not-a-store", "a-folder"])
def test_run_refuses_a_bad_store_before_computing(tmp_path, kind):
    if kind == "no-folder":
        path = tmp_path / "missing" / "out.h5"
    elif kind == "not-a-store":
        path = tmp_path / "junk.h5"
        path.write_bytes(b"not HDF5 at all")
    else:
        path = tmp_path / "dir.h5"
        path.mkdir()
    # cells = 12: tens of seconds of minimisation if the store were checked after the run
    t0 = time.monotonic()
    r = run("run", "vacancies", "--cells", "12", "--label", "C6", "--store", str(path))
    elapsed = time.monotonic() - t0
    one_line_error(r, str(path))
    assert r.stdout == ""
    assert elapsed < 15
    if kind == "not-a-store":
        assert path.read_bytes() == b"not HDF5 at all"


def test_reproduce_into_a_damaged_store_is_one_line(tmp_path):
    (tmp_path / "study.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)
    r = run("reproduce", "--scale", "tiny", "--out", str(tmp_path), "--workers", "1")
    one_line_error(r, "study.h5")
    assert (tmp_path / "study.h5").read_bytes() == b"\x89HDF\r\n\x1a\n" + b"\0" * 100


def test_run_into_a_store_that_has_the_key_is_one_line(tmp_path, store):
    r = run("run", "vacancies", "--cells", "3", "--label", "C6", "--store", str(store))
    assert r.returncode == 0, r.stderr
    r = run("run", "vacancies", "--cells", "3", "--label", "C6", "--store", str(store))
    one_line_error(r)


# -- a closed stdout -------------------------------------------------------------------------
def test_show_into_a_closed_pipe_is_quiet(store):
    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader has gone, as `| head` does after its lines
    try:
        r = subprocess.run(
            [sys.executable, "-m", "forcehet.cli", "show", str(store)],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            env=_env(),
        )
    finally:
        os.close(write_end)
    assert r.stderr == ""
    assert r.returncode == 128 + signal.SIGPIPE


def test_show_piped_into_head(store):
    r = subprocess.run(
        ["bash", "-c", f'{sys.executable} -m forcehet.cli show "$1" | head -n 1', "-", store],
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
    )
    assert r.returncode == 0
    assert r.stdout.startswith(f"{store}: 3 configurations")
    assert r.stderr == ""


# -- options ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "quiet", "verbose"),
    [
        (["reproduce"], False, False),
        (["--quiet", "reproduce"], True, False),
        (["reproduce", "--quiet"], True, False),
        (["reproduce", "--scale", "tiny", "--quiet", "--out", "x"], True, False),
        (["--verbose", "show", "s.h5"], False, True),
        (["show", "s.h5", "--verbose"], False, True),
        (["--quiet", "demo", "--cells", "3"], True, False),
    ],
)
def test_quiet_and_verbose_before_or_after_the_subcommand(argv, quiet, verbose):
    args = build_parser().parse_args(argv)
    assert (args.quiet, args.verbose) == (quiet, verbose)


def test_quiet_after_the_subcommand_runs(store):
    r = run("show", str(store), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "3 configurations" in r.stdout


def test_scale_choices_and_their_help():
    r = run("reproduce", "--help")
    assert r.returncode == 0
    for name, text in SCALE_HELP.items():
        assert f"{name}: {text}" in r.stdout
    r = run("reproduce", "--scale", "huge")
    line = one_line_error(r, "--scale", "huge")
    for name in SCALE_HELP:
        assert name in line
