"""Nested dicts of scalars, strings and NumPy arrays, to and from an HDF5 group.

Mapping (written by :func:`write_tree`, read back by :func:`read_tree`):

- dict -> subgroup (insertion order kept);
- None, bool, int, float, complex, str (and NumPy scalars) -> an attribute of the group;
  read back as the Python type (None is stored as an HDF5 null attribute);
- NumPy array, list or tuple -> a dataset, read back as a NumPy array of the same dtype and
  shape (strings as a ``str`` array). Floating point arrays are stored exactly (no cast).

Data checksums (``checksum=True``, format version 2): every array of one or more dimensions
is stored chunked with HDF5's Fletcher-32 filter, which HDF5 checks on every read; a 0-d
array (which HDF5 cannot filter) carries a CRC-32 of its bytes in the attribute
``forcehet_crc32``, checked by :func:`read_tree` (``verify=True``). A mismatch, or a dataset
with neither, raises :class:`ChecksumError` naming the dataset. Strings, as attributes or
arrays, are stored fixed-length UTF-8 (inside the checksummed object headers and chunks),
never variable-length: those live in HDF5's global heap, which has no checksum (a damaged
heap was seen to hang the HDF5 library). Attributes and all other metadata are covered by
HDF5's metadata checksums, present when the file is written with ``libver`` at least "v110"
(forcehet.store.format.LIBVER). ``checksum=False`` writes the format-1 way (variable-length
strings, no filter).
"""

from __future__ import annotations

import zlib
from collections.abc import Mapping

import h5py
import numpy as np

_STR = h5py.string_dtype("utf-8")
#: The dtype of the null attribute that stands for None.
_NONE = h5py.Empty("f8")


CRC_ATTR = "forcehet_crc32"


class TreeError(ValueError):
    """A value that the store cannot hold (names the key path)."""


class ChecksumError(ValueError):
    """Stored data that does not match its checksum (names the dataset)."""


def _crc(arr: np.ndarray) -> int:
    return zlib.crc32(np.ascontiguousarray(arr).tobytes())


def fixed_utf8(text) -> np.ndarray:
    """str or array of str -> fixed-length UTF-8 bytes, as h5py stores them inline (at least
    one byte wide: HDF5 has no zero-length strings)."""
    raw = np.vectorize(lambda t: str(t).encode("utf-8"), otypes=[object])(np.asarray(text))
    width = max([1, *(len(b) for b in raw.ravel())])
    return np.asarray(raw.astype(f"S{width}"), dtype=h5py.string_dtype("utf-8", length=width))


def set_str_attr(attrs, name: str, text: str, fixed: bool = True) -> None:
    """A string attribute, fixed-length UTF-8 (variable-length without fixed)."""
    if fixed:
        attrs.create(name, fixed_utf8(text))
    else:
        attrs.create(name, text, dtype=_STR)


def _check_name(name, where: str) -> str:
    if not isinstance(name, str) or not name or "/" in name or name in (".", "..") or "\0" in name:
        raise TreeError(
            f"{where}: key {name!r} is not a valid name (a non-empty string without '/')"
        )
    return name


def write_tree(group: h5py.Group, tree: Mapping, where: str = "", checksum: bool = True) -> None:
    """Write the nested mapping `tree` into `group` (which should be empty); with checksum,
    every dataset gets a Fletcher-32 filter or a CRC-32 attribute (module docstring)."""
    if not isinstance(tree, Mapping):
        raise TreeError(f"{where or 'value'}: expected a dict, got {type(tree).__name__}")
    for name, value in tree.items():
        path = f"{where}/{_check_name(name, where or '/')}"
        if isinstance(value, Mapping):
            write_tree(group.create_group(name, track_order=True), value, path, checksum)
        elif value is None:
            group.attrs[name] = _NONE
        elif isinstance(value, (bool, np.bool_)):
            group.attrs[name] = np.bool_(value)
        elif isinstance(value, (int, np.integer)):
            group.attrs[name] = np.int64(value)
        elif isinstance(value, (float, np.floating)):
            group.attrs[name] = np.float64(value)
        elif isinstance(value, (complex, np.complexfloating)):
            group.attrs[name] = np.complex128(value)
        elif isinstance(value, str):
            set_str_attr(group.attrs, name, value, checksum)
        elif isinstance(value, (np.ndarray, list, tuple)):
            write_array(group, name, value, path, checksum)
        else:
            raise TreeError(
                f"{path}: cannot store a {type(value).__name__}; use dicts, scalars, strings "
                f"or NumPy arrays"
            )


def write_array(group: h5py.Group, name: str, value, path: str, checksum: bool = True) -> None:
    """One array as the dataset group[name], in its own dtype (checksummed when asked)."""
    arr = np.asarray(value)
    if arr.dtype.kind in "US" or (
        arr.dtype.kind == "O" and all(isinstance(v, str) for v in arr.ravel())
    ):
        if not checksum:
            ds = group.create_dataset(name, data=arr.astype(str).astype(object), dtype=_STR)
        else:
            ds = _checked_dataset(group, name, fixed_utf8(arr))
        set_str_attr(ds.attrs, "forcehet_kind", "str", checksum)
        return
    if arr.dtype.kind not in "biufc":
        raise TreeError(f"{path}: cannot store an array of dtype {arr.dtype}")
    if checksum:
        _checked_dataset(group, name, arr)
    else:
        group.create_dataset(name, data=arr)


def _checked_dataset(group: h5py.Group, name: str, arr: np.ndarray) -> h5py.Dataset:
    if arr.ndim == 0:
        ds = group.create_dataset(name, data=arr)
        ds.attrs[CRC_ATTR] = np.uint32(_crc(arr))
        return ds
    return group.create_dataset(name, data=arr, fletcher32=True)


def read_array(ds: h5py.Dataset, verify: bool = True) -> np.ndarray:
    """The array in dataset ds; with verify, its checksum is checked (ChecksumError)."""
    raw = ds[()]  # HDF5 checks the Fletcher-32 checksums of the chunks here
    if verify and not ds.fletcher32:
        want = ds.attrs.get(CRC_ATTR)
        if want is None:
            raise ChecksumError(f"dataset {ds.name} carries no checksum")
        if int(want) != _crc(np.asarray(raw)):
            raise ChecksumError(f"dataset {ds.name} does not match its checksum")
    if _scalar(ds.attrs.get("forcehet_kind")) == "str":
        return np.asarray(ds.asstr()[()], dtype=str)
    return raw


def _scalar(value):
    if isinstance(value, h5py.Empty):
        return None
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_tree(group: h5py.Group, verify: bool = True) -> dict:
    """The nested dict stored in `group` by write_tree (attributes, datasets, subgroups);
    with verify, every dataset's checksum is checked (ChecksumError)."""
    out: dict = {}
    for name, value in group.attrs.items():
        out[name] = _scalar(value)
    for name, item in group.items():
        if isinstance(item, h5py.Group):
            out[name] = read_tree(item, verify)
        else:
            out[name] = read_array(item, verify)
    return out
