"""Exchange packings with other tools: MDAnalysis, H5MD, LAMMPS data files, extended XYZ.

What each format holds at which precision (tested in tests/test_interop.py):

=================  ==========================  ===========  ==================================
format             positions, box              radii        contacts
=================  ==========================  ===========  ==================================
MDAnalysis         float32 (MDAnalysis limit)  bitwise      bonds; force in each bond's order
H5MD (MDAnalysis)  float32 frame + bitwise     bitwise      bitwise, in /forcehet (+ H5MD
                   float64 in /forcehet                     /connectivity/contacts pairs)
LAMMPS data        bitwise (17 digits)         bitwise      Bonds section, force as comment
extended XYZ       bitwise (17 digits)         bitwise      none (no bonds); z as a column
=================  ==========================  ===========  ==================================
"""

from forcehet.interop.h5md import read_h5md, write_h5md
from forcehet.interop.lammps import read_lammps_data, write_lammps_data
from forcehet.interop.mdanalysis import from_universe, to_universe
from forcehet.interop.xyz import read_xyz, write_xyz

__all__ = [
    "from_universe",
    "read_h5md",
    "read_lammps_data",
    "read_xyz",
    "to_universe",
    "write_h5md",
    "write_lammps_data",
    "write_xyz",
]
