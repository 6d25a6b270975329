#include "forcehet/modes.hpp"

#include <Eigen/SparseCholesky>
#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <chrono>
#include <random>
#ifdef FORCEHET_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif

namespace forcehet {

bool have_cholmod() {
#ifdef FORCEHET_HAVE_CHOLMOD
  return true;
#else
  return false;
#endif
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Remove the mean of each Cartesian component over particles: the projector Q.
void project_out_translations(double* v, Eigen::Index dim) {
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> m(v, dim / 3, 3);
  const Eigen::RowVector3d mean = m.colwise().mean();
  m.rowwise() -= mean;
}

/// The shift-solve operator Spectra's SymEigsShiftSolver needs (rows, cols, set_shift,
/// perform_op), wrapping any Eigen sparse Cholesky-type solver.
template <class Solver>
class DeflatedShiftSolve {
 public:
  using Scalar = double;
  DeflatedShiftSolve(const SparseMatrix& H, bool deflate) : H_(H), deflate_(deflate) {}
  Eigen::Index rows() const { return H_.rows(); }
  Eigen::Index cols() const { return H_.cols(); }

  void set_shift(double sigma) {
    SparseMatrix I(H_.rows(), H_.cols());
    I.setIdentity();
    const SparseMatrix A = H_ - sigma * I;
    const auto t0 = Clock::now();
    solver_.compute(A);
    factor_seconds = seconds_since(t0);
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
  double factor_seconds = 0.0;
  mutable long operations = 0;

 private:
  bool positive_pivots() const;
  const SparseMatrix& H_;
  bool deflate_;
  Solver solver_;
  mutable Eigen::VectorXd tmp_;
};

using Ldlt = Eigen::SimplicialLDLT<SparseMatrix, Eigen::Lower>;

// LDLT succeeds on indefinite matrices: positive definiteness is the sign of D.
template <>
bool DeflatedShiftSolve<Ldlt>::positive_pivots() const {
  return solver_.vectorD().minCoeff() > 0.0;
}
template <>
long DeflatedShiftSolve<Ldlt>::factor_nonzeros() const {
  return static_cast<long>(solver_.matrixL().nestedExpression().nonZeros()) + H_.rows();
}

#ifdef FORCEHET_HAVE_CHOLMOD
using Cholmod = Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>;
// The supernodal LLT fails (info != Success) on a matrix that is not positive definite.
template <>
bool DeflatedShiftSolve<Cholmod>::positive_pivots() const {
  return true;
}
template <>
long DeflatedShiftSolve<Cholmod>::factor_nonzeros() const {
  // The number of nonzeros of L, as CHOLMOD counts it after the numeric factorisation.
  return static_cast<long>(const_cast<Cholmod&>(solver_).cholmod().lnz);
}
#endif

template <class Solver>
ModesResult run(const SparseMatrix& H, const ModesOptions& o, const char* name) {
  const Eigen::Index dim = H.rows();
  ModesResult res;
  res.factorization = name;
  res.sigma = o.sigma;
  if (res.sigma == 0.0) res.sigma = -1e-4 * H.diagonal().mean();
  res.ncv = o.ncv > 0 ? o.ncv : std::max(2 * o.nev + 1, o.nev + 20);
  res.ncv = static_cast<int>(std::min<Eigen::Index>(res.ncv, dim - 3));
  require(res.ncv > o.nev, "ncv must exceed the number of modes (and be at most dim - 3)");

  DeflatedShiftSolve<Solver> op(H, o.deflate_translations);
  Spectra::SymEigsShiftSolver<DeflatedShiftSolve<Solver>> eigs(op, o.nev, res.ncv, res.sigma);
  res.factor_seconds = op.factor_seconds;
  res.factor_nonzeros = op.factor_nonzeros();

  // A seeded random start vector without translation component.
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  Eigen::VectorXd v0(dim);
  for (Eigen::Index q = 0; q < dim; ++q) v0[q] = uni(rng);
  if (o.deflate_translations) project_out_translations(v0.data(), dim);

  const auto t0 = Clock::now();
  eigs.init(v0.data());
  const Eigen::Index nconv =
      eigs.compute(Spectra::SortRule::LargestMagn, o.maxit, o.tol, Spectra::SortRule::SmallestAlge);
  res.solve_seconds = seconds_since(t0);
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
  require(o.nev <= dim - 4, "the sparse solver finds at most dim - 4 = " +
                                std::to_string(dim - 4) + " modes; use the dense solver");
  require(o.sigma <= 0.0, "sigma must be <= 0 (0: automatic)");
  require(o.maxit >= 1 && o.tol > 0.0, "maxit must be >= 1 and tol > 0");
  switch (o.factorization) {
    case Factorization::cholmod:
#ifdef FORCEHET_HAVE_CHOLMOD
      return run<Cholmod>(H, o, "cholmod");
#else
      throw InvalidArgument("this build of forcehet has no CHOLMOD: use factorization='ldlt'");
#endif
    case Factorization::ldlt:
    default:
      return run<Ldlt>(H, o, "ldlt");
  }
}

}  // namespace forcehet
