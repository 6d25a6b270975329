// Bindings of the engine: one-shot energy/forces/virial, the neighbour list (for tests) and
// the minimisers. Long calls release the GIL and poll for Ctrl-C through the progress hook.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <chrono>
#include <ctime>

#include "arrays.hpp"
#include "forcehet/forces.hpp"
#include "forcehet/lbfgs.hpp"
#include "forcehet/minimize.hpp"
#include "forcehet/neighbors.hpp"
#include "forcehet/newton.hpp"
#include "progress.hpp"
#include "scene.hpp"

namespace forcehet::bind {

namespace {

py::dict evaluate(const DoubleArray& positions, const DoubleArray& radii, const DoubleArray& box,
                  std::array<bool, 3> periodic, const std::string& potential, double k) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  DoubleArray forces({static_cast<py::ssize_t>(x.rows()), py::ssize_t{3}});
  Evaluation ev;
  {
    py::gil_scoped_release release;
    NeighborList list(0.0);
    list.build(x, r, b);
    ev = with_potential(kind, k, [&](const auto& pot) {
      return pair_forces(pot, list.pairs(), x.data(), r.data(), forces.mutable_data(),
                         static_cast<int>(x.rows()));
    });
  }
  for (py::ssize_t q = 0; q < forces.size(); ++q)
    if (!std::isfinite(forces.data()[q]))
      throw InvalidArgument("positions: two particles sit at the same centre (particle " +
                            std::to_string(q / 3) + "); their contact normal is undefined");
  py::dict out;
  out["energy"] = ev.energy;
  out["forces"] = forces;
  out["virial"] = to_array(ev.virial);
  out["contacts"] = ev.contacts;
  out["mean_contact_force"] = ev.mean_contact_force();
  return out;
}

py::tuple pairs_to_arrays(const std::vector<Pair>& pairs) {
  const auto n = static_cast<py::ssize_t>(pairs.size());
  IntArray i(n), j(n);
  DoubleArray shift({n, py::ssize_t{3}});
  for (py::ssize_t q = 0; q < n; ++q) {
    i.mutable_data()[q] = pairs[q].i;
    j.mutable_data()[q] = pairs[q].j;
    for (int a = 0; a < 3; ++a) shift.mutable_data()[3 * q + a] = pairs[q].shift[a];
  }
  return py::make_tuple(i, j, shift);
}

py::tuple neighbor_pairs(const DoubleArray& positions, const DoubleArray& radii,
                         const DoubleArray& box, std::array<bool, 3> periodic, double skin,
                         bool brute_force) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  if (!(std::isfinite(skin) && skin >= 0.0)) throw InvalidArgument("skin must be >= 0");
  std::vector<Pair> pairs;
  {
    py::gil_scoped_release release;
    if (brute_force) {
      pairs = brute_force_pairs(x, r, b, skin);
    } else {
      NeighborList list(skin);
      list.build(x, r, b);
      pairs = list.pairs();
    }
  }
  return pairs_to_arrays(pairs);
}

py::dict result_dict(const MinimizeResult& res, DoubleArray positions) {
  py::dict out;
  out["positions"] = positions;
  put_run_summary(out, res);
  return out;
}

py::dict newton_stats(const NewtonStats& s) {
  py::dict d;
  d["descent_steps"] = s.descent_steps;
  d["newton_steps"] = s.newton_steps;
  d["factorizations"] = s.factorizations;
  d["failed_factorizations"] = s.failed_factorizations;
  d["analyses"] = s.analyses;
  d["cg_iterations"] = s.cg_iterations;
  d["fallbacks"] = s.fallbacks;
  d["backtracks"] = s.backtracks;
  d["hessian_seconds"] = s.hessian_seconds;
  d["factor_seconds"] = s.factor_seconds;
  d["solve_seconds"] = s.solve_seconds;
  d["factorization"] = s.factorization;
  return d;
}

