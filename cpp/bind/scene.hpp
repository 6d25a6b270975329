// The scene of a call at the Python boundary: gravity along -z and a flat base, checked once,
// and the ForceField type that carries exactly the external terms the scene declares (none:
// ForceField<Pot>, the minimisers' own type, so a periodic scene pays nothing for them).
#pragma once

#include <cmath>
#include <utility>

#include "arrays.hpp"
#include "forcehet/external.hpp"
#include "forcehet/forces.hpp"

namespace forcehet::bind {

/// The external terms of a call: gravity g >= 0 (units k d0 / m) and an optional base.
struct Scene {
  double gravity = 0.0;
  bool has_base = false;
  double base_z = 0.0;

  bool external() const { return has_base; }  // gravity needs a base (checked)
};

/// Checks gravity and base_z (None or a finite height) against the box; every error names
/// the parameter.
inline Scene make_scene(const Box& b, double gravity, const py::object& base) {
  if (!(std::isfinite(gravity) && gravity >= 0.0))
    throw InvalidArgument("gravity must be finite and >= 0");
  if (gravity > 0.0 && base.is_none())
    throw InvalidArgument("gravity > 0 needs a base (base_z): without one the packing falls");
  if ((gravity > 0.0 || !base.is_none()) && b.periodic[2])
    throw InvalidArgument("gravity and base need z open: periodic must be (True, True, False)");
  Scene s;
  s.gravity = gravity;
  s.has_base = !base.is_none();
  s.base_z = s.has_base ? base.cast<double>() : 0.0;
  if (s.has_base && !std::isfinite(s.base_z)) throw InvalidArgument("base_z must be finite");
  return s;
}

/// fn(ff) with the ForceField of the scene: ForceField<Pot> without external terms, else
/// with the base, and with gravity when g > 0.
template <class Pot, class Fn>
auto with_scene(const Pot& pot, const Eigen::VectorXd& radii, const Box& box, double skin,
                const Scene& s, Fn&& fn) {
  if (!s.has_base) {
    ForceField ff(pot, radii, box, skin);
    return fn(ff);
  }
  const FlatBase<Pot> base{pot, s.base_z};
  if (s.gravity > 0.0) {
    using Terms = Externals<Gravity, FlatBase<Pot>>;
    ForceField<Pot, Terms> ff(pot, radii, box, skin, Terms(Gravity{s.gravity}, base));
    return fn(ff);
  }
  using Terms = Externals<FlatBase<Pot>>;
  ForceField<Pot, Terms> ff(pot, radii, box, skin, Terms(base));
  return fn(ff);
}

}  // namespace forcehet::bind
