// The scene of a call at the Python boundary: gravity along -z and a flat base, checked once,
// and the ForceField type that carries exactly the external terms the scene declares (none:
// ForceField<Pot>, the minimisers' own type, so a periodic scene pays nothing for them).
#pragma once

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "forcehet/external.hpp"
#include "forcehet/forces.hpp"

namespace forcehet::bind {

/// The external terms of a call: gravity g >= 0 (units k d0 / m), an optional base and the
/// particles held in place (indices, empty for none).
struct Scene {
  double gravity = 0.0;
  bool has_base = false;
  double base_z = 0.0;
  std::vector<int> pinned;

  bool external() const { return has_base || !pinned.empty(); }  // gravity needs a base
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

/// Sets the scene's pinned particles from an optional (N,) bool mask; an error names the
/// parameter.
inline void set_pinned(Scene& s, const py::object& pinned, Eigen::Index n) {
  if (pinned.is_none()) return;
  const std::string want =
      "pinned must be None or a bool array of shape (N,) = (" + std::to_string(n) + ",)";
  // The dtype is checked, not converted: an index array read as a mask would pin others.
  if (!py::isinstance<py::array_t<bool>>(pinned)) throw InvalidArgument(want);
  const auto mask = py::array_t<bool, py::array::c_style>::ensure(pinned);
  if (!mask || mask.ndim() != 1 || mask.shape(0) != n) throw InvalidArgument(want);
  const bool* m = mask.data();
  for (Eigen::Index p = 0; p < n; ++p)
    if (m[p]) s.pinned.push_back(static_cast<int>(p));
}

namespace detail {
/// fn(ff) with the given terms, and the pinned particles after them when there are any
/// (compiled only for the engines that take them: Pinnable).
template <bool Pinnable, class Pot, class Fn, class... Terms>
auto with_terms(const Pot& pot, const Eigen::VectorXd& radii, const Box& box, double skin,
                const Scene& s, Fn&& fn, const Terms&... terms) {
  if constexpr (Pinnable) {
    if (!s.pinned.empty()) {
      using All = Externals<Terms..., Pinned>;
      ForceField<Pot, All> ff(pot, radii, box, skin, All(terms..., Pinned{&s.pinned}));
      return fn(ff);
    }
  }
  if constexpr (sizeof...(Terms) == 0) {
    ForceField ff(pot, radii, box, skin);
    return fn(ff);
  } else {
    using All = Externals<Terms...>;
    ForceField<Pot, All> ff(pot, radii, box, skin, All(terms...));
    return fn(ff);
  }
}
}  // namespace detail

/// fn(ff) with the ForceField of the scene: ForceField<Pot> without external terms, else
/// with the base, with gravity when g > 0, and (Pinnable) with the pinned particles last.
template <bool Pinnable = false, class Pot, class Fn>
auto with_scene(const Pot& pot, const Eigen::VectorXd& radii, const Box& box, double skin,
                const Scene& s, Fn&& fn) {
  if (!s.has_base) return detail::with_terms<Pinnable>(pot, radii, box, skin, s, fn);
  const FlatBase<Pot> base{pot, s.base_z};
  if (s.gravity > 0.0)
    return detail::with_terms<Pinnable>(pot, radii, box, skin, s, fn, Gravity{s.gravity}, base);
  return detail::with_terms<Pinnable>(pot, radii, box, skin, s, fn, base);
}

}  // namespace forcehet::bind
