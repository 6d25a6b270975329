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
#include <limits>
#include <new>
#include <string>
#include <utility>

#include "forcehet/forces.hpp"
#include "forcehet/lanes.hpp"
#include "forcehet/threads.hpp"
#include "forcehet/vector_passes.hpp"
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
/// Called about every RunHooks::poll_seconds of wall time whatever progress_every is, so that
/// a caller can stop a long run that reports nothing (the bindings check for signals there);
/// returning false interrupts the run, and an exception it throws ends the run.
using PollFn = std::function<bool()>;

/// The caller's hooks into a long run (minimisers, MD). Either may be empty.
struct RunHooks {
  RunHooks(ProgressFn progress_ = {}, PollFn poll_ = {})  // NOLINT: implicit by design
      : progress(std::move(progress_)), poll(std::move(poll_)) {}
  ProgressFn progress;
  PollFn poll;
  double poll_seconds = 0.05;
};

/// Asks the hooks, after each step, whether the run goes on: the progress callback every
/// progress_every steps, the poll when poll_seconds have passed. The clock is read only every
/// kClockStride steps, so that even a step of a few particles does not pay for it noticeably.
class Monitor {
 public:
  Monitor(const RunHooks& hooks, long progress_every)
      : hooks_(hooks), every_(progress_every), last_(std::chrono::steady_clock::now()) {}

  /// make() builds the Progress, only on the steps that report it.
  template <class Make>
  bool keep_going(long step, Make&& make) {
    if (hooks_.progress && step % every_ == 0) {
      last_ = std::chrono::steady_clock::now();
      return hooks_.progress(make());
    }
    if (!hooks_.poll || --countdown_ > 0) return true;
    countdown_ = kClockStride;
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_).count() < hooks_.poll_seconds) return true;
    last_ = now;
    return hooks_.poll();
  }

 private:
  static constexpr long kClockStride = 8;
  const RunHooks& hooks_;
  long every_;
  long countdown_ = kClockStride;
  std::chrono::steady_clock::time_point last_;
};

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
/// unit masses. Times in units of sqrt(m / k), k the evaluator's stiffness: the minimiser
/// multiplies them by that time unit, so that a packing relaxes along the same path (to
/// round-off) whatever k is.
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
  std::string stopped_by;  ///< "force", "energy", "round_off", "max_steps", "stalled",
                           ///< "interrupted"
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

