"""Read the study's results back from a store, grouped as the figures need them.

Store keys follow forcehet.plan: "<group>/<label>/seed<k>" with group "i", "ii", "iii",
"amorphous", "fig8", "fcc".
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from forcehet.protocols.labels import LABELS


class StudyData:
    """Grouped, cached access to the records of a forcehet store."""

    def __init__(self, store):
        self.store = store

    @cached_property
    def keys(self) -> list:
        return list(self.store.keys())

    def records(self, group: str, label: str) -> list:
        """Every record (all seeds) of one group and label, in seed order."""
        prefix = f"{group}/{label}/"
        keys = sorted(
            (k for k in self.keys if k.startswith(prefix)),
            key=lambda k: int(k.rsplit("seed", 1)[-1]),
        )
        return [self._read(k) for k in keys]

    def _read(self, key):
        cache = self.__dict__.setdefault("_cache", {})
        if key not in cache:
            cache[key] = self.store.read(key)
        return cache[key]

    def observables(self, group: str, label: str) -> list:
        return [r.observables for r in self.records(group, label)]

    def labels(self, group: str) -> list:
        """Labels present for a group, C1..C12 in order, then others sorted."""
        present = {k.split("/")[1] for k in self.keys if k.startswith(group + "/")}
        ordered = [lab for lab in LABELS if lab in present]
        return ordered + sorted(present - set(ordered))

    def mean(self, group: str, label: str, name: str) -> tuple:
        """Mean and standard error over seeds of a scalar observable."""
        v = np.array([o[name] for o in self.observables(group, label)], dtype=float)
        if v.size == 0:
            return np.nan, np.nan
        err = v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else 0.0
        return float(v.mean()), float(err)

    def need(self, group: str, labels=()) -> None:
        """Raise KeyError naming what is missing unless the store holds the group (and each
        of the labels): a figure is never drawn from partial data without saying so."""
        present = self.labels(group)
        if not present:
            raise KeyError(f"the store holds no configuration of group {group!r}")
        missing = [lab for lab in labels if lab not in present]
        if missing:
            raise KeyError(f"the store holds no {group!r} configuration for {missing}")

    def fcc_reference(self):
        key = "fcc/reference"
        return self._read(key) if key in self.keys else None
