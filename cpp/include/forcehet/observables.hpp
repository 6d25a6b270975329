// Loops over contacts and pairs behind forcehet.analysis: the three-particle contact angle
// histogram, the pair-distance histogram of g(r) and the per-particle stress. Each is one
// call over the whole configuration (physics.md, "Observables").
#pragma once

#include <functional>
#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// Histogram of the angles jik (degrees) over every particle i with keep[i] != 0 and every
/// unordered pair (j, k) of i's contacts with both j and k kept (contacts between kept
/// particles only: the backbone once rattlers are dropped).
///
/// ci, cj: contact end indices (C); normal: (C x 3) unit vectors from i to j. The angle of a
/// pair is acos(u . v), u and v the unit vectors from i towards j and k; bins of width
/// 180 / nbins on [0, 180], an angle of exactly 180 going into the last bin.
/// Returns nbins counts; their sum is sum_i z_i (z_i - 1) / 2 over kept particles.
/// The work grows as z_i^2, so for particles with vast contact numbers (spheres larger than
/// their box touch thousands of images) it can take minutes: `poll`, if given, is called
/// between rows of a particle's pairs, about every kAnglePollPairs pairs, and may throw to
/// end the call (the bindings check for signals there).
std::vector<long long> contact_angle_histogram(const std::vector<int>& ci,
                                               const std::vector<int>& cj, ConstPositionsRef normal,
                                               const std::vector<char>& keep, int nbins,
                                               const std::function<bool()>& poll = {});

/// Pairs of contact_angle_histogram between two calls of its poll: a small fraction of a
/// second of work, so that a signal is seen at once.
inline constexpr long long kAnglePollPairs = 1LL << 22;

/// Histogram of centre distances r < r_max over unordered pairs (i < j) of particles with
/// keep != 0, minimum image in a fully periodic box; bins of width r_max / nbins on
/// [0, r_max). Requires r_max <= min(L) / 2 so that each pair has one image inside r_max.
std::vector<long long> pair_distance_histogram(ConstPositionsRef x, const std::vector<char>& keep,
                                               const Box& box, double r_max, int nbins);

/// Per-particle stress: sigma_i = (1 / (2 v_i)) sum_{contacts c of i} F_c n_c (x) r_c, over
/// the contacts with use[c] != 0 (each contributes half to each end). Returns (N x 9)
/// row-major 3x3 tensors, units k / d0 for volumes v_i in d0^3 (positive in compression).
Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> particle_stress(
    const std::vector<int>& ci, const std::vector<int>& cj, const std::vector<double>& force,
    ConstPositionsRef branch, const std::vector<char>& use, ConstVectorRef volume);

}  // namespace forcehet
