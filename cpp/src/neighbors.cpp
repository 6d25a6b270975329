#include "forcehet/neighbors.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <map>

#include "forcehet/threads.hpp"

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

// The counting sorts of a build cut their items into at most this many runs, one per thread:
// each run keeps a count per key, so their memory grows with the product.
constexpr long kMaxSortRuns = 8;

// The places of a stable counting sort, counted in parallel. The items come in `runs`
// consecutive runs; count(t, counts) adds one to counts[key] for each item of run t, keys in
// [0, keys). On return start[key] is the first place of the key's items (start[keys] the
// number of items), and place[t * keys + key] that of run t's first item of the key, to be
// advanced as run t puts its items in order. Stable: the places are those of one serial pass
// over the items in order, whatever the number of runs.
template <class Count>
void stable_places(long runs, long keys, int threads, Count&& count, std::vector<int>& start,
                   std::vector<int>& place) {
  place.resize(static_cast<std::size_t>(runs * keys));
  for_tasks(runs, threads, [&](long t) {
    int* counts = place.data() + t * keys;
    std::fill(counts, counts + keys, 0);
    count(t, counts);
  });
  start.resize(static_cast<std::size_t>(keys) + 1);
  start[0] = 0;
  if (runs == 1) {
    for (long k = 0; k < keys; ++k) start[k + 1] = start[k] + place[k];
    std::copy(start.begin(), start.end() - 1, place.begin());
    return;
  }
  for_blocks(keys, threads, [&](long, long begin, long end) {
    for (long k = begin; k < end; ++k) {
      int total = 0;
      for (long t = 0; t < runs; ++t) total += place[t * keys + k];
      start[k + 1] = total;
    }
  });
  for (long k = 0; k < keys; ++k) start[k + 1] += start[k];
  for_blocks(keys, threads, [&](long, long begin, long end) {
    for (long k = begin; k < end; ++k) {
      int at = start[k];
      for (long t = 0; t < runs; ++t) {
        const int c = place[t * keys + k];
        place[t * keys + k] = at;
        at += c;
      }
    }
  });
}

// The first of `count` items in run t of `runs` equal runs.
long run_begin(long count, long runs, long t) {
  return count * t / runs;
}

}  // namespace

NeighborList::NeighborList(double skin) : skin_(skin) {
  require(std::isfinite(skin) && skin >= 0.0, "skin must be finite and >= 0");
}

