#include "forcehet/hessian.hpp"

#include <Eigen/SparseCore>

#include <algorithm>
#include <utility>

#include "forcehet/contacts.hpp"
#include "forcehet/threads.hpp"

namespace forcehet {

Hessian build_hessian(ConstPositionsRef x, ConstVectorRef radii, const Box& box, PotentialKind kind,
                      double k, bool remove_rattlers) {
  require(radii.size() == x.rows(), "radii must have one entry per particle");
  const int n = static_cast<int>(x.rows());
  const ContactList c = find_contacts(x, radii, box, kind, k);
  require(c.size() > 0, "positions, radii: the packing has no contacts; its Hessian is zero");

  std::vector<char> rattler(n, 0);
  if (remove_rattlers) rattler = find_rattlers(c.i, c.j, n);
  Hessian h;
  std::vector<int> row_of(n, -1);  // kept index of each particle, -1 for a rattler
  for (int p = 0; p < n; ++p)
    if (!rattler[p]) {
      row_of[p] = static_cast<int>(h.kept.size());
      h.kept.push_back(p);
    }
  require(!h.kept.empty(),
          "positions, radii: every particle is a rattler, so the Hessian without them is empty "
          "(remove_rattlers=False keeps them)");
  const Eigen::Index dim = 3 * static_cast<Eigen::Index>(h.kept.size());

  // The matrix is written column by column in its compressed form, particles in parallel
  // (threads.hpp). Column 3a + v holds rows 3b + u for b in {a} and a's neighbours (none for a
  // particle without contacts), in
  // ascending b. Each 3x3 block is the sum, in contact order, of its contacts' blocks K (the
  // diagonal block) or -K (a neighbour's; several when a pair touches through several images):
  // the order in which setFromTriplets would add up the same entries.
  const long nc = static_cast<long>(c.size());
  std::vector<Mat3> block(static_cast<std::size_t>(nc));
  std::vector<char> used(static_cast<std::size_t>(nc), 0);
  for (long q = 0; q < nc; ++q) {
    const int a = row_of[c.i[q]], b = row_of[c.j[q]];
    if (a < 0 || b < 0) continue;
    if (a == b) {
      ++h.self_contacts;
      continue;
    }
    ++h.contacts;
    used[q] = 1;
  }
  require(h.contacts > 0,
          "positions, radii: no contact between two kept particles, so the Hessian is zero");
  with_potential(kind, k, [&](const auto& pot) {
    for_blocks(nc, threads_for(nc), [&](long, long begin, long end) {
      for (long q = begin; q < end; ++q) {
        if (!used[q]) continue;
        const double r = c.distance[q], d = c.contact_distance[q];
        const Vec3 nrm = c.normal.row(q).transpose();
        // V'(r) = -F: the force evaluator returns -dV/dr.
        block[q] = contact_block(nrm, r, -pot.force(r, d), pot.stiffness(r, d));
      }
    });
    return 0;
  });
  // Each kept particle's contacts (the other end and the contact), in contact order.
  const int nk = static_cast<int>(h.kept.size());
  std::vector<int> start(nk + 1, 0);
  for (long q = 0; q < nc; ++q)
    if (used[q]) {
      ++start[row_of[c.i[q]] + 1];
      ++start[row_of[c.j[q]] + 1];
    }
  for (int a = 0; a < nk; ++a) start[a + 1] += start[a];
  std::vector<std::pair<int, int>> touch(start[nk]);  // (other end, contact)
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (long q = 0; q < nc; ++q)
      if (used[q]) {
        const int a = row_of[c.i[q]], b = row_of[c.j[q]];
        touch[fill[a]++] = {b, static_cast<int>(q)};
        touch[fill[b]++] = {a, static_cast<int>(q)};
      }
  }
  // The diagonal blocks (in contact order); then each particle's contacts sorted by other end
  // (stable: contact order within) and the count of distinct ends.
  std::vector<int> blocks_of(nk + 1, 0);
  std::vector<Mat3> diag(static_cast<std::size_t>(nk));
  for_blocks(nk, threads_for(nk), [&](long, long begin, long end) {
    for (long a = begin; a < end; ++a) {
      for (int t = start[a]; t < start[a + 1]; ++t)
        diag[a] = t == start[a] ? block[touch[t].second] : Mat3(diag[a] + block[touch[t].second]);
      std::stable_sort(touch.begin() + start[a], touch.begin() + start[a + 1],
                       [](const auto& x, const auto& y) { return x.first < y.first; });
      int distinct = start[a] < start[a + 1];  // the diagonal block, if any contact
      for (int t = start[a]; t < start[a + 1]; ++t)
        distinct += t == start[a] || touch[t].first != touch[t - 1].first;
      blocks_of[a + 1] = distinct;
    }
  });
  for (int a = 0; a < nk; ++a) blocks_of[a + 1] += blocks_of[a];
  const Eigen::Index nnz = 9 * static_cast<Eigen::Index>(blocks_of[nk]);
  h.matrix.resize(dim, dim);
  h.matrix.resizeNonZeros(nnz);
  int* outer = h.matrix.outerIndexPtr();
  int* inner = h.matrix.innerIndexPtr();
  double* value = h.matrix.valuePtr();
  for_blocks(nk, threads_for(nk), [&](long, long begin, long end) {
    for (long a = begin; a < end; ++a) {
      // This particle's blocks in ascending other end, the diagonal among them.
      std::vector<std::pair<int, Mat3>> row;
      for (int t = start[a]; t < start[a + 1]; ++t) {
        const auto [b, q] = touch[t];
        if (t == start[a] || b != touch[t - 1].first) {
          row.emplace_back(b, -block[q]);
        } else {
          row.back().second -= block[q];
        }
      }
      const auto at = std::lower_bound(row.begin(), row.end(), static_cast<int>(a),
                                       [](const auto& x, int v) { return x.first < v; });
      if (!row.empty()) row.insert(at, {static_cast<int>(a), diag[a]});
      const long base = 9L * blocks_of[a];
      const int len = static_cast<int>(row.size());
      for (int v = 0; v < 3; ++v) {
        const long col = 3 * a + v;
        const long first = base + 3L * len * v;
        outer[col] = static_cast<int>(first);
        for (int e = 0; e < len; ++e)
          for (int u = 0; u < 3; ++u) {
            inner[first + 3 * e + u] = 3 * row[e].first + u;
            value[first + 3 * e + u] = row[e].second(u, v);
          }
      }
    }
  });
  outer[dim] = static_cast<int>(nnz);
  return h;
}

}  // namespace forcehet
