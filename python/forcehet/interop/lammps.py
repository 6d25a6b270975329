"""LAMMPS data files (read_data), atom_style sphere.

Written: a title line that records the periodic axes, the box ``0 L xlo xhi`` per axis, and
an Atoms section ``atom-ID atom-type diameter density x y z`` with density = 6 / (pi d^3), so
that every mass is 1 (physics.md). Atom types number the distinct diameters from the largest
(type 1), or are all 1 when there are more than 16. Positions are written as stored (not
wrapped): LAMMPS remaps atoms along periodic axes when it reads the file.

With contacts, the style becomes ``hybrid sphere bond`` (``atom-ID atom-type x y z diameter
density molecule-ID``, molecule-ID 0), since atom_style sphere has no bonds, and a Bonds
section lists ``bond-ID 1 atom1 atom2`` with the contact force as a trailing comment
(``# F``), which LAMMPS ignores: a data file has no per-bond value.

Precision: every real number is written with 17 significant digits, which reads back bitwise
(positions, diameters, box lengths; radii = diameter / 2 is exact in binary). Forces too.
"""

from __future__ import annotations

import io
import os

import numpy as np

from forcehet.interop.mdanalysis import _types_by_radius
from forcehet.system.contact_network import contact_arrays
from forcehet.system.packing import Packing

_F = "%.17g"


def _periodic_tag(periodic) -> str:
    return "".join("p" if p else "f" for p in periodic)


def write_lammps_data(path, packing: Packing, contacts=None) -> None:
    """Write packing (and contacts as bonds) as a LAMMPS data file.

    Args:
        path: the file (overwritten).
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts, a dict with i, j, force, a tuple, or None.

    Raises:
        ValueError: a contact of a particle with its own image (no LAMMPS bond can hold it).
    """
    c = contact_arrays(contacts, packing.n)
    if c is not None and np.any(c["i"] == c["j"]):
        raise ValueError(
            "contacts: a particle touches its own periodic image (a box smaller than a "
            "diameter); a LAMMPS bond needs two atoms"
        )
    n = packing.n
    d = packing.diameters
    types = _types_by_radius(packing.radii)
    density = 6.0 / (np.pi * d**3)
    ids = np.arange(1, n + 1)
    out = io.StringIO()
    out.write(
        f"forcehet packing periodic={_periodic_tag(packing.periodic)} (units d0 = k = m = 1)\n\n"
    )
    out.write(f"{n} atoms\n{int(types.max())} atom types\n")
    if c is not None:
        out.write(f"{c['i'].size} bonds\n1 bond types\n")
    for axis, length in zip("xyz", packing.box):
        out.write(f"0 {_F % length} {axis}lo {axis}hi\n")
    if c is None:
        out.write("\nAtoms # sphere\n\n")
        cols = np.column_stack([ids, types, d, density, packing.positions])
        np.savetxt(out, cols, fmt=["%d", "%d", _F, _F, _F, _F, _F])
    else:
        out.write("\nAtoms # hybrid sphere bond\n\n")
        cols = np.column_stack([ids, types, packing.positions, d, density, np.zeros(n)])
        np.savetxt(out, cols, fmt=["%d", "%d", _F, _F, _F, _F, _F, "%d"])
        out.write("\nBonds\n\n")
        bids = np.arange(1, c["i"].size + 1)
        cols = np.column_stack([bids, c["i"] + 1, c["j"] + 1, c["force"]])
        np.savetxt(out, cols, fmt="%d 1 %d %d # " + _F)
    with open(os.fspath(path), "w") as f:
        f.write(out.getvalue())


def _sections(text: str):
    """Header lines and {section title: (style comment, body lines)}."""
    lines = text.splitlines()
    header, sections, name, comment, body = [], {}, None, "", []
    keywords = ("Atoms", "Bonds", "Velocities", "Masses", "Pair Coeffs", "Bond Coeffs")
    for line in lines[1:]:
        stripped = line.strip()
        head = stripped.split("#", 1)[0].strip()
        if head in keywords:
            if name is not None:
                sections[name] = (comment, body)
            name = head
            comment = stripped.split("#", 1)[1].strip() if "#" in stripped else ""
            body = []
        elif name is None:
            if head:
                header.append(head)
        elif stripped:
            body.append(stripped)
    if name is not None:
        sections[name] = (comment, body)
    return lines[0] if lines else "", header, sections


def read_lammps_data(path, periodic=None):
    """Read a LAMMPS data file of style sphere or hybrid sphere bond (as written above).

    Args:
        path: the file.
        periodic: the periodic axes; None takes them from a forcehet title line, else all.

    Returns:
        (Packing, contacts): contacts dict i, j (0-based int64), force (float64, from the
        trailing comments; NaN where absent), or None without a Bonds section.

    Raises:
        ValueError: an unsupported atom style, or a box not aligned with the axes.
    """
    with open(os.fspath(path)) as f:
        title, header, sections = _sections(f.read())
    box = np.zeros(3)
    for line in header:
        words = line.split()
        if len(words) == 4 and words[2].endswith("lo") and words[3].endswith("hi"):
            axis = "xyz".index(words[2][0])
            box[axis] = float(words[1]) - float(words[0])
        elif len(words) >= 4 and words[-1] in ("xy", "xz", "yz") and float(words[0]) != 0.0:
            raise ValueError(f"{path}: a triclinic box; forcehet needs an orthorhombic one")
    if periodic is None:
        tag = title.split("periodic=", 1)[1][:3] if "periodic=" in title else "ppp"
        periodic = tuple(ch == "p" for ch in tag)
    if "Atoms" not in sections:
        raise ValueError(f"{path}: no Atoms section")
    style, body = sections["Atoms"]
    table = np.array(" ".join(body).split(), dtype=object).reshape(len(body), -1)
    ids = table[:, 0].astype(np.int64)
    order = np.argsort(ids, kind="stable")
    style = style or "sphere"
    if style == "sphere":
        d, xyz = table[:, 2], table[:, 4:7]
    elif style == "hybrid sphere bond":
        d, xyz = table[:, 5], table[:, 2:5]
    else:
        raise ValueError(f"{path}: atom style {style!r}; expected 'sphere' or 'hybrid sphere bond'")
    d = d.astype(np.float64)[order]
    positions = xyz.astype(np.float64)[order]
    packing = Packing(positions, d / 2.0, box, periodic)
    contacts = None
    if "Bonds" in sections:
        rows = sections["Bonds"][1]
        index = np.empty(ids.max() + 1, dtype=np.int64)
        index[ids[order]] = np.arange(ids.size)
        words = " ".join(rows).replace("#", " ").split()
        if len(words) == 5 * len(rows):  # every bond carries its force comment
            table = np.array(words, dtype=object).reshape(-1, 5)
            force = table[:, 4].astype(np.float64)
        else:
            table = np.array([r.split("#", 1)[0].split()[:4] for r in rows], dtype=object)
            force = np.full(len(rows), np.nan)
        pairs = table[:, 2:4].astype(np.int64).reshape(-1, 2)
        contacts = {"i": index[pairs[:, 0]], "j": index[pairs[:, 1]], "force": force}
    return packing, contacts
