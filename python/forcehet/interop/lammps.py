"""LAMMPS data files (read_data) and per-bond contact forces (a "dump local" file).

Written: a title line that records the periodic axes, the box ``0 L xlo xhi`` per axis, and
an Atoms section ``atom-ID atom-type diameter density x y z`` (atom_style sphere) with
density = 6 / (pi d^3), so that every mass is 1 (physics.md). Atom types number the distinct
diameters from the largest (type 1), or are all 1 when there are more than 16. Positions are
written as stored (not wrapped): LAMMPS remaps atoms along periodic axes when it reads the
file.

With contacts, the style becomes ``hybrid sphere bond`` (``atom-ID atom-type x y z diameter
density molecule-ID``, molecule-ID 0), since atom_style sphere has no bonds, and a Bonds
section lists ``bond-ID 1 atom1 atom2`` with the contact force as a trailing comment
(``# F``), which LAMMPS ignores: a data file has no per-bond value. A LAMMPS run on such a
file needs ``special_bonds lj/coul 1 1 1``: LAMMPS's default (0 0 0) removes the pair
interaction of every bonded pair, i.e. of every contact (:func:`lammps_input` writes it).
:func:`write_lammps_bonds` writes the forces as a real per-bond quantity, a LAMMPS "dump
local" file (``index atom1 atom2 force nx ny nz``) that OVITO's Load trajectory modifier
attaches to the bonds of the data file.

Read: the files above and what LAMMPS's write_data emits for atom_style sphere (``atom-ID
atom-type diameter density x y z`` + image flags) and hybrid sphere bond (title ``Atoms #
hybrid``: ``atom-ID atom-type x y z diameter density molecule-ID`` + image flags), with its
Masses, Pair Coeffs, Bond Coeffs and Velocities sections (skipped). Positions are returned as
written, shifted by the box origin (xlo, ylo, zlo) so that the box is [0, L); image flags are
ignored (LAMMPS wraps atoms into the box, which a periodic axis does not distinguish).

Pair potential: LAMMPS's ``pair_style harmonic/cut`` is E = k (r_c - r)^2 for r < r_c, the
same law as forcehet's V = k (d_ij - r)^2 (no factor 1/2) with r_c = d_ij per type pair.

Precision: every real number is written with 17 significant digits, which reads back bitwise
(positions, diameters, box lengths; radii = diameter / 2 is exact in binary). Forces too.
"""

from __future__ import annotations

import io
import os

import numpy as np

