"""Extended XYZ (the format of OVITO and ASE) with radii and per-particle data.

One frame::

    N
    Lattice="Lx 0 0 0 Ly 0 0 0 Lz" Origin="0 0 0" pbc="T T F"
        Properties=species:S:1:pos:R:3:radius:R:1:coordination:I:1 ...     (one line)
    A x y z r z_i ...

OVITO maps ``pos`` to Position and ``radius`` to Radius; the per-particle contact number z is
the integer column ``coordination`` (not ``z``, which readers may take for a coordinate), and
any other (N,) array given becomes a column of its name. ASE (``ase.io.read``) and OVITO need
the species to be element symbols: size class k (k = 1 for the largest radius, 2 for the
next, ..., one class per distinct radius, up to 16; all class 1 when polydisperse) is written
as the element of atomic number k (H, He, Li, ...). The element stands for the size class
only: the radius is the per-particle ``radius`` column, which ASE keeps in
``atoms.arrays["radius"]`` and OVITO loads as the Radius property (which takes precedence over
an element's preset radius). Contacts cannot be held (the format has no bonds); write them
with :func:`forcehet.interop.write_lammps_data` and
:func:`forcehet.interop.write_lammps_bonds`.

Precision: reals are written with 17 significant digits, which reads back bitwise.
"""

from __future__ import annotations

import io
import os
import shlex

import numpy as np

from forcehet.interop._reading import naming_the_file
from forcehet.interop.mdanalysis import _types_by_radius
from forcehet.system.packing import Packing

_F = "%.17g"

#: The species written for size classes 1, 2, ...: the elements of atomic number 1..16.
ELEMENTS = ("H", "He", "Li", "Be", "B", "C", "N", "O", "F", "Ne", "Na", "Mg", "Al", "Si", "P", "S")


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
    species = np.array(ELEMENTS)[_types_by_radius(packing.radii) - 1]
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


def _header(path, line: str) -> dict:
    out = {}
    try:
        items = shlex.split(line)
    except ValueError as e:
        raise ValueError(f"{path}, line 2: unreadable comment line ({e})") from None
    for item in items:
        if "=" in item:
            key, value = item.split("=", 1)
            out[key] = value
    return out


def _read_xyz(path, periodic=None):
    path = os.fspath(path)
    with open(path) as f:
        first = f.readline()
        try:
            n = int(first.split()[0])
        except (IndexError, ValueError):
            raise ValueError(f"{path}, line 1: expected the atom count, got {first!r}") from None
        if n < 1:
            raise ValueError(f"{path}, line 1: atom count {n}; need N >= 1")
        head = _header(path, f.readline())
        rows = []
        for k in range(n):
            line = f.readline()
            if not line:
                raise ValueError(
                    f"{path}: truncated at line {k + 3}: {k} of the {n} atom lines announced on "
                    "line 1"
                )
            rows.append(line.split())
    if "Lattice" not in head:
        raise ValueError(f"{path}, line 2: no Lattice on the comment line (the box is needed)")
    try:
        lattice = np.array(head["Lattice"].split(), dtype=np.float64).reshape(3, 3)
    except ValueError:
        raise ValueError(
            f"{path}, line 2: Lattice needs 9 numbers, got {head['Lattice']!r}"
        ) from None
    if np.count_nonzero(lattice - np.diag(np.diag(lattice))):
        raise ValueError(f"{path}, line 2: a non-orthorhombic Lattice")
    spec = head.get("Properties", "species:S:1:pos:R:3").split(":")
    if len(spec) % 3:
        raise ValueError(f"{path}, line 2: Properties must be name:kind:width triples")
    widths = [int(w) for w in spec[2::3]]
    for k, row in enumerate(rows):
        if len(row) != sum(widths):
            raise ValueError(
                f"{path}, line {k + 3}: {len(row)} values; Properties announce {sum(widths)}"
            )
    table = np.array(rows, dtype=object).reshape(n, sum(widths))
    columns, at = {}, 0
    for name, kind, width in zip(spec[0::3], spec[1::3], widths):
        block = table[:, at : at + width]
        at += width
        try:
            if kind == "R":
                value = block.astype(np.float64)
            elif kind == "I":
                value = block.astype(np.int64)
            elif kind == "L":
                value = np.isin(block, ["T", "True", "1"])
            else:
                value = block.astype(str)
        except ValueError as e:
            raise ValueError(f"{path}: column {name!r} (kind {kind}): {e}") from None
        columns[name] = value[:, 0] if width == 1 else value
    if "pos" not in columns or "radius" not in columns:
        raise ValueError(f"{path}: needs pos and radius columns, found {list(columns)}")
    if periodic is None:
        periodic = tuple(v in ("T", "True") for v in head.get("pbc", "T T T").split())
    packing = Packing(columns.pop("pos"), columns.pop("radius"), np.diag(lattice), periodic)
    return packing, columns


def read_xyz(path, periodic=None):
    """Read the first frame of an extended-XYZ file with a diagonal Lattice and a radius column
    (as written by :func:`write_xyz`, ASE or OVITO).

    Args:
        path: the file.
        periodic: the periodic axes; None takes them from pbc=, else all periodic.

    Returns:
        (Packing, columns): columns is a dict of the other per-particle columns (species as a
        str array, coordination and other I columns int64, R columns float64).

    Raises:
        ValueError (naming the file and line): a bad atom count, a truncated file, rows of the
        wrong width or values of the wrong kind, no Lattice, a non-diagonal one, no pos or
        radius column.
    """
    path = os.fspath(path)
    return naming_the_file(path, lambda: _read_xyz(path, periodic))