double NeighborList::max_displacement(ConstPositionsRef x) const {
  if (reference_.rows() != x.rows()) return INFINITY;
  const double* a = x.data();
  const double* b = reference_.data();
  double m2 = 0.0;
  for (Eigen::Index p = 0; p < 3 * x.rows(); p += 3) {
    const double u = a[p] - b[p], v = a[p + 1] - b[p + 1], w = a[p + 2] - b[p + 2];
    m2 = std::max(m2, u * u + v * v + w * w);
  }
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
  t_ready_ = false;
  span_plan_.spans = 0;
  ++builds_;
  if (n == 0) {
    pairs_.clear();
    first_.assign(1, 0);
    unshifted_end_.clear();
    partner_.clear();
    image_.clear();
    shifts_.assign(1, Vec3::Zero());
    return;
  }

  const double reach = 2.0 * max_radius(radii) + skin_;  // longest pair cutoff
  // Cell geometry per axis: periodic axes tile [0, L); open axes tile the occupied range.
  // Cell counts are worked out in 64 bits: a sparse packing in a huge box asks for far more
  // cells per axis than an int holds, and their product overflows even 64 bits.
  std::array<std::int64_t, 3> cells{};
  std::array<int, 3> nc{}, m{};
  std::array<double, 3> lo{}, width{};
  wrapped_.resize(n, 3);
  wraps_.resize(n, 3);
  // At most max_cells cells in all, a small multiple of N: a grid of cells wider than the
  // cutoff is still a valid cell list, and the grid's memory must not grow with the volume.
  // (Also below 2^30, so that cell indices stay ints.)
  const std::int64_t max_cells =
      std::min<std::int64_t>(std::max<std::int64_t>(64, 4 * static_cast<std::int64_t>(n)), 1 << 30);
  for (int a = 0; a < 3; ++a) {
    double span;
    if (box.periodic[a]) {
      lo[a] = 0.0;
      span = box.length[a];
      std::atomic<bool> far{false};
      for_blocks(n, threads_for(n), [&](long, long begin, long end) {
        for (long p = begin; p < end; ++p) {
          const double w = std::floor(x(p, a) / span);
          if (!(std::abs(w) < 1e9)) far.store(true, std::memory_order_relaxed);
          wraps_(p, a) = static_cast<int>(std::max(-1e9, std::min(w, 1e9)));
          wrapped_(p, a) = x(p, a) - span * w;
        }
      });
      require(!far.load(), "positions: a particle lies more than 1e9 box lengths away");
    } else {
      lo[a] = x.col(a).minCoeff();
      span = std::max(x.col(a).maxCoeff() - lo[a], reach);
      for (int p = 0; p < n; ++p) {
        wraps_(p, a) = 0;
        wrapped_(p, a) = x(p, a);
      }
    }
    // Clamped in floating point before the conversion (a double beyond the integer's range
    // does not convert); more than max_cells along one axis could never be kept anyway.
    const double fit = std::floor(span / reach);
    cells[a] = fit >= static_cast<double>(max_cells)
                   ? max_cells
                   : std::max<std::int64_t>(1, static_cast<std::int64_t>(fit));
    width[a] = span / static_cast<double>(cells[a]);
  }
  // Halve the longest axis until the total fits; each count is <= max_cells, so the product
  // test by division never overflows.
  auto too_many = [&] {
    return cells[0] > max_cells / cells[1] || cells[0] * cells[1] > max_cells / cells[2];
  };
  while (too_many()) {
    const int a = static_cast<int>(std::max_element(cells.begin(), cells.end()) - cells.begin());
    const double span = width[a] * static_cast<double>(cells[a]);
    cells[a] = std::max<std::int64_t>(1, cells[a] / 2);
    width[a] = span / static_cast<double>(cells[a]);
  }
  for (int a = 0; a < 3; ++a) nc[a] = static_cast<int>(cells[a]);
  // At least one neighbour cell each way, even when the cells are so much wider than the
  // cutoff that reach / width rounds below the tolerance: pairs across a cell face (and
  // through the periodic faces) are found there.
  // Counted in double before any conversion: in a box far smaller than a diameter the reach
  // spans more cells than an int holds.
  std::array<double, 3> reach_cells{};
  for (int a = 0; a < 3; ++a) reach_cells[a] = std::max(1.0, std::ceil(reach / width[a] - 1e-12));
  // A box far smaller than a diameter would need (2m+1)^3 images per particle: refuse rather
  // than run for hours.
  require((2 * reach_cells[0] + 1) * (2 * reach_cells[1] + 1) * (2 * reach_cells[2] + 1) <= 1e5,
          "box: too small for the particles (each would interact with more than 1e5 images); "
          "need box lengths of at least about a twentieth of the largest diameter");
  for (int a = 0; a < 3; ++a) m[a] = static_cast<int>(reach_cells[a]);

  // Stable counting sort of particles into cells, in runs of particles in parallel.
  const int ncell = nc[0] * nc[1] * nc[2];
  const int threads = threads_for(n);
  cell_of_.resize(n);
  cell_members_.resize(n);
  const long cell_runs = std::min<long>({threads, kMaxSortRuns, block_count(n)});
  stable_places(
      cell_runs, ncell, threads,
      [&](long t, int* counts) {
        for (long p = run_begin(n, cell_runs, t); p < run_begin(n, cell_runs, t + 1); ++p) {
          int c[3];
          for (int a = 0; a < 3; ++a) {
            const int ca = static_cast<int>(std::floor((wrapped_(p, a) - lo[a]) / width[a]));
            c[a] = std::min(std::max(ca, 0), nc[a] - 1);
          }
          cell_of_[p] = (c[0] * nc[1] + c[1]) * nc[2] + c[2];
          ++counts[cell_of_[p]];
        }
      },
      cell_start_, sort_place_);
  for_tasks(cell_runs, threads, [&](long t) {
    int* place = sort_place_.data() + t * static_cast<long>(ncell);
    for (long p = run_begin(n, cell_runs, t); p < run_begin(n, cell_runs, t + 1); ++p)
      cell_members_[place[cell_of_[p]]++] = static_cast<int>(p);
  });
  // The members' wrapped positions and radii copied in cell order (x, y, z, r per member), so
  // that the scans below read memory front to back: half the build's time went to gathers.
  member_data_.resize(4 * static_cast<std::size_t>(n));
  for_blocks(n, threads, [&](long, long begin, long end) {
    for (long s = begin; s < end; ++s) {
      const int p = cell_members_[s];
      double* md = member_data_.data() + 4 * s;
      md[0] = wrapped_(p, 0);
      md[1] = wrapped_(p, 1);
      md[2] = wrapped_(p, 2);
      md[3] = radii[p];
    }
  });

  // Boxes of at least three cells along every periodic axis (one cell = one reach): each
  // pair of cells is visited once through a half stencil, one image each. Smaller boxes, where
  // one pair may interact through several images, take the general per-particle scan.
  bool half_stencil = true;
  for (int a = 0; a < 3; ++a) half_stencil &= m[a] == 1 && (!box.periodic[a] || nc[a] >= 3);
  if (half_stencil) {
    scan_cell_pairs(nc, box, radii);
  } else {
    scan_per_particle(nc, m, box, radii);
  }
  group_by_first(n);
}

