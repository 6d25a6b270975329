// Bindings of the thread count of the core's loops (threads.hpp).
#include <pybind11/pybind11.h>

#include <string>

#include "forcehet/threads.hpp"
#include "forcehet/types.hpp"

namespace py = pybind11;

namespace forcehet::bind {

void bind_threads(py::module_& m) {
  m.def(
      "set_num_threads",
      [](int n) {
        if (n < 0 || n > kMaxThreads)
          throw InvalidArgument("n must be in [0, " + std::to_string(kMaxThreads) +
                                "] (0: the default), got " + std::to_string(n));
        set_num_threads(n);
      },
      py::arg("n"),
      "Threads of the core's loops (n >= 1), or 0 for the default (OMP_NUM_THREADS, else the "
      "cores this process may use).");
  m.def("get_num_threads", &num_threads, "Threads the core's loops use now.");
  m.def("num_threads_set", &num_threads_set,
        "Whether set_num_threads chose the count (rather than the default).");
  m.attr("thread_block") = kBlock;
}

}  // namespace forcehet::bind
