// Energy minimisers: FIRE 2.0 and Polak-Ribiere conjugate gradient. Each runs to
// convergence inside one call on a ForceField (forces.hpp), so a minimisation is one call
// into the core.
//
// Stopping (physics.md, issue "core"): the force test max_i |F_i| <= ftol * <F>, with <F> the
// mean contact force of the current configuration, is scale free: it means the same thing
// at phi = 0.742 and a hair above jamming. An absolute force_tol, when > 0, replaces it.
#pragma once

#include <chrono>
#include <cmath>
#include <functional>
#include <new>
#include <string>

#include "forcehet/forces.hpp"
#include "forcehet/lanes.hpp"
#include "forcehet/workspace.hpp"

namespace forcehet {

/// What a minimiser reports to a progress callback.
struct Progress {
  long step = 0;
  long evaluations = 0;
  double energy = 0.0;
  double max_force = 0.0;
  double mean_contact_force = 0.0;
};
/// Called every `progress_every` steps; returning false interrupts the run.
using ProgressFn = std::function<bool(const Progress&)>;

struct StopCriteria {
  double ftol = 1e-10;     ///< max |F_i| <= ftol * <F_contact>
  double force_tol = 0.0;  ///< > 0: max |F_i| <= force_tol instead (absolute, units k d0)
  double etol = 0.0;       ///< > 0: stop when |dE| <= etol * |E| between steps (CG only)
  long max_steps = 1000000;
  long progress_every = 1000;

  void validate() const {
    require(std::isfinite(ftol) && ftol > 0.0 && ftol < 1.0, "ftol must be in (0, 1)");
    require(std::isfinite(force_tol) && force_tol >= 0.0, "force_tol must be >= 0");
    require(std::isfinite(etol) && etol >= 0.0, "etol must be >= 0");
    require(max_steps >= 1, "max_steps must be >= 1");
    require(progress_every >= 1, "progress_every must be >= 1");
  }
  bool forces_converged(double fmax, double mean_force) const {
    return force_tol > 0.0 ? fmax <= force_tol : fmax <= ftol * mean_force;
  }
};

/// FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584 (2020)), semi-implicit Euler,
/// unit masses. Times in units of sqrt(m / k).
struct FireParams {
  double dt_start = 0.1;
  /// With V = k (d - r)^2 a contact's stiffness is 2k, and the stiffest modes of a packing
  /// (omega^2 up to ~8 z k) put dt = 0.5 at the edge of the semi-implicit Euler's stability,
  /// where FIRE keeps resetting. 0.25 took 2x fewer steps than 0.5 on C2 and C6, 4.8x fewer
  /// on C10, 5x fewer on A1 (N = 16,384, docs/tradeoffs.md), and 0.35 was between the two.
  double dt_max = 0.25;
  double dt_min = 0.002;
  long n_delay = 20;  ///< steps with P > 0 before dt may grow
  double f_inc = 1.1;
  double f_dec = 0.5;
  double alpha_start = 0.25;
  double f_alpha = 0.99;
  long n_negative_max = 2000;  ///< consecutive P <= 0 steps before giving up
  bool initial_delay = true;   ///< no dt decrease during the first n_delay steps

  void validate() const {
    require(dt_start > 0.0 && dt_max >= dt_start && dt_min > 0.0 && dt_min <= dt_start,
            "fire: need 0 < dt_min <= dt_start <= dt_max");
    require(f_inc > 1.0 && f_dec > 0.0 && f_dec < 1.0, "fire: need f_inc > 1, 0 < f_dec < 1");
    require(alpha_start > 0.0 && alpha_start < 1.0 && f_alpha > 0.0 && f_alpha < 1.0,
            "fire: alpha_start and f_alpha must be in (0, 1)");
    require(n_delay >= 0 && n_negative_max >= 1, "fire: n_delay >= 0, n_negative_max >= 1");
  }
};

/// Conjugate gradient: Polak-Ribiere+ directions, a secant line search on the directional
/// derivative F . d (forces only: no energy differences, which lose all precision near
/// convergence).
struct CgParams {
  double line_tol = 0.1;   ///< accept when |F.d| <= line_tol * |F0.d|
  long line_max = 20;      ///< secant iterations per line search
  double max_move = 0.05;  ///< largest displacement of a trial step, units d0
  long restart_every = 0;  ///< > 0: steepest-descent restart every so many iterations

