// A minimiser for packings near jamming that uses the exact sparse Hessian: a first-order
// descent (L-BFGS of lbfgs.hpp, or FIRE 2.0 of minimize.hpp) until the forces are small
// against the contact forces, then damped Newton steps whose linear systems are solved by
// conjugate gradients preconditioned with a sparse Cholesky factorisation of the Hessian
// (CHOLMOD when the core has it, else Eigen's SimplicialLLT), factorised afresh only when the
// old factor stops being a good preconditioner.
//
// Why: once the contact network has settled, the harmonic energy is piecewise quadratic and a
// few Newton steps reach round-off whatever the condition number, where a first-order method
// still needs many steps per decade of the forces. Before that (the packing still rearranges)
// the Hessian is indefinite and Newton steps do not pay for their factorisations: the descent
// does that part (docs/tradeoffs.md, "Newton near jamming").
//
// The Newton system. For the current contacts, H is assembled over all N particles
// (3N x 3N, contact_block of hessian.hpp). Rattlers (fewer than 4 contacts, removed
// iteratively as in contacts::find_rattlers) have no stable cage: the tension term
// (V'/r)(I - n n^T) of their contacts is negative and makes H indefinite while their forces
// are not yet zero, so on every contact that touches a rattler that term is clipped at zero.
// At the minimum a rattler's contact forces vanish and with them the clipped term, so the
// steps stay Newton steps where it matters. The three uniform translations (H t = 0 exactly)
// and the loose directions of rattlers are handled by the shift mu: the system solved is
// (H + mu I) d = F with mu >= shift * mean(diag H), and the mean of d (a translation) is
// removed. mu grows tenfold when the factorisation finds H + mu I not positive definite or
// CG meets non-positive curvature, or when the step has to be cut back, and shrinks tenfold
// after a full step (Levenberg-Marquardt). When mu would exceed max_shift * mean(diag H)
// (the packing is not near a minimum) or the line search fails, the method falls back to the
// descent until the switch test holds again, with a ten times tighter threshold; the
// descent resumes where it stood (L-BFGS keeps its memory, FIRE its velocities) when no
// Newton step had been accepted, so that a failed attempt costs only its factorisations.
//
// Acceptance: x + a d with a = 1, 1/2, ... (max_backtracks halvings) is accepted when the
// energy does not rise by more than the round-off slack of lbfgs.hpp (the force test decides
// convergence). The step is capped so that no particle moves more than max_move.
//
// Determinism: every operation is sequential and in a fixed order, and the ordering (METIS
// or AMD) is deterministic; with CHOLMOD the factorisation runs on BLAS, so the bits are the
// same for the same BLAS and BLAS thread count (the study pins BLAS to one thread).
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "forcehet/contacts.hpp"
#include "forcehet/hessian.hpp"
#include "forcehet/lbfgs.hpp"
#include "forcehet/minimize.hpp"

namespace forcehet {

struct NewtonParams {
  /// The first-order method before the Newton steps (and after a fall-back): "lbfgs"
  /// (LbfgsParams) or "fire" (FireParams).
  std::string descent = "lbfgs";
  /// The descent until max_i |F_i| <= switch_ftol <F>, then Newton steps.
  double switch_ftol = 1e-3;
  /// Smallest shift mu, relative to the mean diagonal entry of H.
  double shift = 1e-9;
  /// A shift above this (relative) means H is far from positive definite: back to the descent.
  double max_shift = 1e-4;
  /// Largest displacement of any particle in one Newton step, units d0.
  double max_move = 0.05;
  /// Halvings of a rejected Newton step before falling back to the descent.
  long max_backtracks = 10;
  /// Relative residual |F - (H + mu I) d| / |F| asked of the linear solve: at most this,
  /// and at most max_i |F_i| / <F> (so that the steps converge superlinearly).
  double solve_tol = 1e-2;
  /// CG iterations with an old factor before the Hessian is factorised afresh.
  long max_cg = 20;
  /// Descent steps at least, after a fall-back, before Newton is tried again.
  long descent_steps = 200;

