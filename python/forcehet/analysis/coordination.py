"""Coordination numbers over the mechanically stable backbone (physics.md, "Observables")."""

from __future__ import annotations

import numpy as np

from forcehet.analysis._common import as_contacts

#: The coordination of every particle of the fcc crystal.
Z_FCC = 12
#: P(z) is reported on z = 0..PZ_MAX at least (longer only if some z exceeds it), so that the
#: arrays of different configurations have one shape and can be averaged.
PZ_MAX = 20


def coordination(obj, contacts=None) -> dict:
    """Per-particle contact numbers, their mean and distribution, rattlers removed.

    Rattlers are removed iteratively (fewer than 4 contacts, forcehet.contacts) and their
    contacts go with them; z counts backbone contacts only.

    Args:
        obj: a Packing or its Contacts.
        contacts: the Contacts of obj when already computed.

    Returns:
        dict of plain values:
        "z" (N,) int64: backbone contacts per particle (0 for rattlers);
        "z_all" (N,) int64: all contacts per particle, rattlers included;
        "rattlers" (N,) bool;
        "z_mean": 2 C_b / N_nr (C_b backbone contacts, N_nr non-rattlers; 0 if none);
        "delta_z": 12 - z_mean;
        "n_contacts": C_b; "n_rattlers"; "rattler_fraction": n_rattlers / N;
        "pz_values" (K,) int64: the contact numbers 0..max(PZ_MAX, max z);
        "pz_prob" (K,): P(z), the fraction of non-rattlers with z contacts (sums to 1).
    """
    c = as_contacts(obj, contacts)
    z = np.asarray(c.z_backbone, dtype=np.int64)
    rattlers = np.asarray(c.rattlers, dtype=bool)
    z_nr = z[~rattlers]
    counts = np.bincount(z_nr, minlength=PZ_MAX + 1) if z_nr.size else np.zeros(PZ_MAX + 1, int)
    n_contacts = int(np.count_nonzero(c.backbone))
    z_mean = 2.0 * n_contacts / z_nr.size if z_nr.size else 0.0
    return {
        "z": z,
        "z_all": np.asarray(c.z, dtype=np.int64),
        "rattlers": rattlers,
        "z_mean": z_mean,
        "delta_z": Z_FCC - z_mean,
        "n_contacts": n_contacts,
        "n_rattlers": int(rattlers.sum()),
        "rattler_fraction": float(rattlers.mean()),
        "pz_values": np.arange(counts.size, dtype=np.int64),
        "pz_prob": counts / max(z_nr.size, 1),
    }