  void validate() const {
    require(line_tol > 0.0 && line_tol < 1.0, "cg: line_tol must be in (0, 1)");
    require(line_max >= 1, "cg: line_max must be >= 1");
    require(max_move > 0.0, "cg: max_move must be > 0");
    require(restart_every >= 0, "cg: restart_every must be >= 0");
  }
};

struct MinimizeResult {
  bool converged = false;
  std::string stopped_by;  ///< "force", "energy", "max_steps", "stalled", "interrupted"
  long steps = 0;
  long evaluations = 0;
  long list_builds = 0;
  double energy = 0.0;
  double max_force = 0.0;
  double mean_contact_force = 0.0;
  long contacts = 0;
  Mat3 virial = Mat3::Zero();
  double wall_time = 0.0;  ///< seconds
};

namespace detail {

inline void check_finite(const Evaluation& ev, double e_limit, long step) {
  if (!std::isfinite(ev.energy))
    throw NumericalError("minimiser: energy is not finite at step " + std::to_string(step));
  if (ev.energy > e_limit)
    throw NumericalError("minimiser: energy ran away (" + std::to_string(ev.energy) + ") at step " +
                         std::to_string(step));
}

/// Forces turn NaN when two centres coincide (the normal n_ij is undefined there).
inline void check_forces(double fmax, long step) {
  if (!std::isfinite(fmax))
    throw NumericalError("minimiser: forces are not finite at step " + std::to_string(step) +
                         " (two particles at the same centre?)");
}

/// The stopping tests after an accepted step: "force", "energy" (only when etol > 0), or
/// nullptr to go on.
inline const char* converged_by(const StopCriteria& stop, double fmax, double mean_force,
                                const Evaluation& ev, double e_before) {
  if (stop.forces_converged(fmax, mean_force)) return "force";
  if (stop.etol > 0.0 && std::abs(ev.energy - e_before) <= stop.etol * std::abs(ev.energy))
    return "energy";
  return nullptr;
}

inline double energy_limit(double e0, int n) {
  return 1e6 * std::max(e0, 1e-12 * n) + 1e-300;
}

/// Fills r from one last evaluation at x with every sum (energy, contacts, mean contact
/// force and the virial for the final stress), so that engines may skip them on their steps.
template <class FF>
void finish(MinimizeResult& r, FF& ff, ConstPositionsRef x, double fmax,
            std::chrono::steady_clock::time_point t0) {
  Positions f(x.rows(), 3);
  const Evaluation ev = ff.compute_with_virial(x, f);
  r.virial = ev.virial;
  r.evaluations = ff.evaluations();
  r.list_builds = ff.list_builds();
  r.energy = ev.energy;
  r.max_force = fmax;
  r.mean_contact_force = ev.mean_contact_force();
  r.contacts = ev.contacts;
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// FIRE's and CG's steps sum only the forces; every kTotalsEvery-th step and every progress
/// step also sum the energy (for the runaway check) and the contact forces (<F> of the
/// relative test, which changes slowly).
constexpr long kTotalsEvery = 16;
inline bool totals_step(const StopCriteria& stop, long step) {
  return step % kTotalsEvery == 0 || step % stop.progress_every == 0;
}

/// The relative test passed with the <F> of an earlier step: evaluate everything at x (forces
/// into f, which may be the same forces again or scratch) and return the fresh <F>.
template <class FF, class F>
double fresh_mean_force(FF& ff, ConstPositionsRef x, F&& f, Evaluation& ev, double e_limit,
                        long step) {
  ev = ff.compute(x, f);
  check_finite(ev, e_limit, step);
  return ev.mean_contact_force();
}

inline bool report(const ProgressFn& progress, const StopCriteria& stop, long step, long evals,
                   const Evaluation& ev, double fmax) {
  if (!progress || step % stop.progress_every != 0) return true;
  return progress(Progress{step, evals, ev.energy, fmax, ev.mean_contact_force()});
}

}  // namespace detail

namespace detail {

/// The reductions FIRE needs after each force evaluation, in one pass over f and v (folded
/// into the force loop as a per-particle callback they cost twice as much: measured).
struct FireSums {
  double fmax = 0.0;   ///< max_i |F_i|; NaN when any force is
  double f2 = 0.0;     ///< |F|^2 over all 3N components
  double power = 0.0;  ///< P = F . v
};

inline FireSums fire_sums(const double* f, const double* v, int n) {
  FireSums s;
  double fmax2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double* fi = f + 3 * i;
    const double* vi = v + 3 * i;
    const double q = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
    fmax2 = std::max(fmax2, q);
    s.f2 += q;
    s.power += fi[0] * vi[0] + fi[1] * vi[1] + fi[2] * vi[2];
  }
  // std::max drops a NaN component; the sum keeps it, so that check_forces still sees it.
  s.fmax = std::isfinite(s.f2) ? std::sqrt(fmax2) : s.f2;
  return s;
}

}  // namespace detail

/// FIRE 2.0 from x (N x 3, modified in place to the minimum).
///
/// One step (Guenole et al. 2020, semi-implicit Euler): with P = F . v > 0, after dt and
/// alpha are updated, v <- (1 - alpha)(v + dt F) + alpha |v + dt F| F/|F| and x <- x + dt v;
/// with P <= 0 the step goes back by dt v / 2, the forces are evaluated there and the run
/// restarts from v = 0 (as LAMMPS's min_style fire does). The kick, the mixing, the drift and
/// |v|^2 are one pass over the arrays, and F . v, |F|^2 and max |F_i| one more.
template <class FF>
MinimizeResult minimize_fire(FF& ff, PositionsRef x, const StopCriteria& stop,
                             const FireParams& fp = {}, const ProgressFn& progress = {}) {
  stop.validate();
  fp.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(x.rows());
  const long m = 3L * n;
  Workspace work(n, 3);  // x (a copy, written back at the end), F and v: see workspace.hpp
  Eigen::Map<Positions> xw = work.array(0), f = work.array(1), v = work.array(2);
  xw = x;
  double* xp = xw.data();
  double* fv = f.data();
  double* vp = v.data();
  MinimizeResult r;
  Evaluation ev = ff.compute(xw, f);
  const double e_limit = detail::energy_limit(ev.energy, n);
  detail::check_finite(ev, e_limit, 0);
  detail::FireSums sums = detail::fire_sums(fv, vp, n);
  detail::check_forces(sums.fmax, 0);
  double mean_force = ev.mean_contact_force();  // <F> from the last step that summed it
  double dt = fp.dt_start, alpha = fp.alpha_start, v2 = 0.0;
  long n_positive = 0, n_negative = 0, step = 0;
  r.stopped_by = "max_steps";
  if (stop.forces_converged(sums.fmax, ev.mean_contact_force())) {
    r.converged = true;
    r.stopped_by = "force";
  }
  while (!r.converged && step < stop.max_steps) {
    ++step;
    double keep = 1.0, towards_f = 0.0;  // v <- keep (v + dt F) + towards_f F
    if (sums.power > 0.0) {
      ++n_positive;
      n_negative = 0;
      if (n_positive > fp.n_delay) {
        dt = std::min(dt * fp.f_inc, fp.dt_max);
        alpha *= fp.f_alpha;
      }
      // |v + dt F|^2 from the sums already at hand, so that the mixing costs no extra pass.
      const double kicked2 = std::max(0.0, v2 + 2.0 * dt * sums.power + dt * dt * sums.f2);
      keep = 1.0 - alpha;
      towards_f = sums.f2 > 0.0 ? alpha * std::sqrt(kicked2 / sums.f2) : 0.0;
    } else {
      n_positive = 0;
      if (++n_negative > fp.n_negative_max) {
        r.stopped_by = "stalled";
        break;
      }
      if (!(fp.initial_delay && step < fp.n_delay)) {
        if (dt * fp.f_dec >= fp.dt_min) dt *= fp.f_dec;
        alpha = fp.alpha_start;
      }
      const double back = 0.5 * dt;  // back half a step to where the power changed sign
      for (long k = 0; k < m; ++k) {
        xp[k] -= back * vp[k];
        vp[k] = 0.0;
      }
      // The kick from v = 0 must use the forces where the step back landed (one evaluation
      // per restart; the stale forces cost 12% more steps on the core benchmark's packing).
      ff.compute_forces(xw, f);
    }
    // Semi-implicit Euler, m = 1, with the FIRE mixing; two components at a time, with |v|^2
    // in two partial sums (a single running sum is a chain of dependent additions).
    double v2_lo = 0.0, v2_hi = 0.0;
    long k = 0;
#if FORCEHET_LANES2
    Lanes2 v2_lanes = lanes(0.0, 0.0);
    for (; k + 1 < m; k += 2) {
      const Lanes2 fk = load2(fv + k);
      const Lanes2 vk = keep * (load2(vp + k) + dt * fk) + towards_f * fk;
      store2(vp + k, vk);
      store2(xp + k, load2(xp + k) + dt * vk);
      v2_lanes += vk * vk;
    }
    v2_lo = v2_lanes[0];
    v2_hi = v2_lanes[1];
#endif
    for (; k < m; ++k) {
      const double vk = keep * (vp[k] + dt * fv[k]) + towards_f * fv[k];
      vp[k] = vk;
      xp[k] += dt * vk;
      ((k & 1) ? v2_hi : v2_lo) += vk * vk;
    }
    v2 = v2_lo + v2_hi;
    // Most steps need the forces only (detail::totals_step); NaN forces are caught on every
    // step.
    const bool totals = detail::totals_step(stop, step);
    ev = totals ? ff.compute(xw, f) : ff.compute_forces(xw, f);
    if (totals) {
      detail::check_finite(ev, e_limit, step);
      mean_force = ev.mean_contact_force();
    }
    sums = detail::fire_sums(fv, vp, n);
    detail::check_forces(sums.fmax, step);
    bool done = stop.forces_converged(sums.fmax, mean_force);
    if (done && !totals && stop.force_tol <= 0.0) {  // the relative test: confirm with a fresh <F>
      mean_force = detail::fresh_mean_force(ff, xw, f, ev, e_limit, step);
      done = stop.forces_converged(sums.fmax, mean_force);
    }
    if (done) {
      r.converged = true;
      r.stopped_by = "force";
    } else if (totals && !detail::report(progress, stop, step, ff.evaluations(), ev, sums.fmax)) {
      r.stopped_by = "interrupted";
      break;
    }
  }
  r.steps = step;
  x = xw;
  detail::finish(r, ff, x, sums.fmax, t0);
  return r;
}

/// Polak-Ribiere+ conjugate gradient from x (N x 3, modified in place to the minimum).
template <class FF>
MinimizeResult minimize_cg(FF& ff, PositionsRef x, const StopCriteria& stop,
                           const CgParams& cp = {}, const ProgressFn& progress = {}) {
  stop.validate();
  cp.validate();
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(x.rows());
  Positions f(n, 3), f_old(n, 3), d(n, 3), x0(n, 3), ftrial(n, 3);
  MinimizeResult r;
  Evaluation ev = ff.compute(x, f);
  const double e_limit = detail::energy_limit(ev.energy, n);
  detail::check_finite(ev, e_limit, 0);
  double fmax = max_force(f);
  detail::check_forces(fmax, 0);
  d = f;
  // As in FIRE, most evaluations need the forces only (the line search uses F . d); the
  // energy and <F> are summed on detail::totals_step iterations, at a candidate minimum (to
  // confirm the relative test with a fresh <F>) and always when the energy test (etol > 0)
  // needs consecutive energies.
  double mean_force = ev.mean_contact_force();
  double alpha_guess = 0.05;  // units 1/k: a step x += alpha F of about one inverse stiffness
  long step = 0;
  r.stopped_by = "max_steps";
  if (stop.forces_converged(fmax, ev.mean_contact_force())) {
    r.converged = true;
    r.stopped_by = "force";
  }
  while (!r.converged && step < stop.max_steps) {
    ++step;
    double g0 = (f.array() * d.array()).sum();  // -dE/dalpha at alpha = 0
    if (g0 <= 0.0) {                            // not a descent direction: restart along the force
      d = f;
      g0 = f.squaredNorm();
    }
    const double dmax = d.rowwise().norm().maxCoeff();
    if (dmax == 0.0) break;
    // Secant search for the zero of g(alpha) = F(x + alpha d) . d.
    x0 = x;
    double a_prev = 0.0, g_prev = g0;
    double a = std::min(alpha_guess, cp.max_move / dmax);
    const double e_before = ev.energy;
    const bool totals = stop.etol > 0.0 || detail::totals_step(stop, step);
    auto evaluate = [&] {
      ev = totals ? ff.compute(x, ftrial) : ff.compute_forces(x, ftrial);
      if (totals) detail::check_finite(ev, e_limit, step);
    };
    for (long it = 0; it < cp.line_max; ++it) {
      x = x0 + a * d;
      evaluate();
      const double g = (ftrial.array() * d.array()).sum();
      if (std::abs(g) <= cp.line_tol * g0) break;
      double a_next;
      if (g_prev - g > 0.0) {
        a_next = a - g * (a - a_prev) / (g - g_prev);
        // Keep extrapolation bounded; the step may at most grow tenfold at once.
        a_next = std::min(a_next, 10.0 * a);
      } else {
        a_next = 2.0 * a;  // no positive curvature seen yet along d: expand
      }
      a_prev = a;
      g_prev = g;
      a = std::max(a_next, 0.0);
      if (it + 1 == cp.line_max) {  // evaluate at the last estimate so x and forces agree
        x = x0 + a * d;
        evaluate();
      }
    }
    if (a > 0.0) alpha_guess = a;
    f_old.swap(f);
    f.swap(ftrial);
    fmax = max_force(f);
    detail::check_forces(fmax, step);
    if (totals) mean_force = ev.mean_contact_force();
    if (!totals && stop.force_tol <= 0.0 && stop.forces_converged(fmax, mean_force))
      mean_force = detail::fresh_mean_force(ff, x, ftrial, ev, e_limit, step);  // ftrial: scratch
    if (const char* why = detail::converged_by(stop, fmax, mean_force, ev, e_before)) {
      r.converged = true;
      r.stopped_by = why;
      break;
    }
    const double beta_pr = (f.array() * (f - f_old).array()).sum() / f_old.squaredNorm();
    double beta = std::max(0.0, beta_pr);
    if (cp.restart_every > 0 && step % cp.restart_every == 0) beta = 0.0;
    d = f + beta * d;
    if (totals && !detail::report(progress, stop, step, ff.evaluations(), ev, fmax)) {
      r.stopped_by = "interrupted";
      break;
    }
  }
  r.steps = step;
  detail::finish(r, ff, x, fmax, t0);
  return r;
}

}  // namespace forcehet
