"""The results store: one HDF5 file per study, one group per configuration.

Layout (format version :data:`FORMAT_VERSION`)::

    /                         attrs forcehet_store_format (int), forcehet_store (str)
    /records/<key>            one group per configuration, e.g. /records/vacancies/C6/seed3,
                              attrs forcehet_record = 1, n, n_contacts
        packing/              positions (N, 3) f8, radii (N,) f8, box (3,) f8, periodic (3,)
        contacts/             i (C,) i8, j (C,) i8, force (C,) f8 [+ extra (C, ...) arrays]
        observables/          nested dict (store_tree: scalars as attributes, arrays as data)
        relaxation/           MinimizeResult.summary()
        metadata/             protocol, parameters (incl. seed) ... and the provenance:
                              forcehet_version, git_revision, time_utc, host, versions

Every array is stored in its own dtype (float64 stays float64: a record reads back bitwise).

Crash safety. HDF5 is not safe against a process killed while it writes: it rewrites its
metadata in place. Each :meth:`Store.write` is therefore one transaction under a rollback
journal (:mod:`forcehet.store_journal`): h5py writes through a file object that appends new
data at the end of the file and keeps in-place changes in memory; at commit, the original
bytes of the pages about to change are saved in ``<file>-journal`` (fsynced) before they are
overwritten, and deleting the journal is the commit point. A writer killed at any moment
(SIGKILL included) leaves either the old file or the old file plus a journal, which the next
open rolls back. So a kill loses at most the configuration in flight, never the file; with
``durable=True`` (the default) every step is fsynced, which also covers power loss. The cost
of a write grows with the record, not with the file (no copy of the file is made).

Concurrency. Each operation takes an flock on the file (shared for reads, exclusive for a
write) and opens and closes HDF5 within it, so several processes may read and write one store;
their writes are serialised. A Store object may be shared by threads (it serialises them).

Cost per write, measured by benchmarks/benchmark_store.py (fcc N = 16,384 with its C = 98,304
contacts, observables including an (N,) array, 20 records already in the file, 3.0 MB per
record; the 2-core machine shared by several jobs, load ~5): median 35 ms per write with
``durable=True`` (25-39 ms; mostly the four fsyncs), 10 ms with ``durable=False``; reading one
record back takes 10 ms. The cost does not grow with the number of records already stored.
"""

from __future__ import annotations

import contextlib
import os
import threading
from collections.abc import Mapping

import h5py
import numpy as np

from forcehet.store import provenance
from forcehet.store.format import (
    FORMAT_VERSION,
    HDF5_SIGNATURE,
    RECORD,
    TAG,
    StoreError,
    StoreRecord,
    check_key,
    contact_arrays,
    read_record,
    walk_records,
    write_record,
)
from forcehet.store.journal import JournaledFile, LockTimeout, journal_path, lock, recover, unlock
from forcehet.store.tree import TreeError, read_tree
from forcehet.system.packing import Packing

__all__ = ["FORMAT_VERSION", "Store", "StoreError", "StoreRecord", "check_key", "contact_arrays"]


