// Bindings of the observables: contact angle histogram, g(r) pair histogram, per-particle
// stress. Each checks its arrays, then runs with the GIL released.
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "forcehet/observables.hpp"
#include "progress.hpp"

namespace forcehet::bind {

namespace {

using BoolArray = py::array_t<bool, py::array::c_style>;

std::vector<int> indices(const IntArray& a, const std::string& name) {
  if (a.ndim() != 1) throw InvalidArgument(name + " must be one-dimensional");
  return std::vector<int>(a.data(), a.data() + a.size());
}

std::vector<char> mask(const BoolArray& a, py::ssize_t n, const std::string& name) {
  if (a.ndim() != 1 || a.shape(0) != n)
    throw InvalidArgument(name + " must have shape (" + std::to_string(n) + ",)");
  return std::vector<char>(a.data(), a.data() + a.size());
}

py::array_t<long long> angles(const IntArray& i, const IntArray& j, const DoubleArray& normal,
                              const BoolArray& keep, int nbins) {
  const std::vector<int> ci = indices(i, "i"), cj = indices(j, "j");
  const auto nrm = positions_view(normal, "normal");
  const std::vector<char> k = mask(keep, keep.size(), "keep");
  const RunHooks hooks = run_hooks(py::none());  // Ctrl-C ends a long histogram
  std::vector<long long> h;
  {
    py::gil_scoped_release release;
    h = contact_angle_histogram(ci, cj, nrm, k, nbins, hooks.poll);
  }
  return to_array1(h);
}

py::array_t<long long> pair_histogram(const DoubleArray& positions, const BoolArray& keep,
                                      const DoubleArray& box, std::array<bool, 3> periodic,
                                      double r_max, int nbins) {
  const auto x = positions_view(positions, "positions");
  const std::vector<char> k = mask(keep, x.rows(), "keep");
  const Box b = make_box(box, periodic);
  std::vector<long long> h;
  {
    py::gil_scoped_release release;
    h = pair_distance_histogram(x, k, b, r_max, nbins);
  }
  return to_array1(h);
}

DoubleArray stress(const IntArray& i, const IntArray& j, const DoubleArray& force,
                   const DoubleArray& branch, const BoolArray& use, const DoubleArray& volume) {
  const std::vector<int> ci = indices(i, "i"), cj = indices(j, "j");
  const auto br = positions_view(branch, "branch");
  const auto f = vector_view(force, static_cast<py::ssize_t>(ci.size()), "force");
  const std::vector<double> fv(f.data(), f.data() + f.size());
  const std::vector<char> u = mask(use, static_cast<py::ssize_t>(ci.size()), "use");
  const auto v = vector_view(volume, -1, "volume", true);
  Eigen::Matrix<double, Eigen::Dynamic, 9, Eigen::RowMajor> s;
  {
    py::gil_scoped_release release;
    s = particle_stress(ci, cj, fv, br, u, v);
  }
  DoubleArray out({static_cast<py::ssize_t>(s.rows()), py::ssize_t{3}, py::ssize_t{3}});
  std::copy(s.data(), s.data() + s.size(), out.mutable_data());
  return out;
}

}  // namespace

void bind_observables(py::module_& m) {
  m.def("contact_angle_histogram", &angles, py::arg("i").noconvert(), py::arg("j").noconvert(),
        py::arg("normal").noconvert(), py::arg("keep").noconvert(), py::arg("nbins"),
        "Counts of the angles jik (degrees, nbins bins on [0, 180]) over kept particles i and "
        "pairs of their contacts with kept particles.");
  m.def("pair_distance_histogram", &pair_histogram, py::arg("positions").noconvert(),
        py::arg("keep").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("r_max"), py::arg("nbins"),
        "Counts of minimum-image distances r < r_max over unordered pairs of kept particles.");
  m.def("particle_stress", &stress, py::arg("i").noconvert(), py::arg("j").noconvert(),
        py::arg("force").noconvert(), py::arg("branch").noconvert(), py::arg("use").noconvert(),
        py::arg("volume").noconvert(),
        "(N, 3, 3) per-particle stress (1 / 2 v_i) sum_c F_c n_c (x) r_c over used contacts.");
}

}  // namespace forcehet::bind
