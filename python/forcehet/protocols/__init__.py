"""Every way the study makes a packing, each a seeded function returning a ProtocolResult and
registered by name in PROTOCOLS (``forcehet.protocols.NAME``; ``remake(result.params)``
makes any of them again):

- ``vacancies`` (protocol i) and ``bidisperse`` (protocol ii): fcc with defects, re-quenched.
- ``amorphous`` (A1, A2): random positions minimised at fixed phi.
- ``jammed``: packings just above jamming (bisection in phi).
- ``sediment`` (protocol iii) and ``sediment_amorphous`` (GA): settled under gravity.
- ``glass`` and ``melted_crystal``: heated, then quenched (Fig. 8).
"""

from forcehet.protocols.crystal import PHI_A1, PHI_A2, amorphous, bidisperse, vacancies
from forcehet.protocols.heat_quench import glass, melted_crystal
from forcehet.protocols.jamming import jammed
from forcehet.protocols.labels import LABELS, WEAK_LABELS
from forcehet.protocols.registry import PROTOCOLS, remake
from forcehet.protocols.result import ProtocolResult, is_jammed
from forcehet.protocols.sedimentation import sediment, sediment_amorphous

__all__ = [
    "LABELS",
    "PHI_A1",
    "PHI_A2",
    "PROTOCOLS",
    "WEAK_LABELS",
    "ProtocolResult",
    "amorphous",
    "bidisperse",
    "glass",
    "is_jammed",
    "jammed",
    "melted_crystal",
    "remake",
    "sediment",
    "sediment_amorphous",
    "vacancies",
]
