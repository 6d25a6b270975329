// The progress hook handed to long C++ calls: it re-takes the GIL only every
// `progress_every` steps, raises KeyboardInterrupt on Ctrl-C, and forwards to an optional
// Python callable cb(dict) that may return False to stop the run.
#pragma once

#include <pybind11/pybind11.h>

#include "forcehet/minimize.hpp"

namespace forcehet::bind {

inline ProgressFn progress_hook(const pybind11::object& callback) {
  namespace py = pybind11;
  return [callback](const Progress& p) -> bool {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (callback.is_none()) return true;
    py::dict info;
    info["step"] = p.step;
    info["evaluations"] = p.evaluations;
    info["energy"] = p.energy;
    info["max_force"] = p.max_force;
    info["mean_contact_force"] = p.mean_contact_force;
    py::object keep_going = callback(info);
    return keep_going.is_none() || keep_going.cast<bool>();
  };
}

}  // namespace forcehet::bind
