"""The physical system: packings, lattices, the interaction model, energy, forces and stress,
and the contact network. Everything above builds on these; they import nothing above."""

from forcehet.system.contact_network import MIN_CONTACTS, Contacts, contacts
from forcehet.system.evaluation import energy, evaluate, forces, pressure, stress
from forcehet.system.lattice import PHI_FCC, fcc, random_packing
from forcehet.system.packing import Packing

__all__ = [
    "MIN_CONTACTS",
    "PHI_FCC",
    "Contacts",
    "Packing",
    "contacts",
    "energy",
    "evaluate",
    "fcc",
    "forces",
    "pressure",
    "random_packing",
    "stress",
]
