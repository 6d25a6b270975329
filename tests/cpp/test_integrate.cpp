// Kernels of the dynamics: external terms (finite differences, compile-time composition),
// the seeded generator, velocity Verlet energy conservation and the base overlap m g / 2k.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

#include "forcehet/external.hpp"
#include "forcehet/forces.hpp"
#include "forcehet/integrate.hpp"
#include "forcehet/thermostat.hpp"

using namespace forcehet;

namespace {

// fcc with n^3 cubic cells of side a sqrt(2), nearest-neighbour distance a, radii 1/2.
Positions fcc_positions(int n, double a, Box& box) {
  const double side = a * std::sqrt(2.0);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Positions x(4 * n * n * n, 3);
  int p = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) {
          x(p, 0) = (i + b[0] + 0.25) * side;
          x(p, 1) = (j + b[1] + 0.25) * side;
          x(p, 2) = (k + b[2] + 0.25) * side;
          ++p;
        }
  box = Box(Vec3::Constant(n * side), {true, true, true});
  return x;
}

}  // namespace

TEST_CASE("empty composition is inactive, so the scene loop skips it") {
  STATIC_REQUIRE_FALSE(Externals<>::active);
  STATIC_REQUIRE_FALSE(NoExternal::active);
  STATIC_REQUIRE(Externals<Gravity>::active);
  STATIC_REQUIRE(Externals<Gravity, FlatBase<Harmonic>>::active);
}

TEST_CASE("gravity and base forces are minus the gradient of their energy") {
  using Scene = Externals<Gravity, FlatBase<Hertzian>>;
  const Scene scene(Gravity{0.01}, FlatBase<Hertzian>{Hertzian{1.5}, 0.2});
  const int n = 4;
  double x[3 * n] = {0.1, 0.2, 0.3, 1.0, 1.1, 0.65, 2.0, 0.5, 0.71, 0.4, 0.4, 1.5};
  const double radii[n] = {0.5, 0.45, 0.55, 0.5};
  double f[3 * n] = {};
  scene.add(x, radii, f, n);
  const double h = 1e-6;
  for (int q = 0; q < 3 * n; ++q) {
    double fp[3 * n] = {}, fm[3 * n] = {};
    const double keep = x[q];
    x[q] = keep + h;
    const double ep = scene.add(x, radii, fp, n);
    x[q] = keep - h;
    const double em = scene.add(x, radii, fm, n);
    x[q] = keep;
    CHECK(f[q] == Approx(-(ep - em) / (2 * h)).margin(1e-8));
  }
}

TEST_CASE("seeded generator: reproducible, standard normal moments") {
  Rng a(42), b(42), c(43);
  for (int q = 0; q < 100; ++q) REQUIRE(a.next() == b.next());
  REQUIRE(Rng(42).next() != c.next());
  Rng r(7);
  const int m = 200000;
  double s1 = 0, s2 = 0, s4 = 0;
  for (int q = 0; q < m; ++q) {
    const double z = r.normal();
    s1 += z;
    s2 += z * z;
    s4 += z * z * z * z;
  }
  CHECK(std::abs(s1 / m) < 5.0 / std::sqrt(m));
  CHECK(s2 / m == Approx(1.0).epsilon(0.01));
  CHECK(s4 / m == Approx(3.0).epsilon(0.03));
}

TEST_CASE("velocity Verlet conserves energy with an O(dt^2) error") {
  Box box;
  const double a = 0.998;  // compressed: every nearest-neighbour pair in contact
  Positions x0 = fcc_positions(2, a, box);
  const Eigen::VectorXd radii = Eigen::VectorXd::Constant(x0.rows(), 0.5);
  Rng rng(3);
  Positions v0(x0.rows(), 3);
  for (Eigen::Index q = 0; q < v0.size(); ++q) v0.data()[q] = 1e-4 * rng.normal();
  auto drift = [&](double dt) {
    ForceField ff(Harmonic{1.0}, radii, box, 0.1);
    Positions x = x0, v = v0;
    MdParams p;
    p.dt = dt;
    p.max_steps = static_cast<long>(std::lround(200.0 / dt));
    p.record_every = 1;
    const MdResult r = run_md(ff, x, v, p, stability_limit(2.0), 1.0);
    double h0 = r.trace_energy[0] + r.trace_kinetic[0], worst = 0.0;
    for (std::size_t q = 0; q < r.trace_energy.size(); ++q)
      worst = std::max(worst, std::abs(r.trace_energy[q] + r.trace_kinetic[q] - h0));
    return worst / h0;
  };
  const double d1 = drift(0.1), d2 = drift(0.05);
  CHECK(d1 < 1e-3);
  CHECK(d1 / d2 > 3.0);
  CHECK(d1 / d2 < 5.0);
}

