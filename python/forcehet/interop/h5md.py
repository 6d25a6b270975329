"""H5MD files written and read through MDAnalysis, with what it cannot hold beside it.

MDAnalysis's H5MDWriter stores positions and box edges as float32 (hard-coded) and has no
place for radii or contacts. :func:`write_h5md` therefore writes one H5MD frame with
MDAnalysis (group ``/particles/trajectory``: position, box/edges, float32; readable by any
H5MD reader) and adds the exact state in an extra group ``/forcehet`` of the same file:
positions (N, 3) f8, radii (N,) f8, box (3,) f8, periodic (3,) bool and, when given, contacts
i, j (int64) and force (float64), plus ``/connectivity/contacts`` (C, 2) as H5MD's
connectivity element. :func:`read_h5md` reads the frame with MDAnalysis's H5MDReader and takes
the float64 values from ``/forcehet`` (after checking they round to the float32 frame); on a
file without that group it returns the float32 values and needs the radii.
"""

from __future__ import annotations

import os

import h5py
import numpy as np

from forcehet.interop.mdanalysis import to_universe
from forcehet.system.contact_network import contact_arrays
from forcehet.system.packing import Packing

_GROUP = "forcehet"


def write_h5md(path, packing: Packing, contacts=None, *, author: str = "forcehet") -> None:
    """Write packing (and contacts) as a one-frame H5MD file plus the exact /forcehet group.

    Args:
        path: the .h5md file (overwritten).
        packing: the forcehet.Packing.
        contacts: a forcehet.Contacts, a dict with i, j, force, a tuple, or None.
        author: the H5MD author attribute.
    """
    from MDAnalysis.coordinates.H5MD import H5MDWriter

    path = os.fspath(path)
    c = contact_arrays(contacts, packing.n)
    u = to_universe(packing)
    with H5MDWriter(
        path,
        packing.n,
        n_frames=1,
        convert_units=False,
        velocities=False,
        forces=False,
        author=author,
        creator="forcehet",
    ) as w:
        w.write(u.atoms)
    with h5py.File(path, "r+") as f:
        g = f.create_group(_GROUP)
        g.attrs["description"] = "exact float64 state of the packing (forcehet.interop.h5md)"
        g["positions"] = packing.positions
        g["radii"] = packing.radii
        g["box"] = packing.box
        g["periodic"] = np.array(packing.periodic, dtype=bool)
        if c is not None:
            g["contacts/i"] = c["i"]
            g["contacts/j"] = c["j"]
            g["contacts/force"] = c["force"]
            conn = f.require_group("connectivity")
            conn["contacts"] = np.stack([c["i"], c["j"]], axis=1)
            conn["contacts"].attrs["particles_group"] = f["particles/trajectory"].ref


def read_h5md(path, radii=None, periodic=(True, True, True)):
    """Read an H5MD file (first frame) through MDAnalysis.

    Args:
        path: the file.
        radii: (N,) radii when the file has no /forcehet group (a foreign H5MD file).
        periodic: the periodic axes when the file has no /forcehet group.

    Returns:
        (Packing, contacts): float64 bitwise when /forcehet is present, else the float32
        values of the frame; contacts dict (i, j, force) or None.

    Raises:
        ValueError: no box, no radii, or a /forcehet group that does not match the frame.
    """
    from MDAnalysis.coordinates.H5MD import H5MDReader

    path = os.fspath(path)
    reader = H5MDReader(path, convert_units=False)
    try:
        ts = reader.ts
        pos32 = np.array(ts.positions, dtype=np.float32)
        dims = None if ts.dimensions is None else np.array(ts.dimensions, dtype=np.float64)
    finally:
        reader.close()
    with h5py.File(path, "r") as f:
        g = f.get(_GROUP)
        if g is None:
            if radii is None:
                raise ValueError(f"{path}: no /forcehet group; pass the radii")
            if dims is None:
                raise ValueError(f"{path}: the H5MD frame has no box")
            return Packing(pos32.astype(np.float64), radii, dims[:3], periodic), None
        positions = g["positions"][()]
        if not np.array_equal(positions.astype(np.float32), pos32):
            raise ValueError(f"{path}: /forcehet/positions do not match the H5MD frame")
        packing = Packing(
            positions, g["radii"][()], g["box"][()], tuple(bool(v) for v in g["periodic"][()])
        )
        contacts = None
        if "contacts" in g:
            contacts = {name: g["contacts"][name][()] for name in ("i", "j", "force")}
    return packing, contacts
