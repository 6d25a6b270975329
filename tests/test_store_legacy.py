"""Single-file stores of format version 1 (tests/data/store_v1.h5, written by the format-1
writer of forcehet, commit 3a3cbf8, from v1_records below): read as they are, migrated when
opened for writing, a leftover format-1 journal refused; and packed copies."""

from __future__ import annotations

import logging
import os
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

import forcehet as fh
from forcehet.store import FORMAT_VERSION, Store, StoreError

FIXTURE = Path(__file__).parent / "data" / "store_v1.h5"


def v1_records():
    """{key: write kwargs} of the records in tests/data/store_v1.h5."""
    rng = np.random.default_rng(11)
    p1 = fh.fcc(2)
    n = p1.n
    c = 3 * n
    contacts = {
        "i": rng.integers(0, n, c),
        "j": rng.integers(0, n, c),
        "force": rng.exponential(1.0, c),
        "normal": rng.normal(size=(c, 3)),
    }
    box = np.array([4.1, 4.3, 4.7])
    p2 = fh.Packing(
        rng.uniform(0, 1, (40, 3)) * box, rng.uniform(0.4, 0.5, 40), box, (True, True, False)
    )
    obs = {
        "z_mean": 5.875,
        "n": 7,
        "ok": True,
        "none": None,
        "label": "C6",
        "c": 1 + 2j,
        "pf": {"f": np.linspace(0, 3, 31), "counts": np.arange(30), "fit": {"s": 0.25}},
        "names": ["C1", "C12"],
        "scalar_array": np.array(2.5),
    }
    relax = {"converged": True, "steps": 321, "energy": 1.25e-9, "method": "fire"}
    return {
        "vacancies/C6/seed0": dict(
            packing=p1,
            contacts=contacts,
            observables=obs,
            relaxation=relax,
            metadata={"protocol": "vacancies", "parameters": {"seed": 0, "label": "C6"}},
        ),
        "sediment/seed1": dict(
            packing=p2, metadata={"protocol": "sediment", "parameters": {"seed": 1}}
        ),
    }


def check_v1_content(store: Store) -> None:
    want = v1_records()
    assert store.keys() == sorted(want)
    for key, w in want.items():
        r = store.read(key)
        for name in ("positions", "radii", "box"):
            assert getattr(r.packing, name).tobytes() == getattr(w["packing"], name).tobytes()
        assert r.packing.periodic == w["packing"].periodic
        if "contacts" in w:
            assert sorted(r.contacts_arrays) == sorted(w["contacts"])
            for name, value in w["contacts"].items():
                assert r.contacts_arrays[name].tobytes() == value.tobytes()
            o = r.observables
            assert o["z_mean"] == 5.875 and o["n"] == 7 and o["ok"] is True
            assert o["none"] is None and o["label"] == "C6" and o["c"] == 1 + 2j
            assert o["pf"]["f"].tobytes() == w["observables"]["pf"]["f"].tobytes()
            assert o["pf"]["counts"].dtype == np.arange(30).dtype
            assert o["pf"]["fit"] == {"s": 0.25}
            assert list(o["names"]) == ["C1", "C12"] and float(o["scalar_array"]) == 2.5
            assert r.relaxation == w["relaxation"]
        else:
            assert r.contacts_arrays is None and r.relaxation is None
        assert r.metadata["parameters"] == w["metadata"]["parameters"]
        assert r.metadata["git_revision"] == "3a3cbf8"  # the provenance of the old writer
        assert store.metadata_of(key) == r.metadata


def test_format_1_is_read_as_it_is(tmp_path):
    path = tmp_path / "study.h5"
    shutil.copy(FIXTURE, path)
    with Store(path, "r") as s:
        check_v1_content(s)
        assert "sediment/seed1" in s and len(s) == 2
        assert s.listing()["vacancies/C6/seed0"]["n_contacts"] == 96
        with pytest.raises(KeyError, match="no record"):
            s.read("sediment/seed2")
        with pytest.raises(StoreError, match="read-only"):
            s.write("x", packing=fh.fcc(1))
    assert path.read_bytes() == FIXTURE.read_bytes()
    assert sorted(os.listdir(tmp_path)) == ["study.h5"]


def test_format_1_is_migrated_in_mode_a(tmp_path, caplog):
    path = tmp_path / "study.h5"
    shutil.copy(FIXTURE, path)
    with caplog.at_level(logging.WARNING, logger="forcehet.store"):
        s = Store(path)
    assert "migrated the format-1 store to format 2: 2 records" in caplog.text
    assert "study.h5.v1" in caplog.text
    assert (tmp_path / "study.h5.v1").read_bytes() == FIXTURE.read_bytes()
    with h5py.File(path, "r") as f:
        assert int(f.attrs["forcehet_store_format"]) == FORMAT_VERSION
    check_v1_content(s)
    s.write("new/seed0", packing=fh.fcc(1))
    assert s.keys() == ["new/seed0", "sediment/seed1", "vacancies/C6/seed0"]
    s.close()
    rec = str(path) + ".records/vacancies%2FC6%2Fseed0.h5"
    with h5py.File(rec, "r") as f:  # the migrated records are checksummed
        assert f["packing/positions"].fletcher32 and f["contacts/normal"].fletcher32
        assert int(f.attrs["forcehet_migrated_from_format"]) == 1
    caplog.clear()
    with caplog.at_level(logging.WARNING, logger="forcehet.store"), Store(path) as s:
        assert len(s) == 3
    assert caplog.text == ""  # migrated once


def test_a_format_1_journal_is_refused_never_applied(tmp_path):
    path = tmp_path / "study.h5"
    shutil.copy(FIXTURE, path)
    journal = tmp_path / "study.h5-journal"
    journal.write_bytes(b"FHJRNL01" + os.urandom(200))
    for mode in ("r", "a"):
        with pytest.raises(StoreError, match=r"journal .* left by a writer that was killed"):
            Store(path, mode)
    assert path.read_bytes() == FIXTURE.read_bytes()
    journal.unlink()
    check_v1_content(Store(path, "r"))


def test_pack_makes_one_read_only_file(tmp_path):
    path = tmp_path / "study.h5"
    shutil.copy(FIXTURE, path)
    with Store(path) as s:
        s.pack(tmp_path / "shared.h5")
    with pytest.raises(StoreError, match=r"packed store .* read-only"):
        Store(tmp_path / "shared.h5")
    with Store(tmp_path / "shared.h5", "r") as p:
        check_v1_content(p)
    with h5py.File(tmp_path / "shared.h5", "r") as f:
        assert f["records/vacancies/C6/seed0/packing/positions"].fletcher32
