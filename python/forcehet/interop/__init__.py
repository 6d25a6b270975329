"""Exchange packings with other tools: ASE, OVITO, LAMMPS, MDAnalysis, H5MD readers, freud.

Recipes for each tool, run by the test suite: docs/interop.md. What each format holds at
which precision (tested in tests/test_interop*.py):

=================  ==========================  ===========  ==================================
format             positions, box              radii        contacts
=================  ==========================  ===========  ==================================
MDAnalysis         float32 (MDAnalysis limit)  bitwise      bonds; force in each bond's order
H5MD               bitwise (float64)           bitwise      /connectivity/contacts, forces in
                                                            /forcehet/contact_force, bitwise
LAMMPS data        bitwise (17 digits)         bitwise      Bonds section, force as comment
LAMMPS dump local  box only                    none         i, j, force, normal: bitwise
extended XYZ       bitwise (17 digits)         bitwise      none (no bonds); z as a column
=================  ==========================  ===========  ==================================
"""

from forcehet.interop.h5md import read_h5md, write_h5md
from forcehet.interop.lammps import (
    lammps_input,
    read_lammps_data,
    write_lammps_bonds,
    write_lammps_data,
)
from forcehet.interop.mdanalysis import from_universe, to_universe
from forcehet.interop.widget import widget
from forcehet.interop.xyz import read_xyz, write_xyz

__all__ = [
    "from_universe",
    "lammps_input",
    "read_h5md",
    "read_lammps_data",
    "read_xyz",
    "to_universe",
    "widget",
    "write_h5md",
    "write_lammps_bonds",
    "write_lammps_data",
    "write_xyz",
]
