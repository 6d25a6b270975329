"""Every observable of one configuration, in one dict of plain numbers and arrays."""

from __future__ import annotations

import numpy as np

from forcehet.analysis._common import as_contacts
from forcehet.analysis.angles import THETA_BINS, contact_angles
from forcehet.analysis.coordination import coordination
from forcehet.analysis.force_distribution import force_distribution, gaussian_peak_fit
from forcehet.analysis.order import order_parameters
from forcehet.analysis.rdf import radial_distribution
from forcehet.analysis.stress import particle_pressure
from forcehet.system.evaluation import evaluate
from forcehet.system.packing import Packing


def observe(
    packing: Packing,
    contacts=None,
    *,
    theta_bins: int = THETA_BINS,
    r_max: float | None = None,
    rdf_bins: int | None = None,
) -> dict:
    """All structural and force observables of one packing (rattlers removed throughout).

    Args:
        packing: the Packing (harmonic potential, k = 1: the study's model).
        contacts: its Contacts when already computed.
        theta_bins: bins of P(theta); r_max, rdf_bins: g(r) range and bins
            (see radial_distribution); g(r) is skipped for a box not periodic in 3D.

    Returns:
        dict (values are Python numbers or NumPy arrays, storable as is in HDF5):
        coordination: "z_mean", "delta_z", "rattler_fraction", "n_rattlers",
        "n_contacts" (backbone), "pz_values", "pz_prob", "z" (N,), "rattlers" (N,);
        angles: "theta_centres", "theta_density" (1/degree, unit area), "theta_counts",
        "n_angle_pairs";
        forces: "forces" (C_b,) backbone contact forces F (k d0), "f_mean" <F> over them
        (per configuration), "pf_lin_centres", "pf_lin_density", "pf_log_centres",
        "pf_log_density" (P(f) per unit f, unit area), "f_peak", "f_peak_err", "s", "s_err",
        "fit_window" (2,), "fit_points", "fit_method", "fit_gaussian", "fit_chi2_red",
        "f_std", "fit_valid", "fit_reason" (the per-configuration peak fit with its goodness
        and validity, see force_distribution; NaN, with fit_valid 0, where the backbone has
        no contact force);
        order (analysis.order): "collinear_fraction" (theta >= "collinear_threshold"
        degrees), "q6" (N,), "q6_mean", "q6_global", "crystalline_fraction",
        "n_neighbours_mean", "fcc_bragg", "ordered" (1 or 0, analysis.order.ordered);
        stress and energy: "pressure" (1/3V) sum over all contacts F r (k / d0),
        "pressure_backbone" the same over backbone contacts, "energy" E (k d0^2),
        "energy_per_particle" E / N, "particle_pressure" (N,) p_i (0 for rattlers);
        g(r) over non-rattlers: "r_centres", "g_r";
        "n" particles; "phi" the packing fraction, only for a packing periodic along all
        three axes (a pile on a base fills only part of its box, so the box's fraction is not
        the pile's: protocol (iii) reports its own "phi_bulk" in a depth window).
    """
    c = as_contacts(packing, contacts)
    out = {"n": packing.n}
    if all(packing.periodic):
        out["phi"] = packing.phi
    coord = coordination(c)
    out.update(coord)
    ang = contact_angles(c, nbins=theta_bins)
    out.update(
        {k: ang[k] for k in ("theta_centres", "theta_density", "theta_counts", "n_angle_pairs")}
    )
    f = np.asarray(c.force)[np.asarray(c.backbone)]
    out["forces"] = f
    if f.size:
        pf = force_distribution(f)
        out.update(
            {
                k: pf[k]
                for k in (
                    "f_mean",
                    "pf_lin_centres",
                    "pf_lin_density",
                    "pf_log_centres",
                    "pf_log_density",
                )
            }
        )
        out.update(
            gaussian_peak_fit(pf["f"])
            if f.size > 1
            else {
                "f_peak": 1.0,
                "f_peak_err": 0.0,
                "s": 0.0,
                "s_err": 0.0,
                "fit_window": np.array([1.0, 1.0]),
                "fit_points": 1,
                "fit_method": "moments",
                "fit_gaussian": 0,
                "fit_chi2_red": np.nan,
                "f_std": 0.0,
                "fit_valid": 0,
                "fit_reason": "a single contact force",
            }
        )
    else:
        empty = np.zeros(0)
        out.update(
            f_mean=0.0,
            pf_lin_centres=empty,
            pf_lin_density=empty,
            pf_log_centres=empty,
            pf_log_density=empty,
            f_peak=np.nan,
            f_peak_err=np.nan,
            s=np.nan,
            s_err=np.nan,
            fit_window=np.array([np.nan, np.nan]),
            fit_points=0,
            fit_method="none",
            fit_gaussian=0,
            fit_chi2_red=np.nan,
            f_std=np.nan,
            fit_valid=0,
            fit_reason="no contact force",
        )
    out.update(order_parameters(packing, c))
    ev = evaluate(packing)
    out["pressure"] = float(np.trace(ev["virial"]) / (3.0 * packing.volume))
    pp = particle_pressure(packing, c)
    out["particle_pressure"] = pp
    out["pressure_backbone"] = float(pp.sum() / packing.n)
    out["energy"] = float(ev["energy"])
    out["energy_per_particle"] = float(ev["energy"]) / packing.n
    if all(packing.periodic):
        g = radial_distribution(packing, r_max=r_max, nbins=rdf_bins, keep=~coord["rattlers"])
        out["r_centres"], out["g_r"] = g["r_centres"], g["g_r"]
    return out
