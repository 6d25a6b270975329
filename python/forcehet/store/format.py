"""What is written inside one record, how it is read back and checked, and the record files.

See forcehet.store.results for the layout of a store and its crash-safety scheme. A record is
the same tree of groups in both layouts: the root of its own file (format version 2) or a
group /records/<key> of a single file (format version 1, and packed copies of version 2)::

    attrs forcehet_record = 1, n, n_contacts [, forcehet_key, forcehet_store_format]
    packing/        positions (N, 3) f8, radii (N,) f8, box (3,) f8, periodic (3,) bool
    contacts/       i (C,) i8, j (C,) i8, force (C,) f8 [+ extra (C, ...) arrays]
    observables/    nested dict (store.tree: scalars as attributes, arrays as datasets)
    relaxation/     MinimizeResult.summary()
    metadata/       protocol, parameters (incl. seed) ... and the provenance

Every array keeps its dtype (float64 stays float64: a record reads back bitwise). In format
version 2 every dataset is checksummed (store.tree) and the file is written with HDF5 format
bounds ``LIBVER`` (object headers, B-trees and heaps of HDF5 1.10, which carry checksums), so
that damaged data or metadata is detected on read instead of being returned.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from urllib.parse import quote, unquote

import h5py
import numpy as np

from forcehet.store.tree import ChecksumError, read_array, read_tree, write_array, write_tree
from forcehet.system.contact_network import contact_arrays as checked_contact_arrays
from forcehet.system.packing import Packing

#: Version of the layout written (see forcehet.store.results).
FORMAT_VERSION = 2
#: The single-file layout of earlier forcehet versions: read, and migrated when opened for
#: writing.
LEGACY_VERSION = 1
TAG = "forcehet results store"
RECORD = "forcehet_record"
KEY_ATTR = "forcehet_key"
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: HDF5 file-format bounds of the files written: structures of HDF5 >= 1.10, all checksummed.
LIBVER = ("v110", "latest")
#: Suffix of a record file; the stem is the percent-encoded key.
RECORD_SUFFIX = ".h5"
_NAME_MAX = 255


class StoreError(ValueError):
    """A store that cannot be used: not HDF5, corrupted, another format version, locked, or a
    key that is missing or already taken. The message names the file and the problem."""


@dataclass(frozen=True, eq=False)
class StoreRecord:
    """One configuration read back from a store.

    Attributes:
        key: its key, e.g. "vacancies/C6/seed3".
        packing: the forcehet.Packing (positions, radii, box, periodic; float64 bitwise).
        contacts_arrays: dict with i, j (int64) and force (float64) over the C contacts (and
            any extra arrays written), or None when no contacts were stored.
        observables: nested dict of scalars, strings and arrays ({} when none).
        relaxation: the minimisation summary dict, or None.
        metadata: nested dict: what the caller gave plus the provenance fields.
    """

    key: str
    packing: Packing
    contacts_arrays: dict | None
    observables: dict = field(default_factory=dict)
    relaxation: dict | None = None
    metadata: dict = field(default_factory=dict)


def check_key(key) -> str:
    """A valid record key: '/'-separated non-empty names, e.g. "vacancies/C6/seed3"."""
    if not isinstance(key, str) or not key:
        raise StoreError(f"key must be a non-empty string, got {key!r}")
    parts = key.split("/")
    if any(not p or p in (".", "..") or "\0" in p for p in parts):
        raise StoreError(
            f"key {key!r}: expected '/'-separated non-empty names (no leading, trailing or "
            f"double '/', no '.' or '..')"
        )
    return key


def record_name(key: str) -> str:
    """The file name of the record key: its percent-encoding (no '/') plus RECORD_SUFFIX,
    e.g. "vacancies%2FC6%2Fseed3.h5" (StoreError when longer than a file name may be)."""
    name = quote(check_key(key), safe="") + RECORD_SUFFIX
    if len(name.encode()) > _NAME_MAX:
        raise StoreError(
            f"key {key!r}: too long (its file name would have {len(name.encode())} bytes, "
            f"at most {_NAME_MAX})"
        )
    return name


def key_of_name(name: str) -> str | None:
    """The key whose record file is called name, or None when name is no record file."""
    if not name.endswith(RECORD_SUFFIX):
        return None
    key = unquote(name[: -len(RECORD_SUFFIX)])
    try:
        if quote(check_key(key), safe="") + RECORD_SUFFIX != name:
            return None  # not the canonical encoding: a file that the store did not write
    except StoreError:
        return None
    return key


def contact_arrays(contacts, n: int) -> dict | None:
    """system.contact_arrays, with a StoreError for bad input."""
    try:
        return checked_contact_arrays(contacts, n)
    except ValueError as e:
        raise StoreError(str(e)) from None


def write_record(rec, packing, cdict, observables, relaxation, meta, checksum=True) -> None:
    """Fill the empty group rec (contacts as checked by contact_arrays); TreeError for a
    value that cannot be stored. The record attributes are set by the caller."""
    pk = rec.create_group("packing")
    write_array(pk, "positions", packing.positions, "/packing/positions", checksum)
    write_array(pk, "radii", packing.radii, "/packing/radii", checksum)
    write_array(pk, "box", packing.box, "/packing/box", checksum)
    write_array(
        pk, "periodic", np.array(packing.periodic, dtype=bool), "/packing/periodic", checksum
    )
    if cdict is not None:
        cg = rec.create_group("contacts", track_order=True)
        for name, value in cdict.items():
            write_array(cg, name, value, f"/contacts/{name}", checksum)
    write_tree(rec.create_group("observables", track_order=True), observables or {}, "", checksum)
    if relaxation is not None:
        write_tree(rec.create_group("relaxation", track_order=True), relaxation, "", checksum)
    write_tree(rec.create_group("metadata", track_order=True), meta, "", checksum)


def walk_records(f: h5py.File, prefix: str | None) -> list[tuple[str, h5py.Group]]:
    """(key, group) of every record of a single-file store at or below prefix, by key."""
    root, base = f["records"], ""
    if prefix:
        base = check_key(prefix.rstrip("/"))
        root = root.get(base)
        if not isinstance(root, h5py.Group):
            return []
        if RECORD in root.attrs:
            return [(base, root)]
    out: list[tuple[str, h5py.Group]] = []

    def walk(group, path):
        for name, item in group.items():
            sub = f"{path}/{name}" if path else name
            if isinstance(item, h5py.Group):
                if RECORD in item.attrs:
                    out.append((sub, item))
                else:
                    walk(item, sub)

    walk(root, base)
    return sorted(out, key=lambda kv: kv[0])


def read_record(rec: h5py.Group, key: str, verify: bool = True) -> StoreRecord:
    """The StoreRecord of the record group rec; with verify every checksum is checked.

    Raises:
        ChecksumError, KeyError, OSError, ValueError ...: a damaged record (the caller names
        the record and the file).
    """
    pk = rec["packing"]
    packing = Packing(
        read_array(pk["positions"], verify),
        read_array(pk["radii"], verify),
        read_array(pk["box"], verify),
        tuple(bool(v) for v in read_array(pk["periodic"], verify)),
    )
    cg = rec.get("contacts")
    contacts = None if cg is None else {n: read_array(d, verify) for n, d in cg.items()}
    return StoreRecord(
        key=key,
        packing=packing,
        contacts_arrays=contacts,
        observables=read_tree(rec["observables"], verify),
        relaxation=read_tree(rec["relaxation"], verify) if "relaxation" in rec else None,
        metadata=read_tree(rec["metadata"], verify),
    )


__all__ = [
    "FORMAT_VERSION",
    "LEGACY_VERSION",
    "ChecksumError",
    "StoreError",
    "StoreRecord",
    "check_key",
    "contact_arrays",
    "key_of_name",
    "read_record",
    "record_name",
    "walk_records",
    "write_record",
]
