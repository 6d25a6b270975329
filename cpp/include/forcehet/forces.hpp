// Energy, forces and virial over a neighbour list: the one hot loop every engine shares.
//
// A ForceField is a *scene*: the pair potential (a template parameter, see potentials.hpp)
// plus any external terms (gravity, walls) the scene declares. External terms are composed at
// compile time; with the default NoExternal a periodic scene pays nothing for them.
#pragma once

#include <cmath>
#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/neighbors.hpp"
#include "forcehet/potentials.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// What one evaluation measured besides the forces.
struct Evaluation {
  double energy = 0.0;         ///< total potential energy E
  Mat3 virial = Mat3::Zero();  ///< sum over contacts of F_ij n_ij (x) r_ij  (= V sigma)
  long contacts = 0;           ///< pairs with r < d_ij (a self-image pair counts once)
  double force_sum = 0.0;      ///< sum of contact force magnitudes
  double mean_contact_force() const { return contacts ? force_sum / contacts : 0.0; }
};

/// No external field: the scene of periodic packings.
struct NoExternal {
  static constexpr bool active = false;
  /// Adds its energy to the return value and its forces to f (N x 3, row-major).
  double add(const double*, const double*, double*, int) const { return 0.0; }
};

/// Pair energy, forces and virial of positions x over the pairs of `pairs`: the plain loop,
/// kept beside the grouped one below as the simple reference the tests compare against and
/// for one-shot evaluations.
///
/// x, f: N x 3 row-major arrays; f is overwritten. Units: k, d0 (physics.md).
template <class Pot>
Evaluation pair_forces(const Pot& pot, const std::vector<Pair>& pairs, const double* x,
                       const double* radii, double* f, int n) {
  Evaluation ev;
  std::fill(f, f + 3 * static_cast<long>(n), 0.0);
  double e = 0.0, fsum = 0.0;
  double v00 = 0, v01 = 0, v02 = 0, v11 = 0, v12 = 0, v22 = 0;
  long count = 0;
  for (const Pair& p : pairs) {
    const double* xi = x + 3 * p.i;
    const double* xj = x + 3 * p.j;
    const double dx = xj[0] - xi[0] + p.shift[0];
    const double dy = xj[1] - xi[1] + p.shift[1];
    const double dz = xj[2] - xi[2] + p.shift[2];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double dij = radii[p.i] + radii[p.j];
    if (r2 >= dij * dij) continue;
    const double r = std::sqrt(r2);
    const double fm = pot.force(r, dij);
    e += pot.energy(r, dij);
    fsum += fm;
    ++count;
    const double s = fm / r;
    const double fx = s * dx, fy = s * dy, fz = s * dz;  // force on j, along n_ij
    double* fi = f + 3 * p.i;
    double* fj = f + 3 * p.j;
    fi[0] -= fx;
    fi[1] -= fy;
    fi[2] -= fz;
    fj[0] += fx;
    fj[1] += fy;
    fj[2] += fz;
    v00 += fx * dx;
    v01 += fx * dy;
    v02 += fx * dz;
    v11 += fy * dy;
    v12 += fy * dz;
    v22 += fz * dz;
  }
  ev.energy = e;
  ev.contacts = count;
  ev.force_sum = fsum;
  ev.virial << v00, v01, v02, v01, v11, v12, v02, v12, v22;
  return ev;
}

