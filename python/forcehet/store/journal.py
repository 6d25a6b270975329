"""Crash-safe in-place updates of one file: a rollback journal under an advisory lock.

HDF5 rewrites metadata in place (superblock, group B-trees and heaps, object headers) while a
dataset is being added, so a process killed in the middle of an h5py write can leave a file
that no longer opens. The store therefore never lets HDF5 touch the committed bytes directly.
h5py writes through :class:`JournaledFile`, a Python file object (h5py's ``fileobj`` driver):

- bytes beyond the committed length ``L`` (new datasets, which HDF5 allocates at the end of
  the file) go straight to the file: until commit nothing refers to them;
- bytes inside ``[0, L)`` (rewritten metadata) are kept in memory, page by page.

Commit, after h5py has closed the file (so the image is complete):

1. write ``<path>-journal``: ``L`` and the *original* content of every page about to change,
   then a footer with a CRC-32; fsync it and the folder;
2. fsync the file (the appended bytes are durable);
3. write the new pages in place, truncate to the new length, fsync;
4. delete the journal and fsync the folder: this is the commit point.

Recovery (:func:`recover`, run under the exclusive lock whenever a journal is found): a journal
with a valid footer means step 3 may have been cut short: its pages are written back and the
file truncated to ``L``. A journal without a valid footer means step 3 never began: the file
is only truncated to ``L``. Either way the file is again exactly the last committed state.
The journal is the scheme of SQLite's rollback journal, applied under HDF5.

Locking: ``flock`` on the file (exclusive for a transaction, shared for a read), released by
the kernel when a process dies, so a journal found while holding the exclusive lock is
always the remnant of a dead writer.
"""

from __future__ import annotations

import fcntl
import os
import struct
import time
import zlib

PAGE = 4096
_HEAD = struct.Struct("<8sQ")  # magic, committed length L
_ENTRY = struct.Struct("<QQ")  # offset, length
_FOOT = struct.Struct("<8sQI")  # magic, number of entries, crc32 of everything before
_MAGIC_HEAD = b"FHJRNL01"
_MAGIC_FOOT = b"FHJEND01"


class LockTimeout(OSError):
    """The lock on a store could not be taken within the time allowed."""


def journal_path(path: str) -> str:
    """The journal of a store file: ``<path>-journal`` in the same folder."""
    return os.fspath(path) + "-journal"


