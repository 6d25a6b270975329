// Cell list + Verlet neighbour list with a skin, correct for boxes of any size.
//
// Each pair stores the periodic image it refers to as a shift vector, so that the branch
// vector from i to j is  x_j - x_i + shift  for the unwrapped positions the list was built
// from. This handles boxes shorter than twice the interaction range, where one pair interacts
// through several images (fcc with one cell: each particle touches 12 images of the other 3),
// and a particle may even touch its own images.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// One entry of a half neighbour list: each interacting (pair, image) appears once.
struct Pair {
  int i;
  int j;
  Vec3 shift;  ///< image shift: branch vector r_ij = x_j - x_i + shift
};

class NeighborList {
 public:
  /// skin: extra distance beyond contact (d_ij) kept in the list; >= 0, in units of d0.
  explicit NeighborList(double skin = 0.1);

  /// Build from scratch. Pairs with |r_ij| < r_i + r_j + skin are kept.
  void build(ConstPositionsRef x, ConstVectorRef radii, const Box& box);

  /// Rebuild if any particle moved more than skin/2 since the last build (or if never built).
  /// Returns true when it rebuilt.
  bool update(ConstPositionsRef x, ConstVectorRef radii, const Box& box);

  /// Largest displacement of any particle since the last build.
  double max_displacement(ConstPositionsRef x) const;

  /// True when the list was built for as many particles as x holds (it may still be stale).
  bool built_for(ConstPositionsRef x) const { return builds_ > 0 && reference_.rows() == x.rows(); }
  /// Positions at the last build (N x 3) and the displacement, skin / 2, that makes it stale.
  const Positions& reference() const { return reference_; }
  double max_move() const { return 0.5 * skin_; }

  const std::vector<Pair>& pairs() const { return pairs_; }

  // The same pairs grouped by their first particle (CSR), for the hot force loop:
  // partners of i are partner_[first_[i] .. first_[i+1]), with image shift
  // shifts_[image_[k]] (few distinct shifts exist, so a small table replaces 24 bytes a pair).
  // Within a row the partners with a zero shift come first, up to unshifted_end_[i];
  // shifts_[0] is the zero shift.
  const std::vector<int>& first() const { return first_; }
  const std::vector<int>& unshifted_end() const { return unshifted_end_; }
  const std::vector<int>& partner() const { return partner_; }
  const std::vector<std::uint16_t>& image() const { return image_; }
  const std::vector<Vec3>& shifts() const { return shifts_; }
  // The same entries by their second particle, for the threaded force loop: the entries k
  // with partner_[k] == j are partner_entry()[partner_first()[j] .. partner_first()[j+1]) in
  // increasing k, and partner_row() holds each one's first particle. Made on the first call
  // of prepare_partner_index() after a build (single-threaded runs never need them).
  void prepare_partner_index() const;
  const std::vector<int>& partner_first() const { return t_first_; }
  const std::vector<int>& partner_entry() const { return t_entry_; }
  const std::vector<int>& partner_row() const { return t_row_; }
  /// Scratch of one double per entry for the threaded force loop. Two evaluations over one
  /// list must not run at the same time.
  double* pair_scratch() const {
    scratch_.resize(partner_.size());
    return scratch_.data();
  }

  /// A force on one particle that the threaded loop adds after every span is done.
  struct DeferredForce {
    double f[3];
    int j;
  };
  /// The rows split into `spans` runs of whole blocks, for the threaded force loop. A span
  /// adds each force to its particle at once where the single-threaded loop's order allows:
  /// the particle is in the span and no row of an earlier span lists it. Every other force
  /// goes, in the span's row order, to its run of `deferred`, which the loop adds span by
  /// span afterwards: each particle's forces are then added in the single-threaded order.
  struct SpanPlan {
    int spans = 0;
    std::vector<long> begin;           ///< span s holds rows [begin[s], begin[s + 1])
    std::vector<int> owner;            ///< the span that adds to particle j at once, or -1
    std::vector<long> deferred_first;  ///< span s's deferred forces start here
    /// Rows [inner_begin[s], inner_end[s]) of span s (the longest such run; empty if none)
    /// add to their own particle and to every partner at once: the span owns them all, so
    /// these rows can run as the single-threaded loop's rows, without the ownership test.
    std::vector<long> inner_begin, inner_end;
    long entries = 0;  ///< entries of the list (for the share deferred)
  };
  /// The plan for `spans` spans of blocks of kBlock rows (threads.hpp), made once per build
  /// and span count; spans >= 1.
  const SpanPlan& prepare_spans(int spans) const;
  /// Scratch for a plan's deferred forces (as pair_scratch).
  DeferredForce* deferred_scratch(long size) const {
    deferred_.resize(static_cast<std::size_t>(size));
    return deferred_.data();
  }
  double skin() const { return skin_; }
  long builds() const { return builds_; }

 private:
  double skin_;
  long builds_ = 0;
  Positions reference_;  // positions at the last build
  std::vector<Pair> pairs_;
  std::vector<int> first_, unshifted_end_, partner_;
  std::vector<std::uint16_t> image_;
  std::vector<Vec3> shifts_;
  mutable bool t_ready_ = false;
  mutable std::vector<int> t_first_, t_entry_, t_row_;
  mutable std::vector<double> scratch_;
  mutable SpanPlan span_plan_;
  mutable std::vector<std::vector<int>> span_listed_;  // prepare_spans: later spans' particles
  mutable std::vector<DeferredForce> deferred_;
  // Lays the pairs (sorted by first particle, first_ holding the rows' starts) out as rows.
  void group_by_first(int n);
  // The two ways build() enumerates pairs into pairs_ (sorted by first particle).
  void scan_per_particle(const std::array<int, 3>& nc, const std::array<int, 3>& m, const Box& box,
                         ConstVectorRef radii);
  void scan_cell_pairs(const std::array<int, 3>& nc, const Box& box, ConstVectorRef radii);
  // Work arrays of the cell list, kept between builds to avoid reallocation.
  std::vector<int> cell_of_, cell_start_, cell_members_;
  std::vector<double> member_data_;  // x, y, z, radius of cell_members_[s] at 4 s
  // Each parallel chunk's pairs before they are joined, kept between builds with their
  // capacity: allocated afresh, these arrays of a few hundred kB each were returned to the
  // kernel and faulted in again at every build.
  std::vector<std::vector<Pair>> chunk_pairs_;
  std::vector<int> sort_place_;                          // the counting sorts' places per run
  std::vector<std::vector<Vec3>> block_shifts_;          // shifts in a block of rows, as met
  std::vector<std::vector<std::uint16_t>> block_table_;  // their indices in shifts_
  Positions wrapped_;
  Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> wraps_;  // floor(x / L) per axis
};

/// All (pair, image) combinations with |r_ij| < r_i + r_j + skin by direct enumeration over
/// images: the O(N^2) reference against which the cell list is tested.
std::vector<Pair> brute_force_pairs(ConstPositionsRef x, ConstVectorRef radii, const Box& box,
                                    double skin);

}  // namespace forcehet
