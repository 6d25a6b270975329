"""Shared helpers of the analysis subpackage: accept a Packing or its Contacts."""

from __future__ import annotations

from forcehet.system.contact_network import Contacts, contacts
from forcehet.system.packing import Packing


def as_contacts(obj, contacts_: Contacts | None = None) -> Contacts:
    """The Contacts of `obj` (a Packing or Contacts); `contacts_` when already computed."""
    if contacts_ is not None:
        if not isinstance(contacts_, Contacts):
            raise ValueError(
                f"contacts must be a forcehet.Contacts, got {type(contacts_).__name__}"
            )
        return contacts_
    if isinstance(obj, Contacts):
        return obj
    if isinstance(obj, Packing):
        return contacts(obj)
    raise ValueError(
        f"obj must be a forcehet.Packing or forcehet.Contacts, got {type(obj).__name__}"
    )
