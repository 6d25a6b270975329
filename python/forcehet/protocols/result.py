"""The one result type of every protocol, and the one definition of a jammed packing."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from forcehet.relax.result import MinimizeResult
from forcehet.system.contact_network import MIN_CONTACTS, contacts
from forcehet.system.model import Model, as_model
from forcehet.system.packing import Packing


@dataclass(frozen=True, eq=False)
class ProtocolResult:
    """One configuration made by a protocol.

    Attributes:
        packing: the final, relaxed Packing.
        minimization: the MinimizeResult of the final relaxation (minimiser or quench).
        protocol: the protocol's name in forcehet.protocols.PROTOCOLS.
        params: plain values only: "arguments" (every argument of the call, seed included,
            so that ``remake(params)`` makes the same packing bit for bit) and what the run
            derived from them (label, fraction, n_removed, n_initial, ...).
        jammed: the final packing is a jammed solid (``is_jammed``).
        initial: the packing handed to the final relaxation's first stage.
        selected: indices (into the initial fcc) of removed or resized particles (else empty).
        details: what the protocol measured on the way, by name (the depth profile of a
            sediment, phi_J of a jammed packing, the order of a melted crystal, ...); each is
            also readable as an attribute (``result.phi_j``).
    """

    packing: Packing
    minimization: MinimizeResult
    protocol: str
    params: dict
    jammed: bool
    initial: Packing
    selected: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    details: dict = field(default_factory=dict)

    def __getattr__(self, name: str):
        details = self.__dict__.get("details", {})
        if name in details:
            return details[name]
        raise AttributeError(f"{type(self).__name__} of {self.protocol!r} has no {name!r}")

    def __repr__(self) -> str:
        return (
            f"ProtocolResult(protocol={self.protocol!r}, n={self.packing.n}, "
            f"phi={self.packing.phi:.6f}, jammed={self.jammed}, "
            f"stopped_by={self.minimization.stopped_by!r}, seed={self.params.get('seed')})"
        )


def isostatic_count(n_backbone: int, periodic) -> int:
    """Contacts a rigid backbone of n_backbone frictionless spheres needs at least: one per
    degree of freedom not fixed by symmetry, 3 n - (periodic axes, the free translations),
    plus one for the fixed box (3 (n - 1) + 1 for a periodic box, O'Hern et al. 2003)."""
    return 3 * n_backbone - int(sum(bool(p) for p in periodic)) + 1


def is_jammed(
    result: MinimizeResult, model: Model | None = None, min_contacts: int = MIN_CONTACTS
) -> bool:
    """The one definition of a jammed packing: the relaxation converged, the pressure is
    > 0, and the backbone (rattlers, with fewer than min_contacts contacts, removed
    iteratively) has at least ``isostatic_count`` contacts.

    Under gravity on a base (a sediment) a sphere can rest on three contacts below it and the
    base carries the bottom layer, so the count is not a test there: such a packing is jammed
    when it converged to a static state with a contact network and a pressure > 0.
    """
    model = as_model(model)
    if not result.converged or not result.pressure > 0.0:
        return False
    p = result.packing
    if model.has_external:
        return contacts(p, model.pair, min_contacts=0).size > 0
    c = contacts(p, model, min_contacts=min_contacts)
    n_nr = c.n - c.n_rattlers
    return n_nr > 1 and int(np.count_nonzero(c.backbone)) >= isostatic_count(n_nr, p.periodic)
