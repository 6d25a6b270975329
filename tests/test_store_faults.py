"""The store against damaged, replaced, deleted and foreign files, full disks and read-only
folders: every record already stored reads back, or the damage is reported as a StoreError
naming the record and its file (never read silently, never an h5py traceback)."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import logging
import os
import shutil
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

from forcehet import cli
from forcehet.store import Store, StoreError
from forcehet.store import files as store_files
from forcehet.store.format import record_name
from test_store import age_temp_files, check_complete, make_record, temp_files

KEYS = [f"run/k{i:05d}" for i in range(3)]


def make_store(path, n: int = 3, durable: bool = False) -> str:
    path = str(path)
    with Store(path, durable=durable) as s:
        for i in range(n):
            s.write(f"run/k{i:05d}", **make_record(i))
    return path


def record_file(path: str, key: str) -> str:
    return os.path.join(path + ".records", record_name(key))


def check_all(path: str, keys=KEYS) -> None:
    with Store(path, "r") as s:
        assert s.keys() == list(keys)
        for k in keys:
            check_complete(s, k)


def cli_one_line_exit_2(capsys, *argv) -> str:
    assert cli.main(list(argv)) == 2
    err = capsys.readouterr().err
    assert err.startswith("forcehet: error:") and err.count("\n") == 1, err
    return err


# -- leftovers, replaced and deleted files -------------------------------------------------
def test_a_killed_writer_then_a_backup_copy_or_a_deleted_study_file(tmp_path, capsys):
    """What used to roll a stale journal onto a restored copy: kill a writer inside its
    commit, restore the study file from a copy, leave garbage journals: nothing is lost."""
    path = make_store(tmp_path / "study.h5")
    backup = tmp_path / "backup.h5"
    shutil.copy(path, backup)
    from test_store import _run_killed

    point = 0  # killed at each I/O call in turn, until the record is committed
    while "run/k00003" not in Store(path, "r") and not _run_killed(path, "run/k00003", point):
        point += 1
        if point % 3 == 0:
            age_temp_files(path)  # the next writer then removes what the killed ones left
    assert point > 5
    with open(path + "-journal", "wb") as f:  # a garbage journal of the old format
        f.write(os.urandom(5000))
    with open(os.path.join(path + ".records", ".garbage.tmp"), "wb") as f:
        f.write(os.urandom(5000))
    shutil.copy(backup, path)
    before = Path(path).read_bytes()
    keys = [*KEYS, "run/k00003"]  # the last attempt committed the write
    check_all(path, keys)
    assert cli.main(["show", path]) == 0
    assert "4 configurations" in capsys.readouterr().out
    assert Path(path).read_bytes() == before  # nothing rewrote the study file
    age_temp_files(path)
    with Store(path) as s:  # a writer removes the stale temporary files and goes on
        assert temp_files(path) == []
        s.write("run/k00004", **make_record(4))
    check_all(path, [*keys, "run/k00004"])

    os.unlink(path)
    with pytest.raises(StoreError, match=r"no such store.*records folder.*exists"):
        Store(path, "r")
    cli_one_line_exit_2(capsys, "show", path)


def test_a_deleted_study_file_is_recreated_in_mode_a(tmp_path, caplog):
    path = make_store(tmp_path / "study.h5")
    os.unlink(path)
    with caplog.at_level(logging.WARNING, logger="forcehet.store"):
        Store(path).close()
    assert "re-created it for the 3 records" in caplog.text
    check_all(path)


def test_missing_records_folder_and_garbage_study_file(tmp_path, capsys):
    path = make_store(tmp_path / "study.h5")
    shutil.move(path + ".records", tmp_path / "moved")
    for mode in ("r", "a"):
        with pytest.raises(StoreError, match=r"records folder .* is missing"):
            Store(path, mode)
    assert not os.path.exists(path + ".records")  # mode "a" did not make an empty one
    cli_one_line_exit_2(capsys, "show", path)
    shutil.move(tmp_path / "moved", path + ".records")
    check_all(path)

    garbage = os.urandom(10_000)
    with open(path, "wb") as f:
        f.write(garbage)
    for mode in ("r", "a"):
        with pytest.raises(StoreError, match="not an HDF5 file"):
            Store(path, mode)
    assert Path(path).read_bytes() == garbage
    cli_one_line_exit_2(capsys, "show", path)


def test_stray_files_in_the_records_folder_are_not_records(tmp_path):
    path = make_store(tmp_path / "study.h5")
    folder = path + ".records"
    for name in ("notes.txt", "run%2fk00009.h5", ".abc.tmp", "x.h5.tmp"):
        with open(os.path.join(folder, name), "wb") as f:
            f.write(b"junk")
    os.mkdir(os.path.join(folder, "sub.h5"))
    check_all(path)
    assert not Store(path, "r").has("run/k00009")


def test_stale_temporary_files_go_but_not_a_live_writers(tmp_path):
    path = make_store(tmp_path / "study.h5")
    folder = path + ".records"
    dead, live = os.path.join(folder, ".dead.tmp"), os.path.join(folder, ".live.tmp")
    for name in (dead, live):
        with open(name, "wb") as f:
            f.write(b"partial")
    age_temp_files(path)
    fd = os.open(live, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)  # a writer still at work holds the lock of its file
    try:
        Store(path).close()
        assert temp_files(path) == [".live.tmp"]
    finally:
        os.close(fd)
    Store(path, "r").close()  # readers never delete anything
    assert temp_files(path) == [".live.tmp"]
    Store(path).close()
    assert temp_files(path) == []


def test_a_record_file_moved_to_another_key_or_overwritten_with_garbage(tmp_path, capsys):
    path = make_store(tmp_path / "study.h5")
    shutil.copy(record_file(path, KEYS[0]), record_file(path, KEYS[1]))
    with Store(path, "r") as s, pytest.raises(StoreError) as err:
        s.read(KEYS[1])
    msg = str(err.value)
    assert KEYS[1] in msg and record_file(path, KEYS[1]) in msg and "holds record" in msg
    with open(record_file(path, KEYS[2]), "wb") as f:
        f.write(os.urandom(3000))
    with Store(path, "r") as s:
        check_complete(s, KEYS[0])
        with pytest.raises(StoreError, match=f"record '{KEYS[2]}' is damaged"):
            s.read(KEYS[2])
        assert sorted(s.verify()) == KEYS[1:]
    err = cli_one_line_exit_2(capsys, "show", path)
    assert "k0000" in err


# -- damaged bytes ------------------------------------------------------------------------
def _chunk_ranges(file: str) -> list[tuple[str, int, int]]:
    """(dataset name, offset, size) of every stored chunk of every dataset in file."""
    out = []

    def visit(name, obj):
        if isinstance(obj, h5py.Dataset) and obj.chunks is not None:
            for c in range(obj.id.get_num_chunks()):
                info = obj.id.get_chunk_info(c)
                out.append((name, info.byte_offset, info.size))

    with h5py.File(file, "r") as f:
        f.visititems(visit)
    return out


def _read_or_store_error(path: str, key: str) -> bool:
    """Read key: True when it reads back complete and bitwise, False on a StoreError naming
    it and its file; any other outcome fails."""
    try:
        with Store(path, "r") as s:
            check_complete(s, key)
            s.metadata_of(key)
            s.listing()
        return True
    except StoreError as err:
        assert key in str(err) and record_file(path, key) in str(err), err
        return False


def test_flipped_bytes_inside_datasets_are_detected_and_named(tmp_path):
    path = make_store(tmp_path / "study.h5")
    file = record_file(path, KEYS[1])
    good = Path(file).read_bytes()
    chunks = _chunk_ranges(file)
    assert {name for name, _, _ in chunks} >= {"packing/positions", "contacts/force"}
    rng = np.random.default_rng(7)
    for _name, offset, size in chunks:
        bad = bytearray(good)
        for at in rng.integers(offset, offset + size, 5):
            bad[at] ^= 1 << int(rng.integers(8))
        if bad == bytearray(good):
            continue
        with open(file, "wb") as f:
            f.write(bad)
        with Store(path, "r") as s:
            with pytest.raises(StoreError, match=f"record '{KEYS[1]}' is damaged") as err:
                s.read(KEYS[1])
            assert file in str(err.value)
            for k in (KEYS[0], KEYS[2]):
                check_complete(s, k)
    with open(file, "wb") as f:
        f.write(good)
    check_all(path)


def test_zeroed_4kib_blocks_anywhere_are_detected_or_harmless(tmp_path):
    path = make_store(tmp_path / "study.h5")
    file = record_file(path, KEYS[0])
    good = Path(file).read_bytes()
    data = {(o // 4096) for _, o, s in _chunk_ranges(file) for o in range(o, o + s, 512)}
    detected = 0
    for block in range(0, (len(good) + 4095) // 4096):
        bad = bytearray(good)
        bad[block * 4096 : (block + 1) * 4096] = bytes(len(bad[block * 4096 : (block + 1) * 4096]))
        with open(file, "wb") as f:
            f.write(bad)
        ok = _read_or_store_error(path, KEYS[0])
        detected += not ok
        if block in data and bad != bytearray(good):
            assert not ok, f"zeroed block {block} inside the data was read back"
    assert detected >= len(data)
    with open(file, "wb") as f:
        f.write(good)
    check_all(path)


@pytest.mark.parametrize("what", ["record", "study"])
def test_random_byte_flips_never_pass_silently(tmp_path, what):
    """50 random bytes flipped anywhere in a record file (or the study file), 40 times: the
    record reads back bitwise, or a StoreError is raised (for the study file it names it)."""
    path = make_store(tmp_path / "study.h5")
    file = record_file(path, KEYS[2]) if what == "record" else path
    good = Path(file).read_bytes()
    rng = np.random.default_rng(2026)
    outcomes = []
    for _ in range(40):
        bad = bytearray(good)
        for at in rng.integers(0, len(good), 50):
            bad[at] ^= int(rng.integers(1, 256))
        with open(file, "wb") as f:
            f.write(bad)
        if what == "record":
            outcomes.append(_read_or_store_error(path, KEYS[2]))
        else:
            try:
                check_all(path)
                outcomes.append(True)
            except StoreError as err:
                assert path in str(err)
                outcomes.append(False)
    assert not all(outcomes)
    with open(file, "wb") as f:
        f.write(good)
    check_all(path)


def test_every_single_byte_of_the_study_file(tmp_path):
    """Each byte of the study file flipped in turn: it opens as before or a StoreError."""
    path = make_store(tmp_path / "study.h5", n=1)
    good = Path(path).read_bytes()
    errors = 0
    for at in range(len(good)):
        bad = bytearray(good)
        bad[at] ^= 0xFF
        with open(path, "wb") as f:
            f.write(bad)
        try:
            check_all(path, KEYS[:1])
        except StoreError:
            errors += 1
    assert errors > 0
    with open(path, "wb") as f:
        f.write(good)
    check_all(path, KEYS[:1])


def test_cli_reports_damage_in_one_line(tmp_path, capsys):
    path = make_store(tmp_path / "study.h5")
    file = record_file(path, KEYS[0])
    bad = bytearray(Path(file).read_bytes())
    for at in range(0, len(bad), len(bad) // 50):
        bad[at] ^= 0xA5
    with open(file, "wb") as f:
        f.write(bad)
    for argv in (("show", path), ("figures", path, "--out", str(tmp_path / "fig"))):
        err = cli_one_line_exit_2(capsys, *argv)
        assert KEYS[0] in err


# -- full disk, read-only folder ------------------------------------------------------------
@contextlib.contextmanager
def tmpfs(folder, size="2m"):
    """A small tmpfs mounted at folder (needs root), unmounted afterwards."""
    os.makedirs(folder, exist_ok=True)
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True,
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    try:
        yield str(folder)
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=True)


def test_full_disk_a_failed_write_leaves_every_earlier_record(tmp_path):
    with tmpfs(tmp_path / "small") as small:
        path = os.path.join(small, "study.h5")
        written = []
        with Store(path) as s:
            with pytest.raises(StoreError, match=r"not written .*No space left on device") as err:
                for i in range(1000):
                    s.write(f"run/k{i:05d}", **make_record(i))
                    written.append(f"run/k{i:05d}")
            assert f"run/k{len(written):05d}" in str(err.value)
            assert len(written) > 3
            assert temp_files(path) == []  # the failed write left nothing behind
            assert s.keys() == written
            for k in written:
                check_complete(s, k)
        check_all(path, written)
        os.unlink(record_file(path, written[-1]))  # space again: writing goes on
        with Store(path) as s:
            s.write(written[-1], **make_record(len(written) - 1))
        check_all(path, written)


def test_a_failing_fsync_raises_store_error_and_keeps_the_store(tmp_path, monkeypatch):
    path = make_store(tmp_path / "study.h5")

    def failing_fsync(fd):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(store_files.os, "fsync", failing_fsync)
    with Store(path, durable=True) as s, pytest.raises(StoreError, match="Input/output"):
        s.write("run/k00003", **make_record(3))
    monkeypatch.undo()
    assert temp_files(path) == []
    check_all(path)


def test_read_only_folder(tmp_path):
    if os.geteuid() == 0:
        ctx = tmpfs(tmp_path / "ro", size="8m")
    else:
        ctx = contextlib.nullcontext(str(tmp_path / "ro"))
        os.makedirs(tmp_path / "ro")
    with ctx as folder:
        path = make_store(os.path.join(folder, "study.h5"))
        with open(os.path.join(path + ".records", ".stale.tmp"), "wb") as f:
            f.write(b"partial")
        age_temp_files(path)
        if os.geteuid() == 0:
            subprocess.run(["mount", "-o", "remount,ro", folder], check=True)
        else:
            os.chmod(path + ".records", 0o555)
            os.chmod(folder, 0o555)
        try:
            check_all(path)
            with Store(path) as s:  # opening in mode "a" works; writing says why it cannot
                with pytest.raises(StoreError, match="not written"):
                    s.write("run/k00003", **make_record(3))
            check_all(path)
            with pytest.raises(StoreError, match="cannot create"):
                Store(os.path.join(folder, "new.h5"))
        finally:
            if os.geteuid() != 0:
                os.chmod(folder, 0o755)
                os.chmod(path + ".records", 0o755)
