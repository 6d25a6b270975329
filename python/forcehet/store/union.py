"""Several stores read as one: each group of keys (the first segment, "i", "iii", "fig8", ...)
from the first store that holds it.

The rule is per group, not per key, so that no group mixes records of two stores (two scales
of one protocol would otherwise be averaged together): `forcehet validate study.h5
paper-part.h5` takes protocols (i), (ii) and the amorphous packings from the study scale and
only what the study scale lacks (protocol iii, Fig. 8) from the second store. The fcc
reference ("fcc/...") belongs to group "i": protocol (i)'s modes are measured against it, so
it always comes from the store that gives protocol (i).
"""

from __future__ import annotations

from forcehet.store.results import Store

#: Groups read together with another: the fcc reference with protocol (i).
GROUP_OF = {"fcc": "i"}


def group_of(key: str) -> str:
    """The group a key belongs to: its first segment, the fcc reference's being "i"."""
    first = key.split("/", 1)[0]
    return GROUP_OF.get(first, first)


class StoreUnion:
    """Read-only view of open stores (Store objects, first one first) as one store: keys(),
    read(key), metadata_of(key) and `key in union`, each group from the first store that
    holds any key of it."""

    def __init__(self, stores):
        self.stores = list(stores)
        if not self.stores:
            raise ValueError("stores: give at least one store")
        self._owner = {}  # key -> the store it is read from
        taken = set()
        for store in self.stores:
            mine = [k for k in store.keys() if group_of(k) not in taken]
            for key in mine:
                self._owner[key] = store
            taken |= {group_of(k) for k in mine}

    def keys(self):
        return iter(self._owner)

    def __contains__(self, key) -> bool:
        return key in self._owner

    def read(self, key):
        return self._store_of(key).read(key)

    def metadata_of(self, key) -> dict:
        return self._store_of(key).metadata_of(key)

    def source(self, key) -> Store:
        """The store a key is read from."""
        return self._store_of(key)

    def _store_of(self, key) -> Store:
        try:
            return self._owner[key]
        except KeyError:
            raise KeyError(f"{key!r}: in none of the stores") from None
