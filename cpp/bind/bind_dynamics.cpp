// Bindings of the dynamics: one MD run (NVE, damped quench or Langevin, with or without
// gravity and a flat base) per call, GIL released, progress through progress.hpp.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <chrono>

#include "arrays.hpp"
#include "forcehet/external.hpp"
#include "forcehet/forces.hpp"
#include "forcehet/integrate.hpp"
#include "progress.hpp"
#include "scene.hpp"

namespace forcehet::bind {

namespace {

py::dict md_run(const DoubleArray& positions, const DoubleArray& velocities,
                const DoubleArray& radii, const DoubleArray& box, std::array<bool, 3> periodic,
                const std::string& potential, double k, const MdParams& params, double gravity,
                const py::object& base_z, double skin, const py::object& progress) {
  const auto x0 = positions_view(positions, "positions");
  const auto v0 = positions_view(velocities, "velocities");
  if (v0.rows() != x0.rows()) throw InvalidArgument("velocities must have shape (N, 3)");
  const auto r = vector_view(radii, x0.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  const Scene scene = make_scene(b, gravity, base_z);
  if (!(std::isfinite(skin) && skin >= 0.0)) throw InvalidArgument("skin must be >= 0");
  const double dt_limit = stability_limit(contact_stiffness(kind, k));
  params.validate(dt_limit);

  const auto n = static_cast<py::ssize_t>(x0.rows());
  DoubleArray xo({n, py::ssize_t{3}}), vo({n, py::ssize_t{3}});
  Eigen::Map<Positions> x(xo.mutable_data(), n, 3), v(vo.mutable_data(), n, 3);
  x = x0;
  v = v0;
  const RunHooks hooks = run_hooks(progress);
  const Eigen::VectorXd rad(r);
  MdResult res;
  {
    py::gil_scoped_release release;
    res = with_potential(kind, k, [&](const auto& pot) {
      return with_scene(pot, rad, b, skin, scene,
                        [&](auto& ff) { return run_md(ff, x, v, params, dt_limit, pot.k, hooks); });
    });
  }
  py::dict out;
  out["positions"] = xo;
  out["velocities"] = vo;
  put_run_summary(out, res);
  out["kinetic"] = res.kinetic;
  out["trace_step"] = to_array1(res.trace_step);
  out["trace_energy"] = to_array1(res.trace_energy);
  out["trace_kinetic"] = to_array1(res.trace_kinetic);
  out["dt_limit"] = dt_limit;
  return out;
}

/// Energy and forces of a scene with gravity and a base (the external terms included), for
/// tests (finite differences) and the base load.
py::dict scene_evaluate(const DoubleArray& positions, const DoubleArray& radii,
                        const DoubleArray& box, std::array<bool, 3> periodic,
                        const std::string& potential, double k, double gravity,
                        const py::object& base_z) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  const Scene scene = make_scene(b, gravity, base_z);
  const double z0 = scene.base_z;
  const int n = static_cast<int>(x.rows());
  DoubleArray forces({static_cast<py::ssize_t>(n), py::ssize_t{3}});
  double energy = 0.0, base_force = 0.0;
  long base_contacts = 0;
  with_potential(kind, k, [&](const auto& pot) {
    NeighborList list(0.0);
    list.build(x, r, b);
    energy = pair_forces(pot, list.pairs(), x.data(), r.data(), forces.mutable_data(), n).energy;
    energy += Gravity{gravity}.add(x.data(), r.data(), forces.mutable_data(), n);
    if (!base_z.is_none()) {
      using P = std::decay_t<decltype(pot)>;
      const FlatBase<P> base{pot, z0};
      energy += base.add(x.data(), r.data(), forces.mutable_data(), n);
      std::tie(base_contacts, base_force) = base.load(x.data(), r.data(), n);
    }
    return 0;
  });
  py::dict out;
  out["energy"] = energy;
  out["forces"] = forces;
  out["base_contacts"] = base_contacts;
  out["base_force"] = base_force;
  return out;
}

#ifdef FORCEHET_BENCHMARK_TIMERS
/// Seconds per ForceField::compute at fixed positions (list built once), for the benchmark
/// that compares an MD step with the bare force loop.
double time_force_calls(const DoubleArray& positions, const DoubleArray& radii,
                        const DoubleArray& box, std::array<bool, 3> periodic,
                        const std::string& potential, double k, double skin, long repeats) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  if (repeats < 1) throw InvalidArgument("repeats must be >= 1");
  const Eigen::VectorXd rad(r);
  py::gil_scoped_release release;
  return with_potential(kind, k, [&](const auto& pot) {
    ForceField ff(pot, rad, b, skin);
    Positions f(x.rows(), 3);
    ff.compute(x, f);  // builds the list
    const auto t0 = std::chrono::steady_clock::now();
    for (long q = 0; q < repeats; ++q) ff.compute(x, f);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() /
           static_cast<double>(repeats);
  });
}
#endif  // FORCEHET_BENCHMARK_TIMERS

}  // namespace

void bind_dynamics(py::module_& m) {
  py::class_<MdParams>(m, "MdParams", "Molecular-dynamics parameters (see integrate.hpp).")
      .def(py::init<>())
      .def_readwrite("dt", &MdParams::dt)
      .def_readwrite("damping", &MdParams::damping)
      .def_readwrite("temperature", &MdParams::temperature)
      .def_readwrite("seed", &MdParams::seed)
      .def_readwrite("max_steps", &MdParams::max_steps)
      .def_readwrite("stop_when_static", &MdParams::stop_when_static)
      .def_readwrite("ftol", &MdParams::ftol)
      .def_readwrite("force_tol", &MdParams::force_tol)
      .def_readwrite("ke_tol", &MdParams::ke_tol)
      .def_readwrite("progress_every", &MdParams::progress_every)
      .def_readwrite("record_every", &MdParams::record_every);
  m.def(
      "md_stability_limit",
      [](const std::string& potential, double k) {
        check_stiffness(k);
        return stability_limit(contact_stiffness(potential_kind(potential), k));
      },
      py::arg("potential"), py::arg("k"),
      "dt_limit = 2 / sqrt(2 kappa z_max), kappa the contact stiffness, z_max = 12.");
  m.def("md_run", &md_run, py::arg("positions").noconvert(), py::arg("velocities").noconvert(),
        py::arg("radii").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("potential"), py::arg("k"), py::arg("params"), py::arg("gravity") = 0.0,
        py::arg("base_z") = py::none(), py::arg("skin") = 0.1, py::arg("progress") = py::none(),
        "One MD run (velocity Verlet / BAOAB) in one call, GIL released. Returns a dict.");
  m.def("scene_evaluate", &scene_evaluate, py::arg("positions").noconvert(),
        py::arg("radii").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("potential"), py::arg("k"), py::arg("gravity") = 0.0,
        py::arg("base_z") = py::none(),
        "Energy and forces with gravity and a base; base_contacts and base_force.");
#ifdef FORCEHET_BENCHMARK_TIMERS
  m.def("time_force_calls", &time_force_calls, py::arg("positions").noconvert(),
        py::arg("radii").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("potential"), py::arg("k"), py::arg("skin"), py::arg("repeats"),
        "Seconds per ForceField::compute at fixed positions (benchmark helper).");
#endif
}

}  // namespace forcehet::bind
