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
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "forcehet/minimize.hpp"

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

/// a . b over N x 3 arrays, blocked over particles (threads.hpp).
inline double dot(const Positions& a, const Positions& b) {
  return vec::dot(a.data(), b.data(), a.rows());
}

/// a <- a + c b, elementwise over N x 3 arrays.
inline void add_scaled(Positions& a, double c, const Positions& b) {
  double* ap = a.data();
  const double* bp = b.data();
  vec::each(a.rows(), [&](long k) { ap[k] += c * bp[k]; });
}

/// Ring buffer of (s, y, 1 / s.y) with the two-loop recursion d = H f (f = -gradient).
class LbfgsMemory {
 public:
  LbfgsMemory(long m, int n)
      : s_(m, Positions(n, 3)), y_(m, Positions(n, 3)), rho_(m, 0.0), alpha_(m, 0.0) {}

  void clear() { size_ = 0; }
  long size() const { return size_; }

  /// Store a pair if its curvature s.y is positive (returns false and stores nothing if not).
  bool push(const Positions& s, const Positions& y) {
    const double sy = dot(s, y);
    if (!(sy > 0.0) || !std::isfinite(sy)) return false;
    const long m = static_cast<long>(s_.size());
    head_ = (head_ + 1) % m;
    s_[head_] = s;
    y_[head_] = y;
    rho_[head_] = 1.0 / sy;
    size_ = std::min(size_ + 1, m);
    return true;
  }

  /// d = H_k f by the two-loop recursion (f the force, i.e. minus the gradient).
  void direction(const Positions& f, Positions& d) {
    const long m = static_cast<long>(s_.size());
    d = f;
    for (long q = 0; q < size_; ++q) {  // newest to oldest
      const long idx = (head_ - q + m) % m;
      alpha_[idx] = rho_[idx] * dot(s_[idx], d);
      add_scaled(d, -alpha_[idx], y_[idx]);
    }
    const double gamma = 1.0 / (rho_[head_] * dot(y_[head_], y_[head_]));
    double* dp = d.data();
    vec::each(d.rows(), [&](long k) { dp[k] *= gamma; });
    for (long q = size_ - 1; q >= 0; --q) {  // oldest to newest
      const long idx = (head_ - q + m) % m;
      const double beta = rho_[idx] * dot(y_[idx], d);
      add_scaled(d, alpha_[idx] - beta, s_[idx]);
    }
  }

 private:
  std::vector<Positions> s_, y_;
  std::vector<double> rho_, alpha_;
  long head_ = -1;  // index of the newest pair
  long size_ = 0;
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
    s_.resize(n, 3);
    y_.resize(n, 3);
    initial_step_ = lp.initial_step / ff.potential().k;
  }

  void init(MinimizerState& s) {
    s.ev = ff_.compute(x_, f_);
    s.fmax = max_force(f_);
  }

  StepOutcome step(MinimizerState& s) {
    if (memory_.size() > 0) {
      memory_.direction(f_, d_);
      if (detail::dot(f_, d_) <= 0.0) {  // not a descent direction: forget and restart
        memory_.clear();
      }
    }
    const long n = x_.rows();
    double* dp = d_.data();
    const double* fp = f_.data();
    double* xp = x_.data();
    double* x0p = x0_.data();
    if (memory_.size() == 0) vec::each(n, [&](long k) { dp[k] = initial_step_ * fp[k]; });
    const double dmax = vec::max_row_norm(dp, n);
    if (!(dmax > 0.0)) return StepOutcome{true, true, "stalled"};  // zero force everywhere
    if (dmax > lp_.max_move) {
      const double c = lp_.max_move / dmax;
      vec::each(n, [&](long k) { dp[k] *= c; });
    }
    vec::each(n, [&](long k) { x0p[k] = xp[k]; });
    const double e_old = s.ev.energy;
    // Energy round-off: each overlap carries ~eps * (coordinate scale) of error, so E carries
    // up to sum_c F_c * that; near convergence real decreases are smaller than it.
    const double scale = std::max(ff_.box().length.maxCoeff(), x_.cwiseAbs().maxCoeff());
    const double slack = lp_.energy_slack * std::abs(e_old) +
                         4.0 * std::numeric_limits<double>::epsilon() * scale * s.ev.force_sum;
    Evaluation trial;
    bool accepted = false;
    double a = 1.0;
    for (long b = 0; b <= lp_.max_backtracks; ++b) {
      vec::each(n, [&](long k) { xp[k] = x0p[k] + a * dp[k]; });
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
    double* sp = s_.data();
    double* yp = y_.data();
    const double* fnp = f_new_.data();
    vec::each(n, [&](long k) {
      sp[k] = a * dp[k];
      yp[k] = fp[k] - fnp[k];  // gradient change g_new - g_old = -(f_new - f)
    });
    memory_.push(s_, y_);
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
  Positions f_, f_new_, d_, x0_, s_, y_;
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