class Store:
    """One study's HDF5 results file.

    Args:
        path: the file. Mode "a" creates it when missing; "r" requires it.
        mode: "a" (read and write) or "r" (read only).
        timeout: seconds to wait for another process's lock before StoreError.
        durable: fsync each commit (power-loss safe); False keeps the SIGKILL safety only.

    Raises:
        StoreError: the file is not HDF5, is corrupted, is not a forcehet store, or has another
            format version.
    """

    def __init__(self, path, mode: str = "a", *, timeout: float = 60.0, durable: bool = True):
        if mode not in ("a", "r"):
            raise StoreError(f"mode must be 'a' or 'r', got {mode!r}")
        self.path = os.fspath(path)
        self.mode = mode
        self.timeout = float(timeout)
        self.durable = bool(durable)
        self._mutex = threading.RLock()
        flags = os.O_RDWR | os.O_CREAT if mode == "a" else os.O_RDONLY
        try:
            self._fd = os.open(self.path, flags, 0o644)
        except FileNotFoundError:
            what = "no such store" if mode == "r" else "cannot create the store (no such folder)"
            raise StoreError(f"{self.path}: {what}") from None
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot open the store ({exc.strerror})") from None
        try:
            self._initialise()
        except BaseException:
            os.close(self._fd)
            self._fd = -1
            raise

    # -- opening and locking --------------------------------------------------------------
    def _initialise(self) -> None:
        with self._locked(exclusive=self.mode == "a"):
            if os.fstat(self._fd).st_size == 0:
                if self.mode == "r":
                    raise StoreError(f"{self.path}: empty file, not a forcehet store")
                with self._h5_transaction(new=True) as f:
                    f.attrs["forcehet_store_format"] = np.int64(FORMAT_VERSION)
                    f.attrs.create("forcehet_store", TAG, dtype=h5py.string_dtype())
                    f.create_group("records", track_order=True)
            with self._h5_read():
                pass  # validates signature, tag and version

    @contextlib.contextmanager
    def _locked(self, exclusive: bool):
        if self._fd < 0:
            raise StoreError(f"{self.path}: the store is closed")
        with self._mutex:
            try:
                lock(self._fd, exclusive, self.timeout)
            except LockTimeout as exc:
                raise StoreError(f"{self.path}: {exc}") from None
            try:
                if os.path.exists(journal_path(self.path)):
                    self._recover(exclusive)
                yield
            finally:
                unlock(self._fd)

    def _recover(self, exclusive: bool) -> None:
        # A journal seen under our lock belongs to a dead writer (a live one holds LOCK_EX).
        if not exclusive:
            unlock(self._fd)
            try:
                lock(self._fd, True, self.timeout)
            except LockTimeout as exc:
                lock(self._fd, False, self.timeout)  # _locked releases it
                raise StoreError(f"{self.path}: {exc}") from None
        try:
            fd = self._fd if self.mode == "a" else os.open(self.path, os.O_RDWR)
        except OSError as exc:
            raise StoreError(
                f"{self.path}: an interrupted write must be rolled back, but the file is not "
                f"writable ({exc.strerror})"
            ) from None
        try:
            recover(fd, self.path)
        finally:
            if fd != self._fd:
                os.close(fd)
            if not exclusive:
                lock(self._fd, False, self.timeout)

    @contextlib.contextmanager
    def _h5_read(self):
        """The HDF5 file, validated, read-only; call under _locked."""
        with open(self.path, "rb") as raw:
            head = raw.read(8)
        if head != HDF5_SIGNATURE:  # a store is written without a user block
            raise StoreError(f"{self.path}: not an HDF5 file (no HDF5 signature at its start)")
        try:
            f = h5py.File(self.path, "r", locking=False)
        except OSError as exc:
            raise StoreError(f"{self.path}: corrupted HDF5 file ({exc})") from None
        with f:
            tag = f.attrs.get("forcehet_store")
            version = f.attrs.get("forcehet_store_format")
            if tag is None or version is None or "records" not in f:
                raise StoreError(f"{self.path}: an HDF5 file but not a forcehet store")
            if int(version) != FORMAT_VERSION:
                raise StoreError(
                    f"{self.path}: store format version {int(version)}; this forcehet reads "
                    f"version {FORMAT_VERSION}"
                )
            try:
                yield f
            except OSError as exc:  # HDF5 could not read an object: damaged bytes
                raise StoreError(f"{self.path}: corrupted HDF5 file ({exc})") from None

    @contextlib.contextmanager
    def _h5_transaction(self, new: bool = False):
        """The HDF5 file open for writing through the journal; commits on success."""
        jf = JournaledFile(self._fd, self.path, durable=self.durable)
        try:
            with h5py.File(jf, "w" if new else "r+") as f:
                yield f
        except BaseException:
            jf.abort()
            raise
        jf.commit()

    def _write_mode(self) -> None:
        if self.mode != "a":
            raise StoreError(f"{self.path}: the store is open read-only (mode 'r')")

    # -- public API -------------------------------------------------------------------------
    def write(
        self,
        key: str,
        *,
        packing: Packing,
        contacts=None,
        observables: Mapping | None = None,
        relaxation=None,
        metadata: Mapping | None = None,
        overwrite: bool = False,
    ) -> None:
        """Store one configuration atomically (all of it, or nothing if interrupted).

        Args:
            key: "/"-separated name, e.g. "vacancies/C6/seed3".
            packing: the forcehet.Packing.
            contacts: a forcehet.Contacts, a dict with i, j, force (and optional extra (C, ...)
                arrays), a tuple (i, j, force), or None.
            observables: nested dict of scalars, strings and arrays.
            relaxation: a MinimizeResult (its .summary() is stored) or a summary dict.
            metadata: nested dict: protocol, parameters (with the seed) ... The provenance
                fields (forcehet_version, git_revision, time_utc, host, ...) are added; a
                value given by the caller for one of them wins (to copy records).
            overwrite: replace an existing record (its old space is not reclaimed).

        Raises:
            StoreError: read-only store, bad key, key taken (without overwrite), or a value
                that cannot be stored.
        """
        self._write_mode()
        key = check_key(key)
        if not isinstance(packing, Packing):
            raise StoreError(f"packing must be a forcehet.Packing, got {type(packing).__name__}")
        cdict = contact_arrays(contacts, packing.n)
        if relaxation is not None and hasattr(relaxation, "summary"):
            relaxation = relaxation.summary()
        meta = {**provenance.collect(), **dict(metadata or {})}
        with self._locked(exclusive=True), self._h5_transaction() as f:
            parent = self._parent_for(f, key, overwrite)
            name = key.rsplit("/", 1)[-1]
            rec = parent.create_group(name, track_order=True)
            try:
                write_record(rec, packing, cdict, observables, relaxation, meta)
            except TreeError as exc:
                raise StoreError(f"{key}: {exc}") from None
            rec.attrs["n"] = np.int64(packing.n)
            rec.attrs["n_contacts"] = np.int64(-1 if cdict is None else cdict["i"].size)
            rec.attrs[RECORD] = np.int64(1)

    def _parent_for(self, f: h5py.File, key: str, overwrite: bool) -> h5py.Group:
        group = f["records"]
        *parents, name = key.split("/")
        for i, part in enumerate(parents):
            if part in group:
                group = group[part]
                if RECORD in group.attrs:
                    raise StoreError(
                        f"{key}: '{'/'.join(parents[: i + 1])}' is a record; a key cannot "
                        f"lie inside another"
                    )
            else:
                group = group.create_group(part, track_order=True)
        if name in group:
            if RECORD not in group[name].attrs:
                raise StoreError(f"{key}: the key is a prefix of other records")
            if not overwrite:
                raise StoreError(f"{key}: already stored (overwrite=True replaces it)")
            del group[name]
        return group

    def _record(self, f: h5py.File, key: str) -> h5py.Group:
        check_key(key)
        rec = f["records"].get(key)
        if not isinstance(rec, h5py.Group) or RECORD not in rec.attrs:
            raise KeyError(f"{self.path}: no record {key!r}")
        return rec

    def read(self, key: str) -> StoreRecord:
        """The configuration stored under key (KeyError when there is none)."""
        with self._locked(exclusive=False), self._h5_read() as f:
            rec = self._record(f, key)
            try:
                return read_record(rec, key)
            except (KeyError, OSError) as exc:
                raise StoreError(f"{self.path}: record {key!r} is corrupted ({exc})") from None

    def metadata_of(self, key: str) -> dict:
        """The metadata of one record, without reading its arrays."""
        with self._locked(exclusive=False), self._h5_read() as f:
            return read_tree(self._record(f, key)["metadata"])

    def has(self, key: str) -> bool:
        """Whether a complete record is stored under key."""
        with self._locked(exclusive=False), self._h5_read() as f:
            rec = f["records"].get(check_key(key))
            return isinstance(rec, h5py.Group) and RECORD in rec.attrs

    __contains__ = has

    def keys(self, prefix: str | None = None) -> list[str]:
        """Sorted keys of all records, or of those at or below prefix ("vacancies/C1" matches
        "vacancies/C1/seed0" but not "vacancies/C10/seed0")."""
        with self._locked(exclusive=False), self._h5_read() as f:
            return [key for key, _ in walk_records(f, prefix)]

    def listing(self, prefix: str | None = None) -> dict[str, dict]:
        """What the store holds, in one pass (for ``forcehet show``): {key: {"n": N,
        "n_contacts": C (-1 when none stored), "metadata": {...}}} at or below prefix."""
        with self._locked(exclusive=False), self._h5_read() as f:
            return {
                key: {
                    "n": int(rec.attrs["n"]),
                    "n_contacts": int(rec.attrs["n_contacts"]),
                    "metadata": read_tree(rec["metadata"]),
                }
                for key, rec in walk_records(f, prefix)
            }

    def __len__(self) -> int:
        return len(self.keys())

    def __iter__(self):
        return iter(self.keys())

    def close(self) -> None:
        """Release the file (no lock is held between operations; this closes the handle)."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        with contextlib.suppress(Exception):
            self.close()

    def __repr__(self) -> str:
        return f"Store({self.path!r}, mode={self.mode!r})"
