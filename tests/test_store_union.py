"""Several stores read as one (store.union.StoreUnion): each group of keys from the first
store that holds it, never a group mixed from two stores; and `forcehet validate` on two."""

from __future__ import annotations

import numpy as np
import pytest

import forcehet as fh
from forcehet.cli import main
from forcehet.store import Store
from forcehet.store.union import StoreUnion


def record(tag: float, n: int = 8) -> dict:
    """A small record whose packing's first coordinate is `tag` (to tell stores apart)."""
    rng = np.random.default_rng(n)
    box = np.full(3, 4.0)
    pos = rng.uniform(0, 4.0, (n, 3))
    pos[0, 0] = tag
    contacts = {"i": np.array([0, 1]), "j": np.array([1, 2]), "force": np.array([1.0, 2.0])}
    return dict(
        packing=fh.Packing(pos, np.full(n, 0.5), box),
        contacts=contacts,
        observables={"z": 1.0},
        metadata={"kind": "vacancies", "scale": f"s{tag:g}"},
    )


@pytest.fixture()
def two_stores(tmp_path):
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    with Store(a, mode="a") as s:
        s.write("i/C1/seed0", **record(1.0))
        s.write("ii/C1/seed0", **record(1.0))
    with Store(b, mode="a") as s:
        s.write("i/C1/seed1", **record(2.0))  # group i is a's: never mixed in
        s.write("iii/C2/seed0", **record(2.0))
    return a, b


def test_each_group_from_the_first_store_that_holds_it(two_stores):
    a, b = two_stores
    with Store(a, mode="r") as sa, Store(b, mode="r") as sb:
        u = StoreUnion([sa, sb])
        assert sorted(u.keys()) == ["i/C1/seed0", "ii/C1/seed0", "iii/C2/seed0"]
        assert "i/C1/seed1" not in u
        assert u.read("iii/C2/seed0").packing.positions[0, 0] == 2.0
        assert u.read("i/C1/seed0").packing.positions[0, 0] == 1.0
        assert u.source("iii/C2/seed0") is sb
        assert u.metadata_of("ii/C1/seed0")["scale"] == "s1"
        with pytest.raises(KeyError, match="none of the stores"):
            u.read("i/C1/seed1")
        # the other order: group i now comes from b alone
        v = StoreUnion([sb, sa])
        assert sorted(k for k in v.keys() if k.startswith("i/")) == ["i/C1/seed1"]
    with pytest.raises(ValueError, match="at least one store"):
        StoreUnion([])


def test_the_fcc_reference_comes_with_protocol_i(two_stores, tmp_path):
    a, b = two_stores
    with Store(b, mode="a") as s:
        s.write("fcc/reference", **record(2.0))
    with Store(a, mode="r") as sa, Store(b, mode="r") as sb:
        # a gives protocol (i), so b's reference (another scale's crystal) is not taken
        assert "fcc/reference" not in StoreUnion([sa, sb])
        assert StoreUnion([sb, sa]).source("fcc/reference") is sb


def test_validate_reads_two_stores_as_one(tmp_path, capsys):
    # real records (forcehet run): protocol (i) in a, protocols (i) and (ii) in b
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    run = ["--quiet", "run", "vacancies", "--cells", "2", "--label", "C6"]
    for store, key, seed in ((a, "i/C6/seed0", "0"), (b, "i/C6/seed1", "1")):
        assert main([*run, "--seed", seed, "--store", str(store), "--key", key]) == 0
    run_ii = ["--quiet", "run", "bidisperse", "--cells", "2", "--label", "C6", "--seed", "0"]
    assert main([*run_ii, "--store", str(b), "--key", "ii/C6/seed0"]) == 0
    out = tmp_path / "report.md"
    assert main(["--quiet", "validate", str(a), str(b), "--out", str(out)]) == 0
    text = out.read_text()
    assert f"`forcehet validate {a} {b}`" in text
    assert f"- {a}: scale None, 1 configurations, groups i" in text
    assert f"- {b}: scale None, 1 configurations, groups ii" in text
    assert "Store: 2 configurations" in text
    capsys.readouterr()
    assert main(["--quiet", "validate", str(a), str(tmp_path / "missing.h5")]) == 2
    assert "missing.h5: no such file" in capsys.readouterr().err
