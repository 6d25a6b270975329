#include "forcehet/modes.hpp"

#include <Spectra/SymEigsShiftSolver.h>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <ctime>
#include <random>
#ifdef FORCEHET_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif
#include <stdexcept>
#if defined(__unix__)
#include <dlfcn.h>
#endif

namespace forcehet {

bool have_cholmod() {
#ifdef FORCEHET_HAVE_CHOLMOD
  return true;
#else
  return false;
#endif
}

std::string blas_vendor() {
#if defined(FORCEHET_HAVE_CHOLMOD) && defined(__unix__)
  // CHOLMOD is loaded, so its libblas.so.3 is: ask it (without loading anything new) whether
  // it is OpenBLAS, which exports openblas_get_config.
  void* h = dlopen("libblas.so.3", RTLD_LAZY | RTLD_NOLOAD);
  if (!h) return "unknown";
  const bool openblas = dlsym(h, "openblas_get_config") != nullptr;
  dlclose(h);
  return openblas ? "openblas" : "other (reference BLAS?)";
#else
  return "none";
#endif
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
// Processor time of the whole process (all threads): on a loaded machine it measures the
// work where the wall clock measures the queue.
double cpu_seconds_since(std::clock_t c0) {
  return static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

/// Remove the mean of each Cartesian component over particles: the projector Q.
void project_out_translations(double* v, Eigen::Index dim) {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> m(v, dim / 3, 3);
  const Eigen::RowVector3d mean = m.colwise().mean();
  m.rowwise() -= mean;
}

/// The shift-solve operator Spectra's SymEigsShiftSolver needs (rows, cols, set_shift,
/// perform_op), wrapping any Eigen sparse Cholesky-type solver.
#ifdef FORCEHET_HAVE_CHOLMOD
/// Eigen ordering functor: METIS nested dissection through CHOLMOD (which links METIS), so
/// that Eigen's SimplicialLDLT can use the same fill-reducing ordering as CHOLMOD.
struct CholmodMetisOrdering {
  using PermutationType = Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>;
  template <class MatrixType>
  void operator()(const MatrixType& a, PermutationType& perm) const {
    SparseMatrix full = a;  // both triangles (Eigen passes the full symmetric matrix)
    cholmod_common common;
    cholmod_start(&common);
    cholmod_sparse view = Eigen::viewAsCholmod(full);
    view.stype = -1;  // symmetric, lower triangle: order A, not A A^T
    perm.resize(full.rows());
    const int ok = cholmod_metis(&view, nullptr, 0, 1, perm.indices().data(), &common);
    cholmod_finish(&common);
    if (!ok) throw NumericalError("METIS ordering failed in CHOLMOD");
  }
};
#endif

template <class Solver>
class DeflatedShiftSolve {
 public:
  using Scalar = double;
  DeflatedShiftSolve(const SparseMatrix& H, bool deflate, Ordering ordering)
      : H_(H), deflate_(deflate) {
    configure(ordering);
  }
  Eigen::Index rows() const { return H_.rows(); }
  Eigen::Index cols() const { return H_.cols(); }

  void set_shift(double sigma) {
    SparseMatrix I(H_.rows(), H_.cols());
    I.setIdentity();
    const SparseMatrix A = H_ - sigma * I;
    const auto t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    solver_.compute(A);
    factor_seconds = seconds_since(t0);
    factor_cpu_seconds = cpu_seconds_since(c0);
    if (solver_.info() != Eigen::Success || !positive_pivots())
      throw NumericalError(
          "H - sigma I is not positive definite (sigma = " + std::to_string(sigma) +
          "): the Hessian has an eigenvalue below sigma, so the packing is not at an energy "
          "minimum; minimise it further, pass a more negative sigma or use solver='dense'");
    tmp_.resize(H_.rows());
  }

  void perform_op(const double* x_in, double* y_out) const {
    const Eigen::Index n = H_.rows();
    tmp_ = Eigen::Map<const Eigen::VectorXd>(x_in, n);
    if (deflate_) project_out_translations(tmp_.data(), n);
    Eigen::Map<Eigen::VectorXd> y(y_out, n);
    y = solver_.solve(tmp_);
    if (deflate_) project_out_translations(y_out, n);
    ++operations;
  }

  long factor_nonzeros() const;
  void configure(Ordering ordering);
  double factor_seconds = 0.0;
  double factor_cpu_seconds = 0.0;
  mutable long operations = 0;

 private:
  bool positive_pivots() const;
  const SparseMatrix& H_;
  bool deflate_;
  Solver solver_;
  mutable Eigen::VectorXd tmp_;
};

// Eigen's simplicial LDLT with AMD (Eigen's own) or METIS (through CHOLMOD) ordering.
template <class Order>
using LdltWith = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower, Order>;
using LdltAmd = LdltWith<Eigen::AMDOrdering<int>>;

// The ordering of LDLT is its type; the run-time option was resolved when choosing it.
#define FORCEHET_LDLT_HOOKS(TYPE)                                                     \
  template <>                                                                         \
  void DeflatedShiftSolve<TYPE>::configure(Ordering) {}                               \
  /* LDLT succeeds on indefinite matrices: positive definiteness is the sign of D. */ \
  template <>                                                                         \
  bool DeflatedShiftSolve<TYPE>::positive_pivots() const {                            \
    return solver_.vectorD().minCoeff() > 0.0;                                        \
  }                                                                                   \
  template <>                                                                         \
  long DeflatedShiftSolve<TYPE>::factor_nonzeros() const {                            \
    return static_cast<long>(solver_.matrixL().nestedExpression().nonZeros());        \
  }
FORCEHET_LDLT_HOOKS(LdltAmd)
#ifdef FORCEHET_HAVE_CHOLMOD
using LdltMetis = LdltWith<CholmodMetisOrdering>;
FORCEHET_LDLT_HOOKS(LdltMetis)
#endif
#undef FORCEHET_LDLT_HOOKS

#ifdef FORCEHET_HAVE_CHOLMOD
using Cholmod = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;
// The supernodal LLT fails (info != Success) on a matrix that is not positive definite.
template <>
bool DeflatedShiftSolve<Cholmod>::positive_pivots() const {
  return true;
}
template <>
void DeflatedShiftSolve<Cholmod>::configure(Ordering ordering) {
  cholmod_common& c = solver_.cholmod();
  c.nmethods = 1;  // one ordering, no trial of several
  c.method[0].ordering = ordering == Ordering::metis ? CHOLMOD_METIS : CHOLMOD_AMD;
  c.postorder = 1;
}
template <>
long DeflatedShiftSolve<Cholmod>::factor_nonzeros() const {
  // The number of nonzeros of L, as CHOLMOD counts it after the numeric factorisation.
  return static_cast<long>(const_cast<Cholmod&>(solver_).cholmod().lnz);
}
#endif

template <class Solver>
ModesResult run(const SparseMatrix& H, const ModesOptions& o, const std::string& name) {
  const Eigen::Index dim = H.rows();
  ModesResult res;
  res.factorization = name;
  res.sigma = o.sigma;
  if (res.sigma == 0.0) res.sigma = -1e-4 * H.diagonal().mean();
  res.ncv = o.ncv > 0 ? o.ncv : std::max(2 * o.nev + 1, o.nev + 20);
  res.ncv = static_cast<int>(std::min<Eigen::Index>(res.ncv, dim - 3));
  require(res.ncv > o.nev, "ncv must exceed the number of modes (and be at most dim - 3)");

  DeflatedShiftSolve<Solver> op(H, o.deflate_translations, o.ordering);
  Spectra::SymEigsShiftSolver<DeflatedShiftSolve<Solver>> eigs(op, o.nev, res.ncv, res.sigma);
  res.factor_seconds = op.factor_seconds;
  res.factor_cpu_seconds = op.factor_cpu_seconds;
  res.factor_nonzeros = op.factor_nonzeros();

  // A seeded random start vector without translation component.
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd v0(dim);
  for (Eigen::Index q = 0; q < dim; ++q) v0[q] = uni(rng);
  if (o.deflate_translations) project_out_translations(v0.data(), dim);

  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  eigs.init(v0.data());
  const Eigen::Index nconv =
      eigs.compute(Spectra::SortRule::LargestMagn, o.maxit, o.tol, Spectra::SortRule::SmallestAlge);
  res.solve_seconds = seconds_since(t0);
  res.solve_cpu_seconds = cpu_seconds_since(c0);
  if (eigs.info() != Spectra::CompInfo::Successful || nconv < o.nev)
    throw NumericalError("Lanczos did not converge: " + std::to_string(nconv) + " of " +
                         std::to_string(o.nev) + " modes after " + std::to_string(o.maxit) +
                         " restarts; raise maxit or ncv");
  res.iterations = eigs.num_iterations();
  res.operations = op.operations;
  res.eigenvalues = eigs.eigenvalues();
  res.eigenvectors = eigs.eigenvectors();
  res.residual.resize(res.eigenvalues.size());
  for (Eigen::Index m = 0; m < res.eigenvalues.size(); ++m) {
    const Eigen::VectorXd u = res.eigenvectors.col(m).normalized();
    res.residual[m] = (H * u - res.eigenvalues[m] * u).norm();
  }
  res.participation = participation_ratio(res.eigenvectors);
  return res;
}

}  // namespace

Eigen::VectorXd participation_ratio(const Eigen::MatrixXd& U) {
  require(U.rows() % 3 == 0, "eigenvectors need 3 rows per particle");
  const Eigen::Index n = U.rows() / 3;
  Eigen::VectorXd pr(U.cols());
  for (Eigen::Index m = 0; m < U.cols(); ++m) {
    double s2 = 0.0, s4 = 0.0;
    for (Eigen::Index p = 0; p < n; ++p) {
      const double a2 = U.col(m).segment<3>(3 * p).squaredNorm();
      s2 += a2;
      s4 += a2 * a2;
    }
    pr[m] = s4 > 0.0 ? s2 * s2 / (static_cast<double>(n) * s4) : 0.0;
  }
  return pr;
}

ModesResult lowest_modes(const SparseMatrix& H, const ModesOptions& o) {
  const Eigen::Index dim = H.rows();
  require(H.rows() == H.cols() && dim % 3 == 0, "the Hessian must be square, 3 rows a particle");
  require(o.nev >= 1, "the number of modes must be >= 1");
  require(o.nev <= dim - 4, "the sparse solver finds at most dim - 4 = " + std::to_string(dim - 4) +
                                " modes; use the dense solver");
  require(o.sigma <= 0.0, "sigma must be <= 0 (0: automatic)");
  require(o.maxit >= 1 && o.tol > 0.0, "maxit must be >= 1 and tol > 0");
  const bool metis = o.ordering == Ordering::metis;
#ifndef FORCEHET_HAVE_CHOLMOD
  require(o.factorization == Factorization::ldlt && !metis,
          "this build of forcehet has no CHOLMOD (nor METIS): use factorization='ldlt', "
          "ordering='amd'");
  return run<LdltAmd>(H, o, "ldlt-amd");
#else
  if (o.factorization == Factorization::cholmod)
    return run<Cholmod>(H, o, metis ? "cholmod-metis" : "cholmod-amd");
  if (metis) return run<LdltMetis>(H, o, "ldlt-metis");
  return run<LdltAmd>(H, o, "ldlt-amd");
#endif
}

}  // namespace forcehet
