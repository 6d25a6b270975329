// Orthorhombic simulation box, periodic along the axes the scene asks for.
#pragma once

#include <array>
#include <cmath>

#include "forcehet/types.hpp"

namespace forcehet {

/// An orthorhombic box [0, L_x) x [0, L_y) x [0, L_z), periodic along each axis flagged.
///
/// Along a non-periodic axis the length is only a reference (for the volume of a bulk
/// region); particles may sit anywhere along it.
struct Box {
  Vec3 length{1.0, 1.0, 1.0};
  std::array<bool, 3> periodic{true, true, true};

  Box() = default;
  Box(const Vec3& L, const std::array<bool, 3>& p) : length(L), periodic(p) { validate(); }

  double volume() const { return length.prod(); }

  void validate() const {
    for (int a = 0; a < 3; ++a)
      require(std::isfinite(length[a]) && length[a] > 0.0,
              "box: every length must be finite and > 0");
  }
};

}  // namespace forcehet
