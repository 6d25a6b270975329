"""Extended XYZ (the format of OVITO and ASE) with radii and per-particle data.

One frame::

    N
    Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="0 0 0" pbc="T T F"
        Properties=species:S:1:pos:R:3:radius:R:1:coordination:I:1 ...     (one line)
    A x y z r z_i ...

OVITO maps ``pos`` to Position and ``radius`` to Radius; the per-particle contact number z is
the integer column ``coordination`` (not ``z``, which readers may take for a coordinate), and
any other (N,) array given becomes a column of its name. The species is "A" for the largest
radius, "B" for the next, ... (one type per distinct radius, up to 16). Contacts cannot be
held (the format has no bonds); write them as a LAMMPS data file or H5MD instead.

Precision: reals are written with 17 significant digits, which reads back bitwise.
"""

from __future__ import annotations

import io
import os
import shlex

import numpy as np

from forcehet.interop.mdanalysis import _types_by_radius
from forcehet.system.packing import Packing

_F = "%.17g"


def write_xyz(path, packing: Packing, z=None, *, comment: str = "", **columns) -> None:
    """Write one extended-XYZ frame.

    Args:
        path: the file (overwritten).
        packing: the forcehet.Packing.
        z: (N,) contact numbers (e.g. forcehet.contacts(p).z), the column "coordination".
        comment: free text stored as comment="..." on the second line.
        **columns: further (N,) arrays: integer, boolean (written 0/1, kind I) or real.

    Raises:
        ValueError: a column of the wrong length or kind.
    """
    n = packing.n
    cols = [("pos", "R", 3, packing.positions, _F), ("radius", "R", 1, packing.radii, _F)]
    extra = {"coordination": z, **columns} if z is not None else dict(columns)
    for name, value in extra.items():
        a = np.asarray(value)
        if a.shape != (n,):
            raise ValueError(f"column {name!r} must have shape ({n},), got {a.shape}")
        if a.dtype.kind in "biu":
            cols.append((name, "I", 1, a.astype(np.int64), "%d"))
        elif a.dtype.kind == "f":
            cols.append((name, "R", 1, a.astype(np.float64), _F))
        else:
            raise ValueError(f"column {name!r}: dtype {a.dtype} is not integer or real")
    letters = np.array([chr(ord("A") + k) for k in range(16)])
    species = letters[_types_by_radius(packing.radii) - 1]
    lx, ly, lz = (_F % v for v in packing.box)
    pbc = " ".join("T" if p else "F" for p in packing.periodic)
    props = "species:S:1:" + ":".join(f"{name}:{kind}:{width}" for name, kind, width, _, _ in cols)
    head = f'Lattice="{lx} 0 0 0 {ly} 0 0 0 {lz}" Origin="0 0 0" pbc="{pbc}" Properties={props}'
    if comment:
        head += ' comment="' + comment.replace("\n", " ").replace('"', "'") + '"'
    table = np.column_stack([np.asarray(v, dtype=np.float64).reshape(n, -1) for *_, v, _ in cols])
    fmt = " ".join(" ".join([f] * width) for _, _, width, _, f in cols)
    body = io.StringIO()
    np.savetxt(body, table, fmt=fmt)
    rows = body.getvalue().splitlines()
    with open(os.fspath(path), "w") as f:
        f.write(f"{n}\n{head}\n")
        f.write("\n".join(f"{s} {r}" for s, r in zip(species, rows)) + "\n")


def _header(line: str) -> dict:
    out = {}
    for item in shlex.split(line):
        if "=" in item:
            key, value = item.split("=", 1)
            out[key] = value
    return out


def read_xyz(path, periodic=None):
    """Read the first frame of an extended-XYZ file with a diagonal Lattice and a radius column.

    Args:
        path: the file.
        periodic: the periodic axes; None takes them from pbc=, else all periodic.

    Returns:
        (Packing, columns): columns is a dict of the other per-particle columns (species as a
        str array, coordination and other I columns int64, R columns float64).

    Raises:
        ValueError: no Lattice, a non-diagonal one, no pos or radius column.
    """
    with open(os.fspath(path)) as f:
        n = int(f.readline().split()[0])
        head = _header(f.readline())
        rows = [f.readline().split() for _ in range(n)]
    if "Lattice" not in head:
        raise ValueError(f"{path}: no Lattice on the comment line (the box is needed)")
    lattice = np.array(head["Lattice"].split(), dtype=np.float64).reshape(3, 3)
    if np.count_nonzero(lattice - np.diag(np.diag(lattice))):
        raise ValueError(f"{path}: a non-orthorhombic Lattice")
    spec = head.get("Properties", "species:S:1:pos:R:3").split(":")
    table = np.array(rows, dtype=object)
    columns, at = {}, 0
    for name, kind, width in zip(spec[0::3], spec[1::3], spec[2::3]):
        width = int(width)
        block = table[:, at : at + width]
        at += width
        if kind == "R":
            value = block.astype(np.float64)
        elif kind == "I":
            value = block.astype(np.int64)
        elif kind == "L":
            value = np.isin(block, ["T", "True", "1"])
        else:
            value = block.astype(str)
        columns[name] = value[:, 0] if width == 1 else value
    if "pos" not in columns or "radius" not in columns:
        raise ValueError(f"{path}: needs pos and radius columns, found {list(columns)}")
    if periodic is None:
        periodic = tuple(v == "T" for v in head.get("pbc", "T T T").split())
    packing = Packing(columns.pop("pos"), columns.pop("radius"), np.diag(lattice), periodic)
    return packing, columns
