"""forcehet's files read by the real tools (ASE, OVITO, LAMMPS, MDAnalysis), LAMMPS's own
write_data output read back, and every reader refusing a damaged file with a ValueError that
names the file and the line."""

from __future__ import annotations

import ctypes
import os
import sys

import numpy as np
import pytest

import forcehet as fh
from forcehet.interop import (
    from_universe,
    lammps_input,
    read_lammps_data,
    read_xyz,
    write_lammps_bonds,
    write_lammps_data,
    write_xyz,
)


@pytest.fixture(scope="module")
def jammed():
    """A relaxed bidisperse packing (radii 0.5, 0.45) and its contacts."""
    n = 120
    radii = np.where(np.arange(n) % 3 == 0, 0.45, 0.5)
    p = fh.minimize(fh.random_packing(n, 0.72, seed=5, radii=radii)).packing
    return p, fh.contacts(p)


def lammps():
    libmpi = os.path.join(sys.prefix, "lib", "libmpi.so.12")  # the mpich wheel's
    if os.path.exists(libmpi):
        ctypes.CDLL(libmpi, ctypes.RTLD_GLOBAL)
    from lammps import lammps as lmp

    return lmp(cmdargs=["-log", "none", "-screen", "none"])


def test_ase_reads_the_extended_xyz(tmp_path, jammed):
    import ase.io

    p, c = jammed
    p = fh.Packing(p.positions, p.radii, p.box, (True, False, True))
    write_xyz(tmp_path / "p.xyz", p, c.z, rattler=c.rattlers)
    atoms = ase.io.read(tmp_path / "p.xyz")
    assert np.array_equal(atoms.positions, p.positions)
    assert np.array_equal(atoms.arrays["radius"], p.radii)
    assert np.array_equal(atoms.arrays["coordination"], c.z)
    assert np.array_equal(np.diag(atoms.cell[:]), p.box) and atoms.pbc.tolist() == [1, 0, 1]
    assert set(atoms.symbols[p.radii == 0.5]) == {"H"}
    # ASE's own extended XYZ (8 decimals) reads back with read_xyz.
    ase.io.write(tmp_path / "ase.xyz", atoms)
    q, cols = read_xyz(tmp_path / "ase.xyz")
    assert np.allclose(q.positions, p.positions, rtol=0, atol=1e-8)
    assert np.array_equal(q.radii, p.radii) and q.periodic == (True, False, True)
    assert np.array_equal(cols["coordination"], c.z)


def test_ovito_reads_the_extended_xyz_with_per_particle_radius(tmp_path, jammed):
    from ovito.io import import_file

    p, c = jammed
    write_xyz(tmp_path / "p.xyz", p, c.z)
    data = import_file(str(tmp_path / "p.xyz")).compute()
    assert np.array_equal(data.particles["Radius"], p.radii.astype(np.float32))
    assert np.allclose(data.particles.positions, p.positions, rtol=0, atol=1e-12)
    assert np.array_equal(data.particles["coordination"], c.z)
    assert np.allclose(np.diag(np.asarray(data.cell)[:, :3]), p.box, rtol=1e-15)
    assert tuple(data.cell.pbc) == (True, True, True)


def test_ovito_attaches_the_dump_local_forces_to_the_data_file_bonds(tmp_path, jammed):
    from ovito.io import import_file
    from ovito.modifiers import LoadTrajectoryModifier

    p, c = jammed
    write_lammps_data(tmp_path / "p.data", p, c)
    write_lammps_bonds(tmp_path / "p.bonds", p, c)
    pipeline = import_file(str(tmp_path / "p.data"))
    data = pipeline.compute()
    assert np.array_equal(data.particles["Radius"], p.radii.astype(np.float32))
    assert data.particles.bonds.count == c.size
    mod = LoadTrajectoryModifier()
    mod.source.load(
        str(tmp_path / "p.bonds"),
        columns=[
            None,
            "Particle Identifiers.1",
            "Particle Identifiers.2",
            "Force",
            "nx",
            "ny",
            "nz",
        ],
    )
    pipeline.modifiers.append(mod)
    bonds = pipeline.compute().particles.bonds
    assert np.array_equal(np.asarray(bonds.topology), np.stack([c.i, c.j], axis=1))
    assert np.allclose(bonds["Force"], c.force, rtol=1e-15, atol=0)
    assert np.allclose(bonds["nx"], c.normal[:, 0], rtol=0, atol=1e-15)


def test_write_lammps_bonds_needs_contacts(tmp_path, jammed):
    with pytest.raises(ValueError, match="needs contacts"):
        write_lammps_bonds(tmp_path / "x", jammed[0], None)


