"""An independent reference engine in NumPy + SciPy (cKDTree), the baseline the core is
timed against in benchmark_core.py. Same model (V = k (d - r)^2), same FIRE 2.0 algorithm and
parameters as cpp/include/forcehet/minimize.hpp, same stopping rule (max net force)."""

from __future__ import annotations

import time

import numpy as np
from scipy.spatial import cKDTree


def pairs(x, radii, box, skin):
    """Half list (i, j) within 2 max(r) + skin under periodic boundaries."""
    xw = np.mod(x, box)
    tree = cKDTree(xw, boxsize=box)
    ij = tree.query_pairs(2 * radii.max() + skin, output_type="ndarray")
    return ij[:, 0], ij[:, 1]


def energy_forces(x, radii, box, i, j, k=1.0):
    """E and forces over the given pairs (minimum image)."""
    d = x[j] - x[i]
    d -= box * np.round(d / box)
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    dij = radii[i] + radii[j]
    on = r < dij
    h = dij[on] - r[on]
    fv = (2 * k * h / r[on])[:, None] * d[on]
    f = np.zeros_like(x)
    np.add.at(f, j[on], fv)
    np.subtract.at(f, i[on], fv)
    return float(np.sum(k * h * h)), f


def fire(x, radii, box, force_tol, max_steps, skin=0.1):
    """FIRE 2.0 (semi-implicit Euler) as forcehet and LAMMPS's min_style fire run it: mixing
    with |v + dt F| after dt and alpha are updated; after P <= 0 a half step back, forces
    evaluated there and a restart from v = 0. Verlet list rebuilt at skin / 2 displacement."""
    t0 = time.perf_counter()
    x = x.copy()
    v = np.zeros_like(x)
    i, j = pairs(x, radii, box, skin)
    x_ref = x.copy()
    e, f = energy_forces(x, radii, box, i, j)
    dt, alpha, n_pos, evals = 0.1, 0.25, 0, 1
    dt_max, dt_min, n_delay = 0.25, 0.002, 20  # forcehet's FireParams defaults
    step = 0

    def evaluate():
        nonlocal i, j, x_ref, evals
        if np.max(np.linalg.norm(x - x_ref, axis=1)) > 0.5 * skin:
            i, j = pairs(x, radii, box, skin)
            x_ref = x.copy()
        evals += 1
        return energy_forces(x, radii, box, i, j)

    for step in range(1, max_steps + 1):
        if np.sum(f * v) > 0:
            n_pos += 1
            if n_pos > n_delay:
                dt, alpha = min(dt * 1.1, dt_max), alpha * 0.99
            kicked = v + dt * f
            fn = np.linalg.norm(f)
            v = (1 - alpha) * kicked + alpha * np.linalg.norm(kicked) / fn * f
        else:
            n_pos = 0
            if step >= n_delay:
                dt = dt * 0.5 if dt * 0.5 >= dt_min else dt
                alpha = 0.25
            x -= 0.5 * dt * v
            e, f = evaluate()
            v = dt * f
        x += dt * v
        e, f = evaluate()
        if np.max(np.linalg.norm(f, axis=1)) <= force_tol:
            break
    fmax = float(np.max(np.linalg.norm(f, axis=1)))
    return {
        "steps": step,
        "evaluations": evals,
        "energy": e,
        "max_force": fmax,
        "converged": fmax <= force_tol,
        "wall_time": time.perf_counter() - t0,
    }


def scipy_cg(x, radii, box, force_tol, max_iter=20000, skin=0.1):
    """SciPy's nonlinear CG (scipy.optimize.minimize, method="CG") on the same energy; its
    gtol is the max-norm of the gradient, compared here per component."""
    from scipy.optimize import minimize

    t0 = time.perf_counter()
    state = {"ref": x.copy(), "pairs": pairs(x, radii, box, skin), "evals": 0}

    def fun(flat):
        y = flat.reshape(-1, 3)
        if np.max(np.linalg.norm(y - state["ref"], axis=1)) > 0.5 * skin:
            state["pairs"] = pairs(y, radii, box, skin)
            state["ref"] = y.copy()
        state["evals"] += 1
        e, f = energy_forces(y, radii, box, *state["pairs"])
        return e, -f.ravel()

    res = minimize(
        fun,
        x.ravel(),
        jac=True,
        method="CG",
        options={"gtol": force_tol / np.sqrt(3), "maxiter": max_iter},
    )
    e, f = fun(res.x)
    fmax = float(np.max(np.linalg.norm(f.reshape(-1, 3), axis=1)))
    return {
        "steps": int(res.nit),
        "evaluations": state["evals"],
        "energy": e,
        "max_force": fmax,
        "converged": fmax <= force_tol,
        "message": str(res.message),
        "wall_time": time.perf_counter() - t0,
    }