  void validate() const {
    require(descent == "lbfgs" || descent == "fire",
            "newton: descent must be 'lbfgs' or 'fire', got '" + descent + "'");
    require(std::isfinite(switch_ftol) && switch_ftol > 0.0 && switch_ftol < 1.0,
            "newton: switch_ftol must be in (0, 1)");
    require(std::isfinite(shift) && shift > 0.0 && shift < 1.0, "newton: shift must be in (0, 1)");
    require(std::isfinite(max_shift) && max_shift > shift && max_shift <= 1e3,
            "newton: max_shift must be in (shift, 1e3]");
    require(std::isfinite(max_move) && max_move > 0.0 && max_move <= 1.0,
            "newton: max_move must be in (0, 1] (units d0)");
    require(max_backtracks >= 1 && max_backtracks <= 60,
            "newton: max_backtracks must be in [1, 60]");
    require(std::isfinite(solve_tol) && solve_tol > 0.0 && solve_tol < 1.0,
            "newton: solve_tol must be in (0, 1)");
    require(max_cg >= 1, "newton: max_cg must be >= 1");
    require(descent_steps >= 0, "newton: descent_steps must be >= 0");
  }
};

/// What the Newton phase did, beside the driver's MinimizeResult.
struct NewtonStats {
  long descent_steps = 0;          ///< steps of the first-order descent (all its phases)
  long newton_steps = 0;           ///< Newton steps accepted
  long factorizations = 0;         ///< numeric factorisations of H + mu I (failed ones included)
  long failed_factorizations = 0;  ///< of which H + mu I was not positive definite
  long analyses = 0;               ///< symbolic analyses (ordering), one per new sparsity pattern
  long cg_iterations = 0;        ///< preconditioned CG iterations (one solve with the factor each)
  long fallbacks = 0;            ///< returns to the descent
  long backtracks = 0;           ///< halvings of Newton steps
  double hessian_seconds = 0.0;  ///< processor time: assembly
  double factor_seconds = 0.0;   ///< processor time: analysis and factorisation
  double solve_seconds = 0.0;    ///< processor time: CG with its solves
  std::string factorization;     ///< "cholmod-supernodal-metis" or "eigen-llt-amd"
};

/// A sparse Cholesky factorisation of a symmetric positive definite matrix (both triangles
/// stored), re-analysed only when the sparsity pattern changes. Defined in newton.cpp, which
/// alone sees CHOLMOD.
class SpdFactor {
 public:
  SpdFactor();
  ~SpdFactor();
  SpdFactor(const SpdFactor&) = delete;
  SpdFactor& operator=(const SpdFactor&) = delete;
  /// Factorise A + shift I (A compressed, its diagonal stored); false when that is not
  /// positive definite (the factor is then unusable).
  bool factorize(const SparseMatrix& a, double shift, NewtonStats& stats);
  bool valid() const { return valid_; }
  /// y = A^{-1} b with the last successful factorisation.
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& y) const;
  static const char* name();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool valid_ = false;
};

/// Result of solve_shifted.
struct ShiftedSolve {
  long iterations = 0;
  bool converged = false;
  bool negative_curvature = false;  ///< p.(H + mu I)p <= 0 met: H + mu I is not positive definite
};

/// Solves (H + mu I) d = b by CG preconditioned with m (a factor of an earlier H + mu' I),
/// from d = 0, to |r| <= tol |b| or max_iterations.
ShiftedSolve solve_shifted(const SparseMatrix& h, double mu, const SpdFactor& m,
                           const Eigen::VectorXd& b, Eigen::VectorXd& d, double tol,
                           long max_iterations);