/// The given configuration: forces are NaN only where two centres coincide (the normal n_ij
/// is undefined there), which is bad input, not a numerical failure.
inline void check_start(double fmax) {
  if (!std::isfinite(fmax))
    throw InvalidArgument(
        "positions: two particles sit at the same centre; their contact normal is undefined");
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

/// The round-off of a net force: a harmonic contact's 2 k delta with the overlap delta off by
/// the coordinates' round-off eps X (X the coordinate scale: the box's longest side or the
/// largest coordinate). A max |F_i| at or below it cannot be told from no force at all. An
/// unjammed packing whose last overlaps have relaxed to round-off ends there: its relative
/// test max |F_i| <= ftol <F> never holds, since <F> shrinks with the forces.
template <class FF>
double force_roundoff(const FF& ff, ConstPositionsRef x) {
  const double scale = std::max(ff.box().length.maxCoeff(), x.cwiseAbs().maxCoeff());
  return 2.0 * ff.potential().k * std::numeric_limits<double>::epsilon() * scale;
}

/// Energies above this are a runaway; k the stiffness, the unit of the floor (k d0^2).
inline double energy_limit(double e0, int n, double k) {
  return 1e6 * std::max(e0, 1e-12 * n * k) + 1e-300;
}

/// The time unit sqrt(m / k) (m = 1) of a scene's pair potential.
template <class FF>
double time_unit(const FF& ff) {
  return 1.0 / std::sqrt(ff.potential().k);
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

}  // namespace detail

namespace detail {

/// The reductions FIRE needs after each force evaluation, in one pass over f and v (folded
/// into the force loop as a per-particle callback they cost twice as much: measured).
struct FireSums {
  double fmax = 0.0;   ///< max_i |F_i|; NaN when any force is
  double f2 = 0.0;     ///< |F|^2 over all 3N components
  double power = 0.0;  ///< P = F . v
};

/// Summed per block of particles and the blocks in order (threads.hpp).
inline FireSums fire_sums(const double* f, const double* v, int n) {
  // fmax holds max |F_i|^2 until the end.
  FireSums s = reduce_blocks(
      n, FireSums{},
      [&](long begin, long end) {
        FireSums b;
        for (long i = begin; i < end; ++i) {
          const double* fi = f + 3 * i;
          const double* vi = v + 3 * i;
          const double q = fi[0] * fi[0] + fi[1] * fi[1] + fi[2] * fi[2];
          b.fmax = std::max(b.fmax, q);
          b.f2 += q;
          b.power += fi[0] * vi[0] + fi[1] * vi[1] + fi[2] * vi[2];
        }
        return b;
      },
      [](FireSums a, const FireSums& b) {
        a.fmax = std::max(a.fmax, b.fmax);
        a.f2 += b.f2;
        a.power += b.power;
        return a;
      });
  // std::max drops a NaN component; the sum keeps it, so that check_forces still sees it.
  s.fmax = std::isfinite(s.f2) ? std::sqrt(s.fmax) : s.f2;
  return s;
}

/// One block [k, stop) of components of FIRE's semi-implicit Euler step (m = 1) with its
/// mixing, v <- keep (v + dt F) + towards_f F, then x <- x + dt v, returning the block's |v|^2.
/// Two components at a time, |v|^2 in two partial sums (a single running sum is a chain of
/// dependent additions). A kernel of its own, with restrict-qualified arrays and the scalars
/// by value, as vector_passes.hpp's: written in the step's closure, the loop reloaded every
/// captured pointer and scalar for each pair of components, the lane stores being allowed to
/// alias anything (docs/performance.md, "Threads inside one call").
inline double fire_update_block(double* __restrict x, double* __restrict v,
                                const double* __restrict f, double keep, double towards_f,
                                double dt, long k, long stop) {
  const long k0 = k;
  double v2_lo = 0.0, v2_hi = 0.0;
#if FORCEHET_LANES2
  Lanes2 v2_lanes = lanes(0.0, 0.0);
  for (; k + 1 < stop; k += 2) {
    const Lanes2 fk = load2(f + k);
    const Lanes2 vk = keep * (load2(v + k) + dt * fk) + towards_f * fk;
    store2(v + k, vk);
    store2(x + k, load2(x + k) + dt * vk);
    v2_lanes += vk * vk;
  }
  v2_lo = v2_lanes[0];
  v2_hi = v2_lanes[1];
#endif
  for (; k < stop; ++k) {
    const double vk = keep * (v[k] + dt * f[k]) + towards_f * f[k];
    v[k] = vk;
    x[k] += dt * vk;
    (((k - k0) & 1) ? v2_hi : v2_lo) += vk * vk;
  }
  return v2_lo + v2_hi;
}

}  // namespace detail

/// The state one minimiser step hands to the next, shared by the driver and the method.
struct MinimizerState {
  Evaluation ev;            ///< the last evaluation (forces only on most steps, see totals)
  double fmax = 0.0;        ///< max_i |F_i| of the current forces
  double mean_force = 0.0;  ///< <F> from the last step that summed it
  double e_limit = 0.0;     ///< energies above this are a runaway
  long step = 0;
};

/// What a method's step tells the driver.
struct StepOutcome {
  bool totals = true;          ///< ev holds this step's energy and contact sums
  bool energy_test = false;    ///< the energy test (StopCriteria::etol) applies to this method
  const char* halt = nullptr;  ///< the method cannot go on: why ("stalled"), or nullptr
};

/// The loop every minimiser shares (the set-up, the stopping tests, the hooks and the final
/// evaluation written once); a method provides
///   init(state)          the first evaluation at its starting point (state.ev, state.fmax)
///   step(state)          one iteration: move, evaluate at the new point, set state.ev and
///                        state.fmax, and say whether ev holds the totals
///   positions()          where it is now; scratch_forces(): an array it lets be overwritten
///   write_back(x)        its final positions into x
/// The relative force test met with the <F> of an earlier step is confirmed with a fresh <F>
/// from one evaluation with every sum (detail::fresh_mean_force) before the run stops.
template <class FF, class Method>
MinimizeResult run_minimizer(FF& ff, PositionsRef x, const StopCriteria& stop, Method& method,
                             const RunHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  MinimizeResult r;
  MinimizerState s;
  method.init(s);
  s.e_limit = detail::energy_limit(s.ev.energy, static_cast<int>(x.rows()), ff.potential().k);
  detail::check_finite(s.ev, s.e_limit, 0);
  detail::check_start(s.fmax);
  s.mean_force = s.ev.mean_contact_force();
  const double roundoff = detail::force_roundoff(ff, x);
  r.stopped_by = "max_steps";
  if (stop.forces_converged(s.fmax, s.mean_force)) {
    r.converged = true;
    r.stopped_by = "force";
  } else if (s.fmax <= roundoff) {
    r.converged = true;
    r.stopped_by = "round_off";
  }
  Monitor monitor(hooks, stop.progress_every);
  while (!r.converged && s.step < stop.max_steps) {
    ++s.step;
    const double e_before = s.ev.energy;
    const StepOutcome o = method.step(s);
    if (o.halt) {
      r.stopped_by = o.halt;
      break;
    }
    if (o.totals) {
      detail::check_finite(s.ev, s.e_limit, s.step);
      s.mean_force = s.ev.mean_contact_force();
    }
    detail::check_forces(s.fmax, s.step);
    if (!o.totals && stop.force_tol <= 0.0 && stop.forces_converged(s.fmax, s.mean_force))
      s.mean_force = detail::fresh_mean_force(ff, method.positions(), method.scratch_forces(), s.ev,
                                              s.e_limit, s.step);
    const char* why = o.energy_test
                          ? detail::converged_by(stop, s.fmax, s.mean_force, s.ev, e_before)
                      : stop.forces_converged(s.fmax, s.mean_force) ? "force"
                                                                    : nullptr;
    if (!why && s.fmax <= roundoff) why = "round_off";
    if (why) {
      r.converged = true;
      r.stopped_by = why;
      break;
    }
    const bool go_on = monitor.keep_going(s.step, [&] {
      return Progress{s.step, ff.evaluations(), s.ev.energy, s.fmax, s.ev.mean_contact_force()};
    });
    if (!go_on) {
      r.stopped_by = "interrupted";
      break;
    }
  }
  r.steps = s.step;
  method.write_back(x);
  detail::finish(r, ff, x, s.fmax, t0);
  return r;
}

/// FIRE 2.0 steps.
///
/// One step (Guenole et al. 2020, semi-implicit Euler): with P = F . v > 0, after dt and
/// alpha are updated, v <- (1 - alpha)(v + dt F) + alpha |v + dt F| F/|F| and x <- x + dt v;
/// with P <= 0 the step goes back by dt v / 2, the forces are evaluated there and the run
/// restarts from v = 0 (as LAMMPS's min_style fire does). The kick, the mixing, the drift and
/// |v|^2 are one pass over the arrays, and F . v, |F|^2 and max |F_i| one more.
template <class FF>
class FireMethod {
 public:
  FireMethod(FF& ff, ConstPositionsRef x0, const StopCriteria& stop, const FireParams& fp)
      : ff_(ff),
        stop_(stop),
        fp_(fp),
        n_(static_cast<int>(x0.rows())),
        work_(n_, 3),  // x (a copy, written back at the end), F and v: see workspace.hpp
        x_(work_.array(0)),
        f_(work_.array(1)),
        v_(work_.array(2)) {
    fp.validate();
    x_ = x0;
    const double tau = detail::time_unit(ff);
    dt_start_ = fp.dt_start * tau;
    dt_max_ = fp.dt_max * tau;
    dt_min_ = fp.dt_min * tau;
  }

  void init(MinimizerState& s) {
    s.ev = ff_.compute(x_, f_);
    sums_ = detail::fire_sums(f_.data(), v_.data(), n_);
    s.fmax = sums_.fmax;
    dt_ = dt_start_;
    alpha_ = fp_.alpha_start;
  }

  StepOutcome step(MinimizerState& s) {
    double* xp = x_.data();
    double* fv = f_.data();
    double* vp = v_.data();
    double keep = 1.0, towards_f = 0.0;  // v <- keep (v + dt F) + towards_f F
    if (sums_.power > 0.0) {
      ++n_positive_;
      n_negative_ = 0;
      if (n_positive_ > fp_.n_delay) {
        dt_ = std::min(dt_ * fp_.f_inc, dt_max_);
        alpha_ *= fp_.f_alpha;
      }
      // |v + dt F|^2 from the sums already at hand, so that the mixing costs no extra pass.
      const double kicked2 = std::max(0.0, v2_ + 2.0 * dt_ * sums_.power + dt_ * dt_ * sums_.f2);
      keep = 1.0 - alpha_;
      towards_f = sums_.f2 > 0.0 ? alpha_ * std::sqrt(kicked2 / sums_.f2) : 0.0;
    } else {
      n_positive_ = 0;
      if (++n_negative_ > fp_.n_negative_max) return StepOutcome{true, false, "stalled"};
      if (!(fp_.initial_delay && s.step < fp_.n_delay)) {
        if (dt_ * fp_.f_dec >= dt_min_) dt_ *= fp_.f_dec;
        alpha_ = fp_.alpha_start;
      }
      const double back = 0.5 * dt_;  // back half a step to where the power changed sign
      vec::each(n_, [xp, vp, back](long k) {
        xp[k] -= back * vp[k];
        vp[k] = 0.0;
      });
      // The kick from v = 0 must use the forces where the step back landed (one evaluation
      // per restart; the stale forces cost 12% more steps on the core benchmark's packing).
      ff_.compute_forces(x_, f_);
    }
    // Semi-implicit Euler, m = 1, with the FIRE mixing, per block of particles, the blocks'
    // sums of |v|^2 added in block order (threads.hpp). dt is a local: stores through xp and
    // vp could otherwise alias the member.
    const double dt = dt_;
    v2_ = reduce_blocks(
        n_, 0.0,
        [xp, vp, fv, keep, towards_f, dt](long begin, long end) {
          return detail::fire_update_block(xp, vp, fv, keep, towards_f, dt, 3 * begin, 3 * end);
        },
        [](double a, double b) { return a + b; });
    // Most steps need the forces only (detail::totals_step); NaN forces are caught on every
    // step.
    const bool totals = detail::totals_step(stop_, s.step);
    s.ev = totals ? ff_.compute(x_, f_) : ff_.compute_forces(x_, f_);
    sums_ = detail::fire_sums(fv, vp, n_);
    s.fmax = sums_.fmax;
    return StepOutcome{totals, false, nullptr};
  }

  Eigen::Map<Positions>& positions() { return x_; }
  /// FIRE confirms the relative test by evaluating into its own forces (the same forces).
  Eigen::Map<Positions>& scratch_forces() { return f_; }
  void write_back(PositionsRef x) { x = x_; }

 private:
  FF& ff_;
  const StopCriteria& stop_;
  const FireParams& fp_;
  int n_;
  Workspace work_;
  Eigen::Map<Positions> x_, f_, v_;
  detail::FireSums sums_;
  double dt_start_, dt_max_, dt_min_;  // the FireParams times in units of this scene
  double dt_ = 0.0, alpha_ = 0.0, v2_ = 0.0;
  long n_positive_ = 0, n_negative_ = 0;
};

/// Polak-Ribiere+ conjugate-gradient steps, on x in place.
template <class FF>
class CgMethod {
 public:
  CgMethod(FF& ff, PositionsRef x, const StopCriteria& stop, const CgParams& cp)
      : ff_(ff), x_(x), stop_(stop), cp_(cp) {
    cp.validate();
    // A step x += alpha F of about one inverse stiffness: alpha in units of 1 / k.
    alpha_guess_ = 0.05 / ff.potential().k;
    const auto n = x.rows();
    n_ = n;
    f_.resize(n, 3);
    f_old_.resize(n, 3);
    d_.resize(n, 3);
    x0_.resize(n, 3);
    ftrial_.resize(n, 3);
  }

  void init(MinimizerState& s) {
    s.ev = ff_.compute(x_, f_);
    s.fmax = max_force(f_);
    d_ = f_;
  }

  StepOutcome step(MinimizerState& s) {
    // Vector sums and updates run blocked over particles (threads.hpp).
    const double* fp = f_.data();
    const double* fop = f_old_.data();
    double* dp = d_.data();
    double* xp = x_.data();
    double* x0p = x0_.data();
    // The new direction from the forces of the previous step (on the first, d = F).
    double g0;  // -dE/dalpha at alpha = 0
    if (s.step > 1) {
      const double beta_pr = vec::dot_diff(fp, fop, n_) / vec::dot(fop, fop, n_);
      double beta = std::max(0.0, beta_pr);
      if (cp_.restart_every > 0 && (s.step - 1) % cp_.restart_every == 0) beta = 0.0;
      g0 = vec::mix_dot(dp, fp, beta, n_);  // d <- F + beta d, and F . d
    } else {
      g0 = vec::dot(fp, dp, n_);
    }
    if (g0 <= 0.0) {  // not a descent direction: restart along the force
      vec::each(n_, [dp, fp](long k) { dp[k] = fp[k]; });
      g0 = vec::dot(fp, fp, n_);
    }
    const double dmax = vec::max_row_norm(dp, n_);
    if (dmax == 0.0) return StepOutcome{true, true, "stalled"};
    // Secant search for the zero of g(alpha) = F(x + alpha d) . d.
    // As in FIRE, most evaluations need the forces only (the line search uses F . d); the
    // energy and <F> are summed on detail::totals_step iterations, at a candidate minimum (to
    // confirm the relative test with a fresh <F>) and always when the energy test (etol > 0)
    // needs consecutive energies.
    double a_prev = 0.0, g_prev = g0;
    double a = std::min(alpha_guess_, cp_.max_move / dmax);
    // The bracket of the zero seen so far: g(lo) > 0 (lo = 0 to start), g(hi) < 0 (hi = inf
    // until found). Along a line that crosses contacts g is only piecewise linear, and a
    // secant through two points on one side of the zero can point behind alpha = 0; the
    // search then bisects the bracket instead (from 0 it could never move again).
    double lo = 0.0, hi = std::numeric_limits<double>::infinity();
    const bool totals = stop_.etol > 0.0 || detail::totals_step(stop_, s.step);
    auto evaluate = [&] {
      s.ev = totals ? ff_.compute(x_, ftrial_) : ff_.compute_forces(x_, ftrial_);
      if (totals) detail::check_finite(s.ev, s.e_limit, s.step);
    };
    auto move_to = [&](double alpha) {
      vec::each(n_, [xp, x0p, dp, alpha](long k) { xp[k] = x0p[k] + alpha * dp[k]; });
    };
    for (long it = 0; it < cp_.line_max; ++it) {
      if (it == 0) {
        vec::copy_and_step(xp, x0p, dp, a, n_);  // x0 <- x and the first move in one pass
      } else {
        move_to(a);
      }
      evaluate();
      const double g = vec::dot(ftrial_.data(), dp, n_);
      if (std::abs(g) <= cp_.line_tol * g0) break;
      if (g > 0.0)
        lo = std::max(lo, a);
      else
        hi = std::min(hi, a);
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
      if (!(a_next > 0.0)) a_next = std::isfinite(hi) ? 0.5 * (lo + hi) : 2.0 * std::max(lo, a);
      a = a_next;
      if (it + 1 == cp_.line_max) {  // evaluate at the last estimate so x and forces agree
        move_to(a);
        evaluate();
      }
    }
    if (a > 0.0) alpha_guess_ = a;
    f_old_.swap(f_);
    f_.swap(ftrial_);
    s.fmax = max_force(f_);
    return StepOutcome{totals, true, nullptr};
  }

  PositionsRef positions() { return x_; }
  /// After a step the trial forces array holds nothing needed.
  Positions& scratch_forces() { return ftrial_; }
  void write_back(PositionsRef) {}  // CG works on x itself

 private:
  FF& ff_;
  PositionsRef x_;
  const StopCriteria& stop_;
  const CgParams& cp_;
  Positions f_, f_old_, d_, x0_, ftrial_;
  long n_ = 0;
  double alpha_guess_;
};

/// FIRE 2.0 from x (N x 3, modified in place to the minimum).
template <class FF>
MinimizeResult minimize_fire(FF& ff, PositionsRef x, const StopCriteria& stop,
                             const FireParams& fp = {}, const RunHooks& hooks = {}) {
  stop.validate();
  FireMethod<FF> method(ff, x, stop, fp);
  return run_minimizer(ff, x, stop, method, hooks);
}

/// Polak-Ribiere+ conjugate gradient from x (N x 3, modified in place to the minimum).
template <class FF>
MinimizeResult minimize_cg(FF& ff, PositionsRef x, const StopCriteria& stop,
                           const CgParams& cp = {}, const RunHooks& hooks = {}) {
  stop.validate();
  CgMethod<FF> method(ff, x, stop, cp);
  return run_minimizer(ff, x, stop, method, hooks);
}

}  // namespace forcehet