/// The same sums over a NeighborList in its grouped (CSR) form: the hot loop of every
/// engine. Forces on i accumulate in registers over i's partners; the image shift comes from
/// a small table. With Virial = false the six virial sums are skipped.
template <bool Virial = true, class Pot>
Evaluation pair_forces(const Pot& pot, const NeighborList& list, const double* x,
                       const double* radii, double* f, int n) {
  Evaluation ev;
  std::fill(f, f + 3 * static_cast<long>(n), 0.0);
  const int* first = list.first().data();
  const int* partner = list.partner().data();
  const std::uint16_t* image = list.image().data();
  const Vec3* shifts = list.shifts().data();
  double e = 0.0, fsum = 0.0;
  double v00 = 0, v01 = 0, v02 = 0, v11 = 0, v12 = 0, v22 = 0;
  long count = 0;
  for (int i = 0; i < n; ++i) {
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    const double ri = radii[i];
    double fix = 0.0, fiy = 0.0, fiz = 0.0;
    for (int k = first[i]; k < first[i + 1]; ++k) {
      const int j = partner[k];
      const Vec3& s = shifts[image[k]];
      const double dx = x[3 * j] - xi + s[0];
      const double dy = x[3 * j + 1] - yi + s[1];
      const double dz = x[3 * j + 2] - zi + s[2];
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double dij = ri + radii[j];
      if (r2 >= dij * dij) continue;
      const double r = std::sqrt(r2);
      const double fm = pot.force(r, dij);
      e += pot.energy(r, dij);
      fsum += fm;
      ++count;
      const double q = fm / r;
      const double fx = q * dx, fy = q * dy, fz = q * dz;  // force on j, along n_ij
      fix -= fx;
      fiy -= fy;
      fiz -= fz;
      f[3 * j] += fx;
      f[3 * j + 1] += fy;
      f[3 * j + 2] += fz;
      if constexpr (Virial) {
        v00 += fx * dx;
        v01 += fx * dy;
        v02 += fx * dz;
        v11 += fy * dy;
        v12 += fy * dz;
        v22 += fz * dz;
      }
    }
    f[3 * i] += fix;
    f[3 * i + 1] += fiy;
    f[3 * i + 2] += fiz;
  }
  ev.energy = e;
  ev.contacts = count;
  ev.force_sum = fsum;
  ev.virial << v00, v01, v02, v01, v11, v12, v02, v12, v22;
  return ev;
}

/// A scene the engines (minimisers, MD) act on: owns the neighbour list and evaluates
/// energy and forces on demand, rebuilding the list only when particles moved more than
/// half the skin.
template <class Pot, class External = NoExternal>
class ForceField {
 public:
  ForceField(const Pot& pot, const Eigen::VectorXd& radii, const Box& box, double skin,
             const External& external = External{})
      : pot_(pot), radii_(radii), box_(box), external_(external), list_(skin) {
    box_.validate();
  }

  /// E and forces at x (N x 3); f is overwritten. The virial is left zero here: its six
  /// running sums cost a third of the loop (measured), and engines need it only at the end.
  Evaluation compute(ConstPositionsRef x, PositionsRef f) { return evaluate<false>(x, f); }

  /// As compute, with the pair virial sum F_ij n_ij (x) r_ij filled in.
  Evaluation compute_with_virial(ConstPositionsRef x, PositionsRef f) {
    return evaluate<true>(x, f);
  }

 private:
  template <bool Virial>
  Evaluation evaluate(ConstPositionsRef x, PositionsRef f) {
    list_.update(x, radii_, box_);
    Evaluation ev = pair_forces<Virial>(pot_, list_, x.data(), radii_.data(), f.data(),
                                        static_cast<int>(x.rows()));
    if constexpr (External::active)
      ev.energy += external_.add(x.data(), radii_.data(), f.data(), static_cast<int>(x.rows()));
    ++evaluations_;
    return ev;
  }

 public:
  int size() const { return static_cast<int>(radii_.size()); }
  const Box& box() const { return box_; }
  const Eigen::VectorXd& radii() const { return radii_; }
  const Pot& potential() const { return pot_; }
  const External& external() const { return external_; }
  long evaluations() const { return evaluations_; }
  long list_builds() const { return list_.builds(); }
  const NeighborList& neighbor_list() const { return list_; }

 private:
  Pot pot_;
  Eigen::VectorXd radii_;
  Box box_;
  External external_;
  NeighborList list_;
  long evaluations_ = 0;
};

/// Largest net force |F_i| over particles of a (N x 3) force array.
inline double max_force(ConstPositionsRef f) {
  return f.rows() ? f.rowwise().norm().maxCoeff() : 0.0;
}

}  // namespace forcehet
