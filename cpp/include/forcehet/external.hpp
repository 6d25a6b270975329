// External force terms of a scene: gravity along -z and a flat frictionless base. Each is a
// small struct with the interface ForceField<Pot, External> (forces.hpp) expects,
//   static constexpr bool active;
//   double add(const double* x, const double* radii, double* f, int n) const;
// (adds its forces to f, N x 3 row-major, and returns its energy), and `Externals<...>`
// composes any number of them at compile time. A scene that declares none uses NoExternal,
// so its force loop is exactly the minimisers' one.
#pragma once

#include <cmath>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "forcehet/types.hpp"

namespace forcehet {

/// Uniform gravity along -z on unit masses: V = m g z, F = -m g e_z.
///
/// g is the acceleration in units of k d0 / m (the dimensionless m g d0 / k of the issue).
struct Gravity {
  static constexpr bool active = true;
  double g = 0.0;

  double add(const double* x, const double*, double* f, int n) const {
    double e = 0.0;
    for (int p = 0; p < n; ++p) {
      e += g * x[3 * p + 2];
      f[3 * p + 2] -= g;
    }
    return e;
  }
};

/// A flat frictionless base, the plane z = z0, pushing particles up with the pair potential
/// of the scene evaluated as if the plane were a particle of zero radius: the height
/// h = z_i - z0 plays the centre distance and the particle's own radius r_i the contact
/// distance. For the harmonic potential V = k (r_i - h)^2 and F = 2 k (r_i - h) for h < r_i,
/// so a particle of weight m g rests at the overlap m g / (2 k).
///
/// A particle below the plane (h < 0) still feels the same analytic branch, which stays
/// finite and points up, so a bad start is pushed back instead of producing NaN.
template <class Pot>
struct FlatBase {
  static constexpr bool active = true;
  Pot pot{};
  double z0 = 0.0;

  double add(const double* x, const double* radii, double* f, int n) const {
    double e = 0.0;
    for (int p = 0; p < n; ++p) {
      const double h = x[3 * p + 2] - z0;
      const double r = radii[p];
      if (h >= r) continue;
      e += pot.energy(h, r);
      f[3 * p + 2] += pot.force(h, r);
    }
    return e;
  }

  /// Number of particles touching the base and the total force it exerts (units k d0).
  std::pair<long, double> load(const double* x, const double* radii, int n) const {
    long c = 0;
    double total = 0.0;
    for (int p = 0; p < n; ++p) {
      const double h = x[3 * p + 2] - z0;
      if (h >= radii[p]) continue;
      ++c;
      total += pot.force(h, radii[p]);
    }
    return {c, total};
  }
};

/// Particles held in place (LAMMPS's `fix setforce 0 0 0` on a group): their net force is set
/// to zero after every other term has added its own, so an engine that starts them at rest
/// never moves them and its force test runs over the free particles only. Their pair energy
/// stays in E: it changes only as the free particles move, so E and F remain consistent for
/// the line searches. Must be the last term of an Externals list.
struct Pinned {
  static constexpr bool active = true;
  const std::vector<int>* index = nullptr;  // particle indices, owned by the caller

  double add(const double*, const double*, double* f, int) const {
    for (const int p : *index) f[3 * p] = f[3 * p + 1] = f[3 * p + 2] = 0.0;
    return 0.0;
  }
};

/// Compile-time sum of external terms: the scene's loop calls each term's add in turn;
/// with no active term the ForceField skips the call entirely (if constexpr).
template <class... Terms>
struct Externals {
  static constexpr bool active = (false || ... || Terms::active);
  std::tuple<Terms...> terms;

  Externals() = default;
  template <class... Given, std::enable_if_t<(sizeof...(Given) > 0), int> = 0>
  explicit Externals(const Given&... t) : terms(t...) {}

  double add(const double* x, const double* radii, double* f, int n) const {
    return std::apply(
        [&](const auto&... t) {
          double e = 0.0;
          ((e += t.active ? t.add(x, radii, f, n) : 0.0), ...);
          return e;
        },
        terms);
  }
};

}  // namespace forcehet
