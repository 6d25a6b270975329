"""The configuration labels of the study, C1..C12, as named fractions.

physics.md ("Configurations"): C1..C12 remove (protocol i) or resize (protocol ii) the
fraction delta N / N = 0.006, 0.012, 0.018, 0.024, 0.030, 0.06, 0.09, 0.12, 0.15, 0.18,
0.24, 0.36 of the fcc particles; C1..C7 form the weakly disordered regime where
delta z is proportional to delta N (the study's Fig. 2).
"""

from __future__ import annotations

#: label -> removed (or resized) fraction delta N / N, ordered C1..C12 (physics.md).
LABELS: dict = {
    "C1": 0.006,
    "C2": 0.012,
    "C3": 0.018,
    "C4": 0.024,
    "C5": 0.030,
    "C6": 0.06,
    "C7": 0.09,
    "C8": 0.12,
    "C9": 0.15,
    "C10": 0.18,
    "C11": 0.24,
    "C12": 0.36,
}

#: The weakly disordered regime, C1..C7 (delta z proportional to delta N).
WEAK_LABELS: tuple = ("C1", "C2", "C3", "C4", "C5", "C6", "C7")


def fraction_of(label: str) -> float:
    """The fraction of a label; ValueError lists the labels for an unknown one."""
    if not isinstance(label, str) or label not in LABELS:
        raise ValueError(f"label must be one of {list(LABELS)}, got {label!r}")
    return LABELS[label]
