// Bindings of the contact network: contacts, coordination and rattlers.
#include <pybind11/stl.h>

#include <limits>

#include "arrays.hpp"
#include "forcehet/contacts.hpp"

namespace forcehet::bind {

namespace {

py::dict contacts(const DoubleArray& positions, const DoubleArray& radii, const DoubleArray& box,
                  std::array<bool, 3> periodic, const std::string& potential, double k) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  ContactList c;
  {
    py::gil_scoped_release release;
    c = find_contacts(x, r, b, kind, k);
  }
  py::dict out;
  std::vector<long long> i(c.i.begin(), c.i.end()), j(c.j.begin(), c.j.end());
  out["i"] = to_array1(i);
  out["j"] = to_array1(j);
  out["force"] = to_array1(c.force);
  out["overlap"] = to_array1(c.overlap);
  out["distance"] = to_array1(c.distance);
  out["contact_distance"] = to_array1(c.contact_distance);
  out["normal"] = to_array(c.normal);
  out["branch"] = to_array(c.branch);
  return out;
}

std::vector<int> to_int(const IntArray& a, const std::string& name) {
  if (a.ndim() != 1) throw InvalidArgument(name + " must be one-dimensional");
  // Narrowing to int must not wrap an out-of-range index onto a valid one.
  for (py::ssize_t q = 0; q < a.size(); ++q)
    if (a.data()[q] < 0 || a.data()[q] > std::numeric_limits<int>::max())
      throw InvalidArgument(name + ": contact indices must lie in [0, n)");
  std::vector<int> v(a.data(), a.data() + a.size());
  return v;
}

py::array_t<bool> rattlers(const IntArray& i, const IntArray& j, int n, int min_contacts) {
  if (n < 0) throw InvalidArgument("n must be >= 0");
  if (min_contacts < 0) throw InvalidArgument("min_contacts must be >= 0");
  const std::vector<int> ci = to_int(i, "i"), cj = to_int(j, "j");
  std::vector<char> mask;
  {
    py::gil_scoped_release release;
    mask = find_rattlers(ci, cj, n, min_contacts);
  }
  py::array_t<bool> out(n);
  for (int p = 0; p < n; ++p) out.mutable_data()[p] = mask[p] != 0;
  return out;
}

py::array_t<long long> coordination_numbers(const IntArray& i, const IntArray& j, int n) {
  if (n < 0) throw InvalidArgument("n must be >= 0");
  const std::vector<int> ci = to_int(i, "i"), cj = to_int(j, "j");
  for (std::size_t q = 0; q < ci.size(); ++q)
    if (ci[q] < 0 || ci[q] >= n || cj[q] < 0 || cj[q] >= n)
      throw InvalidArgument("contact indices must lie in [0, n)");
  const std::vector<int> z = coordination(ci, cj, n);
  return to_array1(std::vector<long long>(z.begin(), z.end()));
}

}  // namespace

void bind_contacts(py::module_& m) {
  m.def("contacts", &contacts, py::arg("positions").noconvert(), py::arg("radii").noconvert(),
        py::arg("box").noconvert(), py::arg("periodic"), py::arg("potential") = "harmonic",
        py::arg("k") = 1.0,
        "Every contact (r < d_ij): i, j, force, overlap, distance, contact_distance, "
        "normal (C, 3), branch (C, 3).");
  m.def("rattlers", &rattlers, py::arg("i").noconvert(), py::arg("j").noconvert(), py::arg("n"),
        py::arg("min_contacts") = 4,
        "Rattler mask: particles left with fewer than min_contacts after iterative removal.");
  m.def("coordination", &coordination_numbers, py::arg("i").noconvert(), py::arg("j").noconvert(),
        py::arg("n"), "Contacts per particle.");
}

}  // namespace forcehet::bind
