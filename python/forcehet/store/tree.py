"""Nested dicts of scalars, strings and NumPy arrays, to and from an HDF5 group.

Mapping (written by :func:`write_tree`, read back by :func:`read_tree`):

- dict -> subgroup (insertion order kept);
- None, bool, int, float, complex, str (and NumPy scalars) -> an attribute of the group;
  read back as the Python type (None is stored as an HDF5 null attribute);
- NumPy array, list or tuple -> a dataset, read back as a NumPy array of the same dtype and
  shape (strings as a ``str`` array). Floating point arrays are stored exactly (no cast).
"""

from __future__ import annotations

from collections.abc import Mapping

import h5py
import numpy as np

_STR = h5py.string_dtype("utf-8")
#: The dtype of the null attribute that stands for None.
_NONE = h5py.Empty("f8")


class TreeError(ValueError):
    """A value that the store cannot hold (names the key path)."""


def _check_name(name, where: str) -> str:
    if not isinstance(name, str) or not name or "/" in name or name in (".", "..") or "\0" in name:
        raise TreeError(
            f"{where}: key {name!r} is not a valid name (a non-empty string without '/')"
        )
    return name


def write_tree(group: h5py.Group, tree: Mapping, where: str = "") -> None:
    """Write the nested mapping `tree` into `group` (which should be empty)."""
    if not isinstance(tree, Mapping):
        raise TreeError(f"{where or 'value'}: expected a dict, got {type(tree).__name__}")
    for name, value in tree.items():
        path = f"{where}/{_check_name(name, where or '/')}"
        if isinstance(value, Mapping):
            write_tree(group.create_group(name, track_order=True), value, path)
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
            group.attrs.create(name, value, dtype=_STR)
        elif isinstance(value, (np.ndarray, list, tuple)):
            _write_array(group, name, value, path)
        else:
            raise TreeError(
                f"{path}: cannot store a {type(value).__name__}; use dicts, scalars, strings "
                f"or NumPy arrays"
            )


def _write_array(group: h5py.Group, name: str, value, path: str) -> None:
    arr = np.asarray(value)
    if arr.dtype.kind in "US" or (
        arr.dtype.kind == "O" and all(isinstance(v, str) for v in arr.ravel())
    ):
        ds = group.create_dataset(name, data=arr.astype(str).astype(object), dtype=_STR)
        ds.attrs["forcehet_kind"] = "str"
        return
    if arr.dtype.kind not in "biufc":
        raise TreeError(f"{path}: cannot store an array of dtype {arr.dtype}")
    group.create_dataset(name, data=arr)


def _scalar(value):
    if isinstance(value, h5py.Empty):
        return None
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    return value


def read_tree(group: h5py.Group) -> dict:
    """The nested dict stored in `group` by write_tree (attributes, datasets, subgroups)."""
    out: dict = {}
    for name, value in group.attrs.items():
        out[name] = _scalar(value)
    for name, item in group.items():
        if isinstance(item, h5py.Group):
            out[name] = read_tree(item)
        elif item.attrs.get("forcehet_kind") == "str":
            out[name] = np.asarray(item.asstr()[()], dtype=str)
        else:
            out[name] = item[()]
    return out