void NeighborList::scan_per_particle(const std::array<int, 3>& nc, const std::array<int, 3>& m,
                                     const Box& box, ConstVectorRef radii) {
  const int n = static_cast<int>(radii.size());
  // Enumerate cell offsets; along a periodic axis an offset past the edge wraps with an image
  // count q, so small boxes visit the same cell several times, each time as another image.
  const double* xw = wrapped_.data();  // for i; the partners j come from member_data_
  const int* wr = wraps_.data();
  const double* rad = radii.data();
  const double L[3] = {box.length[0], box.length[1], box.length[2]};
  // Blocks of particles in parallel, each into its own list; the lists joined in block order
  // are the pairs in particle order, whatever the thread count.
  std::vector<std::vector<Pair>>& found = chunk_pairs_;
  found.resize(static_cast<std::size_t>(block_count(n)));
  for_blocks(n, threads_for(n), [&](long b, long i_begin, long i_end) {
    std::vector<Pair>& out = found[b];
    out.clear();
    for (int i = static_cast<int>(i_begin); i < i_end; ++i) {
      const int ci = cell_of_[i];
      const int cc[3] = {ci / (nc[1] * nc[2]), (ci / nc[2]) % nc[1], ci % nc[2]};
      const double xi0 = xw[3 * i], xi1 = xw[3 * i + 1], xi2 = xw[3 * i + 2];
      const double ri = rad[i] + skin_;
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
          // Along the last axis the cells of one row are contiguous in cell_members_, so the
          // offsets o2 = -m .. m are scanned as runs of adjacent cells with one image each
          // (usually one run of 2m + 1 cells): fewer, longer scans cost fewer mispredicted
          // loop exits, which dominated the build.
          const int row = (cell[0] * nc[1] + cell[1]) * nc[2];
          int run_first = -1, run_last = -1;
          auto scan = [&](int c_first, int c_last, int q2) {
            q[2] = q2;
            const bool self_ok = positive_image(q);
            const double im0 = q[0] * L[0] - xi0, im1 = q[1] * L[1] - xi1, im2 = q2 * L[2] - xi2;
            const int* wi = wr + 3 * i;
            const int end = cell_start_[row + c_last + 1];
            for (int s = cell_start_[row + c_first]; s < end; ++s) {
              const int j = cell_members_[s];
              const double* md = member_data_.data() + 4 * s;
              const double d0 = md[0] + im0, d1 = md[1] + im1, d2 = md[2] + im2;
              const double cut = ri + md[3];
              // One branch for the three tests (j >= i, a self image once, in reach).
              const bool keep = (j > i) | ((j == i) & self_ok);
              if (!(keep & (d0 * d0 + d1 * d1 + d2 * d2 < cut * cut))) continue;
              // Back to the unwrapped positions the caller holds: an exact multiple of L.
              const int* wj = wr + 3 * j;
              out.push_back(Pair{i, j,
                                 Vec3((q[0] - wj[0] + wi[0]) * L[0], (q[1] - wj[1] + wi[1]) * L[1],
                                      (q2 - wj[2] + wi[2]) * L[2])});
            }
          };
          int run_q2 = 0;
          for (int o2 = -m[2]; o2 <= m[2]; ++o2) {
            int w = cc[2] + o2, q2 = 0;
            if (box.periodic[2]) {
              q2 = floor_div(w, nc[2]);
              w -= q2 * nc[2];
            } else if (w < 0 || w >= nc[2]) {
              continue;
            }
            if (run_first >= 0 && w == run_last + 1 && q2 == run_q2) {
              run_last = w;
              continue;
            }
            if (run_first >= 0) scan(run_first, run_last, run_q2);
            run_first = run_last = w;
            run_q2 = q2;
          }
          if (run_first >= 0) scan(run_first, run_last, run_q2);
        }
      }
    }
  });
  std::size_t total = 0;
  for (const auto& part : found) total += part.size();
  pairs_.clear();
  pairs_.reserve(total);
  for (const auto& part : found) pairs_.insert(pairs_.end(), part.begin(), part.end());
  first_.assign(static_cast<std::size_t>(n) + 1, 0);  // the rows' starts
  for (const Pair& p : pairs_) ++first_[p.i + 1];
  for (int i = 0; i < n; ++i) first_[i + 1] += first_[i];
}

