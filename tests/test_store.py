"""The HDF5 results store: round trips, errors, and crash safety under SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import h5py
import numpy as np
import pytest

import forcehet as fh
from forcehet.store import FORMAT_VERSION, Store, StoreError
from forcehet.store import files as store_files

PYTHON_DIR = os.path.dirname(os.path.dirname(os.path.abspath(fh.__file__)))

# The configuration number i -> its record, shared by the writer subprocess and the checks.
RECORD_SOURCE = textwrap.dedent(
    """
    import numpy as np
    import forcehet as fh

    def make_record(i):
        rng = np.random.default_rng(i)
        n = 600 + 37 * (i % 11)
        box = rng.uniform(5.0, 9.0, 3)
        packing = fh.Packing(rng.uniform(0, 1, (n, 3)) * box, rng.uniform(0.4, 0.5, n), box)
        c = 4 * n
        contacts = {"i": rng.integers(0, n, c), "j": rng.integers(0, n, c),
                    "force": rng.exponential(1.0, c)}
        observables = {"z": float(rng.normal()), "pf": {"hist": rng.normal(size=50),
                       "label": f"C{i % 12 + 1}"}}
        metadata = {"protocol": "vacancies", "parameters": {"seed": i, "phi": 0.742}}
        return dict(packing=packing, contacts=contacts, observables=observables,
                    metadata=metadata)
    """
)
_ns: dict = {}
exec(RECORD_SOURCE, _ns)
make_record = _ns["make_record"]

WRITER_SOURCE = RECORD_SOURCE + textwrap.dedent(
    """
    import sys
    from forcehet.store import Store

    with Store(sys.argv[1], durable=sys.argv[2] == "durable") as store:
        print("ready", flush=True)
        i = 0
        while True:
            key = f"run/k{i:05d}"
            if key not in store:
                print("start", i, flush=True)
                store.write(key, **make_record(i))
                print("wrote", i, flush=True)
            i += 1
    """
)


def temp_files(path: str) -> list[str]:
    """The temporary files (writes in progress or left by killed writers) of a store."""
    folder = str(path) + ".records"
    return sorted(n for n in os.listdir(folder) if n.endswith(store_files.TMP_SUFFIX))


def age_temp_files(path: str) -> None:
    """Make the temporary files of a store look older than files.STALE_AFTER."""
    old = time.time() - 10 * store_files.STALE_AFTER
    for name in temp_files(path):
        os.utime(os.path.join(str(path) + ".records", name), (old, old))


def n_keys_of(said: list[str]) -> int:
    """The configuration number of the last "start i" line in a writer's output."""
    starts = [line for line in said if line.startswith("start")]
    return int(starts[-1].split()[1]) if starts else -1


def check_complete(store: Store, key: str) -> None:
    """The record under key equals, bitwise, the one make_record wrote."""
    i = int(key.rsplit("k", 1)[1])
    want = make_record(i)
    rec = store.read(key)
    assert np.array_equal(rec.packing.positions, want["packing"].positions)
    assert np.array_equal(rec.packing.radii, want["packing"].radii)
    assert np.array_equal(rec.packing.box, want["packing"].box)
    for name in ("i", "j", "force"):
        assert np.array_equal(rec.contacts_arrays[name], want["contacts"][name])
    assert rec.observables["z"] == want["observables"]["z"]
    assert np.array_equal(rec.observables["pf"]["hist"], want["observables"]["pf"]["hist"])
    assert rec.observables["pf"]["label"] == want["observables"]["pf"]["label"]
    assert rec.metadata["parameters"] == {"seed": i, "phi": 0.742}


@pytest.fixture(scope="module")
def relaxed():
    p = fh.random_packing(150, 0.70, seed=4)
    r = fh.minimize(p)
    return r, fh.contacts(r.packing)


