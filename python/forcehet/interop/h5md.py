"""H5MD files (the H5MD 1.1 specification, https://www.nongnu.org/h5md/h5md.html), one frame.

Layout written by :func:`write_h5md` (all reals float64, so everything reads back bitwise)::

    /h5md                  version [1, 1]; author (name), creator (name "forcehet", version)
    /particles/trajectory  the particle group (MDAnalysis reads only this name)
        box                dimension 3, boundary ("periodic" | "none" per axis)
            edges          time-dependent: step (1,), time (1,), value (1, 3), unit
        position           time-dependent: step (1,), time (1,), value (1, N, 3), unit
        radius             time-independent (N,), unit: the particle radii
        species            time-independent (N,) int: size class 0 = largest radius, 1, ...
    /connectivity/contacts (C, 2) int64 particle indices, particles_group -> the group
    /forcehet/contact_force (C,) float64, the contact force F_ij (k d0) of each row above

Units: forcehet's lengths are in d0 and times in sqrt(m / k); H5MD readers such as
MDAnalysis need a physical unit string they know, so the files label lengths with
``length_unit`` (default "Angstrom": one d0 is labelled 1 Å, and MDAnalysis with its default
convert_units=True then returns positions numerically in d0) and times with "ps". Set
``length_unit="nm"`` (or "pm", "fm") when d0 stands for that length in your system.

:func:`read_h5md` reads such a file, or a foreign H5MD file (one written by MDAnalysis, say)
given the radii, with h5py; values are returned as stored, without unit conversion.
"""

from __future__ import annotations

import os

import h5py
import numpy as np

from forcehet._core import __version__
from forcehet.interop._reading import naming_the_file
from forcehet.interop.mdanalysis import _types_by_radius
from forcehet.system.contact_network import contact_arrays
from forcehet.system.packing import Packing

#: The length units MDAnalysis's H5MD reader understands (H5MD unit notation).
LENGTH_UNITS = ("Angstrom", "nm", "pm", "fm")
_GROUP = "trajectory"


def _time_dependent(parent, name, value, unit=None):
    g = parent.create_group(name)
    g["step"] = np.zeros(1, dtype=np.int64)
    g["time"] = np.zeros(1, dtype=np.float64)
    g["time"].attrs["unit"] = "ps"
    g["value"] = np.asarray(value, dtype=np.float64)[np.newaxis]
    if unit is not None:
        g["value"].attrs["unit"] = unit
    return g


def write_h5md(
    path,
    packing: Packing,
    contacts=None,
    *,
    author: str = "forcehet",
    length_unit: str = "Angstrom",
) -> None:
    """Write packing (and contacts) as a one-frame H5MD file (layout: module docstring).

    Args:
        path: the .h5md file (overwritten).
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts, a dict with i, j, force, a tuple, or None.
        author: the H5MD author name.
        length_unit: the unit string lengths are labelled with, one of LENGTH_UNITS.

    Raises:
        ValueError: an unknown length_unit.
    """
    if length_unit not in LENGTH_UNITS:
        raise ValueError(f"length_unit must be one of {LENGTH_UNITS}, got {length_unit!r}")
    c = contact_arrays(contacts, packing.n)
    with h5py.File(os.fspath(path), "w") as f:
        h5md = f.create_group("h5md")
        h5md.attrs["version"] = np.array([1, 1], dtype=np.int32)
        h5md.create_group("author").attrs["name"] = author
        creator = h5md.create_group("creator")
        creator.attrs["name"] = "forcehet"
        creator.attrs["version"] = __version__
        g = f.create_group(f"particles/{_GROUP}")
        box = g.create_group("box")
        box.attrs["dimension"] = np.int32(3)
        box.attrs["boundary"] = np.array(
            [b"periodic" if p else b"none" for p in packing.periodic], dtype="S8"
        )
        _time_dependent(box, "edges", packing.box, length_unit)
        _time_dependent(g, "position", packing.positions, length_unit)
        g["radius"] = packing.radii
        g["radius"].attrs["unit"] = length_unit
        g["species"] = (_types_by_radius(packing.radii) - 1).astype(np.int32)
        if c is not None:
            conn = f.create_group("connectivity")
            conn["contacts"] = np.stack([c["i"], c["j"]], axis=1)
            conn["contacts"].attrs["particles_group"] = g.ref
            extra = f.create_group("forcehet")
            extra["contact_force"] = c["force"]
            extra["contact_force"].attrs["rows_of"] = "/connectivity/contacts"


