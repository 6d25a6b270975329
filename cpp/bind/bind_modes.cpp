// Bindings of the modes area: the sparse Hessian (as CSR arrays) and its lowest modes.
#include <pybind11/stl.h>

#include <chrono>

#include "arrays.hpp"
#include "forcehet/hessian.hpp"
#include "forcehet/modes.hpp"

namespace forcehet::bind {

namespace {

using Int32Array = py::array_t<int, py::array::c_style>;

py::dict hessian(const DoubleArray& positions, const DoubleArray& radii, const DoubleArray& box,
                 std::array<bool, 3> periodic, const std::string& potential, double k,
                 bool remove_rattlers) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  Hessian h;
  double seconds = 0.0;
  {
    py::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    h = build_hessian(x, r, b, kind, k, remove_rattlers);
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  // The matrix is symmetric: its CSC arrays are its CSR arrays.
  const SparseMatrix& m = h.matrix;
  const auto nnz = static_cast<py::ssize_t>(m.nonZeros());
  Int32Array indptr(m.outerSize() + 1), indices(nnz);
  DoubleArray data(nnz);
  std::copy(m.outerIndexPtr(), m.outerIndexPtr() + m.outerSize() + 1, indptr.mutable_data());
  std::copy(m.innerIndexPtr(), m.innerIndexPtr() + nnz, indices.mutable_data());
  std::copy(m.valuePtr(), m.valuePtr() + nnz, data.mutable_data());
  py::dict out;
  out["indptr"] = indptr;
  out["indices"] = indices;
  out["data"] = data;
  out["dim"] = m.rows();
  out["kept"] = to_array1(std::vector<long long>(h.kept.begin(), h.kept.end()));
  out["contacts"] = h.contacts;
  out["self_contacts"] = h.self_contacts;
  out["seconds"] = seconds;
  return out;
}

/// A symmetric matrix given by CSR arrays (equal to its CSC arrays), checked and copied.
SparseMatrix from_csr(const Int32Array& indptr, const Int32Array& indices, const DoubleArray& data,
                      long dim) {
  if (dim < 1) throw InvalidArgument("the matrix dimension must be >= 1");
  if (indptr.ndim() != 1 || indptr.shape(0) != dim + 1)
    throw InvalidArgument("indptr must have shape (dim + 1,)");
  if (indices.ndim() != 1 || data.ndim() != 1 || indices.shape(0) != data.shape(0))
    throw InvalidArgument("indices and data must be one-dimensional of equal length");
  check_finite(data.data(), data.size(), "data");
  const int* p = indptr.data();
  const int* ix = indices.data();
  if (p[0] != 0 || p[dim] != indices.shape(0))
    throw InvalidArgument("indptr must start at 0 and end at the number of entries");
  for (long c = 0; c < dim; ++c) {
    if (p[c + 1] < p[c]) throw InvalidArgument("indptr must be non-decreasing");
    for (int q = p[c]; q < p[c + 1]; ++q) {
      if (ix[q] < 0 || ix[q] >= dim) throw InvalidArgument("indices must lie in [0, dim)");
      if (q > p[c] && ix[q] <= ix[q - 1])
        throw InvalidArgument("indices must be sorted and unique within each row");
    }
  }
  const Eigen::Map<const SparseMatrix> view(dim, dim, data.shape(0), p, ix, data.data());
  return SparseMatrix(view);
}

Factorization factorization_kind(const std::string& name) {
  if (name == "ldlt") return Factorization::ldlt;
  if (name == "cholmod") return Factorization::cholmod;
  throw InvalidArgument("factorization must be 'ldlt' or 'cholmod', got '" + name + "'");
}

py::dict lowest_modes_csr(const Int32Array& indptr, const Int32Array& indices,
                          const DoubleArray& data, long dim, int nev, int ncv, double sigma,
                          int maxit, double tol, const std::string& factorization,
                          const std::string& ordering, bool deflate_translations,
                          unsigned long long seed, bool eigenvectors) {
  const SparseMatrix H = from_csr(indptr, indices, data, dim);
  ModesOptions o;
  o.nev = nev;
  o.ncv = ncv;
  o.sigma = sigma;
  o.maxit = maxit;
  o.tol = tol;
  o.factorization = factorization_kind(factorization);
  if (ordering != "amd" && ordering != "metis")
    throw InvalidArgument("ordering must be 'amd' or 'metis', got '" + ordering + "'");
  o.ordering = ordering == "metis" ? Ordering::metis : Ordering::amd;
  o.deflate_translations = deflate_translations;
  o.seed = seed;
  ModesResult r;
  {
    py::gil_scoped_release release;
    r = lowest_modes(H, o);
  }
  py::dict out;
  out["eigenvalues"] = to_array1(
      std::vector<double>(r.eigenvalues.data(), r.eigenvalues.data() + r.eigenvalues.size()));
  out["participation"] = to_array1(
      std::vector<double>(r.participation.data(), r.participation.data() + r.participation.size()));
  out["residual"] =
      to_array1(std::vector<double>(r.residual.data(), r.residual.data() + r.residual.size()));
  if (eigenvectors) out["eigenvectors"] = to_array(r.eigenvectors);
  out["sigma"] = r.sigma;
  out["ncv"] = r.ncv;
  out["iterations"] = r.iterations;
  out["operations"] = r.operations;
  out["factor_seconds"] = r.factor_seconds;
  out["solve_seconds"] = r.solve_seconds;
  out["factor_cpu_seconds"] = r.factor_cpu_seconds;
  out["solve_cpu_seconds"] = r.solve_cpu_seconds;
  out["factor_nonzeros"] = r.factor_nonzeros;
  out["factorization"] = r.factorization;
  out["seed"] = seed;
  return out;
}

}  // namespace

void bind_modes(py::module_& m) {
  m.def("hessian", &hessian, py::arg("positions").noconvert(), py::arg("radii").noconvert(),
        py::arg("box").noconvert(), py::arg("periodic"), py::arg("potential") = "harmonic",
        py::arg("k") = 1.0, py::arg("remove_rattlers") = true,
        "Sparse Hessian (unit masses) as CSR arrays indptr, indices (int32), data, with dim, "
        "kept (original indices of the rows' particles), contacts, self_contacts, seconds.");
  m.def("lowest_modes_csr", &lowest_modes_csr, py::arg("indptr").noconvert(),
        py::arg("indices").noconvert(), py::arg("data").noconvert(), py::arg("dim"), py::arg("nev"),
        py::arg("ncv") = 0, py::arg("sigma") = 0.0, py::arg("maxit") = 1000, py::arg("tol") = 1e-10,
        py::arg("factorization") = "ldlt", py::arg("ordering") = "amd",
        py::arg("deflate_translations") = true, py::arg("seed") = 12345ULL,
        py::arg("eigenvectors") = false,
        "Lowest nev eigenpairs of a symmetric CSR matrix by shift-invert Lanczos (Spectra) "
        "with the 3 translations deflated: eigenvalues (ascending), participation, residual, "
        "eigenvectors (dim, nev) when asked, timings and factor size.");
  m.def("blas_vendor", &blas_vendor, "The BLAS under CHOLMOD: 'openblas', 'other ...', 'none'.");
}

}  // namespace forcehet::bind
