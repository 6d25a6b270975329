"""Property-based tests of the file readers on damaged files (docs/reliability.md, "Bad
input"): valid files written by forcehet's writers, then truncated, with bytes flipped or lines
deleted by hypothesis. A read either returns a valid Packing or raises ValueError naming the
file (StoreError is a ValueError); never another exception, never a crash."""

from __future__ import annotations

import os
import tempfile
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import forcehet as fh
from forcehet import interop


def _packing():
    p = fh.fcc(1, phi=0.8)
    return fh.Packing(p.positions, p.radii * np.linspace(0.9, 1.0, p.n), p.box, (1, 1, 0))


WRITERS = {
    "xyz": (lambda path, p: interop.write_xyz(path, p), interop.read_xyz),
    "lammps": (lambda path, p: interop.write_lammps_data(path, p), interop.read_lammps_data),
    "h5md": (lambda path, p: interop.write_h5md(path, p), interop.read_h5md),
}


def _valid_bytes(kind: str) -> bytes:
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"valid.{kind}")
        WRITERS[kind][0](path, _packing())
        with open(path, "rb") as f:
            return f.read()


VALID = {kind: _valid_bytes(kind) for kind in WRITERS}


@st.composite
def damaged(draw, kind: str) -> bytes:
    data = bytearray(VALID[kind])
    how = draw(st.sampled_from(["truncate", "flip", "delete_line", "flip_many"]))
    if how == "truncate":
        return bytes(data[: draw(st.integers(0, len(data) - 1))])
    if how == "delete_line":
        lines = bytes(data).split(b"\n")
        del lines[draw(st.integers(0, len(lines) - 1))]
        return b"\n".join(lines)
    for _ in range(1 if how == "flip" else draw(st.integers(2, 20))):
        at = draw(st.integers(0, len(data) - 1))
        data[at] ^= draw(st.integers(1, 255))
    return bytes(data)


def _read(kind: str, blob: bytes):
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, f"damaged.{kind}")
        with open(path, "wb") as f:
            f.write(blob)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # readers may warn about what they repair
                out = WRITERS[kind][1](path)
        except ValueError as exc:
            assert path in str(exc) or os.path.basename(path) in str(exc), (
                f"{type(exc).__name__} names not the file: {exc}"
            )
            return None
    packing = out[0] if isinstance(out, tuple) else out
    assert isinstance(packing, fh.Packing)
    return packing


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_valid_files_read_back(kind):
    p = _read(kind, VALID[kind])
    assert np.array_equal(p.positions, _packing().positions)


@given(blob=damaged("xyz"))
def test_damaged_xyz(blob):
    _read("xyz", blob)


@given(blob=damaged("lammps"))
def test_damaged_lammps_data(blob):
    _read("lammps", blob)


@given(blob=damaged("h5md"))
def test_damaged_h5md(blob):
    _read("h5md", blob)