namespace detail {

inline double cpu_seconds() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

/// The contacts (r < d) of the force field's current neighbour list at x, as (pair index,
/// r, d), and the rattler mask they define.
struct ContactSet {
  std::vector<int> i, j;
  std::vector<Vec3> normal;
  std::vector<double> r, d;
  std::vector<char> rattler;
};

template <class FF>
void current_contacts(const FF& ff, ConstPositionsRef x, ContactSet& c) {
  c.i.clear();
  c.j.clear();
  c.normal.clear();
  c.r.clear();
  c.d.clear();
  const Eigen::VectorXd& radii = ff.radii();
  for (const Pair& p : ff.neighbor_list().pairs()) {
    const Vec3 b = x.row(p.j).transpose() - x.row(p.i).transpose() + p.shift;
    const double r = b.norm(), d = radii[p.i] + radii[p.j];
    if (!(r < d) || r == 0.0) continue;
    c.i.push_back(p.i);
    c.j.push_back(p.j);
    c.normal.push_back(b / r);
    c.r.push_back(r);
    c.d.push_back(d);
  }
  c.rattler = find_rattlers(c.i, c.j, static_cast<int>(x.rows()));
}

/// H (3N x 3N, both triangles) of the contact set, the tension term clipped at zero on the
/// contacts of rattlers; returns the mean diagonal entry.
template <class Pot>
double assemble_hessian(const Pot& pot, const ContactSet& c, int n, SparseMatrix& h,
                        std::vector<Eigen::Triplet<double, int>>& t) {
  t.clear();
  t.reserve(36 * c.i.size() + 3 * static_cast<std::size_t>(n));
  for (int q = 0; q < 3 * n; ++q) t.emplace_back(q, q, 0.0);  // a full diagonal: H + mu I
  for (std::size_t q = 0; q < c.i.size(); ++q) {
    const int a = c.i[q], b = c.j[q];
    if (a == b) continue;  // a contact with one's own image cannot change length
    const double r = c.r[q], d = c.d[q];
    double dv = -pot.force(r, d);  // V'(r) = -F
    if (c.rattler[a] || c.rattler[b]) dv = std::max(dv, 0.0);
    const Mat3 k = contact_block(c.normal[q], r, dv, pot.stiffness(r, d));
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v) {
        const double kv = k(u, v);
        t.emplace_back(3 * a + u, 3 * a + v, kv);
        t.emplace_back(3 * b + u, 3 * b + v, kv);
        t.emplace_back(3 * a + u, 3 * b + v, -kv);
        t.emplace_back(3 * b + u, 3 * a + v, -kv);
      }
  }
  h.resize(3 * n, 3 * n);
  h.setFromTriplets(t.begin(), t.end());
  h.makeCompressed();
  return h.diagonal().mean();
}

}  // namespace detail

/// A first-order descent, then Newton steps (see the top of this file), on x in place.
template <class FF>
class NewtonMethod {
 public:
  NewtonMethod(FF& ff, PositionsRef x, const StopCriteria& stop, const FireParams& fp,
               const LbfgsParams& lp, const NewtonParams& np, NewtonStats& stats)
      : ff_(ff), x_(x), stop_(stop), fp_(fp), lp_(lp), np_(np), stats_(stats) {
    fp.validate();
    lp.validate();
    np.validate();
    const auto n = x.rows();
    f_.resize(n, 3);
    ftrial_.resize(n, 3);
    x0_.resize(n, 3);
    d_.resize(n, 3);
    switch_ftol_ = np.switch_ftol;
    mu_rel_ = np.shift;
    stats_.factorization = SpdFactor::name();
  }

  void init(MinimizerState& s) { start_descent(s); }