def _fsync_dir(path: str) -> None:
    fd = os.open(os.path.dirname(os.path.abspath(path)) or ".", os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def lock(fd: int, exclusive: bool, timeout: float) -> None:
    """flock fd, polling until timeout seconds have passed (LockTimeout then)."""
    op = (fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH) | fcntl.LOCK_NB
    deadline = time.monotonic() + timeout
    delay = 0.001
    while True:
        try:
            fcntl.flock(fd, op)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                raise LockTimeout(
                    f"the store is locked by another process (waited {timeout:g} s)"
                ) from None
            time.sleep(delay)
            delay = min(2 * delay, 0.05)


def unlock(fd: int) -> None:
    fcntl.flock(fd, fcntl.LOCK_UN)


def recover(fd: int, path: str) -> bool:
    """Roll back an interrupted transaction; call with the exclusive lock held.

    Returns:
        True if a journal was found (and the file restored), False if there was none.
    """
    jpath = journal_path(path)
    try:
        with open(jpath, "rb") as jf:
            data = jf.read()
    except FileNotFoundError:
        return False
    if len(data) >= _HEAD.size:
        magic, length = _HEAD.unpack_from(data, 0)
        if magic == _MAGIC_HEAD:
            entries = _parse_complete(data)
            for offset, chunk in entries or ():
                os.pwrite(fd, chunk, offset)
            os.ftruncate(fd, length)
            os.fsync(fd)
    # A journal shorter than its header was cut before anything was appended: nothing to undo.
    os.unlink(jpath)
    _fsync_dir(path)
    return True


def _parse_complete(data: bytes):
    """The (offset, bytes) entries of a journal with a valid footer, else None."""
    if len(data) < _HEAD.size + _FOOT.size:
        return None
    body, foot = data[: -_FOOT.size], data[-_FOOT.size :]
    magic, count, crc = _FOOT.unpack(foot)
    if magic != _MAGIC_FOOT or zlib.crc32(body) != crc:
        return None
    entries, pos = [], _HEAD.size
    for _ in range(count):
        offset, length = _ENTRY.unpack_from(body, pos)
        pos += _ENTRY.size
        entries.append((offset, body[pos : pos + length]))
        pos += length
    return entries if pos == len(body) else None


class JournaledFile:
    """A binary file object for h5py's fileobj driver that defers in-place changes to commit.

    Args:
        fd: an open read-write descriptor of the store file, exclusively locked by the caller.
        path: the store's path (the journal goes next to it).
        durable: fsync at each step (power-loss safety); without it the scheme still survives
            the death of the process (SIGKILL), since the kernel keeps every completed write.
    """

    def __init__(self, fd: int, path: str, durable: bool = True):
        self._fd = fd
        self._path = os.fspath(path)
        self._durable = durable
        self._committed = os.fstat(fd).st_size  # L
        self._size = self._committed
        self._pos = 0
        self._pages: dict[int, bytearray] = {}
        self._closed = False
        # The journal header goes first: once anything is appended, recovery must know L.
        with open(journal_path(self._path), "wb") as jf:
            jf.write(_HEAD.pack(_MAGIC_HEAD, self._committed))

    # -- the file-object protocol used by h5py ------------------------------------------
    def seek(self, offset: int, whence: int = 0) -> int:
        base = {0: 0, 1: self._pos, 2: self._size}[whence]
        self._pos = base + offset
        return self._pos

    def tell(self) -> int:
        return self._pos

    def seekable(self) -> bool:
        return True

    def readable(self) -> bool:
        return True

    def writable(self) -> bool:
        return True

    def flush(self) -> None:
        pass  # durability is the business of commit()

    def read(self, size: int = -1) -> bytes:
        if size < 0:
            size = max(self._size - self._pos, 0)
        buf = bytearray(size)
        n = self.readinto(buf)
        return bytes(buf[:n])

    def readinto(self, buf) -> int:
        view = memoryview(buf).cast("B")
        want = len(view)
        pos, done = self._pos, 0
        while done < want:
            at = pos + done
            if at < self._committed:
                page, off = divmod(at, PAGE)
                n = min(want - done, PAGE - off, self._committed - at)
                content = self._pages.get(page)
                if content is not None:
                    view[done : done + n] = content[off : off + n]
                else:
                    view[done : done + n] = os.pread(self._fd, n, at).ljust(n, b"\0")
            else:
                n = want - done
                got = os.pread(self._fd, n, at) if at < self._size else b""
                view[done : done + len(got)] = got
                view[done + len(got) : done + n] = bytes(n - len(got))  # zeros past the end
            done += n
        self._pos += want
        return want

    def write(self, data) -> int:
        view = memoryview(data).cast("B")
        total = len(view)
        pos, done = self._pos, 0
        while done < total:
            at = pos + done
            if at < self._committed:
                page, off = divmod(at, PAGE)
                n = min(total - done, PAGE - off, self._committed - at)
                content = self._pages.get(page)
                if content is None:
                    start = page * PAGE
                    stop = min(start + PAGE, self._committed)
                    content = bytearray(os.pread(self._fd, stop - start, start))
                    self._pages[page] = content
                content[off : off + n] = view[done : done + n]
            else:
                n = total - done
                os.pwrite(self._fd, view[done:], at)
            done += n
        self._pos += total
        self._size = max(self._size, pos + total)
        return total

    def truncate(self, size: int | None = None) -> int:
        size = self._pos if size is None else int(size)
        if size >= self._committed:
            os.ftruncate(self._fd, size)
        # Shrinking below L is deferred to commit (the original tail is journaled first).
        self._size = size
        return size

    def close(self) -> None:
        self._closed = True

    @property
    def closed(self) -> bool:
        return self._closed

    # -- transaction --------------------------------------------------------------------
    def commit(self) -> None:
        """Make the written state the committed one (steps 1-4 of the module docstring)."""
        L = self._committed
        changes, undo = [], []
        for page in sorted(self._pages):
            start = page * PAGE
            new = bytes(self._pages[page])
            old = os.pread(self._fd, len(new), start)
            if new != old and start < self._size:
                changes.append((start, new[: self._size - start]))
                undo.append((start, old))
        if self._size < L:
            undo.append((self._size, os.pread(self._fd, L - self._size, self._size)))
        jpath = journal_path(self._path)
        body = bytearray(_HEAD.pack(_MAGIC_HEAD, L))
        for offset, old in undo:
            body += _ENTRY.pack(offset, len(old)) + old
        body += _FOOT.pack(_MAGIC_FOOT, len(undo), zlib.crc32(body))
        # Overwrite in place (the header bytes are unchanged), never truncate first: at every
        # moment the journal starts with a valid header, so recovery always knows L.
        with open(jpath, "r+b") as jf:
            jf.write(body)
            jf.truncate(len(body))
            if self._durable:
                jf.flush()
                os.fsync(jf.fileno())
        if self._durable:
            _fsync_dir(self._path)
            os.fsync(self._fd)
        for offset, new in changes:
            os.pwrite(self._fd, new, offset)
        os.ftruncate(self._fd, self._size)
        if self._durable:
            os.fsync(self._fd)
        os.unlink(jpath)
        if self._durable:
            _fsync_dir(self._path)
        self._pages.clear()
        self._committed = self._size

    def abort(self) -> None:
        """Discard the transaction: drop the appended bytes and the journal."""
        os.ftruncate(self._fd, self._committed)
        self._pages.clear()
        self._size = self._committed
        try:
            os.unlink(journal_path(self._path))
        except FileNotFoundError:
            pass
