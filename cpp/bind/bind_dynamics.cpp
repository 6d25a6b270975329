// Bindings of the dynamics area (filled in by its issue).
#include <pybind11/pybind11.h>

namespace forcehet::bind {
void bind_dynamics(pybind11::module_& /*m*/) {}
}  // namespace forcehet::bind