def _value(path, g, name, frame):
    item = g[name]
    if isinstance(item, h5py.Dataset):  # time-independent
        return item[()]
    n = item["value"].shape[0]
    if not -n <= frame < n:
        raise ValueError(f"{path}: frame {frame} out of range; {g.name}/{name} has {n} frames")
    return item["value"][frame]


def _read_h5md(path, radii=None, periodic=None, *, frame: int = 0):
    path = os.fspath(path)
    with h5py.File(path, "r") as f:
        if "h5md" not in f or "particles" not in f or not len(f["particles"]):
            raise ValueError(f"{path}: not an H5MD file (needs /h5md and a /particles group)")
        name = _GROUP if _GROUP in f["particles"] else next(iter(f["particles"]))
        g = f["particles"][name]
        for element in ("position", "box"):
            if element not in g:
                raise ValueError(f"{path}: {g.name} has no {element} element")
        positions = np.asarray(_value(path, g, "position", frame), dtype=np.float64)
        box = g["box"]
        if "edges" not in box:
            raise ValueError(f"{path}: {box.name} has no edges (the box is needed)")
        edges = np.asarray(_value(path, box, "edges", frame), dtype=np.float64)
        if edges.shape == (3, 3):
            if np.count_nonzero(edges - np.diag(np.diag(edges))):
                raise ValueError(f"{path}: {box.name}/edges is triclinic; forcehet needs a cuboid")
            edges = np.diag(edges).copy()
        if edges.shape != (3,):
            raise ValueError(f"{path}: {box.name}/edges has shape {edges.shape}; need (3,)")
        if periodic is None:
            boundary = box.attrs.get("boundary")
            if boundary is None:
                raise ValueError(f"{path}: {box.name} has no boundary attribute; pass periodic")
            periodic = tuple(
                (b.decode() if isinstance(b, bytes) else str(b)) == "periodic" for b in boundary
            )
        if "radius" in g:
            radii = np.asarray(_value(path, g, "radius", frame), dtype=np.float64)
        elif radii is None:
            raise ValueError(f"{path}: {g.name} has no radius element; pass the radii")
        packing = Packing(positions, radii, edges, periodic)
        contacts = None
        if "connectivity/contacts" in f:
            pairs = np.asarray(f["connectivity/contacts"][()], dtype=np.int64)
            if pairs.ndim != 2 or pairs.shape[1] != 2:
                raise ValueError(f"{path}: /connectivity/contacts must be (C, 2), {pairs.shape}")
            force = np.full(pairs.shape[0], np.nan)
            if "forcehet/contact_force" in f:
                force = f["forcehet/contact_force"][()]
                if force.shape != (pairs.shape[0],):
                    raise ValueError(
                        f"{path}: /forcehet/contact_force has shape {force.shape}, "
                        f"expected ({pairs.shape[0]},) like /connectivity/contacts"
                    )
            contacts = contact_arrays((pairs[:, 0], pairs[:, 1], force), packing.n)
    return packing, contacts


def read_h5md(path, radii=None, periodic=None, *, frame: int = 0):
    """Read one frame of an H5MD file (written by write_h5md or by another program).

    Args:
        path: the file.
        radii: (N,) radii where the particle group has no ``radius`` element.
        periodic: the periodic axes; None takes them from box/boundary.
        frame: which frame (0-based; negative counts from the end).

    Returns:
        (Packing, contacts): positions, radii and box as stored (float64 bitwise for files
        written by write_h5md; no unit conversion); contacts dict i, j (int64), force (NaN
        where the file holds no forces) from /connectivity/contacts, or None.

    Raises:
        ValueError naming the file and the element: not H5MD, no position or box, a box that
        is not a diagonal cuboid, no radii.
    """
    path = os.fspath(path)
    # h5py's errors for a damaged file (bad signature, truncated, corrupt metadata) are
    # OSError, KeyError, RuntimeError or TypeError
    return naming_the_file(
        path,
        lambda: _read_h5md(path, radii, periodic, frame=frame),
        unreadable=(OSError, KeyError, RuntimeError, TypeError),
        what="HDF5 file",
    )
