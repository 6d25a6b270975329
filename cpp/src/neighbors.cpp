#include "forcehet/neighbors.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

namespace forcehet {
namespace {

int floor_div(int a, int b) {
  int q = a / b;
  if ((a % b != 0) && ((a < 0) != (b < 0))) --q;
  return q;
}

// A self-image pair (i, i, s) and (i, i, -s) are the same interaction: keep the one whose
// integer image vector is lexicographically positive.
bool positive_image(const std::array<int, 3>& q) {
  for (int a = 0; a < 3; ++a) {
    if (q[a] > 0) return true;
    if (q[a] < 0) return false;
  }
  return false;
}

double max_radius(ConstVectorRef radii) {
  return radii.size() ? radii.maxCoeff() : 0.0;
}

}  // namespace

NeighborList::NeighborList(double skin) : skin_(skin) {
  require(std::isfinite(skin) && skin >= 0.0, "skin must be finite and >= 0");
}

double NeighborList::max_displacement(ConstPositionsRef x) const {
  if (reference_.rows() != x.rows()) return INFINITY;
  double m2 = 0.0;
  for (Eigen::Index p = 0; p < x.rows(); ++p)
    m2 = std::max(m2, (x.row(p) - reference_.row(p)).squaredNorm());
  return std::sqrt(m2);
}

bool NeighborList::update(ConstPositionsRef x, ConstVectorRef radii, const Box& box) {
  if (builds_ > 0 && max_displacement(x) <= 0.5 * skin_) return false;
  build(x, radii, box);
  return true;
}

void NeighborList::build(ConstPositionsRef x, ConstVectorRef radii, const Box& box) {
  const int n = static_cast<int>(x.rows());
  require(radii.size() == n, "radii must have one entry per particle");
  reference_ = x;
  pairs_.clear();
  ++builds_;
  if (n == 0) return;

  const double reach = 2.0 * max_radius(radii) + skin_;  // longest pair cutoff
  // Cell geometry per axis: periodic axes tile [0, L); open axes tile the occupied range.
  std::array<int, 3> nc{}, m{};
  std::array<double, 3> lo{}, width{};
  wrapped_.resize(n, 3);
  wraps_.resize(n, 3);
  for (int a = 0; a < 3; ++a) {
    double span;
    if (box.periodic[a]) {
      lo[a] = 0.0;
      span = box.length[a];
      for (int p = 0; p < n; ++p) {
        const double w = std::floor(x(p, a) / span);
        require(std::abs(w) < 1e9, "positions: a particle lies more than 1e9 box lengths away");
        wraps_(p, a) = static_cast<int>(w);
        wrapped_(p, a) = x(p, a) - span * w;
      }
    } else {
      lo[a] = x.col(a).minCoeff();
      span = std::max(x.col(a).maxCoeff() - lo[a], reach);
      for (int p = 0; p < n; ++p) {
        wraps_(p, a) = 0;
        wrapped_(p, a) = x(p, a);
      }
    }
    nc[a] = std::max(1, static_cast<int>(std::floor(span / reach)));
    width[a] = span / nc[a];
  }
  // Keep the cell count O(N): a sparse cloud in a huge box must not allocate a huge grid.
  const long max_cells = std::max<long>(64, 4L * n);
  while (static_cast<long>(nc[0]) * nc[1] * nc[2] > max_cells) {
    const int a = static_cast<int>(std::max_element(nc.begin(), nc.end()) - nc.begin());
    const double span = width[a] * nc[a];
    nc[a] = std::max(1, nc[a] / 2);
    width[a] = span / nc[a];
  }
  for (int a = 0; a < 3; ++a) m[a] = static_cast<int>(std::ceil(reach / width[a] - 1e-12));
  // A box far smaller than a diameter would need (2m+1)^3 images per particle: refuse rather
  // than run for hours.
  require(static_cast<double>(2 * m[0] + 1) * (2 * m[1] + 1) * (2 * m[2] + 1) <= 1e5,
          "box: too small for the particles (each would interact with more than 1e5 images); "
          "need box lengths of at least about a twentieth of the largest diameter");

  // Counting sort of particles into cells.
  const int ncell = nc[0] * nc[1] * nc[2];
  cell_of_.assign(n, 0);
  cell_start_.assign(ncell + 1, 0);
  cell_members_.resize(n);
  for (int p = 0; p < n; ++p) {
    int c[3];
    for (int a = 0; a < 3; ++a) {
      int ca = static_cast<int>(std::floor((wrapped_(p, a) - lo[a]) / width[a]));
      c[a] = std::min(std::max(ca, 0), nc[a] - 1);
    }
    cell_of_[p] = (c[0] * nc[1] + c[1]) * nc[2] + c[2];
    ++cell_start_[cell_of_[p] + 1];
  }
  for (int c = 0; c < ncell; ++c) cell_start_[c + 1] += cell_start_[c];
  {
    std::vector<int> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (int p = 0; p < n; ++p) cell_members_[fill[cell_of_[p]]++] = p;
  }

  // Enumerate cell offsets; along a periodic axis an offset past the edge wraps with an image
  // count q, so small boxes visit the same cell several times, each time as another image.
  for (int i = 0; i < n; ++i) {
    const int ci = cell_of_[i];
    const int c0 = ci / (nc[1] * nc[2]), c1 = (ci / nc[2]) % nc[1], c2 = ci % nc[2];
    const int cc[3] = {c0, c1, c2};
    const Vec3 xi = wrapped_.row(i);
    const double ri = radii[i];
    for (int o0 = -m[0]; o0 <= m[0]; ++o0) {
      std::array<int, 3> cell{}, q{};
      int t = cc[0] + o0;
      if (box.periodic[0]) {
        q[0] = floor_div(t, nc[0]);
        t -= q[0] * nc[0];
      } else if (t < 0 || t >= nc[0]) {
        continue;
      }
      cell[0] = t;
      for (int o1 = -m[1]; o1 <= m[1]; ++o1) {
        int u = cc[1] + o1;
        if (box.periodic[1]) {
          q[1] = floor_div(u, nc[1]);
          u -= q[1] * nc[1];
        } else if (u < 0 || u >= nc[1]) {
          continue;
        }
        cell[1] = u;
        for (int o2 = -m[2]; o2 <= m[2]; ++o2) {
          int w = cc[2] + o2;
          if (box.periodic[2]) {
            q[2] = floor_div(w, nc[2]);
            w -= q[2] * nc[2];
          } else if (w < 0 || w >= nc[2]) {
            continue;
          }
          cell[2] = w;
          const Vec3 image(q[0] * box.length[0], q[1] * box.length[1], q[2] * box.length[2]);
          const int c = (cell[0] * nc[1] + cell[1]) * nc[2] + cell[2];
          for (int s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
            const int j = cell_members_[s];
            if (j < i) continue;
            if (j == i && !positive_image(q)) continue;
            const Vec3 d = wrapped_.row(j).transpose() + image - xi;
            const double cut = ri + radii[j] + skin_;
            if (d.squaredNorm() >= cut * cut) continue;
            // Back to the unwrapped positions the caller holds: an exact multiple of L.
            Vec3 shift;
            for (int a = 0; a < 3; ++a)
              shift[a] = (q[a] - wraps_(j, a) + wraps_(i, a)) * box.length[a];
            pairs_.push_back(Pair{i, j, shift});
          }
        }
      }
    }
  }
  group_by_first(n);
}

void NeighborList::group_by_first(int n) {
  // Pairs were generated particle by particle, so they are already sorted by i.
  first_.assign(n + 1, 0);
  partner_.resize(pairs_.size());
  image_.resize(pairs_.size());
  shifts_.clear();
  std::map<std::array<double, 3>, std::uint16_t> index;
  std::uint16_t last = 0;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const Pair& p = pairs_[k];
    ++first_[p.i + 1];
    partner_[k] = p.j;
    if (!shifts_.empty() && p.shift == shifts_[last]) {  // runs of equal shifts are common
      image_[k] = last;
      continue;
    }
    const std::array<double, 3> key{p.shift[0], p.shift[1], p.shift[2]};
    auto it = index.find(key);
    if (it == index.end()) {
      if (shifts_.size() >= 65535)
        throw NumericalError("neighbour list: more than 65535 distinct image shifts");
      it = index.emplace(key, static_cast<std::uint16_t>(shifts_.size())).first;
      shifts_.push_back(p.shift);
    }
    image_[k] = last = it->second;
  }
  for (int q = 0; q < n; ++q) first_[q + 1] += first_[q];
}

