"""The layout of a store file (format version FORMAT_VERSION): records, keys, contacts.

See forcehet.store for the layout diagram and the crash-safety scheme; this module holds what
is written inside one record and how it is read back.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import h5py
import numpy as np

from forcehet.store.tree import read_tree, write_tree
from forcehet.system.contact_network import contact_arrays as checked_contact_arrays
from forcehet.system.packing import Packing

#: Version of the file layout (see forcehet.store); a store of another version is refused.
FORMAT_VERSION = 1
TAG = "forcehet results store"
RECORD = "forcehet_record"
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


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


def contact_arrays(contacts, n: int) -> dict | None:
    """system.contact_arrays, with a StoreError for bad input."""
    try:
        return checked_contact_arrays(contacts, n)
    except ValueError as e:
        raise StoreError(str(e)) from None


def write_record(rec, packing, cdict, observables, relaxation, meta) -> None:
    """Fill the new record group rec (contacts as checked by contact_arrays)."""
    pk = rec.create_group("packing")
    pk.create_dataset("positions", data=packing.positions)
    pk.create_dataset("radii", data=packing.radii)
    pk.create_dataset("box", data=packing.box)
    pk.create_dataset("periodic", data=np.array(packing.periodic, dtype=bool))
    if cdict is not None:
        cg = rec.create_group("contacts", track_order=True)
        for name, value in cdict.items():
            cg.create_dataset(name, data=value)
    write_tree(rec.create_group("observables", track_order=True), observables or {})
    if relaxation is not None:
        write_tree(rec.create_group("relaxation", track_order=True), relaxation)
    write_tree(rec.create_group("metadata", track_order=True), meta)


def walk_records(f: h5py.File, prefix: str | None) -> list[tuple[str, h5py.Group]]:
    """(key, group) of every record at or below prefix, sorted by key."""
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


def read_record(rec: h5py.Group, key: str) -> StoreRecord:
    """The StoreRecord of the record group rec (KeyError/OSError when damaged)."""
    pk = rec["packing"]
    packing = Packing(
        pk["positions"][()],
        pk["radii"][()],
        pk["box"][()],
        tuple(bool(v) for v in pk["periodic"][()]),
    )
    cg = rec.get("contacts")
    contacts = None if cg is None else {n: d[()] for n, d in cg.items()}
    return StoreRecord(
        key=key,
        packing=packing,
        contacts_arrays=contacts,
        observables=read_tree(rec["observables"]),
        relaxation=read_tree(rec["relaxation"]) if "relaxation" in rec else None,
        metadata=read_tree(rec["metadata"]),
    )
