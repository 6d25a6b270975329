// The contact network of a packing: every pair (and periodic image) with positive overlap,
// coordination numbers and iterative rattler removal.
#pragma once

#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/neighbors.hpp"
#include "forcehet/potentials.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// Contacts as structure-of-arrays, one entry per (pair, image) with r < d_ij.
struct ContactList {
  std::vector<int> i, j;
  std::vector<double> force;             ///< normal force magnitude F_ij > 0 (units k d0)
  std::vector<double> overlap;           ///< d_ij - r > 0 (units d0)
  std::vector<double> distance;          ///< r (units d0)
  std::vector<double> contact_distance;  ///< d_ij = r_i + r_j
  Positions normal;                      ///< unit vector n_ij from i towards j, (C x 3)
  Positions branch;                      ///< branch vector r_ij = r n_ij, (C x 3)
  std::size_t size() const { return i.size(); }
};

/// Every contact of positions x (N x 3) with the given radii in the box, with forces of the
/// potential `kind`. Throws InvalidArgument where two centres coincide (no contact normal).
ContactList find_contacts(ConstPositionsRef x, ConstVectorRef radii, const Box& box,
                          PotentialKind kind, double k);

/// Number of contacts of each particle (a contact with one's own image counts twice: it
/// touches two images).
std::vector<int> coordination(const std::vector<int>& ci, const std::vector<int>& cj, int n);

/// Rattler mask: remove, repeatedly until none is left, every particle with fewer than
/// `min_contacts` contacts among the particles still kept (3D frictionless: d + 1 = 4).
std::vector<char> find_rattlers(const std::vector<int>& ci, const std::vector<int>& cj, int n,
                                int min_contacts = 4);

}  // namespace forcehet
