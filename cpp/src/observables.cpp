#include "forcehet/observables.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace forcehet {
namespace {

void check_contacts(const std::vector<int>& ci, const std::vector<int>& cj, Eigen::Index rows,
                    int n) {
  require(ci.size() == cj.size(), "contact arrays i and j must have the same length");
  require(static_cast<Eigen::Index>(ci.size()) == rows,
          "contact vectors must have one row per contact");
  for (std::size_t q = 0; q < ci.size(); ++q)
    require(ci[q] >= 0 && ci[q] < n && cj[q] >= 0 && cj[q] < n,
            "contact indices must lie in [0, n)");
}

constexpr double kDegree = 180.0 / 3.14159265358979323846;

}  // namespace

std::vector<long long> contact_angle_histogram(const std::vector<int>& ci,
                                               const std::vector<int>& cj, ConstPositionsRef normal,
                                               const std::vector<char>& keep, int nbins,
                                               const std::function<bool()>& poll) {
  require(nbins >= 1, "nbins must be >= 1");
  const int n = static_cast<int>(keep.size());
  check_contacts(ci, cj, normal.rows(), n);
  // Per particle, the unit vectors towards its kept partners, in CSR form. A contact with
  // one's own image gives the particle two vectors (+n and -n), as it touches two images.
  std::vector<int> start(n + 1, 0);
  for (std::size_t q = 0; q < ci.size(); ++q) {
    if (!keep[ci[q]] || !keep[cj[q]]) continue;
    ++start[ci[q] + 1];
    ++start[cj[q] + 1];
  }
  for (int p = 0; p < n; ++p) start[p + 1] += start[p];
  std::vector<Vec3> dir(static_cast<std::size_t>(start[n]));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (std::size_t q = 0; q < ci.size(); ++q) {
    if (!keep[ci[q]] || !keep[cj[q]]) continue;
    const Vec3 u = normal.row(static_cast<Eigen::Index>(q)).transpose();
    dir[fill[ci[q]]++] = u;
    dir[fill[cj[q]]++] = -u;
  }
  std::vector<long long> hist(nbins, 0);
  const double per_degree = nbins / 180.0;
  long long since_poll = 0;
  for (int p = 0; p < n; ++p) {
    for (int a = start[p]; a < start[p + 1]; ++a) {
      since_poll += start[p + 1] - a - 1;  // the pairs of this row, counted before its loop
      if (poll && since_poll >= kAnglePollPairs) {
        poll();
        since_poll = 0;
      }
      for (int b = a + 1; b < start[p + 1]; ++b) {
        // Clamp: rounding can put |u . v| a hair above 1 for collinear contacts.
        const double c = std::clamp(dir[a].dot(dir[b]), -1.0, 1.0);
        const int bin = std::min(nbins - 1, static_cast<int>(std::acos(c) * kDegree * per_degree));
        ++hist[bin];
      }
    }
  }
  return hist;
}

