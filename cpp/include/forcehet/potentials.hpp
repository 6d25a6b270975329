// Pair potentials, one small evaluator struct each (the HOOMD-blue pattern): the generic pair
// loop in forces.hpp is templated on the evaluator, so adding a potential is adding a struct.
//
// Every evaluator is a function of the centre distance r and the contact distance
// d = r_i + r_j, and is zero for r >= d. It provides
//   energy(r, d)    V(r)
//   force(r, d)     -dV/dr   (> 0: repulsive)
//   stiffness(r, d) d2V/dr2
// energy and force are templates over the number type, so that the pair loop can evaluate two
// pairs at once (lanes.hpp); write them with lane_sqrt rather than std::sqrt.
#pragma once

#include <cmath>

#include "forcehet/lanes.hpp"

namespace forcehet {

/// V(r) = k (d - r)^2 for r < d (physics.md: no factor 1/2), so F = 2 k (d - r), V'' = 2 k.
struct Harmonic {
  double k = 1.0;
  template <class T>
  T energy(T r, T d) const {
    const T h = d - r;
    return k * h * h;
  }
  template <class T>
  T force(T r, T d) const {
    return 2.0 * k * (d - r);
  }
  double stiffness(double, double) const { return 2.0 * k; }
};

/// Hertzian contact V(r) = k (d - r)^{5/2} for r < d.
struct Hertzian {
  double k = 1.0;
  template <class T>
  T energy(T r, T d) const {
    const T h = d - r;
    return k * h * h * lane_sqrt(h);
  }
  template <class T>
  T force(T r, T d) const {
    const T h = d - r;
    return 2.5 * k * h * lane_sqrt(h);
  }
  double stiffness(double r, double d) const { return 3.75 * k * std::sqrt(d - r); }
};

enum class PotentialKind { harmonic, hertzian };

/// Call f(evaluator) with the evaluator struct that `kind` names, so that run-time choice
/// (from Python) still reaches a loop compiled for that one potential.
template <class F>
decltype(auto) with_potential(PotentialKind kind, double k, F&& f) {
  switch (kind) {
    case PotentialKind::hertzian:
      return f(Hertzian{k});
    case PotentialKind::harmonic:
    default:
      return f(Harmonic{k});
  }
}

}  // namespace forcehet