  StepOutcome step(MinimizerState& s) {
    if (!descending() || trial_) return newton_step(s);
    const StepOutcome o = fire_ ? fire_->step(s) : lbfgs_->step(s);
    ++stats_.descent_steps;
    ++descent_count_;
    if (o.halt) return o;
    const double mean_force = s.ev.totals ? s.ev.mean_contact_force() : s.mean_force;
    if (descent_count_ >= min_descent_ && s.fmax <= switch_ftol_ * mean_force &&
        !stop_.forces_converged(s.fmax, mean_force)) {
      // To Newton: take the descent's positions and evaluate everything there. The descent
      // is kept until a Newton step is accepted, so that a first attempt that finds H
      // indefinite costs its factorisations and nothing else.
      if (fire_) x_ = fire_->positions();
      trial_ = true;
      s.ev = ff_.compute(x_, f_);
      s.fmax = max_force(f_);
      return StepOutcome{true, false, nullptr};
    }
    return o;
  }

  PositionsRef positions() {
    if (fire_) return fire_->positions();
    return x_;  // L-BFGS and Newton work on x itself
  }
  PositionsRef scratch_forces() {
    if (fire_) return fire_->scratch_forces();
    if (lbfgs_) return lbfgs_->scratch_forces();
    return ftrial_;
  }
  void write_back(PositionsRef x) {
    if (fire_) x = fire_->positions();
  }

 private:
  bool descending() const { return fire_.has_value() || lbfgs_.has_value(); }

  /// The descent from x_ (one evaluation; FIRE from v = 0, L-BFGS with no memory).
  void start_descent(MinimizerState& s) {
    descent_count_ = 0;
    if (np_.descent == "fire") {
      fire_.emplace(ff_, x_, stop_, fp_);
      fire_->init(s);
    } else {
      lbfgs_.emplace(ff_, x_, lp_);
      lbfgs_->init(s);
    }
  }

  /// Back to the descent, for at least descent_steps steps and until the switch test holds
  /// with a ten times tighter threshold: where it stood when no Newton step was accepted
  /// (x_ and s still hold its point), else afresh from x_.
  StepOutcome fall_back(MinimizerState& s) {
    ++stats_.fallbacks;
    switch_ftol_ *= 0.1;
    min_descent_ = np_.descent_steps;
    mu_rel_ = np_.shift;
    if (trial_) {
      trial_ = false;
      descent_count_ = 0;
    } else {
      start_descent(s);
    }
    return StepOutcome{true, false, nullptr};
  }

