// Limited-memory BFGS (Nocedal, Math. Comp. 35, 773 (1980); Liu & Nocedal, Math. Prog. 45,
// 503 (1989)): the third minimiser beside FIRE and CG (minimize.hpp), with the same
// interface, stopping rule and result.
//
// Direction: the two-loop recursion over the last `memory` pairs (s, y) = (step, change of
// gradient), scaled by gamma = s.y / y.y of the newest pair. The step is capped so that no
// particle moves more than max_move. Acceptance: the full quasi-Newton step is tried first
// and halved while the energy rises by more than a round-off slack (energy_slack |E| plus
// 4 eps X sum_c F_c, X the coordinate scale: the error of E from the overlaps' round-off): at
// convergence energy differences are round-off, so without the slack a correct step would be
// rejected; the force test, not the energy, decides convergence. A rejected step, or a pair
// with s.y <= 0 (the harmonic potential is only piecewise quadratic: contacts open and close),
// clears the memory, which restarts from a scaled steepest-descent step.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "forcehet/minimize.hpp"
#include "forcehet/vector_passes.hpp"

namespace forcehet {

struct LbfgsParams {
  long memory = 5;         ///< (s, y) pairs kept; 5 was fastest near jamming (docs/tradeoffs.md)
  double max_move = 0.05;  ///< largest displacement of any particle in one step, units d0
  double initial_step = 0.02;   ///< first step x += initial_step F with no memory, units 1/k
  double energy_slack = 1e-12;  ///< accept a step if E_new <= E_old + energy_slack |E_old|
  long max_backtracks = 30;     ///< halvings of a rejected step before giving up ("stalled")

  void validate() const {
    require(memory >= 1 && memory <= 1000, "lbfgs: memory must be in [1, 1000]");
    require(std::isfinite(max_move) && max_move > 0.0, "lbfgs: max_move must be > 0");
    require(std::isfinite(initial_step) && initial_step > 0.0, "lbfgs: initial_step must be > 0");
    require(std::isfinite(energy_slack) && energy_slack >= 0.0 && energy_slack < 1e-3,
            "lbfgs: energy_slack must be in [0, 1e-3)");
    require(max_backtracks >= 1, "lbfgs: max_backtracks must be >= 1");
  }
};

namespace detail {

/// Ring buffer of (s, y, 1 / s.y, y.y) with the two-loop recursion d = H f (f = -gradient).
///
/// Each loop of the recursion is a dot product followed by an update of d; here every
/// update shares its pass over memory with the next loop's dot product (vector_passes.hpp),
/// so a direction from m pairs reads the arrays in 2 m + 1 passes instead of 4 m + 3, with
/// the same sums in the same order as the loops one after the other. A new pair is written in
/// place into a spare slot, so that a pair refused for its curvature leaves the memory as it
/// was.
class LbfgsMemory {
 public:
  LbfgsMemory(long m, int n)
      : s_(m + 1, Positions(n, 3)),
        y_(m + 1, Positions(n, 3)),
        rho_(m + 1, 0.0),
        yy_(m + 1, 0.0),
        alpha_(m + 1, 0.0),
        capacity_(m),
        spare_(m) {
    order_.reserve(m);
  }

  void clear() { order_.clear(); }
  long size() const { return static_cast<long>(order_.size()); }

  /// The arrays the next pair is written into (N x 3 each), then offered with push_spare.
  Positions& spare_s() { return s_[spare_]; }
  Positions& spare_y() { return y_[spare_]; }

  /// Keeps the spare pair, whose s.y and y.y the caller summed while writing it, if its
  /// curvature s.y is positive (returns false and keeps nothing if not); the oldest pair
  /// makes room when the memory is full.
  bool push_spare(double sy, double yy) {
    if (!(sy > 0.0) || !std::isfinite(sy)) return false;
    rho_[spare_] = 1.0 / sy;
    yy_[spare_] = yy;
    const long freed = size() == capacity_ ? order_.back() : -1;
    if (freed >= 0) order_.pop_back();
    order_.insert(order_.begin(), spare_);
    spare_ = freed >= 0 ? freed : unused_slot();
    return true;
  }

  /// d = H_k f by the two-loop recursion (f the force, i.e. minus the gradient); returns
  /// f . d. Needs size() >= 1.
  double direction(const Positions& f, Positions& d) {
    const long n = f.rows();
    const long m = size();
    const double* fp = f.data();
    double* dp = d.data();
    // First loop, newest to oldest: alpha_q = rho_q s_q . d, then d -= alpha_q y_q (d = f
    // before the first update); the last update also scales d by gamma = s.y / y.y of the
    // newest pair, and each pass sums the next loop's dot product.
    const long newest = order_.front();
    const double gamma = 1.0 / (rho_[newest] * yy_[newest]);
    alpha_[newest] = rho_[newest] * vec::dot(s_[newest].data(), fp, n);
    double beta = 0.0;
    for (long q = 0; q < m; ++q) {
      const long idx = order_[q];
      const double c = -alpha_[idx];
      const double* yq = y_[idx].data();
      if (q + 1 < m) {
        const long next = order_[q + 1];
        const double* sn = s_[next].data();
        alpha_[next] = rho_[next] * (q == 0 ? vec::update_dot<true>(dp, fp, c, yq, sn, n)
                                            : vec::update_dot<false>(dp, nullptr, c, yq, sn, n));
      } else {
        // Second loop, oldest to newest, starts with beta = rho y . d of the oldest pair.
        const double* yo = y_[idx].data();
        beta =
            rho_[idx] * (q == 0 ? vec::update_dot<true, true>(dp, fp, c, yq, yo, n, gamma)
                                : vec::update_dot<false, true>(dp, nullptr, c, yq, yo, n, gamma));
      }
    }
    // Second loop: d += (alpha_q - beta_q) s_q, each pass summing the next pair's y . d, and
    // the last one f . d.
    double fd = 0.0;
    for (long q = m - 1; q >= 0; --q) {
      const long idx = order_[q];
      const double c = alpha_[idx] - beta;
      const double* sq = s_[idx].data();
      if (q > 0) {
        const long next = order_[q - 1];
        const double* yn = y_[next].data();
        beta = rho_[next] * vec::update_dot<false>(dp, nullptr, c, sq, yn, n);
      } else {
        fd = vec::update_dot<false>(dp, nullptr, c, sq, fp, n);
      }
    }
    return fd;
  }

