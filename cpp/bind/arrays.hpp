// Checks at the Python boundary: shapes, dtypes and finiteness of NumPy arrays, and the
// zero-copy views (Eigen::Map / Ref) the core works on. Only the bindings include pybind11.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cmath>
#include <sstream>
#include <string>

#include "forcehet/box.hpp"
#include "forcehet/potentials.hpp"
#include "forcehet/types.hpp"

namespace forcehet::bind {

namespace py = pybind11;

/// C-contiguous float64 array; the bindings take these with py::arg().noconvert() semantics
/// checked here, so that no silent copy or cast happens.
using DoubleArray = py::array_t<double, py::array::c_style>;
using IntArray = py::array_t<long long, py::array::c_style>;

inline void check_finite(const double* p, py::ssize_t count, const std::string& name) {
  for (py::ssize_t q = 0; q < count; ++q)
    if (!std::isfinite(p[q])) throw InvalidArgument(name + " must be finite (found NaN or inf)");
}

/// View an (N, 3) float64 array as Positions without copying.
inline Eigen::Map<const Positions> positions_view(const DoubleArray& a, const std::string& name) {
  if (a.ndim() != 2 || a.shape(1) != 3) throw InvalidArgument(name + " must have shape (N, 3)");
  check_finite(a.data(), a.size(), name);
  return Eigen::Map<const Positions>(a.data(), a.shape(0), 3);
}

/// View an (N,) float64 array without copying; optionally require every entry > 0.
inline Eigen::Map<const Eigen::VectorXd> vector_view(const DoubleArray& a, py::ssize_t n,
                                                     const std::string& name,
                                                     bool positive = false) {
  if (a.ndim() != 1 || (n >= 0 && a.shape(0) != n))
    throw InvalidArgument(name + " must have shape (N,) with N = " + std::to_string(n));
  check_finite(a.data(), a.size(), name);
  if (positive)
    for (py::ssize_t q = 0; q < a.size(); ++q)
      if (!(a.data()[q] > 0.0)) throw InvalidArgument(name + " must be > 0 everywhere");
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

inline Box make_box(const DoubleArray& lengths, const std::array<bool, 3>& periodic) {
  if (lengths.ndim() != 1 || lengths.shape(0) != 3)
    throw InvalidArgument("box must have shape (3,)");
  const double* L = lengths.data();
  for (int a = 0; a < 3; ++a)
    if (!(std::isfinite(L[a]) && L[a] > 0.0))
      throw InvalidArgument("box lengths must be finite and > 0");
  return Box(Vec3(L[0], L[1], L[2]), periodic);
}

/// k is refused outside [1e-100, 1e100]: energies go as k overlap^2 and forces as k overlap,
/// and beyond that range they underflow or overflow for overlaps the packings have (at
/// k = 1e-300 the largest force of a packing rounds to 0).
inline constexpr double kStiffnessMin = 1e-100, kStiffnessMax = 1e100;
inline void check_stiffness(double k) {
  if (!(std::isfinite(k) && k >= kStiffnessMin && k <= kStiffnessMax)) {
    std::ostringstream got;
    got << k;
    throw InvalidArgument(
        "k must be in [1e-100, 1e+100] (energies and forces under- or "
        "overflow beyond), got " +
        got.str());
  }
}

/// A new (rows, 3) float64 array owned by Python, filled from an Eigen row-major matrix.
template <class M>
DoubleArray to_array(const M& m) {
  DoubleArray out({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      out.mutable_data(), m.rows(), m.cols()) = m;
  return out;
}

template <class T>
py::array_t<T> to_array1(const std::vector<T>& v) {
  py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

/// The fields every run result shares (MinimizeResult, MdResult), as dict entries: one place
/// that names them for Python (minimize.make_result and dynamics read these keys).
template <class Result>
void put_run_summary(py::dict& out, const Result& res) {
  out["converged"] = res.converged;
  out["stopped_by"] = res.stopped_by;
  out["steps"] = res.steps;
  out["evaluations"] = res.evaluations;
  out["list_builds"] = res.list_builds;
  out["energy"] = res.energy;
  out["max_force"] = res.max_force;
  out["mean_contact_force"] = res.mean_contact_force;
  out["contacts"] = res.contacts;
  out["virial"] = to_array(res.virial);
  out["wall_time"] = res.wall_time;
}

}  // namespace forcehet::bind