void NeighborList::scan_cell_pairs(const std::array<int, 3>& nc, const Box& box,
                                   ConstVectorRef radii) {
  const int n = static_cast<int>(radii.size());
  const int* wr = wraps_.data();
  const double L[3] = {box.length[0], box.length[1], box.length[2]};
  // The 13 offsets of a half stencil (lexicographically positive) plus the cell itself.
  std::vector<std::array<int, 3>> offsets{{0, 0, 0}};
  for (int o0 = -1; o0 <= 1; ++o0)
    for (int o1 = -1; o1 <= 1; ++o1)
      for (int o2 = -1; o2 <= 1; ++o2)
        if (positive_image({o0, o1, o2})) offsets.push_back({o0, o1, o2});
  // Pairs come out cell by cell, in chunks of kBlock cells in parallel, each chunk into its
  // own list (joined in chunk order: the same list on any number of threads); a counting sort
  // by first particle follows.
  const long ncell = static_cast<long>(nc[0]) * nc[1] * nc[2];
  std::vector<std::vector<Pair>>& chunks = chunk_pairs_;
  chunks.resize(static_cast<std::size_t>(block_count(ncell)));
  for_blocks(ncell, threads_for(n), [&](long chunk, long c_begin, long c_end) {
    std::vector<Pair>& found = chunks[chunk];
    found.clear();
    for (int c = static_cast<int>(c_begin); c < c_end; ++c) {
      const int c0 = c / (nc[1] * nc[2]), c1 = (c / nc[2]) % nc[1], c2 = c % nc[2];
      const int a_begin = cell_start_[c], a_end = cell_start_[c + 1];
      if (a_begin == a_end) continue;
      for (const auto& o : offsets) {
        const int t[3] = {c0 + o[0], c1 + o[1], c2 + o[2]};
        int cell[3], q[3];
        bool inside = true;
        for (int a = 0; a < 3; ++a) {
          q[a] = 0;
          cell[a] = t[a];
          if (t[a] < 0 || t[a] >= nc[a]) {
            if (!box.periodic[a]) inside = false;
            q[a] = t[a] < 0 ? -1 : 1;
            cell[a] = t[a] - q[a] * nc[a];
          }
        }
        if (!inside) continue;
        const int cb = (cell[0] * nc[1] + cell[1]) * nc[2] + cell[2];
        const double im[3] = {q[0] * L[0], q[1] * L[1], q[2] * L[2]};
        const bool same = cb == c;  // the offset (0, 0, 0): each pair of members once
        for (int sa = a_begin; sa < a_end; ++sa) {
          const double* ma = member_data_.data() + 4 * sa;
          const double ax = ma[0] - im[0], ay = ma[1] - im[1], az = ma[2] - im[2];
          const double ra = ma[3] + skin_;
          const int pa = cell_members_[sa];
          for (int sb = same ? sa + 1 : cell_start_[cb]; sb < cell_start_[cb + 1]; ++sb) {
            const double* mb = member_data_.data() + 4 * sb;
            const double d0 = mb[0] - ax, d1 = mb[1] - ay, d2 = mb[2] - az;
            const double cut = ra + mb[3];
            if (d0 * d0 + d1 * d1 + d2 * d2 >= cut * cut) continue;
            const int pb = cell_members_[sb];
            // r_ab = x_b - x_a + (q - w_b + w_a) L in the caller's unwrapped positions.
            const int* wa = wr + 3 * pa;
            const int* wb = wr + 3 * pb;
            const Vec3 shift((q[0] - wb[0] + wa[0]) * L[0], (q[1] - wb[1] + wa[1]) * L[1],
                             (q[2] - wb[2] + wa[2]) * L[2]);
            if (pa < pb)
              found.push_back(Pair{pa, pb, shift});
            else
              found.push_back(Pair{pb, pa, -shift});
          }
        }
      }
    }
  });
  // Stable counting sort by first particle (rows in index order, as the CSR form expects), in
  // runs of chunks in parallel; first_ receives the rows' starts. pairs_ is resized, not
  // cleared first: its old entries are overwritten, and the memory is not zeroed again.
  const long nchunk = static_cast<long>(chunks.size());
  const int threads = threads_for(n);
  const long runs = std::min<long>({threads, kMaxSortRuns, nchunk});
  stable_places(
      runs, n, threads,
      [&](long t, int* counts) {
        for (long c = run_begin(nchunk, runs, t); c < run_begin(nchunk, runs, t + 1); ++c)
          for (const Pair& p : chunks[c]) ++counts[p.i];
      },
      first_, sort_place_);
  pairs_.resize(static_cast<std::size_t>(first_[n]));
  for_tasks(runs, threads, [&](long t) {
    int* place = sort_place_.data() + t * static_cast<long>(n);
    for (long c = run_begin(nchunk, runs, t); c < run_begin(nchunk, runs, t + 1); ++c)
      for (const Pair& p : chunks[c]) pairs_[place[p.i]++] = p;
  });
}

