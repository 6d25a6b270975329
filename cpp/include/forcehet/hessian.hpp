// The Hessian (dynamical matrix, unit masses) of a packing's contact network.
//
// For a contact ij with branch vector r_ij = r n (from i to j, periodic image included) the
// off-diagonal 3x3 block is  H_ij = -[V''(r) n n^T + (V'(r) / r) (I - n n^T)]  and each
// diagonal block is minus the sum of the off-diagonal blocks of its row (physics.md). Since
// V'(r) = -F < 0 for a compressed contact, the second (tension) term lowers the frequencies.
// A contact of a particle with its own periodic image adds nothing (its length cannot change).
#pragma once

#include <Eigen/SparseCore>
#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/potentials.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

using SparseMatrix = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

struct Hessian {
  /// (3 n_kept) x (3 n_kept), both triangles stored, compressed; row 3 a + c is component c
  /// of kept particle a. Symmetric, so its CSC arrays are also its CSR arrays.
  SparseMatrix matrix;
  std::vector<int> kept;   ///< original index of each kept particle (ascending)
  long contacts = 0;       ///< contacts between kept particles that entered the matrix
  long self_contacts = 0;  ///< contacts of a kept particle with its own image (no entry)
};

/// Assemble the Hessian of positions x (N x 3) with the given radii in the box, for the pair
/// potential `kind` with stiffness k. With remove_rattlers, particles with fewer than 4
/// contacts are removed iteratively first (contacts::find_rattlers) and their rows dropped;
/// otherwise every particle is kept (a particle without contacts then has 3 zero modes).
/// Throws InvalidArgument when no contact is left.
Hessian build_hessian(ConstPositionsRef x, ConstVectorRef radii, const Box& box, PotentialKind kind,
                      double k, bool remove_rattlers = true);

/// The 3x3 stiffness block K = V'' n n^T + (V'/r) (I - n n^T) of one contact; the Hessian
/// has -K off the diagonal and +K on it. dv = V'(r), d2v = V''(r).
inline Mat3 contact_block(const Vec3& n, double r, double dv, double d2v) {
  const Mat3 nn = n * n.transpose();
  return d2v * nn + (dv / r) * (Mat3::Identity() - nn);
}

}  // namespace forcehet
