// The sparse factorisation and the preconditioned CG solve of the Newton minimiser
// (newton.hpp); the only part of it that sees CHOLMOD.
#include "forcehet/newton.hpp"

#include <Eigen/SparseCholesky>
#ifdef FORCEHET_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace forcehet {

#ifdef FORCEHET_HAVE_CHOLMOD
// Supernodal LLT on BLAS, METIS ordering (far less fill than AMD on 3D contact networks,
// docs/performance.md), one ordering tried.
using NewtonSolver = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;
#else
using NewtonSolver = Eigen::SimplicialLLT<SparseMatrix, Eigen::Lower, Eigen::AMDOrdering<int> >;
#endif

struct SpdFactor::Impl {
  NewtonSolver solver;
  // The pattern of the last analysis: a new one is needed only when it changes.
  std::vector<int> outer, inner;
  bool analysed = false;
  Impl() {
#ifdef FORCEHET_HAVE_CHOLMOD
    cholmod_common& c = solver.cholmod();
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_METIS;
    c.postorder = 1;
    c.print = 0;  // "not positive definite" is an answer here, not a message
#endif
  }
  bool same_pattern(const SparseMatrix& a) const {
    const auto cols = static_cast<std::size_t>(a.outerSize()) + 1;
    const auto nnz = static_cast<std::size_t>(a.nonZeros());
    return analysed && outer.size() == cols && inner.size() == nnz &&
           std::equal(outer.begin(), outer.end(), a.outerIndexPtr()) &&
           std::equal(inner.begin(), inner.end(), a.innerIndexPtr());
  }
};

SpdFactor::SpdFactor() : impl_(std::make_unique<Impl>()) {}
SpdFactor::~SpdFactor() = default;

const char* SpdFactor::name() {
#ifdef FORCEHET_HAVE_CHOLMOD
  return "cholmod-supernodal-metis";
#else
  return "eigen-llt-amd";
#endif
}

bool SpdFactor::factorize(const SparseMatrix& a, double shift, NewtonStats& stats) {
  require(a.isCompressed(), "SpdFactor: the matrix must be compressed");
  Impl& m = *impl_;
  if (!m.same_pattern(a)) {
    m.solver.analyzePattern(a);
    m.outer.assign(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1);
    m.inner.assign(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros());
    m.analysed = true;
    ++stats.analyses;
  }
  m.solver.setShift(shift);
  m.solver.factorize(a);
  ++stats.factorizations;
  valid_ = m.solver.info() == Eigen::Success;
  if (!valid_) ++stats.failed_factorizations;
  return valid_;
}

void SpdFactor::solve(const Eigen::VectorXd& b, Eigen::VectorXd& y) const {
  y = impl_->solver.solve(b);
}

ShiftedSolve solve_shifted(const SparseMatrix& h, double mu, const SpdFactor& m,
                           const Eigen::VectorXd& b, Eigen::VectorXd& d, double tol,
                           long max_iterations) {
  ShiftedSolve out;
  const Eigen::Index n = b.size();
  d.setZero(n);
  const double bnorm = b.norm();
  if (bnorm == 0.0) {
    out.converged = true;
    return out;
  }
  Eigen::VectorXd r = b, z(n), p(n), q(n);
  m.solve(r, z);
  p = z;
  double rz = r.dot(z);
  for (long it = 1; it <= max_iterations; ++it) {
    q.noalias() = h * p;
    q += mu * p;
    const double pq = p.dot(q);
    out.iterations = it;
    if (!(pq > 0.0)) {
      out.negative_curvature = true;
      return out;
    }
    const double alpha = rz / pq;
    d += alpha * p;
    r -= alpha * q;
    if (r.norm() <= tol * bnorm) {
      out.converged = true;
      return out;
    }
    m.solve(r, z);
    const double rz_new = r.dot(z);
    if (!(rz_new > 0.0)) return out;  // the preconditioner lost definiteness to round-off
    p = z + (rz_new / rz) * p;
    rz = rz_new;
  }
  return out;
}

}  // namespace forcehet
