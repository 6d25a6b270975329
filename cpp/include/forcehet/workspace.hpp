// Work arrays of an engine (N x 3 each) in one buffer, each starting a different quarter page
// past a page boundary.
//
// Why: malloc places large arrays alike modulo 4 KiB (each on fresh pages, the same few bytes
// in), and then the CPU takes loads from one array for loads of a pending store to another
// (4K aliasing). FIRE's time on the core benchmark's packing varied by 20% (0.53 to 0.64 s)
// with where its arrays had landed; with its x, F and v staggered, by 5%.
#pragma once

#include <cstdint>
#include <vector>

#include "forcehet/types.hpp"

namespace forcehet {

class Workspace {
 public:
  /// `count` arrays of n x 3 doubles, zeroed.
  Workspace(int n, int count) : n_(n) {
    const long m = 3L * n;
    slot_ = (m + kPage - 1) / kPage * kPage + kPage / 4;  // whole pages + a quarter page
    buffer_.assign(count * slot_ + kPage, 0.0);
    const auto offset = (reinterpret_cast<std::uintptr_t>(buffer_.data()) / sizeof(double)) % kPage;
    base_ = buffer_.data() + (kPage - offset) % kPage;  // page aligned
  }
  /// The k-th array, as an N x 3 row-major map (binds to PositionsRef without a copy).
  Eigen::Map<Positions> array(int k) { return Eigen::Map<Positions>(base_ + k * slot_, n_, 3); }

 private:
  static constexpr long kPage = 4096 / sizeof(double);  // doubles per 4 KiB page
  int n_;
  long slot_ = 0;
  std::vector<double> buffer_;
  double* base_ = nullptr;
};

}  // namespace forcehet