 private:
  long unused_slot() const {
    for (long slot = 0; slot <= capacity_; ++slot)
      if (std::find(order_.begin(), order_.end(), slot) == order_.end()) return slot;
    return capacity_;  // not reached: m + 1 slots hold at most m pairs
  }

  std::vector<Positions> s_, y_;
  std::vector<double> rho_, yy_, alpha_;
  std::vector<long> order_;  // slots of the stored pairs, newest first
  long capacity_;
  long spare_;  // the slot the next pair is written into
};

}  // namespace detail

/// L-BFGS steps, on x in place.
template <class FF>
class LbfgsMethod {
 public:
  LbfgsMethod(FF& ff, PositionsRef x, const LbfgsParams& lp)
      : ff_(ff), x_(x), lp_(lp), memory_((lp.validate(), lp.memory), static_cast<int>(x.rows())) {
    const auto n = x.rows();
    f_.resize(n, 3);
    f_new_.resize(n, 3);
    d_.resize(n, 3);
    x0_.resize(n, 3);
    initial_step_ = lp.initial_step / ff.potential().k;
  }

  void init(MinimizerState& s) {
    s.ev = ff_.compute(x_, f_);
    s.fmax = max_force(f_);
  }

  StepOutcome step(MinimizerState& s) {
    if (memory_.size() > 0) {
      if (memory_.direction(f_, d_) <= 0.0) {  // not a descent direction: forget and restart
        memory_.clear();
      }
    }
    const long n = x_.rows();
    double* dp = d_.data();
    const double* fp = f_.data();
    double* xp = x_.data();
    double* x0p = x0_.data();
    if (memory_.size() == 0) {
      const double h = initial_step_;
      vec::each(n, [dp, fp, h](long k) { dp[k] = h * fp[k]; });
    }
    const double dmax = vec::max_row_norm(dp, n);
    if (!(dmax > 0.0)) return StepOutcome{true, true, "stalled"};  // zero force everywhere
    if (dmax > lp_.max_move) {
      const double c = lp_.max_move / dmax;
      vec::each(n, [dp, c](long k) { dp[k] *= c; });
    }
    vec::copy_and_step(xp, x0p, dp, 1.0, n);  // x0 <- x, x <- x0 + d in one pass
    const double e_old = s.ev.energy;
    // Energy round-off: each overlap carries ~eps * (coordinate scale) of error, so E carries
    // up to sum_c F_c * that; near convergence real decreases are smaller than it.
    const double scale = std::max(ff_.box().length.maxCoeff(), x0_.cwiseAbs().maxCoeff());
    const double slack = lp_.energy_slack * std::abs(e_old) +
                         4.0 * std::numeric_limits<double>::epsilon() * scale * s.ev.force_sum;
    Evaluation trial;
    bool accepted = false;
    double a = 1.0;
    for (long b = 0; b <= lp_.max_backtracks; ++b) {
      if (b > 0) vec::each(n, [xp, x0p, dp, a](long k) { xp[k] = x0p[k] + a * dp[k]; });
      trial = ff_.compute(x_, f_new_);
      if (std::isfinite(trial.energy) && trial.energy <= e_old + slack) {
        accepted = true;
        break;
      }
      a *= 0.5;
      memory_.clear();  // the model overshot: its curvature information is stale
    }
    if (!accepted) {  // back to the last accepted point, whose forces are still in f
      x_ = x0_;
      s.ev = ff_.compute(x_, f_);
      return StepOutcome{true, true, "stalled"};
    }
    // The new pair written straight into the memory's spare slot, with s.y and y.y summed
    // in the same pass.
    double* sp = memory_.spare_s().data();
    double* yp = memory_.spare_y().data();
    const double* fnp = f_new_.data();
    const std::array<double, 2> sy_yy = vec::new_pair(sp, yp, a, dp, fp, fnp, n);
    memory_.push_spare(sy_yy[0], sy_yy[1]);
    f_.swap(f_new_);
    s.ev = trial;
    s.fmax = max_force(f_);
    return StepOutcome{true, true, nullptr};  // every evaluation here sums the energy
  }

  PositionsRef positions() { return x_; }
  Positions& scratch_forces() { return f_new_; }
  void write_back(PositionsRef) {}  // L-BFGS works on x itself

 private:
  FF& ff_;
  PositionsRef x_;
  const LbfgsParams& lp_;
  detail::LbfgsMemory memory_;
  Positions f_, f_new_, d_, x0_;
  double initial_step_;  // LbfgsParams::initial_step in units of this scene
};

/// L-BFGS from x (N x 3, modified in place to the minimum).
template <class FF>
MinimizeResult minimize_lbfgs(FF& ff, PositionsRef x, const StopCriteria& stop,
                              const LbfgsParams& lp = {}, const RunHooks& hooks = {}) {
  stop.validate();
  LbfgsMethod<FF> method(ff, x, lp);
  return run_minimizer(ff, x, stop, method, hooks);
}

}  // namespace forcehet
