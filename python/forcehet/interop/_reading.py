"""The readers' one error contract: whatever goes wrong reading a file becomes a ValueError
that names the file."""

from __future__ import annotations


def naming_the_file(path: str, read, *, unreadable: tuple = (), what: str = "file"):
    """read() with its errors as ValueError naming `path`: undecodable bytes ("not a text
    file"), the exceptions in `unreadable` (a library's errors for a damaged file: "damaged or
    unreadable <what>"), and a ValueError that does not name the file yet (a Packing built
    from damaged values names its part; this says which file it came from)."""
    try:
        return read()
    except UnicodeDecodeError as exc:
        raise ValueError(f"{path}: not a text file ({exc.reason} at byte {exc.start})") from None
    except unreadable as exc:
        raise ValueError(f"{path}: damaged or unreadable {what} ({exc})") from None
    except ValueError as exc:
        if path in str(exc):
            raise
        raise ValueError(f"{path}: {exc}") from None
