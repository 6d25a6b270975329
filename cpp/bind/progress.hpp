// The hooks handed to long C++ calls (minimisers, MD; RunHooks in minimize.hpp):
// - poll, about every 50 ms of wall time, with or without a callback: re-takes the GIL and
//   runs the pending signal handlers (PyErr_CheckSignals), so that Ctrl-C (KeyboardInterrupt)
//   or an exception raised by a Python-level handler (SIGTERM in a worker) stops the run and
//   propagates to Python. Only on the main thread, the one where Python runs signal handlers.
// - progress, every `progress_every` steps when a Python callable cb(dict) is given: checks
//   the signals as well, then calls cb, which returns None or True to go on, False to stop.
#pragma once

#include <pybind11/pybind11.h>

#include <string>

#include "forcehet/minimize.hpp"

namespace forcehet::bind {

inline RunHooks run_hooks(const pybind11::object& callback) {
  namespace py = pybind11;
  const auto threading = py::module_::import("threading");
  const bool main_thread =
      threading.attr("get_ident")().equal(threading.attr("main_thread")().attr("ident"));
  PollFn poll;
  if (main_thread) {
    poll = [] {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      return true;
    };
  }
  ProgressFn progress;
  if (!callback.is_none()) {
    progress = [callback](const Progress& p) -> bool {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      py::dict info;
      info["step"] = p.step;
      info["evaluations"] = p.evaluations;
      info["energy"] = p.energy;
      info["max_force"] = p.max_force;
      info["mean_contact_force"] = p.mean_contact_force;
      const py::object keep_going = callback(info);
      if (keep_going.is_none()) return true;
      if (py::isinstance<py::bool_>(keep_going) ||
          py::isinstance(keep_going, py::module_::import("numpy").attr("bool_")))
        return keep_going.cast<bool>();
      throw py::type_error("progress must return None or a bool (False stops the run), got " +
                           std::string(py::repr(keep_going)) + " of type " +
                           std::string(py::str(py::type::handle_of(keep_going).attr("__name__"))));
    };
  }
  return RunHooks(std::move(progress), std::move(poll));
}

}  // namespace forcehet::bind