@pytest.mark.parametrize("bonds", [False, True])
def test_lammps_energy_and_its_write_data_read_back(tmp_path, jammed, bonds):
    p, c = jammed
    e = fh.energy(p)
    write_lammps_data(tmp_path / "p.data", p, c if bonds else None)
    lmp = lammps()
    try:
        lmp.commands_string(lammps_input(p, tmp_path / "p.data", bonds=bonds))
        pe = lmp.get_thermo("pe")
        lmp.command(f"write_data {tmp_path / 'w.data'}")
    finally:
        lmp.close()
    assert abs(pe - e) <= 1e-12 * e, (pe, e)
    text = (tmp_path / "w.data").read_text()
    assert ("Atoms # hybrid\n" if bonds else "Atoms # sphere\n") in text  # LAMMPS's own
    q, cq = read_lammps_data(tmp_path / "w.data")
    assert np.array_equal(q.radii, p.radii) and np.array_equal(q.box, p.box)
    assert abs(fh.energy(q) - e) <= 1e-12 * e
    assert np.array_equal(fh.contacts(q).z, c.z)
    if bonds:
        got = set(zip(np.minimum(cq["i"], cq["j"]), np.maximum(cq["i"], cq["j"])))
        assert got == set(zip(np.minimum(c.i, c.j), np.maximum(c.i, c.j)))
        assert np.all(np.isnan(cq["force"]))  # LAMMPS keeps no per-bond value
    else:
        assert cq is None


def test_lammps_input_refusals(jammed):
    p, _ = jammed
    poly = fh.Packing(p.positions, 0.4 + 0.001 * np.arange(p.n), p.box)
    with pytest.raises(ValueError, match="16 size classes"):
        lammps_input(poly, "x.data")
    with pytest.raises(ValueError, match="k must be"):
        lammps_input(p, "x.data", k=-1.0)


def test_mdanalysis_universe_of_forcehets_lammps_file_takes_radii(tmp_path, jammed):
    import MDAnalysis as mda

    p, c = jammed
    write_lammps_data(tmp_path / "p.data", p, c)
    u = mda.Universe(
        str(tmp_path / "p.data"), atom_style="id type x y z diameter density resid", to_guess=()
    )
    with pytest.raises(ValueError, match="pass radii="):
        from_universe(u)
    with pytest.raises(ValueError, match="one per atom"):
        from_universe(u, radii=p.radii[:-1])
    q, cq = from_universe(u, radii=p.radii)
    assert np.array_equal(q.positions, p.positions.astype(np.float32))
    assert np.array_equal(q.radii, p.radii) and cq["i"].size == c.size


DATA = """forcehet packing periodic=ppp

{n} atoms
1 atom types
{nb} bonds
1 bond types
0 4 xlo xhi
0 4 ylo yhi
0 4 zlo zhi

Atoms # hybrid sphere bond

{atoms}

Bonds

1 1 1 2 # 0.5
2 1 2 {other}
"""
ATOMS = "1 1 0 0 0 1 1.9 0\n2 1 0.9 0 0 1 1.9 0\n3 1 2 2 2 1 1.9 0"


def write_data(path, n=3, nb=2, atoms=ATOMS, other=3):
    path.write_text(DATA.format(n=n, nb=nb, atoms=atoms, other=other))
    return path


def test_lammps_reader_accepts_the_well_formed_file(tmp_path):
    p, c = read_lammps_data(write_data(tmp_path / "ok.data"))
    assert p.n == 3 and c["i"].tolist() == [0, 1] and c["j"].tolist() == [1, 2]
    assert c["force"][0] == 0.5 and np.isnan(c["force"][1])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"other": 7}, r"bad\.data, line 20 \(Bonds\): atom-ID 7 is not in Atoms"),
        ({"atoms": ATOMS.replace("3 1 2", "2 1 2")}, r"lines 14 and 15 \(Atoms\): atom-ID 2 twice"),
        ({"n": 4}, r"bad\.data, line 3: header says 4 atoms, the Atoms section has 3"),
        ({"nb": 3}, r"bad\.data, line 5: header says 3 bonds, the Bonds section has 2"),
        ({"atoms": ATOMS.replace("0.9 0 0", "0.9 0")}, r"line 14 \(Atoms\): 7 values, expected 8"),
        ({"atoms": ATOMS.replace("0.9", "x")}, r"line 14 \(Atoms\): the values must be numbers"),
        ({"atoms": ATOMS.replace("2 2 2 1", "2 2 2 0")}, r"line 15 \(Atoms\): diameter 0"),
    ],
)
def test_lammps_reader_refuses_a_damaged_file(tmp_path, kwargs, match):
    path = write_data(tmp_path / "bad.data", **kwargs)
    with pytest.raises(ValueError, match=match):
        read_lammps_data(path)


def test_xyz_reader_refuses_a_damaged_file(tmp_path, jammed):
    p, c = jammed
    path = tmp_path / "p.xyz"
    write_xyz(path, p, c.z)
    lines = path.read_text().splitlines(keepends=True)
    bad = tmp_path / "bad.xyz"
    bad.write_text("".join(lines[:50]))
    with pytest.raises(ValueError, match=rf"bad\.xyz: truncated at line 51: 48 of the {p.n}"):
        read_xyz(bad)
    bad.write_text("many\n" + "".join(lines[1:]))
    with pytest.raises(ValueError, match=r"bad\.xyz, line 1: expected the atom count"):
        read_xyz(bad)
    bad.write_text("".join(lines[:7]) + lines[7].rsplit(" ", 1)[0] + "\n" + "".join(lines[8:]))
    with pytest.raises(ValueError, match=r"bad\.xyz, line 8: 5 values; Properties announce 6"):
        read_xyz(bad)
    bad.write_text("".join(lines[:7]) + lines[7].replace(" ", " x", 1) + "".join(lines[8:]))
    with pytest.raises(ValueError, match=r"bad\.xyz: column 'pos'"):
        read_xyz(bad)
