// Molecular dynamics on a scene (ForceField<Pot, External>): velocity Verlet with unit
// masses, plus, as the scene asks, viscous damping (the quench) or a Langevin bath.
//
// One step is the BAOAB splitting (Leimkuhler and Matthews, Appl. Math. Res. Express 2013):
//   v += dt/2 F;  x += dt/2 v;  v <- c1 v + sqrt((1 - c1^2) T) xi;  x += dt/2 v;  F(x);
//   v += dt/2 F,  c1 = exp(-gamma dt).
// With gamma = 0 the middle update is the identity and the step is exactly velocity Verlet
// (NVE); with T = 0 it is velocity Verlet with the viscous force -gamma v integrated
// exactly (the quench). One force evaluation per step, the same ForceField::compute the
// minimisers call.
//
// Time step (physics.md: harmonic V'' = 2 k, m = 1). The contact stiffness kappa = V''
// sets the contact time t_c = sqrt(m / kappa). Velocity Verlet is stable while
// dt < 2 / omega_max; by Gershgorin on the dynamical matrix a particle with at most z_max
// contacts has omega_max^2 <= 2 kappa z_max / m (tension terms F / r << kappa neglected),
// so dt_limit = 2 / sqrt(2 kappa z_max / m), with z_max = 12 (fcc, and the dense packings
// here), i.e. dt_limit = 0.289 / sqrt(k) for the harmonic potential. Steps at or above it
// are refused. The default dt = 0.1 / sqrt(k) has omega_max dt <= 0.69 (0.4 in fcc).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "forcehet/forces.hpp"
#include "forcehet/minimize.hpp"
#include "forcehet/thermostat.hpp"

namespace forcehet {

/// Largest contact count the stability bound assumes (see the file comment).
inline constexpr int kStabilityZMax = 12;

/// dt_limit = 2 / sqrt(2 kappa z_max / m) for contact stiffness kappa (m = 1).
inline double stability_limit(double kappa, int z_max = kStabilityZMax) {
  return 2.0 / std::sqrt(2.0 * kappa * z_max);
}

/// The contact stiffness kappa = V'' used for the time step: each evaluator gives its own
/// (md_stiffness in potentials.hpp), so that a new potential cannot inherit another's bound.
inline double contact_stiffness(PotentialKind kind, double k) {
  return md_contact_stiffness(kind, k);
}

struct MdParams {
  double dt = 0.1;           ///< time step, units sqrt(m d0^2 / (k d0^2)) = sqrt(m / k)
  double damping = 0.0;      ///< gamma >= 0 (1 / time): viscous force -gamma m v, or bath
  double temperature = 0.0;  ///< Langevin T >= 0 (k_B = 1, units k d0^2); needs gamma > 0
  std::uint64_t seed = 0;    ///< seed of the Langevin noise
  long max_steps = 10000;
  bool stop_when_static = false;  ///< stop at the static (or round-off) test below (the quench)
  double ftol = 1e-10;            ///< static: max |F_i| <= ftol <F> ...
  double force_tol = 0.0;         ///< ... or, when > 0, max |F_i| <= force_tol (units k d0)
  double ke_tol = 0.0;            ///< static also needs K / N <= ke_tol (k d0^2); 0: F_tol^2 / k
  long progress_every = 1000;
  long record_every = 0;  ///< > 0: record (step, E, K) every so many steps

