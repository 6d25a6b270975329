"""Round trips through MDAnalysis, H5MD, LAMMPS data and extended XYZ at the precision each
format holds: bitwise where the format keeps float64, exactly float32 where it caps there."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

import forcehet as fh
from forcehet.interop import (
    from_universe,
    read_h5md,
    read_lammps_data,
    read_xyz,
    to_universe,
    write_h5md,
    write_lammps_data,
    write_xyz,
)


@pytest.fixture(scope="module")
def jammed():
    """A relaxed bidisperse packing (radii 0.5 and 0.45, not exact in binary) and its
    contacts; positions are shifted so that some lie outside the box (unwrapped, negative)."""
    n = 240
    radii = np.where(np.arange(n) % 3 == 0, 0.45, 0.5)
    r = fh.minimize(fh.random_packing(n, 0.70, seed=11, radii=radii))
    shifted = r.packing.with_positions(r.packing.positions - 0.37 * r.packing.box)
    return shifted, fh.contacts(shifted)


def bitwise(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def sorted_pairs(c):
    """Contacts as (i <= j) sorted by (i, j), with their forces, for order-free comparison."""
    get = c.get if isinstance(c, dict) else lambda name: getattr(c, name)
    i, j, f = (np.asarray(get(name)) for name in ("i", "j", "force"))
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    order = np.lexsort((hi, lo))
    return lo[order], hi[order], f[order]


def test_fixture_is_a_real_test_case(jammed):
    p, c = jammed
    assert c.size > 2 * p.n and np.unique(p.radii).size == 2
    assert p.positions.min() < 0.0  # unwrapped coordinates are kept as they are
    assert np.all(p.box > 4.0)  # no pair touches through two images


def test_universe_round_trip_float32_positions_exact_radii_and_forces(jammed):
    p, c = jammed
    u = to_universe(p, c)
    assert u.atoms.n_atoms == p.n and len(u.bonds) == c.size
    assert u.atoms.positions.dtype == np.float32
    assert bitwise(np.asarray(u.atoms.radii), p.radii)
    assert np.array_equal(u.dimensions, np.r_[p.box, 90, 90, 90].astype(np.float32))
    big = p.radii == 0.5
    assert set(u.atoms.types[big]) == {"1"} and set(u.atoms.types[~big]) == {"2"}
    q, cc = from_universe(u)
    # MDAnalysis holds coordinates in float32: exactly the float32 rounding comes back.
    assert bitwise(q.positions, p.positions.astype(np.float32).astype(np.float64))
    assert bitwise(q.box, p.box.astype(np.float32).astype(np.float64))
    assert bitwise(q.radii, p.radii)
    for got, want in zip(sorted_pairs(cc), sorted_pairs(c)):
        assert np.array_equal(got, want) and got.dtype.kind == want.dtype.kind
    assert bitwise(cc["force"], sorted_pairs(c)[2])
    # The bond lengths MDAnalysis computes are the contact distances (to float32).
    lo, hi, _ = sorted_pairs(c)
    dist = {(a, b): r for a, b, r in zip(np.minimum(c.i, c.j), np.maximum(c.i, c.j), c.distance)}
    want = np.array([dist[(a, b)] for a, b in zip(lo, hi)])
    assert np.allclose(u.bonds.values(pbc=True), want, rtol=1e-5)


def test_universe_refusals(jammed):
    p, _ = jammed
    small = fh.fcc(1)  # 4 particles: each pair touches through several images
    with pytest.raises(ValueError, match="periodic images"):
        to_universe(small, fh.contacts(small))
    u = to_universe(p)
    u.dimensions = np.array([*p.box, 90.0, 60.0, 90.0])
    with pytest.raises(ValueError, match="angles"):
        from_universe(u)
    u.dimensions = None
    with pytest.raises(ValueError, match="dimensions"):
        from_universe(u)
    import MDAnalysis as mda

    bare = mda.Universe.empty(3, trajectory=True)
    bare.dimensions = [1.0, 1.0, 1.0, 90.0, 90.0, 90.0]
    with pytest.raises(ValueError, match="radii"):
        from_universe(bare)
    q, cc = from_universe(to_universe(p))
    assert cc is None and q.n == p.n


def test_h5md_is_float64_per_spec_and_read_by_mdanalysis_defaults(tmp_path, jammed):
    import MDAnalysis as mda

    import forcehet

    p, c = jammed
    p = fh.Packing(p.positions, p.radii, p.box, (True, True, False))
    path = tmp_path / "packing.h5md"
    write_h5md(path, p, c)
    q, cc = read_h5md(path)
    assert bitwise(q.positions, p.positions) and bitwise(q.radii, p.radii)
    assert bitwise(q.box, p.box) and q.periodic == (True, True, False)
    assert bitwise(cc["i"], c.i.astype(np.int64)) and bitwise(cc["j"], c.j.astype(np.int64))
    assert bitwise(cc["force"], c.force)
    with h5py.File(path, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["h5md/creator"].attrs["name"] == "forcehet"
        assert f["h5md/creator"].attrs["version"] == forcehet.__version__
        g = f["particles/trajectory"]
        assert g["position/value"].dtype == np.float64
        assert g["position/value"].attrs["unit"] == "Angstrom"
        assert [b.decode() for b in g["box"].attrs["boundary"]] == ["periodic", "periodic", "none"]
        assert f[f["connectivity/contacts"].attrs["particles_group"]].name == g.name
    # MDAnalysis with its default arguments (convert_units=True) reads it; 1 d0 is 1 Angstrom.
    u = mda.Universe(str(path), to_guess=())
    assert u.atoms.n_atoms == p.n
    assert np.array_equal(u.atoms.positions, p.positions.astype(np.float32))
    assert np.array_equal(u.dimensions[:3], p.box.astype(np.float32))
    u.trajectory.close()
    # Labelled nm, MDAnalysis converts to its Angstrom: 10 x.
    path = tmp_path / "nm.h5md"
    write_h5md(path, p, c, length_unit="nm")
    u = mda.Universe(str(path), to_guess=())
    assert np.allclose(u.atoms.positions, 10 * p.positions, rtol=1e-6, atol=0)
    u.trajectory.close()
    with pytest.raises(ValueError, match="length_unit"):
        write_h5md(path, p, length_unit="d0")


def test_h5md_is_read_by_pyh5md(tmp_path, jammed):
    import pyh5md

    p, c = jammed
    path = tmp_path / "packing.h5md"
    write_h5md(path, p, c)
    with pyh5md.File(str(path), "r") as f:
        g = f.particles_group("trajectory")
        position = pyh5md.element(g, "position")
        assert bitwise(position.value[0], p.positions)
        assert int(position.step[0]) == 0 and float(position.time[0]) == 0.0
        assert bitwise(pyh5md.element(g, "radius").value[()], p.radii)
        assert bitwise(pyh5md.element(g["box"], "edges").value[0], p.box)


def test_h5md_written_by_mdanalysis_needs_the_radii(tmp_path, jammed):
    """A foreign H5MD file (MDAnalysis's writer: float32, no radius element)."""
    from MDAnalysis.coordinates.H5MD import H5MDWriter

    p, _ = jammed
    path = tmp_path / "foreign.h5md"
    with H5MDWriter(str(path), p.n, n_frames=1, convert_units=False) as w:
        w.write(to_universe(p).atoms)
    with pytest.raises(ValueError, match="pass the radii"):
        read_h5md(path)
    q, cc = read_h5md(path, radii=p.radii, periodic=(True, True, False))
    assert bitwise(q.positions, p.positions.astype(np.float32).astype(np.float64))
    assert q.periodic == (True, True, False) and cc is None
    bad = tmp_path / "not.h5md"
    with h5py.File(bad, "w") as f:
        f["x"] = 1
    with pytest.raises(ValueError, match=r"not\.h5md: not an H5MD file"):
        read_h5md(bad)


@pytest.mark.parametrize("with_contacts", [False, True])
def test_lammps_data_round_trip_bitwise(tmp_path, jammed, with_contacts):
    p, c = jammed
    p = fh.Packing(p.positions, p.radii, p.box, (True, True, False))
    path = tmp_path / "packing.data"
    write_lammps_data(path, p, c if with_contacts else None)
    q, cc = read_lammps_data(path)
    assert bitwise(q.positions, p.positions) and bitwise(q.radii, p.radii)
    assert bitwise(q.box, p.box) and q.periodic == (True, True, False)
    text = path.read_text()
    style = "hybrid sphere bond" if with_contacts else "sphere"
    assert f"Atoms # {style}\n" in text
    # density = 6 / (pi d^3), so that LAMMPS's mass = density * pi d^3 / 6 is 1.
    rows = text.split(f"Atoms # {style}\n\n")[1].split("\n\n")[0].splitlines()
    table = np.array([r.split() for r in rows], dtype=np.float64)
    d, rho = (table[:, 2], table[:, 3]) if style == "sphere" else (table[:, 5], table[:, 6])
    assert np.allclose(rho * np.pi * d**3 / 6.0, 1.0, rtol=4e-16, atol=0)
    assert set(table[:, 1][d == 0.9].astype(int)) == {2} and set(table[:, 1][d == 1.0]) == {1}
    if with_contacts:
        assert bitwise(cc["i"], c.i.astype(np.int64)) and bitwise(cc["j"], c.j.astype(np.int64))
        assert bitwise(cc["force"], c.force)
    else:
        assert cc is None


def test_lammps_data_refuses_self_image_contacts(tmp_path):
    with pytest.raises(ValueError, match="own periodic image"):
        write_lammps_data(tmp_path / "x.data", fh.fcc(1), ([0, 1], [0, 2], [1.0, 1.0]))


def test_lammps_data_is_read_by_mdanalysis(tmp_path, jammed):
    """An independent parser (MDAnalysis's DATAParser) reads the file we write."""
    import MDAnalysis as mda

    p, c = jammed
    path = tmp_path / "packing.data"
    write_lammps_data(path, p, c)
    u = mda.Universe(str(path), atom_style="id type x y z diameter density resid", to_guess=())
    assert u.atoms.n_atoms == p.n and len(u.bonds) == c.size
    u.add_TopologyAttr("radii", u.atoms.radii if hasattr(u.atoms, "radii") else p.radii)
    q, cc = from_universe(u)  # bonds without orders: the pairs, with NaN forces
    assert q.n == p.n
    lo, hi, _ = sorted_pairs(c)
    assert np.array_equal(cc["i"], lo) and np.array_equal(cc["j"], hi)
    assert np.all(np.isnan(cc["force"]))
    assert np.array_equal(u.atoms.positions, p.positions.astype(np.float32))
    assert np.allclose(u.dimensions[:3], p.box, rtol=1e-7)
    write_lammps_data(path, p)
    u = mda.Universe(str(path), atom_style="id type diameter density x y z", to_guess=())
    assert np.array_equal(u.atoms.positions, p.positions.astype(np.float32))


def test_extended_xyz_round_trip_bitwise(tmp_path, jammed):
    p, c = jammed
    p = fh.Packing(p.positions, p.radii, p.box, (True, False, True))
    path = tmp_path / "packing.xyz"
    sigma = np.random.default_rng(5).normal(size=p.n)
    write_xyz(path, p, c.z, rattler=c.rattlers, pressure=sigma, comment='A2 "seed" 11')
    q, cols = read_xyz(path)
    assert bitwise(q.positions, p.positions) and bitwise(q.radii, p.radii)
    assert bitwise(q.box, p.box) and q.periodic == (True, False, True)
    assert bitwise(cols["coordination"], c.z.astype(np.int64))
    assert np.array_equal(cols["rattler"].astype(bool), c.rattlers)
    assert bitwise(cols["pressure"], sigma)
    assert set(cols["species"][p.radii == 0.5]) == {"H"}
    assert set(cols["species"][p.radii == 0.45]) == {"He"}
    lines = path.read_text().splitlines()
    assert lines[0] == str(p.n) and len(lines) == p.n + 2
    assert "Properties=species:S:1:pos:R:3:radius:R:1:coordination:I:1" in lines[1]
    with pytest.raises(ValueError, match="shape"):
        write_xyz(path, p, c.z[:-1])


def test_extended_xyz_refuses_a_skewed_box(tmp_path):
    path = tmp_path / "skew.xyz"
    path.write_text(
        '1\nLattice="1 0 0 0.5 1 0 0 0 1" Properties=species:S:1:pos:R:3:radius:R:1\nA 0 0 0 0.5\n'
    )
    with pytest.raises(ValueError, match="non-orthorhombic"):
        read_xyz(path)