std::vector<long long> pair_distance_histogram(ConstPositionsRef x, const std::vector<char>& keep,
                                               const Box& box, double r_max, int nbins) {
  require(nbins >= 1, "nbins must be >= 1");
  require(static_cast<Eigen::Index>(keep.size()) == x.rows(),
          "keep must have one entry per particle");
  require(box.periodic[0] && box.periodic[1] && box.periodic[2],
          "g(r) needs a box periodic along x, y and z");
  require(std::isfinite(r_max) && r_max > 0.0 && r_max <= 0.5 * box.length.minCoeff() * (1 + 1e-12),
          "r_max must be in (0, min(L) / 2]");
  const int n = static_cast<int>(x.rows());
  std::vector<long long> hist(nbins, 0);
  const double r2max = r_max * r_max, per_r = nbins / r_max;
  // Wrapped positions and the cell grid: cells of width >= r_max / m, searched +-m cells
  // around each one.
  Positions w(n, 3);
  for (int a = 0; a < 3; ++a) {
    const double L = box.length[a];
    for (int p = 0; p < n; ++p) w(p, a) = x(p, a) - L * std::floor(x(p, a) / L);
  }
  // m = 2 scans (5 r_max / 2)^3 around each cell instead of (3 r_max)^3 for m = 1; with
  // r_max <= L / 2 the grid fits m = 1 only where it fits m = 2, so 2 is the one choice.
  const int m = 2;
  std::array<int, 3> nc{};
  bool fits = true;
  // Cells wider than r_max / m still cover r_max within +-m cells, so a grid far finer than
  // the particles need (a dilute or huge box) is coarsened until it holds at most about four
  // cells per particle: memory stays O(N) and the counts do not change.
  std::array<double, 3> cells{};
  for (int a = 0; a < 3; ++a) cells[a] = std::floor(std::min(box.length[a] * m / r_max, 1e9));
  const double max_cells = std::max(64.0, 4.0 * n);
  while (cells[0] * cells[1] * cells[2] > max_cells) {
    const int widest =
        static_cast<int>(std::max_element(cells.begin(), cells.end()) - cells.begin());
    cells[widest] = std::floor(cells[widest] / 2);
  }
  for (int a = 0; a < 3; ++a) {
    nc[a] = static_cast<int>(cells[a]);
    fits = fits && nc[a] >= 2 * m + 1;  // every neighbour cell distinct
  }
  auto bin = [&](const Vec3& d) {
    const double r2 = d.squaredNorm();
    if (r2 < r2max) ++hist[std::min(nbins - 1, static_cast<int>(std::sqrt(r2) * per_r))];
  };
  if (!fits) {
    // Too few cells along an axis: neighbouring cells would repeat; go direct.
    for (int p = 0; p < n; ++p)
      if (keep[p])
        for (int q = p + 1; q < n; ++q)
          if (keep[q]) {
            Vec3 d = (w.row(q) - w.row(p)).transpose();
            for (int a = 0; a < 3; ++a) d[a] -= box.length[a] * std::round(d[a] / box.length[a]);
            bin(d);
          }
    return hist;
  }
  const int ncell = nc[0] * nc[1] * nc[2];
  std::vector<int> cell(n), head(ncell + 1, 0), members;
  for (int p = 0; p < n; ++p) {
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a)
      c[a] = std::min(nc[a] - 1, static_cast<int>(w(p, a) / box.length[a] * nc[a]));
    cell[p] = (c[0] * nc[1] + c[1]) * nc[2] + c[2];
    if (keep[p]) ++head[cell[p] + 1];
  }
  for (int c = 0; c < ncell; ++c) head[c + 1] += head[c];
  members.resize(head[ncell]);
  std::vector<int> fill(head.begin(), head.end() - 1);
  for (int p = 0; p < n; ++p)
    if (keep[p]) members[fill[cell[p]]++] = p;
  // Cell index and image shift of the neighbour cell c + o along one axis.
  auto wrap = [&](int a, int c, int o, double& shift) {
    int t = c + o;
    shift = 0.0;
    if (t < 0) {
      t += nc[a];
      shift = -box.length[a];
    } else if (t >= nc[a]) {
      t -= nc[a];
      shift = box.length[a];
    }
    return t;
  };
  for (int cx = 0; cx < nc[0]; ++cx)
    for (int cy = 0; cy < nc[1]; ++cy)
      for (int cz = 0; cz < nc[2]; ++cz) {
        const int c0 = (cx * nc[1] + cy) * nc[2] + cz;
        for (int dx = -m; dx <= m; ++dx)
          for (int dy = -m; dy <= m; ++dy)
            for (int dz = -m; dz <= m; ++dz) {
              Vec3 shift;
              const int tx = wrap(0, cx, dx, shift[0]), ty = wrap(1, cy, dy, shift[1]),
                        tz = wrap(2, cz, dz, shift[2]);
              const int c1 = (tx * nc[1] + ty) * nc[2] + tz;
              if (c1 < c0) continue;  // each unordered cell pair once
              for (int s = head[c0]; s < head[c0 + 1]; ++s) {
                const int p = members[s];
                const Vec3 xp = w.row(p).transpose() - shift;
                for (int t = (c1 == c0 ? s + 1 : head[c1]); t < head[c1 + 1]; ++t)
                  bin(w.row(members[t]).transpose() - xp);
              }
            }
      }
  return hist;
}

Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> particle_stress(
    const std::vector<int>& ci, const std::vector<int>& cj, const std::vector<double>& force,
    ConstPositionsRef branch, const std::vector<char>& use, ConstVectorRef volume) {
  const int n = static_cast<int>(volume.size());
  check_contacts(ci, cj, branch.rows(), n);
  require(force.size() == ci.size() && use.size() == ci.size(),
          "force and use must have one entry per contact");
  for (int p = 0; p < n; ++p)
    require(std::isfinite(volume[p]) && volume[p] > 0.0, "volume must be > 0 everywhere");
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> s =
      Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor>::Zero(n, 9);
  for (std::size_t q = 0; q < ci.size(); ++q) {
    if (!use[q]) continue;
    const Vec3 r = branch.row(static_cast<Eigen::Index>(q)).transpose();
    const double rn = r.norm();
    if (rn == 0.0) continue;
    // F n (x) r = (F / |r|) r (x) r: symmetric, the same for both ends (r and n both flip).
    const Mat3 t = (0.5 * force[q] / rn) * (r * r.transpose());
    for (int e = 0; e < 2; ++e) {
      const int p = e == 0 ? ci[q] : cj[q];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s(p, 3 * a + b) += t(a, b);
    }
  }
  for (int p = 0; p < n; ++p) s.row(p) /= volume[p];
  return s;
}

}  // namespace forcehet
