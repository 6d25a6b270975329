"""docs/interop.md runs as written: its python blocks in order in one namespace (in a temporary
directory), its lammps block with the PyPI lammps wheel, checked against forcehet's energy."""

from __future__ import annotations

import ctypes
import os
import re
import sys
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parent.parent / "docs" / "interop.md"


def blocks(kind: str) -> list:
    return re.findall(rf"^```{kind}\n(.*?)^```", DOC.read_text(), flags=re.S | re.M)


def load_lammps():
    """The lammps module, with the mpich wheel's libmpi loaded first (not on the loader path)."""
    libmpi = os.path.join(sys.prefix, "lib", "libmpi.so.12")
    if os.path.exists(libmpi):
        ctypes.CDLL(libmpi, ctypes.RTLD_GLOBAL)
    from lammps import lammps

    return lammps


def test_the_doc_has_a_recipe_per_tool():
    text = "\n".join(blocks("python"))
    for tool in ("ase.io", "ovito", "lammps", "MDAnalysis", "pyh5md", "freud"):
        assert tool in text, tool
    assert len(blocks("lammps")) == 1


def test_the_python_recipes_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, code in enumerate(blocks("python")):
        exec(compile(code, f"{DOC.name}[python block {k}]", "exec"), namespace)
    assert (tmp_path / "network.png").stat().st_size > 10_000
    assert (tmp_path / "lammps.data").exists()


def test_the_lammps_input_gives_forcehets_energy_and_z(tmp_path, monkeypatch):
    import numpy as np

    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(blocks("python")[0], namespace)
    p, c, e = namespace["p"], namespace["c"], namespace["E"]
    from forcehet import interop

    interop.write_lammps_data("packing.data", p, c)
    lmp = load_lammps()(cmdargs=["-log", "none", "-screen", "none"])
    try:
        lmp.commands_string(blocks("lammps")[0])
        pe = lmp.get_thermo("pe")
        z = np.asarray(lmp.numpy.extract_compute("z", 1, 1), dtype=np.float64).copy()
        ids = np.asarray(lmp.numpy.extract_atom("id"))[: z.size].copy()
    finally:
        lmp.close()
    assert abs(pe - e) <= 1e-12 * e, (pe, e)
    zs = np.empty(p.n)
    zs[ids - 1] = z
    assert np.array_equal(zs, c.z)
    # The same input without special_bonds: LAMMPS excludes every bonded pair, E = 0.
    lmp = load_lammps()(cmdargs=["-log", "none", "-screen", "none"])
    try:
        lmp.commands_string(blocks("lammps")[0].replace("special_bonds   lj/coul 1 1 1\n", ""))
        assert lmp.get_thermo("pe") == 0.0
    finally:
        lmp.close()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__]))