def test_round_trip_is_bitwise(tmp_path, relaxed):
    r, c = relaxed
    obs = {
        "z_mean": c.z_mean,
        "rattler_fraction": c.rattler_fraction,
        "n_rattlers": c.n_rattlers,
        "ok": True,
        "none": None,
        "label": "A2",
        "pf": {"f": np.linspace(0, 3, 31), "counts": np.arange(30), "fit": {"s": 0.25}},
        "stress": r.stress,
        "names": ["C1", "C12"],
    }
    meta = {"protocol": "amorphous", "parameters": {"seed": 4, "phi": 0.70, "n": 150}}
    path = tmp_path / "study.h5"
    with Store(path) as s:
        s.write(
            "amorphous/A2/seed4",
            packing=r.packing,
            contacts=c,
            observables=obs,
            relaxation=r,
            metadata=meta,
        )
    with Store(path, "r") as s:
        rec = s.read("amorphous/A2/seed4")
        meta_only = s.metadata_of("amorphous/A2/seed4")
    p = rec.packing
    assert isinstance(p, fh.Packing)
    for name in ("positions", "radii", "box"):
        got, want = getattr(p, name), getattr(r.packing, name)
        assert got.dtype == np.float64 and got.tobytes() == want.tobytes()
    assert p.periodic == r.packing.periodic
    assert rec.contacts_arrays["i"].tobytes() == c.i.astype(np.int64).tobytes()
    assert rec.contacts_arrays["j"].tobytes() == c.j.astype(np.int64).tobytes()
    assert rec.contacts_arrays["force"].tobytes() == c.force.tobytes()
    o = rec.observables
    assert o["z_mean"] == c.z_mean and type(o["z_mean"]) is float
    assert o["n_rattlers"] == c.n_rattlers and type(o["n_rattlers"]) is int
    assert o["ok"] is True and o["none"] is None and o["label"] == "A2"
    assert np.array_equal(o["pf"]["f"], obs["pf"]["f"])
    assert o["pf"]["counts"].dtype == np.arange(30).dtype
    assert o["pf"]["fit"] == {"s": 0.25}
    assert o["stress"].tobytes() == r.stress.tobytes()
    assert list(o["names"]) == ["C1", "C12"]
    assert rec.relaxation == r.summary()
    assert rec.metadata["protocol"] == "amorphous"
    assert rec.metadata["parameters"] == meta["parameters"]
    for field in ("forcehet_version", "git_revision", "core_sha256", "time_utc", "host"):
        assert field in rec.metadata
    assert rec.metadata["forcehet_version"] == fh.__version__
    assert rec.metadata["time_utc"].endswith("+00:00")
    assert meta_only == rec.metadata


def test_keys_prefix_membership_and_overwrite(tmp_path):
    p = fh.fcc(1)
    with Store(tmp_path / "s.h5") as s:
        for key in ("vac/C1/seed0", "vac/C1/seed1", "vac/C10/seed0", "bidisperse/C2/seed0"):
            s.write(key, packing=p, metadata={"key": key})
        assert s.keys() == sorted(
            ["vac/C1/seed0", "vac/C1/seed1", "vac/C10/seed0", "bidisperse/C2/seed0"]
        )
        assert s.keys("vac/C1") == ["vac/C1/seed0", "vac/C1/seed1"]
        assert s.keys("vac/C1/") == ["vac/C1/seed0", "vac/C1/seed1"]
        assert s.keys("vac/C1/seed1") == ["vac/C1/seed1"]
        assert s.keys("nothing") == []
        assert "vac/C1/seed0" in s and s.has("vac/C10/seed0")
        assert "vac/C1" not in s and "vac/C2/seed0" not in s
        assert len(s) == 4
        listing = s.listing("vac")
        assert list(listing) == ["vac/C1/seed0", "vac/C1/seed1", "vac/C10/seed0"]
        assert listing["vac/C10/seed0"]["metadata"]["key"] == "vac/C10/seed0"
        assert listing["vac/C10/seed0"]["n"] == p.n and listing["vac/C1/seed0"]["n_contacts"] == -1
        with pytest.raises(StoreError, match="already stored"):
            s.write("vac/C1/seed0", packing=p)
        with pytest.raises(StoreError, match="inside another"):
            s.write("vac/C1/seed0/x", packing=p)
        with pytest.raises(StoreError, match="prefix of other records"):
            s.write("vac/C1", packing=p)
        with pytest.raises(KeyError, match="no record"):
            s.read("vac/C9/seed0")
        for bad in ("", "/a", "a/", "a//b", "a/../b", 3):
            with pytest.raises(StoreError, match="key"):
                s.write(bad, packing=p)
        q = fh.fcc(2)
        s.write("vac/C1/seed0", packing=q, overwrite=True)
        assert s.read("vac/C1/seed0").packing.n == q.n
        assert s.read("vac/C1/seed1").packing.n == p.n
        # a failed write leaves the store as it was: no temporary file, the same keys
        with pytest.raises(StoreError, match="cannot store"):
            s.write("vac/C3/seed0", packing=p, observables={"bad": object()})
        assert "vac/C3/seed0" not in s and len(s) == 4
        assert temp_files(s.path) == []


def test_bad_contacts_are_refused(tmp_path):
    p = fh.fcc(1)
    with Store(tmp_path / "s.h5") as s:
        with pytest.raises(StoreError, match="missing"):
            s.write("a", packing=p, contacts={"i": [0], "j": [1]})
        with pytest.raises(StoreError, match=r"\[0, N\)"):
            s.write("a", packing=p, contacts=([0], [p.n], [1.0]))
        with pytest.raises(StoreError, match="rows"):
            s.write("a", packing=p, contacts=([0, 1], [1, 2], [1.0]))
        s.write("a", packing=p, contacts=([0, 1], [1, 2], [1.0, 2.0]))
        assert s.read("a").contacts_arrays["j"].tolist() == [1, 2]
        s.write("b", packing=p)
        assert s.read("b").contacts_arrays is None and s.read("b").relaxation is None