py::dict minimize(const DoubleArray& positions, const DoubleArray& radii, const DoubleArray& box,
                  std::array<bool, 3> periodic, const std::string& method,
                  const std::string& potential, double k, const StopCriteria& stop, double skin,
                  const FireParams& fire, const CgParams& cg, const py::object& progress,
                  const LbfgsParams& lbfgs, const NewtonParams& newton, double gravity,
                  const py::object& base_z, const py::object& pinned) {
  const auto x0 = positions_view(positions, "positions");
  const auto r = vector_view(radii, x0.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  const PotentialKind kind = potential_kind(potential);
  check_stiffness(k);
  if (method != "fire" && method != "cg" && method != "lbfgs" && method != "newton")
    throw InvalidArgument("method must be 'fire', 'cg', 'lbfgs' or 'newton', got '" + method + "'");
  Scene scene = make_scene(b, gravity, base_z);
  set_pinned(scene, pinned, x0.rows());
  // Newton's Hessian holds the pair terms only (the base's curvature is not in it) and moves
  // every particle.
  if (method == "newton" && scene.external())
    throw InvalidArgument(
        "method 'newton' takes no gravity, base or pinned particles: use 'fire', 'cg' or 'lbfgs'");
  stop.validate();
  fire.validate();
  cg.validate();
  lbfgs.validate();
  newton.validate();
  if (!(std::isfinite(skin) && skin >= 0.0)) throw InvalidArgument("skin must be >= 0");
  // The result is a new array (the input stays as it was); the minimiser works on it in place.
  DoubleArray out({static_cast<py::ssize_t>(x0.rows()), py::ssize_t{3}});
  Eigen::Map<Positions> x(out.mutable_data(), x0.rows(), 3);
  x = x0;
  const RunHooks hooks = run_hooks(progress);
  MinimizeResult res;
  NewtonStats stats;
  {
    py::gil_scoped_release release;
    res = with_potential(kind, k, [&](const auto& pot) {
      if (method == "newton") {  // no external terms (refused above)
        ForceField ff(pot, Eigen::VectorXd(r), b, skin);
        return minimize_newton(ff, x, stop, fire, lbfgs, newton, hooks, &stats);
      }
      return with_scene<true>(pot, Eigen::VectorXd(r), b, skin, scene, [&](auto& ff) {
        if (method == "lbfgs") return minimize_lbfgs(ff, x, stop, lbfgs, hooks);
        return method == "fire" ? minimize_fire(ff, x, stop, fire, hooks)
                                : minimize_cg(ff, x, stop, cg, hooks);
      });
    });
  }
  py::dict result = result_dict(res, out);
  if (method == "newton") result["newton"] = newton_stats(stats);
  return result;
}

#ifdef FORCEHET_BENCHMARK_TIMERS
// Times the bare force loop over a fixed neighbour list (for benchmarks/benchmark_core.py):
// the per-pair cost without list builds or Python overhead.
py::dict time_force_loop(const DoubleArray& positions, const DoubleArray& radii,
                         const DoubleArray& box, std::array<bool, 3> periodic, double skin,
                         long repeats, bool with_virial) {
  const auto x = positions_view(positions, "positions");
  const auto r = vector_view(radii, x.rows(), "radii", true);
  const Box b = make_box(box, periodic);
  if (repeats < 1) throw InvalidArgument("repeats must be >= 1");
  NeighborList list(skin);
  Positions f(x.rows(), 3);
  double seconds = 0.0, cpu = 0.0, energy = 0.0, build = INFINITY;
  long contacts = 0;
  {
    py::gil_scoped_release release;
    for (int q = 0; q < 5; ++q) {  // best of 5: the list build alone
      const auto b0 = std::chrono::steady_clock::now();
      list.build(x, r, b);
      build = std::min(
          build, std::chrono::duration<double>(std::chrono::steady_clock::now() - b0).count());
    }
    const Harmonic pot{1.0};
    const auto t0 = std::chrono::steady_clock::now();
    timespec c0{}, c1{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
    for (long q = 0; q < repeats; ++q) {
      const Evaluation ev = with_virial
                                ? pair_forces<Sums::all>(pot, list, x.data(), r.data(), f.data(),
                                                         static_cast<int>(x.rows()))
                                : pair_forces<Sums::totals>(pot, list, x.data(), r.data(), f.data(),
                                                            static_cast<int>(x.rows()));
      energy += ev.energy;
      contacts = ev.contacts;
    }
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    cpu = (c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec);
  }
  py::dict out;
  out["pairs"] = static_cast<long>(list.pairs().size());
  out["build_seconds"] = build;
  out["contacts"] = contacts;
  out["seconds_per_evaluation"] = seconds / repeats;
  out["ns_per_pair"] = 1e9 * seconds / repeats / std::max<std::size_t>(1, list.pairs().size());
  out["energy"] = energy / repeats;
  out["cpu_ns_per_pair"] = 1e9 * cpu / repeats / std::max<std::size_t>(1, list.pairs().size());
  return out;
}
#endif  // FORCEHET_BENCHMARK_TIMERS

}  // namespace

void bind_engine(py::module_& m) {
  py::class_<StopCriteria>(m, "StopCriteria", "When a minimiser stops (see minimize.hpp).")
      .def(py::init<>())
      .def_readwrite("ftol", &StopCriteria::ftol)
      .def_readwrite("force_tol", &StopCriteria::force_tol)
      .def_readwrite("etol", &StopCriteria::etol)
      .def_readwrite("max_steps", &StopCriteria::max_steps)
      .def_readwrite("progress_every", &StopCriteria::progress_every);
  py::class_<FireParams>(m, "FireParams", "FIRE 2.0 parameters; times in sqrt(m/k).")
      .def(py::init<>())
      .def_readwrite("dt_start", &FireParams::dt_start)
      .def_readwrite("dt_max", &FireParams::dt_max)
      .def_readwrite("dt_min", &FireParams::dt_min)
      .def_readwrite("n_delay", &FireParams::n_delay)
      .def_readwrite("f_inc", &FireParams::f_inc)
      .def_readwrite("f_dec", &FireParams::f_dec)
      .def_readwrite("alpha_start", &FireParams::alpha_start)
      .def_readwrite("f_alpha", &FireParams::f_alpha)
      .def_readwrite("n_negative_max", &FireParams::n_negative_max)
      .def_readwrite("initial_delay", &FireParams::initial_delay);
  py::class_<CgParams>(m, "CgParams", "Conjugate-gradient parameters.")
      .def(py::init<>())
      .def_readwrite("line_tol", &CgParams::line_tol)
      .def_readwrite("line_max", &CgParams::line_max)
      .def_readwrite("max_move", &CgParams::max_move)
      .def_readwrite("restart_every", &CgParams::restart_every);
  py::class_<LbfgsParams>(m, "LbfgsParams", "L-BFGS parameters (see lbfgs.hpp).")
      .def(py::init<>())
      .def_readwrite("memory", &LbfgsParams::memory)
      .def_readwrite("max_move", &LbfgsParams::max_move)
      .def_readwrite("initial_step", &LbfgsParams::initial_step)
      .def_readwrite("energy_slack", &LbfgsParams::energy_slack)
      .def_readwrite("max_backtracks", &LbfgsParams::max_backtracks);
  py::class_<NewtonParams>(m, "NewtonParams", "Descent-then-Newton parameters (see newton.hpp).")
      .def(py::init<>())
      .def_readwrite("descent", &NewtonParams::descent)
      .def_readwrite("switch_ftol", &NewtonParams::switch_ftol)
      .def_readwrite("shift", &NewtonParams::shift)
      .def_readwrite("max_shift", &NewtonParams::max_shift)
      .def_readwrite("max_move", &NewtonParams::max_move)
      .def_readwrite("max_backtracks", &NewtonParams::max_backtracks)
      .def_readwrite("solve_tol", &NewtonParams::solve_tol)
      .def_readwrite("max_cg", &NewtonParams::max_cg)
      .def_readwrite("descent_steps", &NewtonParams::descent_steps);

  m.def("evaluate", &evaluate, py::arg("positions").noconvert(), py::arg("radii").noconvert(),
        py::arg("box").noconvert(), py::arg("periodic"), py::arg("potential") = "harmonic",
        py::arg("k") = 1.0,
        "Energy, forces (N, 3), virial (3, 3) = sum F_ij n_ij (x) r_ij, contact count.");
  m.def("neighbor_pairs", &neighbor_pairs, py::arg("positions").noconvert(),
        py::arg("radii").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("skin"), py::arg("brute_force") = false,
        "Half neighbour list (i, j, shift) with |x_j - x_i + shift| < r_i + r_j + skin.");
#ifdef FORCEHET_BENCHMARK_TIMERS
  m.def("time_force_loop", &time_force_loop, py::arg("positions").noconvert(),
        py::arg("radii").noconvert(), py::arg("box").noconvert(), py::arg("periodic"),
        py::arg("skin"), py::arg("repeats"), py::arg("with_virial") = true,
        "Benchmark: seconds per harmonic energy+force evaluation over a fixed list.");
#endif
  m.def("minimize", &minimize, py::arg("positions").noconvert(), py::arg("radii").noconvert(),
        py::arg("box").noconvert(), py::arg("periodic"), py::arg("method"), py::arg("potential"),
        py::arg("k"), py::arg("stop"), py::arg("skin"), py::arg("fire"), py::arg("cg"),
        py::arg("progress") = py::none(), py::arg_v("lbfgs", LbfgsParams(), "LbfgsParams()"),
        py::arg_v("newton", NewtonParams(), "NewtonParams()"), py::arg("gravity") = 0.0,
        py::arg("base_z") = py::none(), py::arg("pinned") = py::none(),
        "Minimise the energy in one call (GIL released), with gravity g (k d0 / m) along -z\n"
        "and a flat base at base_z when given (z open), the particles of the (N,) bool mask\n"
        "pinned held in place. Returns a dict with new positions.");
}

}  // namespace forcehet::bind
