"""`forcehet reproduce` stops on SIGINT and SIGTERM, sent to the parent alone or to its whole
process group, within seconds: jobs not started are cancelled, running workers terminated, no
process is left behind, every record already stored is kept, and one line says what was kept
(exit status 130 / 143). A record that cannot be written stops the run at once (exit 2).

Real processes and real signals: the command runs in its own session, the signal is sent after
the first record is in the store. Its children are found by a marker in their environment
(inherited by the pool's workers and by multiprocessing's resource tracker), so that one
reparented to init after its parent exited is found too.

The tiny scale's jobs are short: a signal arriving while the serial run is inside a core call
acts when the call returns. Once the core loops poll for signals without a progress callback,
the same tests cover a signal landing inside a long core call.
"""

import os
import re
import resource
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

import forcehet
from forcehet.store import Store, StoreError
from forcehet.study.plan import jobs, scale

psutil = pytest.importorskip("psutil")

PYTHON_DIR = str(Path(forcehet.__file__).resolve().parents[1])  # the forcehet under test
TOTAL = len(jobs(scale("tiny")))
#: Seconds from the signal to the exit of the command that count as "within a few seconds".
STOP_WITHIN = 5.0


def _env(tag: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([PYTHON_DIR, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["FORCEHET_TEST_TAG"] = tag
    return env


def _tagged(tag: str) -> list:
    """Live processes (not zombies) whose environment carries the marker."""
    found = []
    for p in psutil.process_iter(["pid"]):
        try:
            if p.status() == psutil.STATUS_ZOMBIE:
                continue
            if p.environ().get("FORCEHET_TEST_TAG") == tag:
                found.append(p)
        except (psutil.NoSuchProcess, psutil.AccessDenied, psutil.ZombieProcess):
            continue
    return found


def _survivors(tag: str, wait: float = 3.0) -> list:
    deadline = time.monotonic() + wait
    while True:
        left = _tagged(tag)
        if not left or time.monotonic() > deadline:
            return [(p.pid, p.cmdline()) for p in left if p.is_running()]
        time.sleep(0.1)


def _stored(path: Path) -> int:
    try:
        with Store(path, mode="r", timeout=1.0) as s:
            return len(s)
    except (StoreError, OSError):  # not created yet, or created and still empty
        return 0


def _start(out: Path, tag: str, workers: int, preexec_fn=None) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "forcehet.cli", "--quiet", "reproduce", "--scale", "tiny"]
    cmd += ["--out", str(out), "--workers", str(workers)]
    return subprocess.Popen(
        cmd,
        env=_env(tag),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: a signal to the group spares pytest
        preexec_fn=preexec_fn,
    )


def _wait_for_first_record(proc, store: Path, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while _stored(store) < 1:
        if proc.poll() is not None:
            _out, err = proc.communicate()
            pytest.fail(f"the command ended before storing anything: {proc.returncode} {err}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("no record stored in time")
        time.sleep(0.05)


@pytest.mark.parametrize(
    ("signum", "to_group", "workers"),
    [
        (signal.SIGINT, False, 2),
        (signal.SIGINT, True, 2),
        (signal.SIGTERM, False, 2),
        (signal.SIGTERM, True, 2),
        (signal.SIGINT, False, 1),
        (signal.SIGTERM, True, 1),
    ],
    ids=["int-parent", "int-group", "term-parent", "term-group", "int-serial", "term-serial"],
)
def test_signal_stops_the_run_and_keeps_what_is_stored(tmp_path, signum, to_group, workers):
    tag = uuid.uuid4().hex
    store = tmp_path / "study.h5"
    proc = _start(tmp_path, tag, workers)
    try:
        _wait_for_first_record(proc, store)
        if workers > 1:
            assert len(_tagged(tag)) > workers, "the pool's workers should be running"
        t0 = time.monotonic()
        if to_group:
            os.killpg(proc.pid, signum)
        else:
            os.kill(proc.pid, signum)
        try:
            _out, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            _out, err = proc.communicate()
            pytest.fail(f"still running 60 s after the signal: {err[-2000:]}")
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    left = _survivors(tag)
    for pid, _ in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes left behind: {left}"
    assert proc.returncode == 128 + signum, err
    assert elapsed < STOP_WITHIN, f"{elapsed:.1f} s from the signal to the exit"
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    m = re.fullmatch(
        rf"forcehet: interrupted: (\d+) of {TOTAL} configurations stored in (.+); "
        r"run again to continue",
        lines[0],
    )
    assert m, lines[0]
    assert Path(m.group(2)) == store
    kept = int(m.group(1))
    assert 1 <= kept < TOTAL  # stopped early, and what was there is still there
    with Store(store, mode="r") as s:
        assert len(s) == kept
        for key in s.keys():
            assert s.read(key).packing.n > 0
    assert not (tmp_path / "figures").exists()


def test_write_error_stops_the_run_at_once(tmp_path):
    """A file-size limit makes the store's writes fail (EFBIG) as a full disk would."""
    tag = uuid.uuid4().hex
    limit = 20_000  # bytes: more than the store's header, less than any record file

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    proc = _start(tmp_path, tag, workers=2, preexec_fn=small_files)
    try:
        _out, err = proc.communicate(timeout=120)
        ended = time.time()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert not _survivors(tag)
    # the failed write is the store's last change: the command ended right after it
    last_write = max(p.stat().st_mtime for p in tmp_path.glob("study.h5*"))
    assert ended - last_write < STOP_WITHIN
    assert proc.returncode == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    m = re.fullmatch(
        rf"forcehet: error: {re.escape(str(tmp_path / 'study.h5'))}: cannot store \S+: .+; "
        rf"(\d+) of {TOTAL} configurations stored, the run stopped",
        lines[0],
    )
    assert m, lines[0]
    kept = int(m.group(1))
    assert kept < TOTAL
    with Store(tmp_path / "study.h5", mode="r") as s:
        assert len(s) == kept
        for key in s.keys():
            assert s.read(key).packing.n > 0
