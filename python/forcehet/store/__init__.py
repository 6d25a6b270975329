"""The results store: one HDF5 file of configurations, written crash-safely."""

from forcehet.store.format import FORMAT_VERSION, StoreError, StoreRecord
from forcehet.store.results import Store

__all__ = ["FORMAT_VERSION", "Store", "StoreError", "StoreRecord"]
