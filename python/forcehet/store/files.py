"""Whole files made durable and then put in place by one rename; the commit lock; clean-up.

The POSIX recipe for replacing a file crash-safely: write the new content to a temporary file
in the same folder, fsync it, ``rename`` it over the final name (atomic: a reader or a crash
sees the old file or the new one, never a mixture), fsync the folder (the rename is durable).
A writer killed before the rename leaves only its temporary file, which no reader looks at.

Temporary files are called ``.<random>.tmp`` and are flock'ed by their writer from creation
to rename; :func:`remove_stale` deletes those whose lock is free (their writer died: the
kernel drops the lock with the process) and that are older than STALE_AFTER seconds.

All file operations go through the module attribute ``os`` (tests intercept them there).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import secrets
import time

#: Bytes per write call.
CHUNK = 1 << 16
TMP_SUFFIX = ".tmp"
LOCK_NAME = ".lock"
#: Age in seconds after which an unlocked temporary file counts as left by a dead writer.
STALE_AFTER = 30.0


class LockTimeout(OSError):
    """The commit lock of a store could not be taken within the time allowed."""


def fsync_dir(folder: str) -> None:
    """Make the entries of folder (creations, renames, removals) durable."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _flock(fd: int, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    delay = 0.001
    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            if time.monotonic() >= deadline:
                raise LockTimeout(
                    f"another process holds the store's commit lock (waited {timeout:g} s)"
                ) from None
            time.sleep(delay)
            delay = min(2 * delay, 0.05)


@contextlib.contextmanager
def commit_lock(folder: str, timeout: float):
    """The exclusive lock that serialises the commits (check, then rename) into folder."""
    fd = os.open(os.path.join(folder, LOCK_NAME), os.O_RDWR | os.O_CREAT, 0o644)
    try:
        _flock(fd, timeout)
        yield
    finally:
        os.close(fd)  # releases the lock


class TempFile:
    """data written to a new locked temporary file in folder (fsynced when durable).

    Use :meth:`commit` to rename it into place, or :meth:`discard`; until then no reader
    sees it.
    """

    def __init__(self, folder: str, data: bytes, durable: bool):
        self.folder = folder
        self.path = os.path.join(folder, f".{secrets.token_hex(8)}{TMP_SUFFIX}")
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            view = memoryview(data)
            done = 0
            while done < len(view):
                done += os.write(self._fd, view[done : done + CHUNK])
            if durable:
                os.fsync(self._fd)
        except BaseException:
            self.discard()
            raise
        self.durable = durable

    def commit(self, final: str, exclusive: bool = False) -> None:
        """Rename into place at final (a path in the same folder) and close.

        Args:
            exclusive: fail with FileExistsError rather than replace an existing final (a
                hard link, then removal of the temporary name).
        """
        try:
            if exclusive:
                try:
                    os.link(self.path, final)
                except OSError as exc:
                    if exc.errno not in (errno.EPERM, errno.ENOTSUP, errno.EOPNOTSUPP):
                        raise
                    # no hard links on this file system: check, then rename (not atomic)
                    if os.path.lexists(final):
                        raise FileExistsError(errno.EEXIST, "exists", final) from None
                    os.replace(self.path, final)
                else:
                    os.unlink(self.path)
            else:
                os.replace(self.path, final)
            if self.durable:
                fsync_dir(self.folder)
                parent = os.path.dirname(final)
                if os.path.realpath(parent) != os.path.realpath(self.folder):
                    fsync_dir(parent)
        finally:
            self.discard()

    def discard(self) -> None:
        """Close, and delete the temporary name if it is still there."""
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)


def remove_stale(folder: str) -> int:
    """Delete the temporary files of dead writers in folder; returns how many. Errors (a
    read-only folder, a file gone meanwhile) are ignored: the files are harmless."""
    removed = 0
    now = time.time()
    try:
        names = os.listdir(folder)
    except OSError:
        return 0
    for name in names:
        if not (name.startswith(".") and name.endswith(TMP_SUFFIX)):
            continue
        path = os.path.join(folder, name)
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            continue
        try:
            if now - os.fstat(fd).st_mtime < STALE_AFTER:
                continue
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # free: its writer is dead
            os.unlink(path)
            removed += 1
        except OSError:
            pass
        finally:
            os.close(fd)
    return removed