  StepOutcome newton_step(MinimizerState& s) {
    const int n = static_cast<int>(x_.rows());
    const long m = 3L * n;
    // The Hessian at x_ (the list is current: the last evaluation was at x_).
    double c0 = detail::cpu_seconds();
    detail::current_contacts(ff_, x_, contacts_);
    const double diag = detail::assemble_hessian(ff_.potential(), contacts_, n, h_, triplets_);
    stats_.hessian_seconds += detail::cpu_seconds() - c0;
    if (!(diag > 0.0)) return fall_back(s);
    const Eigen::Map<const Eigen::VectorXd> fvec(f_.data(), m);
    b_ = fvec;
    const double ratio = s.fmax / std::max(s.ev.mean_contact_force(), 1e-300);
    const double tol = std::max(std::min(np_.solve_tol, ratio), 1e-12);
    Eigen::Map<Eigen::VectorXd> dvec(d_.data(), m);
    bool fresh = false;  // the factor is of this H and mu
    for (;;) {
      const double mu = mu_rel_ * diag;
      if (mu_rel_ > np_.max_shift) return fall_back(s);
      if (!factor_.valid() || refactor_) {
        c0 = detail::cpu_seconds();
        const bool ok = factor_.factorize(h_, mu, stats_);
        stats_.factor_seconds += detail::cpu_seconds() - c0;
        refactor_ = false;
        if (!ok) {  // not positive definite: a much larger shift, or the descent
          mu_rel_ *= 100.0;
          refactor_ = true;
          continue;
        }
        fresh = true;
      }
      c0 = detail::cpu_seconds();
      const ShiftedSolve sol = solve_shifted(h_, mu, factor_, b_, sol_, tol, np_.max_cg);
      stats_.solve_seconds += detail::cpu_seconds() - c0;
      stats_.cg_iterations += sol.iterations;
      if (sol.negative_curvature) {
        mu_rel_ *= 10.0;
        refactor_ = true;
        continue;
      }
      if (!sol.converged) {
        if (fresh) {  // even the factor of this very matrix did not solve it: round-off
          mu_rel_ *= 10.0;
        }
        refactor_ = true;
        continue;
      }
      break;
    }
    dvec = sol_;
    // No translation: remove the mean displacement.
    const Eigen::RowVector3d mean = d_.colwise().mean();
    d_.rowwise() -= mean;
    const double dmax = d_.rowwise().norm().maxCoeff();
    if (!(dmax > 0.0)) return StepOutcome{true, false, "stalled"};
    bool capped = false;
    if (dmax > np_.max_move) {
      d_ *= np_.max_move / dmax;
      capped = true;
    }
    // Line search on the energy with the round-off slack of lbfgs.hpp.
    x0_ = x_;
    const double e_old = s.ev.energy;
    const double scale = std::max(ff_.box().length.maxCoeff(), x_.cwiseAbs().maxCoeff());
    const double slack = 1e-12 * std::abs(e_old) +
                         4.0 * std::numeric_limits<double>::epsilon() * scale * s.ev.force_sum;
    double a = 1.0;
    for (long q = 0; q <= np_.max_backtracks; ++q) {
      x_ = x0_ + a * d_;
      const Evaluation trial = ff_.compute(x_, ftrial_);
      if (std::isfinite(trial.energy) && trial.energy <= e_old + slack) {
        f_.swap(ftrial_);
        s.ev = trial;
        s.fmax = max_force(f_);
        ++stats_.newton_steps;
        if (trial_) {  // Newton has taken over: the descent's state is stale now
          fire_.reset();
          lbfgs_.reset();
          trial_ = false;
        }
        if (a == 1.0 && !capped)
          mu_rel_ = std::max(0.1 * mu_rel_, np_.shift);
        else
          mu_rel_ *= 10.0;
        return StepOutcome{true, false, nullptr};
      }
      ++stats_.backtracks;
      a *= 0.5;
    }
    x_ = x0_;
    return fall_back(s);
  }

  FF& ff_;
  PositionsRef x_;
  const StopCriteria& stop_;
  const FireParams& fp_;
  const LbfgsParams& lp_;
  const NewtonParams& np_;
  NewtonStats& stats_;
  std::optional<FireMethod<FF>> fire_;
  std::optional<LbfgsMethod<FF>> lbfgs_;
  long descent_count_ = 0, min_descent_ = 0;
  bool trial_ = false;  // Newton is being tried with the descent kept aside
  double switch_ftol_ = 0.0;
  double mu_rel_ = 0.0;
  bool refactor_ = false;
  Positions f_, ftrial_, x0_, d_;
  Eigen::VectorXd b_, sol_;
  detail::ContactSet contacts_;
  SparseMatrix h_;
  std::vector<Eigen::Triplet<double, int>> triplets_;
  SpdFactor factor_;
};

/// A first-order descent, then Newton steps, from x (N x 3, modified in place to the
/// minimum). stats, when given, receives what the Newton phase did.
template <class FF>
MinimizeResult minimize_newton(FF& ff, PositionsRef x, const StopCriteria& stop,
                               const FireParams& fp = {}, const LbfgsParams& lp = {},
                               const NewtonParams& np = {}, const RunHooks& hooks = {},
                               NewtonStats* stats = nullptr) {
  stop.validate();
  NewtonStats local;
  NewtonStats& st = stats ? *stats : local;
  st = NewtonStats{};
  NewtonMethod<FF> method(ff, x, stop, fp, lp, np, st);
  return run_minimizer(ff, x, stop, method, hooks);
}

}  // namespace forcehet
