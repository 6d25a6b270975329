#include "forcehet/hessian.hpp"

#include <Eigen/SparseCore>

#include "forcehet/contacts.hpp"

namespace forcehet {

Hessian build_hessian(ConstPositionsRef x, ConstVectorRef radii, const Box& box, PotentialKind kind,
                      double k, bool remove_rattlers) {
  require(radii.size() == x.rows(), "radii must have one entry per particle");
  const int n = static_cast<int>(x.rows());
  const ContactList c = find_contacts(x, radii, box, kind, k);
  require(c.size() > 0, "the packing has no contacts: its Hessian is zero");

  std::vector<char> rattler(n, 0);
  if (remove_rattlers) rattler = find_rattlers(c.i, c.j, n);
  Hessian h;
  std::vector<int> row_of(n, -1);  // kept index of each particle, -1 for a rattler
  for (int p = 0; p < n; ++p)
    if (!rattler[p]) {
      row_of[p] = static_cast<int>(h.kept.size());
      h.kept.push_back(p);
    }
  require(!h.kept.empty(), "every particle is a rattler: the Hessian is empty");
  const Eigen::Index dim = 3 * static_cast<Eigen::Index>(h.kept.size());

  // Triplets: 4 blocks of 9 per contact; duplicates (the diagonal sums) are added by
  // setFromTriplets, which also sorts and compresses.
  std::vector<Eigen::Triplet<double, int>> t;
  t.reserve(36 * c.size());
  with_potential(kind, k, [&](const auto& pot) {
    for (std::size_t q = 0; q < c.size(); ++q) {
      const int a = row_of[c.i[q]], b = row_of[c.j[q]];
      if (a < 0 || b < 0) continue;
      if (a == b) {
        ++h.self_contacts;
        continue;
      }
      ++h.contacts;
      const double r = c.distance[q], d = c.contact_distance[q];
      const Vec3 nrm = c.normal.row(q).transpose();
      // V'(r) = -F: the force evaluator returns -dV/dr.
      const Mat3 K = contact_block(nrm, r, -pot.force(r, d), pot.stiffness(r, d));
      for (int u = 0; u < 3; ++u)
        for (int v = 0; v < 3; ++v) {
          const double kv = K(u, v);
          t.emplace_back(3 * a + u, 3 * a + v, kv);
          t.emplace_back(3 * b + u, 3 * b + v, kv);
          t.emplace_back(3 * a + u, 3 * b + v, -kv);
          t.emplace_back(3 * b + u, 3 * a + v, -kv);
        }
    }
    return 0;
  });
  require(h.contacts > 0, "no contact between two kept particles: the Hessian is zero");
  h.matrix.resize(dim, dim);
  h.matrix.setFromTriplets(t.begin(), t.end());
  h.matrix.makeCompressed();
  return h;
}

}  // namespace forcehet