def test_read_only_mode(tmp_path):
    path = tmp_path / "s.h5"
    with pytest.raises(StoreError, match="no such store"):
        Store(path, "r")
    with pytest.raises(StoreError, match="no such folder"):
        Store(tmp_path / "missing" / "s.h5")
    Store(path).close()
    with Store(path, "r") as s, pytest.raises(StoreError, match="read-only"):
        s.write("a", packing=fh.fcc(1))
    with pytest.raises(StoreError, match="mode"):
        Store(path, "w")


def test_foreign_and_damaged_files_raise_store_error(tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("not a store\n" * 100)
    with pytest.raises(StoreError, match="not an HDF5 file"):
        Store(text, "r")
    with pytest.raises(StoreError, match="not an HDF5 file"):
        Store(text)  # mode "a" must not touch a file that is not a store
    assert text.read_text() == "not a store\n" * 100

    empty = tmp_path / "empty.h5"
    empty.touch()
    with pytest.raises(StoreError, match="empty file"):
        Store(empty, "r")

    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(StoreError, match="not a forcehet store"):
        Store(plain)

    other = tmp_path / "other.h5"
    with Store(other) as s:
        s.write("a", packing=fh.fcc(1))
    with h5py.File(other, "r+") as f:
        f.attrs["forcehet_store_format"] = FORMAT_VERSION + 1
    with pytest.raises(StoreError, match=f"version {FORMAT_VERSION + 1}"):
        Store(other, "r")

    cut = tmp_path / "cut.h5"
    with Store(cut) as s:
        s.write("a", packing=fh.fcc(3))
    size = os.path.getsize(cut)
    with open(cut, "r+b") as f:
        f.truncate(size // 2)
    with pytest.raises(StoreError, match="corrupted"):
        with Store(cut, "r") as s:
            s.read("a")


def test_provenance_fields():
    from forcehet.store import provenance

    info = provenance.collect()
    assert info["forcehet_version"] == fh.__version__
    rev = info["git_revision"]
    assert rev is None or (len(rev.split("-")[0]) == 40 and int(rev.split("-")[0], 16) >= 0)
    assert info["time_utc"].endswith("+00:00") and info["host"]
    # The loaded core's own bytes, independently hashed.
    import hashlib

    from forcehet import _core

    with open(_core.__file__, "rb") as f:
        assert info["core_sha256"] == hashlib.sha256(f.read()).hexdigest()[:16]


def _kill_points_child(path: str, key: str | None, point: int) -> None:
    """In a forked child: write key, SIGKILLing ourselves just before I/O call number point
    (every file operation of the store goes through forcehet.store.files.os)."""
    count = [0]
    real_os = store_files.os

    class KillingOs:
        def __getattr__(self, name):
            fn = getattr(real_os, name)
            if name not in ("open", "write", "fsync", "replace", "link", "unlink", "rename"):
                return fn

            def wrapped(*args, **kwargs):
                if count[0] == point:
                    real_os.kill(real_os.getpid(), signal.SIGKILL)
                count[0] += 1
                return fn(*args, **kwargs)

            return wrapped

    store_files.os = KillingOs()
    with Store(path) as s:
        if key is not None:
            s.write(key, **make_record(int(key.rsplit("k", 1)[1])))
    real_os._exit(0 if count[0] <= point else 3)  # 0: the write ended before the point


def test_kill_at_every_io_point_of_a_write(tmp_path):
    """Deterministic: a writer dies before each of its file operations in turn."""
    path = str(tmp_path / "s.h5")
    with Store(path) as s:
        for i in range(3):
            s.write(f"run/k{i:05d}", **make_record(i))
    point, completed = 0, False
    while not completed:
        key = f"run/k{3 + point:05d}"
        with Store(path, "r") as s:
            before = s.keys()
        completed = _run_killed(path, key, point)
        with Store(path, "r") as s:  # nothing to recover: readers ignore temporary files
            keys = s.keys()
            assert keys in (before, sorted([*before, key]))
            for k in keys:
                check_complete(s, k)
        # What a killed writer leaves is removed by the next writer once it is stale.
        age_temp_files(path)
        Store(path).close()
        assert temp_files(path) == []
        point += 1
    print(f"{point} kill points")
    assert point > 8  # the write had that many kill points: the test reached them all


def _run_killed(path: str, key: str | None, point: int) -> bool:
    """Fork a child that dies before I/O call number point; True if it finished instead."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child never returns
        try:
            _kill_points_child(path, key, point)
        finally:
            os._exit(4)
    _, status = os.waitpid(pid, 0)
    if os.WIFEXITED(status):
        assert os.WEXITSTATUS(status) == 0
        return True
    assert os.WTERMSIG(status) == signal.SIGKILL
    return False


def test_kill_at_every_io_point_of_the_creation(tmp_path):
    """A store killed while it is being created opens afterwards as an empty store."""
    point, completed = 0, False
    while not completed:
        path = str(tmp_path / f"s{point}.h5")
        completed = _run_killed(path, None, point)
        with Store(path) as s:
            assert s.keys() == []
            s.write("run/k00000", **make_record(0))
            check_complete(s, "run/k00000")
        point += 1
    print(f"{point} kill points")
    assert point > 5


@pytest.mark.parametrize(
    ("mode", "rounds"),
    [("durable", 20), ("fast", 10), pytest.param("durable", 200, marks=pytest.mark.slow)],
)
def test_sigkill_at_random_moments(tmp_path, mode, rounds):
    """A writer in a loop is SIGKILLed at random moments; the file always opens and every
    configuration in it reads back complete."""
    path = str(tmp_path / "s.h5")
    script = tmp_path / "writer.py"
    script.write_text(WRITER_SOURCE)
    env = {**os.environ, "PYTHONPATH": PYTHON_DIR}
    rng = np.random.default_rng(2026)
    inside_a_write = 0
    temp_left = 0
    n_keys = 0
    for r in range(rounds):
        proc = subprocess.Popen(
            [sys.executable, str(script), path, mode],
            stdout=subprocess.PIPE,
            env=env,
            text=True,
        )
        assert proc.stdout.readline().strip() == "ready"
        # After one committed write (so that every round makes progress, whatever the load),
        # kill at a random moment of the following writes.
        assert proc.stdout.readline().startswith("start")
        assert proc.stdout.readline().startswith("wrote")
        time.sleep(rng.uniform(0.0, 0.15))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        # Complete lines only: the kill can cut the writer's output anywhere, even inside a
        # line ("start" without its number), and the text after the last newline is that cut.
        said = proc.stdout.read().split("\n")[:-1]
        proc.stdout.close()
        # killed inside a write: the last thing the writer said is that it began one
        inside_a_write += [line for line in said if line][-1:] == [f"start {n_keys_of(said)}"]
        temp_left += len(temp_files(path)) > 0  # killed while its file was being written
        age_temp_files(path)  # the next writer removes what it left
        # Every record is checked after every kill; in the long run (slow) the old ones every
        # 25th kill only and at the end, since checking them all each time grows as rounds^2.
        full = rounds <= 50 or r % 25 == 0 or r == rounds - 1
        with Store(path, "r") as s:
            keys = s.keys()
            assert len(keys) >= n_keys  # nothing committed was lost
            for k in keys if full else keys[max(n_keys - 1, 0) :]:
                check_complete(s, k)
        assert keys == [f"run/k{i:05d}" for i in range(len(keys))]
        n_keys = len(keys)
    assert n_keys >= rounds  # each round committed at least one write
    assert inside_a_write > 0  # some kills did land inside a write (a temporary file was left)
    print(
        f"{mode}: {rounds} kills, {inside_a_write} inside a write ({temp_left} left a temporary "
        f"file), {n_keys} records"
    )


def test_two_processes_write_one_store(tmp_path):
    """Two writers at once: all records of both processes are there and complete."""
    path = str(tmp_path / "s.h5")
    Store(path).close()
    pids = []
    for start in (0, 1):
        pid = os.fork()
        if pid == 0:  # pragma: no cover - child
            code = 1
            try:
                with Store(path) as s:
                    for i in range(start, 16, 2):
                        s.write(f"run/k{i:05d}", **make_record(i))
                code = 0
            finally:
                os._exit(code)
        pids.append(pid)
    for pid in pids:
        _, status = os.waitpid(pid, 0)
        assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    with Store(path, "r") as s:
        assert s.keys() == [f"run/k{i:05d}" for i in range(16)]
        for k in s.keys():
            check_complete(s, k)


def test_reader_never_sees_a_write_in_progress(tmp_path):
    """A reader polling while another process writes sees only complete records."""
    path = str(tmp_path / "s.h5")
    Store(path).close()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - child
        code = 1
        try:
            with Store(path) as s:
                for i in range(12):
                    s.write(f"run/k{i:05d}", **make_record(i))
            code = 0
        finally:
            os._exit(code)
    seen = set()
    with Store(path, "r") as s:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            for k in s.keys():
                if k not in seen:
                    check_complete(s, k)
                    seen.add(k)
            if done:
                break
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    assert len(seen) == 12
