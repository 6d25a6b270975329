#include "forcehet/contacts.hpp"

#include <cmath>
#include <deque>
#include <string>

namespace forcehet {

ContactList find_contacts(ConstPositionsRef x, ConstVectorRef radii, const Box& box,
                          PotentialKind kind, double k) {
  NeighborList list(0.0);
  list.build(x, radii, box);
  ContactList c;
  std::vector<Vec3> nrm, br;
  with_potential(kind, k, [&](const auto& pot) {
    for (const Pair& p : list.pairs()) {
      const Vec3 d = (x.row(p.j) - x.row(p.i)).transpose() + p.shift;
      const double r = d.norm();
      const double dij = radii[p.i] + radii[p.j];
      if (!(r < dij)) continue;
      // Overlapping by a whole contact distance, with no normal: refused as the force
      // evaluation refuses it, never dropped from the network.
      if (r == 0.0)
        throw InvalidArgument("positions: particles " + std::to_string(p.i) + " and " +
                              std::to_string(p.j) +
                              " sit at the same centre; their contact normal is undefined");
      c.i.push_back(p.i);
      c.j.push_back(p.j);
      c.force.push_back(pot.force(r, dij));
      c.overlap.push_back(dij - r);
      c.distance.push_back(r);
      c.contact_distance.push_back(dij);
      nrm.push_back(d / r);
      br.push_back(d);
    }
    return 0;
  });
  c.normal.resize(static_cast<Eigen::Index>(nrm.size()), 3);
  c.branch.resize(static_cast<Eigen::Index>(br.size()), 3);
  for (std::size_t q = 0; q < nrm.size(); ++q) {
    c.normal.row(q) = nrm[q];
    c.branch.row(q) = br[q];
  }
  return c;
}

std::vector<int> coordination(const std::vector<int>& ci, const std::vector<int>& cj, int n) {
  require(ci.size() == cj.size(), "contact arrays i and j must have the same length");
  std::vector<int> z(n, 0);
  for (std::size_t q = 0; q < ci.size(); ++q) {
    ++z[ci[q]];
    ++z[cj[q]];
  }
  return z;
}

std::vector<char> find_rattlers(const std::vector<int>& ci, const std::vector<int>& cj, int n,
                                int min_contacts) {
  require(ci.size() == cj.size(), "contact arrays i and j must have the same length");
  for (std::size_t q = 0; q < ci.size(); ++q)
    require(ci[q] >= 0 && ci[q] < n && cj[q] >= 0 && cj[q] < n,
            "contact indices must lie in [0, n)");
  // Adjacency in CSR form: each contact is listed under both ends.
  std::vector<int> start(n + 1, 0), nbr(2 * ci.size());
  for (std::size_t q = 0; q < ci.size(); ++q) {
    ++start[ci[q] + 1];
    ++start[cj[q] + 1];
  }
  for (int p = 0; p < n; ++p) start[p + 1] += start[p];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::size_t q = 0; q < ci.size(); ++q) {
    nbr[fill[ci[q]]++] = cj[q];
    nbr[fill[cj[q]]++] = ci[q];
  }
  std::vector<int> z = coordination(ci, cj, n);
  std::vector<char> rattler(n, 0);
  std::deque<int> queue;
  for (int p = 0; p < n; ++p)
    if (z[p] < min_contacts) {
      rattler[p] = 1;
      queue.push_back(p);
    }
  // Removing a rattler takes its contacts with it; partners may drop below the threshold.
  while (!queue.empty()) {
    const int p = queue.front();
    queue.pop_front();
    for (int s = start[p]; s < start[p + 1]; ++s) {
      const int q = nbr[s];
      if (rattler[q]) continue;
      if (--z[q] < min_contacts) {
        rattler[q] = 1;
        queue.push_back(q);
      }
    }
  }
  return rattler;
}

}  // namespace forcehet
