"""Free-exponent power-law fits with standard errors (the study's Fig. 10).

|y| = A x^b is fitted as the straight line log|y| = log A + b log x by weighted linear least
squares over the points with x > 0 and y != 0. With standard errors of y (over
realisations) the weights are 1 / sigma_log^2, sigma_log = sigma_y / |y|, and the
covariance is taken as absolute when every point has sigma_y > 0; otherwise the points
weigh the same and the covariance is scaled by the residual variance (which needs at least
3 points). The fit stores its reduced chi^2, the points used and the x range.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forcehet._validate import real_array


@dataclass(frozen=True)
class PowerLawFit:
    """|y| = amplitude x^exponent, free exponent.

    Attributes: exponent, exponent_err (standard error), amplitude, amplitude_err,
    chi2_red (reduced chi^2 on log axes; NaN with 2 points), points, x_range (lo, hi),
    weighted (True when the errors of y set the weights).
    """

    exponent: float
    exponent_err: float
    amplitude: float
    amplitude_err: float
    chi2_red: float
    points: int
    x_range: tuple
    weighted: bool

    def __call__(self, x) -> np.ndarray:
        return self.amplitude * np.asarray(x, dtype=float) ** self.exponent

    def as_dict(self) -> dict:
        return {
            "exponent": self.exponent,
            "exponent_err": self.exponent_err,
            "amplitude": self.amplitude,
            "amplitude_err": self.amplitude_err,
            "chi2_red": self.chi2_red,
            "points": self.points,
            "x_lo": self.x_range[0],
            "x_hi": self.x_range[1],
            "weighted": self.weighted,
        }


def power_law_free_fit(x, y, y_err=None) -> PowerLawFit:
    """Fit |y| = A x^b with A and b free (module docstring).

    Args:
        x: (M,) abscissae (delta z); points with x <= 0 or y == 0 are left out.
        y: (M,) values (Delta omega, ...); their magnitude is fitted.
        y_err: (M,) standard errors of y (>= 0), or None.

    Returns:
        PowerLawFit; ValueError with fewer than 2 usable points, or 2 without errors.
    """
    x = real_array(x, "x", (-1,))
    y = real_array(y, "y", (-1,))
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    if y_err is not None:
        y_err = real_array(y_err, "y_err", x.shape)
        if np.any(y_err < 0):
            raise ValueError("y_err must be >= 0 (standard errors)")
    ok = (x > 0) & (y != 0)
    m = int(np.count_nonzero(ok))
    lx, ly = np.log(x[ok]), np.log(np.abs(y[ok]))
    weighted = y_err is not None and bool(np.all(y_err[ok] > 0))
    if m < 2 or (m < 3 and not weighted):
        raise ValueError(
            f"power_law_free_fit needs at least 3 points with x > 0 and y != 0 (2 with "
            f"errors), got {m}"
        )
    if np.ptp(lx) == 0.0:
        raise ValueError(
            f"x: a power law needs at least two distinct x among the {m} usable points "
            f"(x > 0, y != 0), got x = {float(x[ok][0])!r} for all"
        )
    with np.errstate(over="ignore"):
        w = (np.abs(y[ok]) / y_err[ok]) ** 2 if weighted else np.ones(m)
    if not np.all(np.isfinite(w)):
        raise ValueError("y_err: relative errors |y_err / y| below 1e-154 overflow the weights")
    design = np.stack([np.ones(m), lx], axis=1)
    normal = design.T @ (w[:, None] * design)
    cov = np.linalg.inv(normal)
    coef = cov @ (design.T @ (w * ly))
    resid = ly - design @ coef
    dof = m - 2
    chi2_red = float(np.sum(w * resid**2) / dof) if dof > 0 else float("nan")
    if not weighted:
        cov = cov * chi2_red
    log_a, b = coef
    err = np.sqrt(np.diag(cov))
    amp = float(np.exp(log_a))
    return PowerLawFit(
        exponent=float(b),
        exponent_err=float(err[1]),
        amplitude=amp,
        amplitude_err=float(amp * err[0]),
        chi2_red=chi2_red,
        points=m,
        x_range=(float(x[ok].min()), float(x[ok].max())),
        weighted=weighted,
    )