  void validate(double dt_limit) const {
    require(std::isfinite(dt) && dt > 0.0 && dt < dt_limit,
            "dt must be in (0, " + std::to_string(dt_limit) +
                ") (the velocity Verlet stability limit for this stiffness)");
    require(std::isfinite(damping) && damping >= 0.0, "damping must be >= 0");
    require(std::isfinite(temperature) && temperature >= 0.0, "temperature must be >= 0");
    require(temperature == 0.0 || damping > 0.0,
            "temperature > 0 needs damping > 0 (the Langevin friction couples the bath)");
    require(max_steps >= 0, "max_steps must be >= 0");
    require(std::isfinite(ftol) && ftol > 0.0 && ftol < 1.0, "ftol must be in (0, 1)");
    require(std::isfinite(force_tol) && force_tol >= 0.0, "force_tol must be >= 0");
    require(std::isfinite(ke_tol) && ke_tol >= 0.0, "ke_tol must be >= 0");
    require(progress_every >= 1, "progress_every must be >= 1");
    require(record_every >= 0, "record_every must be >= 0");
  }
};

struct MdResult {
  bool converged = false;  ///< static or round-off test met (always false unless stop_when_static)
  std::string stopped_by;  ///< "static", "round_off", "steps" (ran max_steps), "interrupted"
  long steps = 0;
  long evaluations = 0;
  long list_builds = 0;
  double energy = 0.0;   ///< potential energy (pairs + external terms)
  double kinetic = 0.0;  ///< K = sum v^2 / 2
  double max_force = 0.0;
  double mean_contact_force = 0.0;
  long contacts = 0;
  Mat3 virial = Mat3::Zero();  ///< pair virial only
  double wall_time = 0.0;
  std::vector<double> trace_step, trace_energy, trace_kinetic;
};

namespace detail {

/// The quench's static test, max |F_i| <= f and K / N <= ke, as the parameters ask it.
struct StaticTolerances {
  double force;    ///< force_tol, or ftol <F>
  double kinetic;  ///< ke_tol, or force^2 / k
};

inline StaticTolerances static_tolerances(const MdParams& p, double mean_f, double k) {
  const double f_tol = p.force_tol > 0.0 ? p.force_tol : p.ftol * mean_f;
  return {f_tol, p.ke_tol > 0.0 ? p.ke_tol : f_tol * f_tol / k};
}

/// How far above the minimisers' force round-off (force_roundoff) a quench may end. Each
/// step rounds the positions again (x += dt/2 v), so on an unjammed packing whose last
/// overlaps have relaxed to ~eps X the damped dynamics keeps max |F_i| jiggling at one to
/// a few times that floor, with K / N at a few floor^2 / k, and never meets the relative
/// static test (<F> shrinks with the forces). docs/physics.md gives the measured plateau.
inline constexpr double kQuenchRoundoffFactor = 4.0;

/// Which test, if any, ends a quench: "static", or "round_off" when the force tolerance
/// asked lies below `floor` (kQuenchRoundoffFactor times the force round-off) and the
/// packing has come down to it: max |F_i| <= floor, with K / N at most the larger of the
/// kinetic tolerance and floor^2 / k (the kinetic energy the round-off forces feed), so
/// that a packing still moving does not stop on it.
inline const char* quench_stop(const MdParams& p, double kinetic, int n, double fmax, double mean_f,
                               double k, double floor) {
  const StaticTolerances tol = static_tolerances(p, mean_f, k);
  if (fmax <= tol.force && kinetic <= tol.kinetic * n) return "static";
  if (tol.force < floor && fmax <= floor && kinetic <= std::max(tol.kinetic, floor * floor / k) * n)
    return "round_off";
  return nullptr;
}

}  // namespace detail

/// Run MD from positions x and velocities v (both N x 3, updated in place).
///
/// k: the pair stiffness, only used for the default kinetic threshold ke_tol = F_tol^2 / k.
template <class FF>
MdResult run_md(FF& ff, PositionsRef x, PositionsRef v, const MdParams& p, double dt_limit,
                double k, const RunHooks& hooks = {}) {
  p.validate(dt_limit);
  require(v.rows() == x.rows(), "velocities must have the shape of positions");
  const auto t0 = std::chrono::steady_clock::now();
  const int n = static_cast<int>(x.rows());
  const double dt = p.dt, half = 0.5 * p.dt;
  require(x.outerStride() == 3 && v.outerStride() == 3,
          "md: positions and velocities must be contiguous (N x 3, row-major)");
  Positions f(n, 3);
  // The per-step vector updates run on flat 3N views: on the N x 3 row-major Refs Eigen
  // loops row by row over 3 entries, which made them cost a third of a force call.
  using Flat = Eigen::Map<Eigen::VectorXd>;
  Flat xf(x.data(), 3 * static_cast<Eigen::Index>(n)), vf(v.data(), xf.size());
  Flat ff_(f.data(), xf.size());
  Langevin bath(p.damping, p.temperature, dt, p.seed);
  MdResult r;
  Evaluation ev = ff.compute(x, f);
  double kin = 0.5 * vf.squaredNorm();
  auto record = [&](long step) {
    r.trace_step.push_back(static_cast<double>(step));
    r.trace_energy.push_back(ev.energy);
    r.trace_kinetic.push_back(kin);
  };
  if (p.record_every > 0) record(0);
  double fmax = max_force(f);
  detail::check_start(fmax);
  r.stopped_by = "steps";
  long step = 0;
  const double roundoff = detail::kQuenchRoundoffFactor * detail::force_roundoff(ff, x);
  auto static_test = [&] {
    return detail::quench_stop(p, kin, n, fmax, ev.mean_contact_force(), k, roundoff);
  };
  if (p.stop_when_static) {
    if (const char* why = static_test()) {
      r.converged = true;
      r.stopped_by = why;
    }
  }
  Monitor monitor(hooks, p.progress_every);
  while (!r.converged && step < p.max_steps) {
    ++step;
    vf += half * ff_;
    xf += half * vf;
    bath.apply(v);
    xf += half * vf;
    ev = ff.compute(x, f);
    vf += half * ff_;
    kin = 0.5 * vf.squaredNorm();
    if (!std::isfinite(ev.energy) || !std::isfinite(kin))
      throw NumericalError("md: energy is not finite at step " + std::to_string(step) +
                           " (dt too large for the forces?)");
    if (p.record_every > 0 && step % p.record_every == 0) record(step);
    if (p.stop_when_static) {
      fmax = max_force(f);
      if (const char* why = static_test()) {
        r.converged = true;
        r.stopped_by = why;
        break;
      }
    }
    const bool go_on = monitor.keep_going(step, [&] {
      if (!p.stop_when_static) fmax = max_force(f);
      return Progress{step, ff.evaluations(), ev.energy, fmax, ev.mean_contact_force()};
    });
    if (!go_on) {
      r.stopped_by = "interrupted";
      break;
    }
  }
  r.steps = step;
  r.evaluations = ff.evaluations();
  r.list_builds = ff.list_builds();
  r.energy = ev.energy;
  r.kinetic = kin;
  r.max_force = max_force(f);
  r.mean_contact_force = ev.mean_contact_force();
  r.contacts = ev.contacts;
  {
    // compute() leaves the virial out of the per-step loop; one extra pass gives it here.
    Positions f_end(x.rows(), 3);
    r.virial = ff.compute_with_virial(x, f_end).virial;
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace forcehet