from forcehet.interop._reading import naming_the_file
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
    note = "; contacts as bonds: run with special_bonds lj/coul 1 1 1" if c is not None else ""
    out.write(
        f"forcehet packing periodic={_periodic_tag(packing.periodic)} (units d0 = k = m = 1"
        f"{note})\n\n"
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


_SECTIONS = (
    "Atoms", "Velocities", "Masses", "Bonds", "Angles", "Dihedrals", "Impropers", "Ellipsoids",
    "Lines", "Triangles", "Bodies", "Pair Coeffs", "PairIJ Coeffs", "Bond Coeffs",
    "Angle Coeffs", "Dihedral Coeffs", "Improper Coeffs", "BondBond Coeffs",
    "BondAngle Coeffs", "MiddleBondTorsion Coeffs", "EndBondTorsion Coeffs",
    "AngleTorsion Coeffs", "AngleAngleTorsion Coeffs", "BondBond13 Coeffs",
    "AngleAngle Coeffs", "Atom Type Labels", "Bond Type Labels",
)  # fmt: skip


def _sections(path, lines):
    """The title, the header lines [(line number, words)] and {section: (style comment,
    [(line number, words)])} of a data file; '#' starts a comment everywhere but the title."""
    header, sections, name = [], {}, None
    for number, line in enumerate(lines[1:], start=2):
        head, _, comment = line.partition("#")
        head = head.strip()
        if head in _SECTIONS:
            if head in sections:
                raise ValueError(f"{path}, line {number}: a second {head} section")
            name = head
            sections[name] = (comment.strip(), [])
        elif not head:
            continue
        elif name is None:
            header.append((number, head.split()))
        else:
            sections[name][1].append((number, head.split()))
    return (lines[0] if lines else ""), header, sections


def _table(path, section, rows, width):
    """(rows, width) array of strings; ValueError naming the line with the wrong width."""
    for number, words in rows:
        if len(words) != width:
            raise ValueError(
                f"{path}, line {number} ({section}): {len(words)} values, expected {width}"
            )
    return np.array([w for _, w in rows], dtype=object).reshape(len(rows), width)


def _numbers(path, section, table, rows, dtype, what):
    try:
        return table.astype(dtype)
    except ValueError:
        for (number, _), row in zip(rows, table):
            try:
                row.astype(dtype)
            except ValueError:
                raise ValueError(
                    f"{path}, line {number} ({section}): {what} must be "
                    f"{'integers' if dtype is np.int64 else 'numbers'}, got {' '.join(row)}"
                ) from None
        raise


#: Columns (after atom-ID, atom-type) of the atom styles read: where x y z, diameter start.
_STYLES = {
    "sphere": {"width": 7, "xyz": 4, "diameter": 2, "molecule": None},
    "hybrid sphere bond": {"width": 8, "xyz": 2, "diameter": 5, "molecule": 7},
    "hybrid bond sphere": {"width": 8, "xyz": 2, "diameter": 6, "molecule": 5},
}


def _hybrid_order(path, table, atom_style):
    """The sub-style order of a write_data "Atoms # hybrid" section (the file does not name
    them): "sphere bond" or "bond sphere", from which column holds integer molecule IDs."""
    if atom_style is not None:
        return atom_style

    def integral(col):
        v = table[:, col].astype(np.float64)
        return bool(np.all(v == np.round(v)))

    def positive(col):
        return bool(np.all(table[:, col].astype(np.float64) > 0))

    sphere_bond = positive(5) and positive(6) and integral(7)
    bond_sphere = integral(5) and positive(6) and positive(7)
    if sphere_bond and not bond_sphere:
        return "hybrid sphere bond"
    if bond_sphere and not sphere_bond:
        return "hybrid bond sphere"
    raise ValueError(
        f"{path}: 'Atoms # hybrid' without sub-styles and columns that fit neither "
        "'sphere bond' nor 'bond sphere' unambiguously; pass atom_style='hybrid sphere bond' "
        "or 'hybrid bond sphere'"
    )


def _read_lammps_data(path, periodic=None, *, atom_style=None):
    path = os.fspath(path)
    with open(path) as f:
        lines = f.read().splitlines()
    title, header, sections = _sections(path, lines)
    box, origin, counts = np.full(3, np.nan), np.zeros(3), {}
    for number, words in header:
        try:
            if len(words) == 4 and words[2][1:] == "lo" and words[3][1:] == "hi":
                axis = "xyz".index(words[2][0])
                lo, hi = float(words[0]), float(words[1])
                box[axis], origin[axis] = hi - lo, lo
            elif len(words) == 6 and words[3:] == ["xy", "xz", "yz"]:
                if any(float(w) != 0.0 for w in words[:3]):
                    raise ValueError(
                        f"{path}, line {number}: a triclinic box; forcehet needs an "
                        "orthorhombic one"
                    )
            elif len(words) >= 2 and words[1] in ("atoms", "bonds"):
                counts[words[1]] = (number, int(words[0]))
        except ValueError as e:
            if "triclinic" in str(e):
                raise
            raise ValueError(
                f"{path}, line {number}: unreadable header line {' '.join(words)}"
            ) from None
    if np.isnan(box).any():
        missing = [a for a, v in zip("xyz", box) if np.isnan(v)]
        raise ValueError(
            f"{path}: header has no {', '.join(a + 'lo ' + a + 'hi' for a in missing)}"
        )
    if not np.all(box > 0):
        raise ValueError(f"{path}: box lengths {box.tolist()} must be > 0 (xhi > xlo)")
    if periodic is None:
        tag = title.split("periodic=", 1)[1][:3] if "periodic=" in title else "ppp"
        periodic = tuple(ch == "p" for ch in tag)
    if "Atoms" not in sections:
        raise ValueError(f"{path}: no Atoms section")
    comment, rows = sections["Atoms"]
    if "atoms" not in counts:
        raise ValueError(f"{path}: header has no 'N atoms' line")
    line, n = counts["atoms"]
    if n != len(rows):
        raise ValueError(
            f"{path}, line {line}: header says {n} atoms, the Atoms section has {len(rows)}"
        )
    if n == 0:
        raise ValueError(f"{path}: 0 atoms; a packing needs N >= 1")
    style = atom_style or comment or "sphere"
    if style not in ("sphere", "hybrid", *_STYLES):
        raise ValueError(
            f"{path}, Atoms section: atom style {style!r}; expected 'sphere', 'hybrid sphere "
            "bond' (also written by LAMMPS's write_data as 'hybrid') or 'hybrid bond sphere'"
        )
    width = 7 if style == "sphere" else 8
    first = len(rows[0][1])
    if first == width + 3:  # image flags ix iy iz, as write_data adds them
        width += 3
    table = _table(path, "Atoms", rows, width)
    numbers = _numbers(path, "Atoms", table[:, 2:], rows, np.float64, "the values")
    ids = _numbers(path, "Atoms", table[:, :2], rows, np.int64, "atom-ID and atom-type")[:, 0]
    if style == "hybrid":
        style = _hybrid_order(path, table[:, :8], atom_style)
    cols = _STYLES[style]
    unique, count = np.unique(ids, return_counts=True)
    if np.any(count > 1):
        dup = unique[count > 1][0]
        lines_at = [rows[k][0] for k in np.flatnonzero(ids == dup)[:2]]
        raise ValueError(
            f"{path}, lines {lines_at[0]} and {lines_at[1]} (Atoms): atom-ID {dup} twice"
        )
    order = np.argsort(ids, kind="stable")
    d = numbers[:, cols["diameter"] - 2][order]
    positions = numbers[:, cols["xyz"] - 2 : cols["xyz"] + 1][order] - origin
    bad = np.flatnonzero(~(d > 0))
    if bad.size:
        raise ValueError(
            f"{path}, line {rows[order[bad[0]]][0]} (Atoms): diameter {d[bad[0]]}; "
            "point particles (0) and negative diameters are not spheres"
        )
    packing = Packing(positions, d / 2.0, box, periodic)
    contacts = None
    if "Bonds" in sections:
        brows = sections["Bonds"][1]
        if "bonds" in counts and counts["bonds"][1] != len(brows):
            line, nb = counts["bonds"]
            raise ValueError(
                f"{path}, line {line}: header says {nb} bonds, the Bonds section has {len(brows)}"
            )
        force = np.full(len(brows), np.nan)
        for k, (number, _) in enumerate(brows):
            tail = lines[number - 1].partition("#")[2].split()
            if tail:
                try:
                    force[k] = float(tail[0])
                except ValueError:
                    pass
        btable = _table(path, "Bonds", brows, 4)
        pairs = _numbers(path, "Bonds", btable, brows, np.int64, "bond-ID, type and atoms")[:, 2:]
        index = np.searchsorted(unique, pairs)
        found = (index < unique.size) & (unique[np.minimum(index, unique.size - 1)] == pairs)
        if not found.all():
            k = int(np.flatnonzero(~found.all(axis=1))[0])
            missing = pairs[k][~found[k]][0]
            raise ValueError(
                f"{path}, line {brows[k][0]} (Bonds): atom-ID {missing} is not in Atoms"
            )
        # Particles are in the order of the sorted IDs: an ID's rank is its particle index.
        contacts = {"i": index[:, 0].astype(np.int64), "j": index[:, 1].astype(np.int64)}
        contacts["force"] = force
    elif counts.get("bonds", (0, 0))[1]:
        raise ValueError(
            f"{path}, line {counts['bonds'][0]}: header announces bonds, no Bonds section"
        )
    return packing, contacts


def write_lammps_bonds(path, packing: Packing, contacts) -> None:
    """Write the contact forces as a LAMMPS "dump local" file, one entry per contact.

    Columns ``index atom1 atom2 force nx ny nz``: atom IDs as in :func:`write_lammps_data`
    (particle index + 1), the force F_ij (k d0) and, when the contacts carry them (a
    forcehet.Contacts), the unit normal from atom1 to atom2 (else the columns are omitted).
    OVITO attaches them to the bonds of the data file (docs/interop.md)::

        LoadTrajectoryModifier().source.load(path, columns=[None, "Particle Identifiers.1",
            "Particle Identifiers.2", "Force", ...])

    Args:
        path: the file (overwritten).
        packing: the forcehet.Packing (its box goes into the header).
        contacts: a forcehet.Contacts, a dict with i, j, force (and optional normal), a tuple.
    """
    c = contact_arrays(contacts, packing.n)
    if c is None:
        raise ValueError("contacts: write_lammps_bonds needs contacts, got None")
    normal = getattr(contacts, "normal", None)
    if normal is None and isinstance(contacts, dict):
        normal = contacts.get("normal")
    names = ["index", "atom1", "atom2", "force"]
    cols = [np.arange(1, c["i"].size + 1), c["i"] + 1, c["j"] + 1, c["force"]]
    fmt = ["%d", "%d", "%d", _F]
    if normal is not None:
        normal = np.asarray(normal, dtype=np.float64).reshape(c["i"].size, 3)
        names += ["nx", "ny", "nz"]
        cols += [normal[:, 0], normal[:, 1], normal[:, 2]]
        fmt += [_F] * 3
    bounds = " ".join("pp" if p else "ff" for p in packing.periodic)
    out = io.StringIO()
    out.write(f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n{c['i'].size}\n")
    out.write(f"ITEM: BOX BOUNDS {bounds}\n")
    for length in packing.box:
        out.write(f"0 {_F % length}\n")
    out.write("ITEM: ENTRIES " + " ".join(names) + "\n")
    if c["i"].size:
        np.savetxt(out, np.column_stack(cols), fmt=fmt)
    with open(os.fspath(path), "w") as f:
        f.write(out.getvalue())


def lammps_input(packing: Packing, data_file, *, k: float = 1.0, bonds: bool = False) -> str:
    """A LAMMPS input script that reads `data_file` and evaluates forcehet's harmonic energy.

    ``pair_style harmonic/cut`` with ``pair_coeff I J k d_IJ`` for every pair of size classes
    (d_IJ = r_I + r_J), ``units lj``, the packing's boundaries, and ``run 0``. With
    bonds=True (a data file written with contacts) it declares ``atom_style hybrid sphere
    bond``, ``bond_style zero`` and ``special_bonds lj/coul 1 1 1``, without which LAMMPS
    would drop the pair interaction of every contact.

    Raises:
        ValueError: more than 16 distinct radii (one atom type for all: no per-pair cutoff).
    """
    radii = np.unique(packing.radii)[::-1]
    if radii.size > 16:
        raise ValueError(
            f"packing: {radii.size} distinct radii; per-type cutoffs need at most 16 size classes"
        )
    k = float(k)
    if not (np.isfinite(k) and k > 0):
        raise ValueError(f"k must be a finite stiffness > 0, got {k}")
    boundary = " ".join("p" if p else "f" for p in packing.periodic)
    lines = ["units lj", f"atom_style {'hybrid sphere bond' if bonds else 'sphere'}"]
    lines += [f"boundary {boundary}"]
    if bonds:
        lines += ["special_bonds lj/coul 1 1 1"]
    lines += [f"read_data {os.fspath(data_file)}"]
    if bonds:
        lines += ["bond_style zero", "bond_coeff *"]
    lines += ["pair_style harmonic/cut"]
    for a in range(radii.size):
        for b in range(a, radii.size):
            lines.append(f"pair_coeff {a + 1} {b + 1} {_F % k} {_F % (radii[a] + radii[b])}")
    lines += ["thermo_style custom step pe", "thermo_modify norm no", "run 0"]
    return "\n".join(lines) + "\n"


def read_lammps_data(path, periodic=None, *, atom_style=None):
    """Read a LAMMPS data file of atom style sphere or hybrid sphere bond (see the module
    docstring: forcehet's own files and what LAMMPS's write_data writes).

    Args:
        path: the file.
        periodic: the periodic axes; None takes them from a forcehet title line, else all.
        atom_style: "sphere", "hybrid sphere bond" or "hybrid bond sphere" where the Atoms
            section's comment does not say (None: from the comment, and for a bare "hybrid"
            from which column holds integer molecule IDs).

    Returns:
        (Packing, contacts): positions (N, 3) in the order of the atom IDs, contacts dict
        i, j (0-based int64), force (float64, from the trailing comments; NaN where absent),
        or None without a Bonds section.

    Raises:
        ValueError naming the file and the line or section: an unsupported atom style, a box
        not aligned with the axes, a header count that disagrees with its section, rows of
        the wrong width or non-numeric values, duplicate atom IDs, a bond naming an atom ID
        that does not exist.
    """
    path = os.fspath(path)
    return naming_the_file(path, lambda: _read_lammps_data(path, periodic, atom_style=atom_style))
