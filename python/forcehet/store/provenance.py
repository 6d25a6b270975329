"""Where a result came from: forcehet version, git revision, UTC time, host.

Stored with every configuration of a :class:`forcehet.store.Store`.
"""

from __future__ import annotations

import datetime
import functools
import os
import platform
import subprocess
import sys


def version() -> str:
    """The forcehet version (from the compiled core, which is what computed the numbers)."""
    from forcehet._core import __version__

    return str(__version__)


@functools.lru_cache(maxsize=1)
def git_revision() -> str | None:
    """The git commit of the forcehet source tree, with "-dirty" when it has uncommitted
    changes; None when not known (an installed wheel, git missing).

    The environment variable FORCEHET_GIT_REVISION overrides the lookup (for installs built
    from a known commit). Cached: the answer cannot change within a process that matters.
    """
    env = os.environ.get("FORCEHET_GIT_REVISION")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))

    def git(*args):
        return subprocess.run(
            ["git", "-C", here, *args], capture_output=True, text=True, timeout=10, check=True
        ).stdout.strip()

    try:
        top = git("rev-parse", "--show-toplevel")
        # Only trust a repository that actually holds this file (not an enclosing unrelated one).
        if not os.path.abspath(__file__).startswith(os.path.abspath(top) + os.sep):
            return None
        rev = git("rev-parse", "HEAD")
        dirty = git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return rev + ("-dirty" if dirty else "")


@functools.lru_cache(maxsize=1)
def core_sha256() -> str | None:
    """The first 16 hex digits of the SHA-256 of the loaded compiled core (forcehet._core's
    file): which build computed the numbers, exactly, where git_revision names the source
    checkout at the time of writing (the two differ when the checkout moves on under a
    running process, or the core was built from other sources). None when the file cannot
    be read."""
    import hashlib

    from forcehet import _core

    try:
        with open(_core.__file__, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()[:16]
    except (OSError, AttributeError, TypeError):
        return None


def utc_now() -> str:
    """The current UTC time, ISO 8601 with microseconds, e.g. 2026-12-14T10:33:25.123456+00:00."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat()


def collect() -> dict:
    """The provenance fields stored with each configuration.

    Returns:
        dict with forcehet_version, git_revision (str or None), core_sha256 (str or None),
        time_utc, host, python, numpy and h5py versions.
    """
    import h5py
    import numpy

    return {
        "forcehet_version": version(),
        "git_revision": git_revision(),
        "core_sha256": core_sha256(),
        "time_utc": utc_now(),
        "host": platform.node(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "h5py": h5py.__version__,
    }
