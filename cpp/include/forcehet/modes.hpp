// The lowest vibrational modes of a sparse Hessian by shift-invert Lanczos (Spectra) on a
// sparse Cholesky factorisation of H - sigma I, with the 3 translations deflated exactly.
//
// Zero modes. Pair forces depend only on differences of positions, so the three uniform
// translations t_a (component a of every particle equal, normalised) satisfy H t_a = 0
// exactly, whatever the boundaries. They are deflated by the projector Q = I - sum t_a t_a^T
// (subtracting the mean displacement) applied before and after every solve: the operator
// Q (H - sigma I)^{-1} Q has the eigenvalue 0 on the translations and 1 / (lambda - sigma) on
// every other mode, so Lanczos (largest magnitude) returns the smallest lambda above the
// translations and never the translations themselves. sigma < 0 keeps H - sigma I positive
// definite (Cholesky without pivoting) for a packing at an energy minimum; the
// factorisation's rounding error along the translations, amplified by 1/|sigma|, is removed
// by the second projection. Other zero modes (rattlers kept, floppy regions) are NOT deflated:
// they come out as eigenvalues ~ 0 and the caller counts them.
#pragma once

#include <string>

#include "forcehet/hessian.hpp"

namespace forcehet {

enum class Factorization { ldlt, cholmod };
/// Fill-reducing ordering: AMD, or METIS nested dissection (through CHOLMOD; far less fill on
/// 3D contact networks).
enum class Ordering { amd, metis };

/// True when the core was built with CHOLMOD (FORCEHET_HAVE_CHOLMOD).
bool have_cholmod();

/// The BLAS that CHOLMOD's supernodal factorisation runs on: "openblas", "other (reference
/// BLAS?)", "unknown" or "none" (no CHOLMOD). Its speed decides CHOLMOD's (performance.md).
std::string blas_vendor();

struct ModesOptions {
  int nev = 20;        ///< number of modes wanted, 1 <= nev <= dim - 4
  int ncv = 0;         ///< Lanczos basis size; 0: max(2 nev + 1, nev + 20), capped at dim - 3
  double sigma = 0.0;  ///< shift (< 0); 0: -1e-4 times the mean diagonal entry of H
  int maxit = 1000;    ///< Lanczos restarts
  double tol = 1e-10;  ///< relative tolerance of the Ritz values of the inverted operator
  Factorization factorization = Factorization::ldlt;
  Ordering ordering = Ordering::amd;
  bool deflate_translations = true;
  unsigned long long seed = 12345;  ///< seed of the starting vector (mt19937_64)
};

struct ModesResult {
  Eigen::VectorXd eigenvalues;    ///< ascending, nev entries (lambda = omega^2)
  Eigen::MatrixXd eigenvectors;   ///< dim x nev, orthonormal columns
  Eigen::VectorXd participation;  ///< (sum_i |u_i|^2)^2 / (n sum_i |u_i|^4) per mode
  Eigen::VectorXd residual;       ///< ||H u - lambda u|| per mode (u of unit norm)
  double sigma = 0.0;
  int ncv = 0;
  long iterations = 0;
  long operations = 0;              ///< solves with the factorisation
  double factor_seconds = 0.0;      ///< wall clock
  double solve_seconds = 0.0;       ///< wall clock, Lanczos with its solves
  double factor_cpu_seconds = 0.0;  ///< processor time (std::clock)
  double solve_cpu_seconds = 0.0;
  long factor_nonzeros = 0;  ///< nonzeros of the factor L (memory of the factorisation)
  std::string factorization;
};

/// The nev lowest modes of the symmetric matrix H (both triangles stored). Throws
/// InvalidArgument for bad options and NumericalError when H - sigma I is not positive
/// definite (the packing is not at a minimum, or sigma is above the lowest eigenvalue) or
/// Lanczos did not converge.
ModesResult lowest_modes(const SparseMatrix& H, const ModesOptions& options);

/// Participation ratio of each column of U (dim = 3 n rows, particle-major).
Eigen::VectorXd participation_ratio(const Eigen::MatrixXd& U);

}  // namespace forcehet