TEST_CASE("a damped particle rests on the base at overlap m g / (2 k)") {
  const double g = 1e-3, k = 1.5;
  Box box(Vec3(3, 3, 3), {true, true, false});
  Positions x(1, 3), v = Positions::Zero(1, 3);
  x << 1.0, 1.0, 0.8;
  const Eigen::VectorXd radii = Eigen::VectorXd::Constant(1, 0.5);
  using Scene = Externals<Gravity, FlatBase<Harmonic>>;
  ForceField<Harmonic, Scene> ff(Harmonic{k}, radii, box, 0.1,
                                 Scene(Gravity{g}, FlatBase<Harmonic>{Harmonic{k}, 0.0}));
  MdParams p;
  p.damping = 1.0;
  p.max_steps = 100000;
  p.stop_when_static = true;
  p.force_tol = 1e-14;
  p.ke_tol = 1e-30;
  const MdResult r = run_md(ff, x, v, p, stability_limit(2.0 * k), k);
  REQUIRE(r.stopped_by == "static");
  CHECK(0.5 - x(0, 2) == Approx(g / (2.0 * k)).epsilon(1e-9));
}

TEST_CASE("a quench ends at round-off only when its force tolerance lies below the floor") {
  using detail::quench_stop;
  MdParams p;  // relative test: f_tol = ftol <F>, ke_tol = f_tol^2 / k
  p.ftol = 1e-10;
  const double k = 2.0, floor = 1e-14;
  const int n = 100;
  // <F> = 1: f_tol = 1e-10 lies far above the floor, and only the static test decides.
  CHECK(std::string(quench_stop(p, 0.0, n, 1e-10, 1.0, k, floor)) == "static");
  CHECK(quench_stop(p, 0.0, n, 2e-10, 1.0, k, floor) == nullptr);
  CHECK(quench_stop(p, 1e-20 * n, n, 1e-10, 1.0, k, floor) == nullptr);  // still moving
  // <F> = 1e-15 (an unjammed packing's last overlaps): f_tol = 1e-25, below the floor.
  CHECK(std::string(quench_stop(p, 0.0, n, 9e-15, 1e-15, k, floor)) == "round_off");
  CHECK(quench_stop(p, 0.0, n, 2e-14, 1e-15, k, floor) == nullptr);
  // The kinetic floor is floor^2 / k per particle: at it the quench stops, above it not.
  CHECK(std::string(quench_stop(p, 0.5e-28 * n, n, 9e-15, 1e-15, k, floor)) == "round_off");
  CHECK(quench_stop(p, 1e-28 * n, n, 9e-15, 1e-15, k, floor) == nullptr);
  // An absolute force_tol above the floor is met as asked, never replaced by the floor.
  p.force_tol = 2e-14;
  p.ke_tol = 1e-40;
  CHECK(quench_stop(p, 1e-30 * n, n, 5e-15, 1e-15, k, floor) == nullptr);
  CHECK(std::string(quench_stop(p, 1e-40 * n, n, 5e-15, 1e-15, k, floor)) == "static");
  // One below it gives way to the floor, with the kinetic tolerance raised to floor^2 / k.
  p.force_tol = 1e-20;
  CHECK(std::string(quench_stop(p, 1e-30 * n, n, 5e-15, 1e-15, k, floor)) == "round_off");
}

TEST_CASE("bad parameters are refused") {
  MdParams p;
  p.dt = 0.5;
  CHECK_THROWS_AS(p.validate(stability_limit(2.0)), InvalidArgument);
  p.dt = 0.1;
  p.damping = -1.0;
  CHECK_THROWS_AS(p.validate(stability_limit(2.0)), InvalidArgument);
  p.damping = 0.0;
  p.temperature = 1e-3;  // a bath without friction
  CHECK_THROWS_AS(p.validate(stability_limit(2.0)), InvalidArgument);
}

TEST_CASE("pinned particles lose their net force after every other term, and only they") {
  const std::vector<int> pinned = {1, 3};
  using Scene = Externals<Gravity, FlatBase<Harmonic>, Pinned>;
  STATIC_REQUIRE(Scene::active);
  const Scene scene(Gravity{0.01}, FlatBase<Harmonic>{Harmonic{1.0}, 0.0}, Pinned{&pinned});
  using Free = Externals<Gravity, FlatBase<Harmonic>>;
  const Free free_scene(Gravity{0.01}, FlatBase<Harmonic>{Harmonic{1.0}, 0.0});
  const int n = 4;
  const double x[3 * n] = {0.1, 0.2, 0.3, 1.0, 1.1, 0.25, 2.0, 0.5, 0.71, 0.4, 0.4, 0.1};
  const double radii[n] = {0.5, 0.45, 0.55, 0.5};
  double f[3 * n], g[3 * n];
  for (int q = 0; q < 3 * n; ++q) f[q] = g[q] = 0.1 * (q + 1);  // as if pair forces were there
  const double e = scene.add(x, radii, f, n);
  const double e_free = free_scene.add(x, radii, g, n);
  CHECK(e == e_free);  // pinning adds no energy
  for (int p = 0; p < n; ++p)
    for (int a = 0; a < 3; ++a) {
      const bool held = p == 1 || p == 3;
      CHECK(f[3 * p + a] == (held ? 0.0 : g[3 * p + a]));
    }
}