void NeighborList::group_by_first(int n) {
  // The pairs are sorted by i, and first_ holds the rows' starts. Each row is laid out as its
  // zero-shift partners, then the shifted ones (two cursors per row), in blocks of rows in
  // parallel; a block numbers the distinct shifts it meets in the order it meets them, and
  // the blocks' numbers are then mapped, in block order, onto one table: the table and every
  // index are those of a single pass over the pairs in order.
  const std::size_t entries = pairs_.size();
  unshifted_end_.resize(static_cast<std::size_t>(n));
  partner_.resize(entries);
  image_.resize(entries);
  const long nb = block_count(n);
  block_shifts_.resize(static_cast<std::size_t>(nb));
  const int threads = threads_for(n);
  const Vec3 zero = Vec3::Zero();
  using Key = std::array<double, 3>;
  // Below 65535 distinct shifts in all (image_ is 16 bits, index 0 the zero shift), so below
  // that in every block.
  constexpr std::size_t kMaxShifts = 65535;
  std::atomic<bool> too_many{false};
  for_blocks(n, threads, [&](long b, long begin, long end) {
    std::vector<Vec3>& seen = block_shifts_[b];
    seen.clear();
    std::map<Key, std::uint16_t> index;
    std::uint16_t last = 0;
    for (long i = begin; i < end; ++i) {
      const int row_begin = first_[i], row_end = first_[i + 1];
      int plain = row_begin;
      for (int k = row_begin; k < row_end; ++k) plain += pairs_[k].shift == zero;
      int shifted = plain;
      unshifted_end_[i] = plain;
      plain = row_begin;
      for (int k = row_begin; k < row_end; ++k) {
        const Pair& p = pairs_[k];
        if (p.shift == zero) {
          partner_[plain] = p.j;
          image_[plain++] = 0;
          continue;
        }
        if (seen.empty() || p.shift != seen[last]) {  // runs of equal shifts are common
          auto it = index.find(Key{p.shift[0], p.shift[1], p.shift[2]});
          if (it == index.end()) {
            if (seen.size() + 1 >= kMaxShifts) {
              too_many.store(true, std::memory_order_relaxed);
              return;
            }
            it = index
                     .emplace(Key{p.shift[0], p.shift[1], p.shift[2]},
                              static_cast<std::uint16_t>(seen.size()))
                     .first;
            seen.push_back(p.shift);
          }
          last = it->second;
        }
        partner_[shifted] = p.j;
        image_[shifted++] = last;  // the block's number, mapped onto the table below
      }
    }
  });
  if (too_many.load())
    throw NumericalError("neighbour list: more than 65535 distinct image shifts");
  shifts_.assign(1, zero);  // index 0: no shift
  std::map<Key, std::uint16_t> index;
  block_table_.resize(static_cast<std::size_t>(nb));
  for (long b = 0; b < nb; ++b) {
    std::vector<std::uint16_t>& table = block_table_[b];
    table.clear();
    for (const Vec3& shift : block_shifts_[b]) {
      const Key key{shift[0], shift[1], shift[2]};
      auto it = index.find(key);
      if (it == index.end()) {
        if (shifts_.size() >= kMaxShifts)
          throw NumericalError("neighbour list: more than 65535 distinct image shifts");
        it = index.emplace(key, static_cast<std::uint16_t>(shifts_.size())).first;
        shifts_.push_back(shift);
      }
      table.push_back(it->second);
    }
  }
  for_blocks(n, threads, [&](long b, long begin, long end) {
    const std::vector<std::uint16_t>& table = block_table_[b];
    if (table.empty()) return;
    for (long i = begin; i < end; ++i)
      for (int k = unshifted_end_[i]; k < first_[i + 1]; ++k) image_[k] = table[image_[k]];
  });
}