std::vector<Pair> brute_force_pairs(ConstPositionsRef x, ConstVectorRef radii, const Box& box,
                                    double skin) {
  const int n = static_cast<int>(x.rows());
  std::vector<Pair> out;
  if (n == 0) return out;
  const double reach = 2.0 * max_radius(radii) + skin;
  std::array<int, 3> m{};
  for (int a = 0; a < 3; ++a)
    m[a] = box.periodic[a] ? static_cast<int>(std::ceil(reach / box.length[a])) + 1 : 0;
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      // Nearest image first, then every image around it that could be in reach.
      int base[3];
      for (int a = 0; a < 3; ++a)
        base[a] = box.periodic[a]
                      ? -static_cast<int>(std::lround((x(j, a) - x(i, a)) / box.length[a]))
                      : 0;
      for (int a = -m[0]; a <= m[0]; ++a)
        for (int b = -m[1]; b <= m[1]; ++b)
          for (int c = -m[2]; c <= m[2]; ++c) {
            const std::array<int, 3> q{base[0] + a, base[1] + b, base[2] + c};
            if (i == j && !positive_image(q)) continue;
            const Vec3 shift(q[0] * box.length[0], q[1] * box.length[1], q[2] * box.length[2]);
            const Vec3 d = (x.row(j) - x.row(i)).transpose() + shift;
            const double cut = radii[i] + radii[j] + skin;
            if (d.squaredNorm() < cut * cut) out.push_back(Pair{i, j, shift});
          }
    }
  return out;
}

}  // namespace forcehet
