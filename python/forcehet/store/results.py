"""The results store: one HDF5 file per configuration, made durable and renamed into place.

Layout (format version :data:`FORMAT_VERSION`), for the study file ``results/study.h5``::

    results/study.h5               the study file: attrs forcehet_store (str),
                                   forcehet_store_format = 2, forcehet_layout = "folder",
                                   forcehet_records = "study.h5.records" (relative folder)
    results/study.h5.records/      one HDF5 file per configuration, named by its key,
        vacancies%2FC6%2Fseed3.h5  percent-encoded: the record of key "vacancies/C6/seed3"
        .lock                      the commit lock (flock)
        .<random>.tmp              a write in progress (or left by a killed writer)

Each record file holds the groups packing, contacts, observables, relaxation and metadata at
its root (forcehet.store.format), the attributes forcehet_record, forcehet_key (the key, so
that a misplaced file is recognised), n and n_contacts; every dataset is checksummed and all
metadata is checksummed by HDF5 (forcehet.store.tree), so damage is reported, not read.

Why this design. HDF5 is not crash-safe: it rewrites its metadata in place, so a process
killed while it adds a dataset can leave a file that no longer opens, and making it safe needs
a journal (which earlier versions had). A journal must be matched with the file it belongs to,
and a file replaced or restored from a copy while a journal is left over gets rolled back onto
the wrong bytes. Here no file is ever modified: a record is written complete in memory (the
HDF5 core driver), written to a temporary file in the records folder, fsynced, and renamed to
its final name (``os.replace``, atomic), and the folder is fsynced: the POSIX recipe for
replacing a file (forcehet.store.files). The rename is the commit; there is nothing to recover
and nothing to match. A writer killed at any moment leaves the store as it was plus at most a
temporary file, which readers never look at and later writers delete. The folder itself is
the index (a listing of it is the list of keys), so there is no second structure that could
disagree with the records. The study file only identifies the store and names its folder; it
is written once, atomically, and never changed. SQLite was the alternative; it would put the
records in one file, but its hot journal or WAL file has the same pairing hazard, and records
as HDF5 files stay readable by any HDF5 tool (``h5dump results/study.h5.records/*.h5``).
:meth:`Store.pack` writes a single self-contained file of all records for sharing; it opens
read-only. To back up or move a store, copy the study file together with its records folder.

Older stores. A single-file store of format version 1 is read as it is in mode "r" (it has no
data checksums), and migrated in mode "a": every record is copied into the records folder,
checksummed, the old file is kept as ``study.h5.v1``, and the study file is replaced by a
version-2 one; the migration is logged as a warning. A ``study.h5-journal`` left by a killed
version-1 writer is refused with a message: it is never applied.

Durability. With ``durable=True`` (the default) the record and the folder are fsynced before
``write`` returns, so a record stored survives power loss too; with ``durable=False`` it
survives the death of the process (SIGKILL included), which needs no fsync.

Concurrency. Any number of processes and threads may read and write one store. Writes of
different keys proceed in parallel; only the commit (check that the key is free, rename) takes
an exclusive flock on the folder's lock file. Readers take no lock: a rename is atomic, so
they see each record either absent or complete. Writing the same key from two processes with
``overwrite=True`` leaves one of the two, complete.

Errors. Everything that can go wrong with the files (not HDF5, damaged, a checksum mismatch,
another format version, a full disk, a read-only folder) raises :class:`StoreError`, a
ValueError, whose message names the study file, and for a record its key and its file; no
h5py exception leaves this module. Reading a key that is not stored raises KeyError.
"""

from __future__ import annotations

import contextlib
import logging
import os
import secrets
import threading
from collections.abc import Mapping

import h5py
import numpy as np

from forcehet.store import files, provenance
from forcehet.store.format import (
    FORMAT_VERSION,
    HDF5_SIGNATURE,
    KEY_ATTR,
    LEGACY_VERSION,
    LIBVER,
    RECORD,
    TAG,
    StoreError,
    StoreRecord,
    check_key,
    contact_arrays,
    key_of_name,
    read_record,
    record_name,
    walk_records,
    write_record,
)
from forcehet.store.tree import TreeError, read_tree, set_str_attr
from forcehet.system.packing import Packing

