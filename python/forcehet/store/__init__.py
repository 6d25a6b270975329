"""The results store: one HDF5 file per configuration, written crash-safely and checksummed
(see forcehet.store.results for the design)."""

from forcehet.store.format import FORMAT_VERSION, StoreError, StoreRecord
from forcehet.store.results import Store

__all__ = ["FORMAT_VERSION", "Store", "StoreError", "StoreRecord"]
