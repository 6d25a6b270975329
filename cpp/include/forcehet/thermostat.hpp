// Seeded random numbers and the Langevin (Ornstein-Uhlenbeck) velocity update.
//
// The generator is written out here (xoshiro256** seeded by splitmix64, normals by the
// Box-Muller transform) rather than taken from <random>, whose normal_distribution differs
// between standard libraries: the same seed gives the same trajectory on every platform.
#pragma once

#include <cmath>
#include <cstdint>

#include "forcehet/types.hpp"

namespace forcehet {

/// xoshiro256** (Blackman and Vigna 2018), 2^256 - 1 period, state from splitmix64(seed).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t z = seed;
    for (auto& s : s_) s = splitmix(z);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  /// Uniform in (0, 1): 53 random bits, never exactly 0 (log in Box-Muller).
  double uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }

  /// Standard normal deviate (Box-Muller, the second value of each pair kept for the next).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = uniform(), u2 = uniform();
    const double rho = std::sqrt(-2.0 * std::log(u1));
    const double angle = 6.283185307179586 * u2;  // 2 pi
    spare_ = rho * std::sin(angle);
    has_spare_ = true;
    return rho * std::cos(angle);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix(std::uint64_t& z) {
    std::uint64_t r = (z += 0x9e3779b97f4a7c15ULL);
    r = (r ^ (r >> 30)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31);
  }
  std::uint64_t s_[4]{};
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// The exact solution over a time dt of dv = -gamma v dt + sqrt(2 gamma T / m) dW for unit
/// masses: v <- c1 v + sqrt((1 - c1^2) T) xi, c1 = exp(-gamma dt). With T = 0 this is plain
/// viscous damping integrated exactly (the quench); with gamma = 0 it does nothing (NVE).
class Langevin {
 public:
  Langevin(double gamma, double temperature, double dt, std::uint64_t seed)
      : c1_(std::exp(-gamma * dt)),
        c2_(std::sqrt(std::max(0.0, 1.0 - c1_ * c1_) * temperature)),
        noisy_(temperature > 0.0 && gamma > 0.0),
        active_(gamma > 0.0),
        rng_(seed) {}

  bool active() const { return active_; }

  void apply(PositionsRef v) {
    if (!active_) return;
    double* p = v.data();
    const long count = 3 * static_cast<long>(v.rows());
    if (noisy_) {
      for (long q = 0; q < count; ++q) p[q] = c1_ * p[q] + c2_ * rng_.normal();
    } else {
      for (long q = 0; q < count; ++q) p[q] *= c1_;
    }
  }

 private:
  double c1_, c2_;
  bool noisy_, active_;
  Rng rng_;
};

}  // namespace forcehet