__all__ = ["FORMAT_VERSION", "Store", "StoreError", "StoreRecord", "check_key", "contact_arrays"]

log = logging.getLogger("forcehet.store")

FOLDER_SUFFIX = ".records"
_FORMAT_ATTR = "forcehet_store_format"
_LAYOUT_ATTR = "forcehet_layout"
_RECORDS_ATTR = "forcehet_records"


def _reason(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) < 300 else text[:297] + "..."


def _h5_image(build) -> bytes:
    """The bytes of a new HDF5 file filled by build(file), made in memory."""
    name = f"forcehet-{secrets.token_hex(8)}.h5"
    with h5py.File(name, "w", driver="core", backing_store=False, libver=LIBVER) as f:
        build(f)
        f.flush()
        return f.id.get_file_image()


class Store:
    """One study's results: the study file and its folder of record files.

    Args:
        path: the study file, e.g. "results/study.h5". Mode "a" creates it (and its records
            folder "results/study.h5.records") when missing; "r" requires it.
        mode: "a" (read and write) or "r" (read only).
        timeout: seconds to wait for another process's commit lock before StoreError.
        durable: fsync each record and its folder before write returns (power-loss safe);
            False keeps the safety against the death of the process only.

    Raises:
        StoreError: the file is not HDF5, is damaged, is not a forcehet store, has a format
            version this forcehet does not read, or its records folder is missing.
    """

    def __init__(self, path, mode: str = "a", *, timeout: float = 60.0, durable: bool = True):
        if mode not in ("a", "r"):
            raise StoreError(f"mode must be 'a' or 'r', got {mode!r}")
        self.path = os.fspath(path)
        self.mode = mode
        self.timeout = float(timeout)
        self.durable = bool(durable)
        self._mutex = threading.RLock()
        self._closed = False
        #: The records folder (layout "folder"), or None for a single file read as it is.
        self.folder: str | None = None
        self._single_version = 0
        self._open()

    # -- opening ------------------------------------------------------------------------------
    def _parent(self) -> str:
        return os.path.dirname(os.path.abspath(self.path))

    def _default_folder(self) -> str:
        return os.path.abspath(self.path) + FOLDER_SUFFIX

    def _probe(self):
        """What is at self.path: "missing", "empty", ("folder", name) or ("single", v)."""
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return "missing"
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot open the store ({exc.strerror})") from None
        if not os.path.isfile(self.path):
            raise StoreError(f"{self.path}: not a file")
        if st.st_size == 0:
            return "empty"
        try:
            with open(self.path, "rb") as raw:
                head = raw.read(8)
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot open the store ({exc.strerror})") from None
        if head != HDF5_SIGNATURE:  # a store is written without a user block
            raise StoreError(f"{self.path}: not an HDF5 file (no HDF5 signature at its start)")
        try:
            with h5py.File(self.path, "r", locking=False) as f:
                tag = f.attrs.get("forcehet_store")
                version = f.attrs.get(_FORMAT_ATTR)
                layout = f.attrs.get(_LAYOUT_ATTR)
                records = f.attrs.get(_RECORDS_ATTR)
                has_records_group = "records" in f
        except Exception as exc:  # h5py raises OSError, RuntimeError, KeyError ... on damage
            raise StoreError(f"{self.path}: corrupted HDF5 file ({_reason(exc)})") from None
        if tag is None or version is None:
            raise StoreError(f"{self.path}: an HDF5 file but not a forcehet store")
        version = int(version)
        layout = layout.decode() if isinstance(layout, bytes) else layout
        if version == LEGACY_VERSION and has_records_group:
            return ("single", LEGACY_VERSION)
        if version == FORMAT_VERSION and layout == "packed" and has_records_group:
            return ("single", FORMAT_VERSION)
        if version == FORMAT_VERSION and layout == "folder" and records is not None:
            name = records.decode() if isinstance(records, bytes) else str(records)
            if not name or "/" in name or name in (".", ".."):
                raise StoreError(f"{self.path}: corrupted study file (records folder {name!r})")
            return ("folder", name)
        if version not in (LEGACY_VERSION, FORMAT_VERSION):
            raise StoreError(
                f"{self.path}: store format version {version}; this forcehet reads versions "
                f"{LEGACY_VERSION} and {FORMAT_VERSION}"
            )
        raise StoreError(f"{self.path}: an HDF5 file but not a forcehet store")

    def _open(self) -> None:
        if not os.path.isdir(self._parent()):
            what = (
                "no such store" if self.mode == "r" else "cannot create the store (no such folder)"
            )
            raise StoreError(f"{self.path}: {what}")
        found = self._probe()
        if found in ("missing", "empty"):
            if self.mode == "r":
                if found == "empty":
                    raise StoreError(f"{self.path}: empty file, not a forcehet store")
                hint = ""
                if os.path.isdir(self._default_folder()):
                    hint = (
                        f" (its records folder {self._default_folder()} exists: opening the "
                        f"store in mode 'a' re-creates the study file)"
                    )
                raise StoreError(f"{self.path}: no such store{hint}")
            self._create(replace=found == "empty")
            found = self._probe()
        kind, value = found
        if kind == "single":
            self._single_version = value
            if value == LEGACY_VERSION:
                self._refuse_legacy_journal()
                if self.mode == "a":
                    self._migrate()
                    found = self._probe()
                    kind, value = found
            elif self.mode == "a":
                raise StoreError(
                    f"{self.path}: a packed store (made by Store.pack for sharing) opens "
                    f"read-only; open it with mode 'r'"
                )
        if kind == "folder":
            self._single_version = 0
            folder = os.path.join(self._parent(), value)
            if not os.path.isdir(folder):
                raise StoreError(
                    f"{self.path}: its records folder {folder} is missing (moved or deleted?); "
                    f"a store is the study file together with that folder"
                )
            self.folder = folder
            if self.mode == "a":
                files.remove_stale(folder)

    def _create(self, replace: bool) -> None:
        """Make the records folder and the study file (atomically, never over another
        process's study file)."""
        folder = self._default_folder()
        try:
            os.makedirs(folder, exist_ok=True)
            if self.durable:
                files.fsync_dir(self._parent())
            adopted = [k for k in map(key_of_name, os.listdir(folder)) if k is not None]
            if adopted:
                log.warning(
                    "%s: the study file was missing; re-created it for the %d records in %s",
                    self.path,
                    len(adopted),
                    folder,
                )
            self._put_study_file(folder, exclusive=not replace)
        except StoreError:
            raise
        except OSError as exc:
            raise StoreError(f"{self.path}: cannot create the store ({_reason(exc)})") from None

    def _put_study_file(self, folder: str, exclusive: bool) -> None:
        def build(f):
            f.attrs[_FORMAT_ATTR] = np.int64(FORMAT_VERSION)
            set_str_attr(f.attrs, "forcehet_store", TAG)
            set_str_attr(f.attrs, _LAYOUT_ATTR, "folder")
            set_str_attr(f.attrs, _RECORDS_ATTR, os.path.basename(folder))

        tmp = files.TempFile(folder, _h5_image(build), self.durable)
        try:
            tmp.commit(self.path, exclusive=exclusive)
        except FileExistsError:
            pass  # another process created the store meanwhile: the caller reads theirs

    def _refuse_legacy_journal(self) -> None:
        journal = self.path + "-journal"
        if os.path.exists(journal):
            raise StoreError(
                f"{self.path}: a format-1 store with a journal {journal} left by a writer "
                f"that was killed; this forcehet does not apply old journals (a journal does "
                f"not identify its file). If {self.path} was not replaced since, roll it back "
                f"with the forcehet version that wrote it; otherwise delete the journal"
            )

    def _migrate(self) -> None:
        """Copy a format-1 single file into a records folder and switch the study file."""
        folder = self._default_folder()
        backup = self.path + ".v1"
        try:
            os.makedirs(folder, exist_ok=True)
            with files.commit_lock(folder, self.timeout):
                if self._probe() != ("single", LEGACY_VERSION):
                    return  # migrated by another process meanwhile
                have = {k for k in map(key_of_name, os.listdir(folder)) if k is not None}
                n = 0
                with h5py.File(self.path, "r", locking=False) as f:
                    for key, rec in walk_records(f, None):
                        if key in have:
                            continue
                        try:
                            r = read_record(rec, key, verify=False)
                        except Exception as exc:
                            raise StoreError(
                                f"{self.path}: record {key!r} is damaged ({_reason(exc)}); "
                                f"the format-1 file was not migrated"
                            ) from None
                        self._commit_record(
                            key, self._image(key, r, migrated=True), True, lock_held=True
                        )
                        n += 1
                if os.path.exists(backup) and not os.path.samefile(backup, self.path):
                    raise StoreError(
                        f"{self.path}: cannot migrate the format-1 file: {backup} exists"
                    )
                if not os.path.exists(backup):
                    os.link(self.path, backup)
                self._put_study_file(folder, exclusive=False)
        except StoreError:
            raise
        except files.LockTimeout as exc:
            raise StoreError(f"{self.path}: {exc}") from None
        except Exception as exc:
            raise StoreError(f"{self.path}: migration failed ({_reason(exc)})") from None
        log.warning(
            "%s: migrated the format-1 store to format %d: %d records in %s; the old file is "
            "kept as %s",
            self.path,
            FORMAT_VERSION,
            n,
            folder,
            backup,
        )

    # -- helpers --------------------------------------------------------------------------
    @contextlib.contextmanager
    def _op(self):
        with self._mutex:
            if self._closed:
                raise StoreError(f"{self.path}: the store is closed")
            yield

    def _damaged(self, key: str, where: str, exc: BaseException) -> StoreError:
        return StoreError(f"{self.path}: record {key!r} is damaged ({where}: {_reason(exc)})")

    @contextlib.contextmanager
    def _single_file(self):
        try:
            f = h5py.File(self.path, "r", locking=False)
        except Exception as exc:
            raise StoreError(f"{self.path}: corrupted HDF5 file ({_reason(exc)})") from None
        with f:
            yield f

    @contextlib.contextmanager
    def _record_group(self, key: str):
        """(group, verify) of record key, its damage turned into StoreError naming it."""
        check_key(key)
        if self.folder is None:
            with self._single_file() as f:
                try:
                    rec = f["records"].get(key)
                    found = isinstance(rec, h5py.Group) and RECORD in rec.attrs
                except Exception as exc:
                    raise self._damaged(key, self.path, exc) from None
                if not found:
                    raise KeyError(f"{self.path}: no record {key!r}")
                try:
                    yield rec, self._single_version == FORMAT_VERSION
                except (StoreError, KeyError) as exc:
                    if isinstance(exc, StoreError):
                        raise
                    raise self._damaged(key, self.path, exc) from None
                except Exception as exc:
                    raise self._damaged(key, self.path, exc) from None
            return
        try:
            file = os.path.join(self.folder, record_name(key))
        except StoreError:
            raise KeyError(f"{self.path}: no record {key!r}") from None
        if not os.path.isfile(file):
            raise KeyError(f"{self.path}: no record {key!r}")
        try:
            f = h5py.File(file, "r", locking=False)
        except Exception as exc:
            raise self._damaged(key, file, exc) from None
        try:
            with f:
                stored = f.attrs.get(KEY_ATTR)
                stored = stored.decode() if isinstance(stored, bytes) else stored
                if RECORD not in f.attrs or stored != key:
                    raise self._damaged(
                        key, file, ValueError(f"the file holds record {stored!r}, not this one")
                    )
                yield f, True
        except StoreError:
            raise
        except Exception as exc:
            raise self._damaged(key, file, exc) from None

    def _keys(self, prefix: str | None = None) -> list[str]:
        if self.folder is None:
            with self._single_file() as f:
                try:
                    return [key for key, _ in walk_records(f, prefix)]
                except StoreError:
                    raise
                except Exception as exc:
                    raise StoreError(f"{self.path}: corrupted HDF5 file ({_reason(exc)})") from None
        base = check_key(prefix.rstrip("/")) if prefix else None
        try:
            with os.scandir(self.folder) as entries:
                names = [e.name for e in entries if e.is_file()]
        except OSError as exc:
            raise StoreError(
                f"{self.path}: cannot list its records folder {self.folder} ({exc.strerror})"
            ) from None
        keys = (key_of_name(name) for name in names)
        return sorted(
            k
            for k in keys
            if k is not None and (base is None or k == base or k.startswith(base + "/"))
        )

    def _writable(self) -> None:
        if self.mode != "a":
            raise StoreError(f"{self.path}: the store is open read-only (mode 'r')")

    @staticmethod
    def _check_free(key: str, overwrite: bool, keys) -> None:
        existing = set(keys)
        parts = key.split("/")
        for i in range(1, len(parts)):
            parent = "/".join(parts[:i])
            if parent in existing:
                raise StoreError(f"{key}: '{parent}' is a record; a key cannot lie inside another")
        if any(k.startswith(key + "/") for k in existing):
            raise StoreError(f"{key}: the key is a prefix of other records")
        if key in existing and not overwrite:
            raise StoreError(f"{key}: already stored (overwrite=True replaces it)")

    @staticmethod
    def _image(key: str, r: StoreRecord, migrated: bool = False) -> bytes:
        cdict = r.contacts_arrays

        def build(f):
            write_record(f, r.packing, cdict, r.observables, r.relaxation, r.metadata)
            set_str_attr(f.attrs, "forcehet_store", TAG)
            f.attrs[_FORMAT_ATTR] = np.int64(FORMAT_VERSION)
            set_str_attr(f.attrs, KEY_ATTR, key)
            if migrated:
                f.attrs["forcehet_migrated_from_format"] = np.int64(LEGACY_VERSION)
            f.attrs["n"] = np.int64(r.packing.n)
            f.attrs["n_contacts"] = np.int64(-1 if cdict is None else cdict["i"].size)
            f.attrs[RECORD] = np.int64(1)

        try:
            return _h5_image(build)
        except TreeError as exc:
            raise StoreError(f"{key}: {exc}") from None

    def _commit_record(self, key: str, image: bytes, overwrite: bool, lock_held: bool) -> None:
        """Write image as the record file of key (taking the commit lock unless held)."""
        final = os.path.join(self.folder or self._default_folder(), record_name(key))
        folder = os.path.dirname(final)
        tmp = files.TempFile(folder, image, self.durable)
        try:
            if lock_held:
                tmp.commit(final)
                return
            with files.commit_lock(folder, self.timeout):
                self._check_free(key, overwrite, self._keys())
                tmp.commit(final)
        finally:
            tmp.discard()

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
            overwrite: replace an existing record.

        Raises:
            StoreError: read-only store, bad key, key taken (without overwrite), a value that
                cannot be stored, or a file system that refused the write (full disk,
                read-only folder); every record stored before is then intact.
        """
        with self._op():
            self._writable()
            key = check_key(key)
            record_name(key)
            if self.folder is None:  # pragma: no cover - mode "a" always has a folder
                raise StoreError(f"{self.path}: the store is read-only")
            if not isinstance(packing, Packing):
                raise StoreError(
                    f"packing must be a forcehet.Packing, got {type(packing).__name__}"
                )
            cdict = contact_arrays(contacts, packing.n)
            if relaxation is not None and hasattr(relaxation, "summary"):
                relaxation = relaxation.summary()
            meta = {**provenance.collect(), **dict(metadata or {})}
            self._check_free(key, overwrite, self._keys())  # fail before writing anything
            rec = StoreRecord(key, packing, cdict, observables or {}, relaxation, meta)
            image = self._image(key, rec)
            try:
                self._commit_record(key, image, overwrite, lock_held=False)
            except files.LockTimeout as exc:
                raise StoreError(f"{self.path}: {exc}") from None
            except OSError as exc:
                raise StoreError(
                    f"{self.path}: record {key!r} not written ({exc.strerror or _reason(exc)}); "
                    f"the records stored before are intact"
                ) from None

    def read(self, key: str) -> StoreRecord:
        """The configuration stored under key (KeyError when there is none; StoreError
        naming the record and its file when it is damaged)."""
        with self._op(), self._record_group(key) as (rec, verify):
            return read_record(rec, key, verify)

    def metadata_of(self, key: str) -> dict:
        """The metadata of one record, without reading its arrays."""
        with self._op(), self._record_group(key) as (rec, verify):
            return read_tree(rec["metadata"], verify)

    def relaxation_of(self, key: str) -> dict | None:
        """The relaxation summary of one record (None when it has none), without reading
        its arrays."""
        with self._op(), self._record_group(key) as (rec, verify):
            return read_tree(rec["relaxation"], verify) if "relaxation" in rec else None

    def has(self, key: str) -> bool:
        """Whether a complete record is stored under key."""
        with self._op():
            check_key(key)
            if self.folder is None:
                return key in self._keys(key)
            try:
                return os.path.isfile(os.path.join(self.folder, record_name(key)))
            except StoreError:
                return False  # a key too long to have a file is not stored

    __contains__ = has

    def keys(self, prefix: str | None = None) -> list[str]:
        """Sorted keys of all records, or of those at or below prefix ("vacancies/C1" matches
        "vacancies/C1/seed0" but not "vacancies/C10/seed0")."""
        with self._op():
            return self._keys(prefix)

    def listing(self, prefix: str | None = None) -> dict[str, dict]:
        """What the store holds (for ``forcehet show``): {key: {"n": N, "n_contacts": C (-1
        when none stored), "metadata": {...}}} at or below prefix."""
        out = {}
        with self._op():
            for key in self._keys(prefix):
                with self._record_group(key) as (rec, verify):
                    out[key] = {
                        "n": int(rec.attrs["n"]),
                        "n_contacts": int(rec.attrs["n_contacts"]),
                        "metadata": read_tree(rec["metadata"], verify),
                    }
        return out

    def verify(self, prefix: str | None = None) -> dict[str, str]:
        """Read every record at or below prefix in full; {key: what is wrong} of the damaged
        ones ({} when all are intact)."""
        bad = {}
        with self._op():
            for key in self._keys(prefix):
                try:
                    self.read(key)
                except StoreError as exc:
                    bad[key] = str(exc)
        return bad

    def pack(self, dest) -> str:
        """Write all records into one self-contained read-only HDF5 file at dest (for sharing;
        ``Store(dest, "r")`` reads it). Written atomically; every record is checked first.

        Returns:
            dest as a string.
        """
        dest = os.fspath(dest)
        folder = os.path.dirname(os.path.abspath(dest))
        with self._op():
            keys = self._keys()
            records = [self.read(k) for k in keys]  # checks every checksum

        def build(f):
            f.attrs[_FORMAT_ATTR] = np.int64(FORMAT_VERSION)
            set_str_attr(f.attrs, "forcehet_store", TAG)
            set_str_attr(f.attrs, _LAYOUT_ATTR, "packed")
            root = f.create_group("records", track_order=True)
            for r in records:
                g = root.create_group(r.key, track_order=True)
                write_record(
                    g, r.packing, r.contacts_arrays, r.observables, r.relaxation, r.metadata
                )
                set_str_attr(g.attrs, KEY_ATTR, r.key)
                g.attrs["n"] = np.int64(r.packing.n)
                g.attrs["n_contacts"] = np.int64(
                    -1 if r.contacts_arrays is None else r.contacts_arrays["i"].size
                )
                g.attrs[RECORD] = np.int64(1)

        try:
            files.TempFile(folder, _h5_image(build), self.durable).commit(dest)
        except OSError as exc:
            raise StoreError(f"{dest}: cannot write the packed store ({_reason(exc)})") from None
        return dest

    def __len__(self) -> int:
        return len(self.keys())

    def __iter__(self):
        return iter(self.keys())

    def close(self) -> None:
        """Mark the store closed (no file or lock is held between operations)."""
        self._closed = True

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Store({self.path!r}, mode={self.mode!r})"
