// forcehet._core: joins the bindings of each area. Each bind_<area>.cpp defines one
// bind_<area>(module) function; this file is the only place that lists them.
#include <pybind11/pybind11.h>

#include "forcehet/potentials.hpp"
#include "forcehet/types.hpp"

namespace py = pybind11;

namespace forcehet::bind {
void bind_engine(py::module_& m);
void bind_contacts(py::module_& m);
void bind_observables(py::module_& m);
void bind_modes(py::module_& m);
void bind_dynamics(py::module_& m);
void bind_threads(py::module_& m);
}  // namespace forcehet::bind

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "forcehet compute core (C++17). Arrays: float64, C order; lengths in d0, forces in k d0.";
  m.attr("__version__") = FORCEHET_VERSION;
#ifdef FORCEHET_HAVE_CHOLMOD
  m.attr("have_cholmod") = true;
#else
  m.attr("have_cholmod") = false;
#endif
  {
    // The names of forcehet::PairPotentials, in list order: what `potential` may be.
    py::tuple names(forcehet::potential_names.size());
    for (std::size_t i = 0; i < forcehet::potential_names.size(); ++i)
      names[i] = py::str(forcehet::potential_names[i]);
    m.attr("potentials") = names;
  }
  py::register_exception<forcehet::InvalidArgument>(m, "InvalidArgument", PyExc_ValueError);
  py::register_exception<forcehet::NumericalError>(m, "NumericalError", PyExc_RuntimeError);
  forcehet::bind::bind_engine(m);
  forcehet::bind::bind_contacts(m);
  forcehet::bind::bind_observables(m);
  forcehet::bind::bind_modes(m);
  forcehet::bind::bind_dynamics(m);
  forcehet::bind::bind_threads(m);
}