void NeighborList::prepare_partner_index() const {
  if (t_ready_) return;
  const int n = static_cast<int>(unshifted_end_.size());
  t_first_.assign(n + 1, 0);
  for (const int j : partner_) ++t_first_[j + 1];
  for (int j = 0; j < n; ++j) t_first_[j + 1] += t_first_[j];
  t_entry_.resize(partner_.size());
  t_row_.resize(partner_.size());
  std::vector<int> fill(t_first_.begin(), t_first_.end() - 1);
  for (int i = 0; i < n; ++i)
    for (int k = first_[i]; k < first_[i + 1]; ++k) {
      const int t = fill[partner_[k]]++;
      t_entry_[t] = k;
      t_row_[t] = i;
    }
  t_ready_ = true;
}

const NeighborList::SpanPlan& NeighborList::prepare_spans(int spans) const {
  SpanPlan& plan = span_plan_;
  if (plan.spans == spans) return plan;
  const long n = static_cast<long>(unshifted_end_.size());
  const long nb = block_count(n);
  plan.spans = spans;
  plan.begin.resize(static_cast<std::size_t>(spans) + 1);
  for (int s = 0; s <= spans; ++s) plan.begin[s] = std::min(n, (nb * s / spans) * kBlock);
  // A particle is added to at once by its own span unless a row of an earlier span lists it
  // (partners follow their row: j >= i, so earlier spans are the only other writers). Each
  // span, in parallel, notes the particles of later spans its rows list; the notes are
  // applied after, and the deferred forces counted per span in parallel.
  const int threads = threads_for(n);
  plan.owner.resize(static_cast<std::size_t>(n));
  span_listed_.resize(static_cast<std::size_t>(spans));
  for_tasks(spans, threads, [&](long s) {
    for (long i = plan.begin[s]; i < plan.begin[s + 1]; ++i) plan.owner[i] = static_cast<int>(s);
    std::vector<int>& listed = span_listed_[s];
    listed.clear();
    for (long k = first_[plan.begin[s]]; k < first_[plan.begin[s + 1]]; ++k)
      if (partner_[k] >= plan.begin[s + 1]) listed.push_back(partner_[k]);
  });
  for (int s = 0; s < spans; ++s)
    for (const int j : span_listed_[s]) plan.owner[j] = -1;
  plan.deferred_first.assign(static_cast<std::size_t>(spans) + 1, 0);
  plan.inner_begin.assign(static_cast<std::size_t>(spans), 0);
  plan.inner_end.assign(static_cast<std::size_t>(spans), 0);
  for_tasks(spans, threads, [&](long s) {
    long count = 0;
    long run_begin = plan.begin[s], best_begin = 0, best_end = 0;  // runs of rows it owns
    for (long i = plan.begin[s]; i < plan.begin[s + 1]; ++i) {
      long row_count = plan.owner[i] != s;  // the row's own sum
      for (int k = first_[i]; k < first_[i + 1]; ++k) row_count += plan.owner[partner_[k]] != s;
      count += row_count;
      if (row_count > 0) {
        run_begin = i + 1;
      } else if (i + 1 - run_begin > best_end - best_begin) {
        best_begin = run_begin;
        best_end = i + 1;
      }
    }
    plan.deferred_first[s + 1] = count;
    plan.inner_begin[s] = best_begin;
    plan.inner_end[s] = best_end;
  });
  for (int s = 0; s < spans; ++s) plan.deferred_first[s + 1] += plan.deferred_first[s];
  plan.entries = static_cast<long>(partner_.size());
  return plan;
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
