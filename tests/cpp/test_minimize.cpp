// FIRE 2.0 and CG on small packings: convergence checked by an independent evaluation,
// energy decrease, the stopping reasons (force, max_steps, interrupted), parameter checks, and
// an External term composed into the ForceField.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "forcehet/minimize.hpp"

using forcehet::Box;
using forcehet::ForceField;
using forcehet::Harmonic;
using forcehet::Positions;
using forcehet::Vec3;

namespace {

struct Scene {
  Positions x;
  Eigen::VectorXd r;
  Box box;
};

// N random centres at packing fraction phi, radii uniform in [0.4, 0.6] (seeded).
Scene random_packing(unsigned seed, int n, double phi) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.4, 0.6);
  Eigen::VectorXd r(n);
  double vol = 0.0;
  for (int p = 0; p < n; ++p) {
    r[p] = ur(rng);
    vol += 4.0 / 3.0 * std::acos(-1.0) * r[p] * r[p] * r[p];
  }
  const double L = std::cbrt(vol / phi);
  Scene s{Positions(n, 3), r, Box(Vec3::Constant(L), {true, true, true})};
  for (int p = 0; p < n; ++p)
    for (int a = 0; a < 3; ++a) s.x(p, a) = u(rng) * L;
  return s;
}

// Energy, max net force and mean contact force from a fresh brute-force list.
struct Check {
  double energy, fmax, mean_force;
};
Check independent(const Positions& x, const Eigen::VectorXd& r, const Box& box) {
  const auto pairs = forcehet::brute_force_pairs(x, r, box, 0.0);
  Positions f(x.rows(), 3);
  const auto ev = forcehet::pair_forces(Harmonic{1.0}, pairs, x.data(), r.data(), f.data(),
                                        static_cast<int>(x.rows()));
  return {ev.energy, forcehet::max_force(f), ev.mean_contact_force()};
}

}  // namespace

TEST_CASE("FIRE and CG converge on a random packing", "[minimize]") {
  const Scene s = random_packing(2024, 128, 0.80);
  const double e0 = independent(s.x, s.r, s.box).energy;
  forcehet::StopCriteria stop;
  stop.ftol = 1e-11;
  for (int method = 0; method < 2; ++method) {
    ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
    Positions x = s.x;
    const forcehet::MinimizeResult res =
        method == 0 ? forcehet::minimize_fire(ff, x, stop) : forcehet::minimize_cg(ff, x, stop);
    INFO("method " << method << " stopped by " << res.stopped_by << " after " << res.steps);
    REQUIRE(res.converged);
    CHECK(res.stopped_by == "force");
    const Check c = independent(x, s.r, s.box);
    CHECK(c.fmax <= stop.ftol * c.mean_force);
    CHECK(res.energy == Approx(c.energy).epsilon(1e-12));
    CHECK(res.mean_contact_force == Approx(c.mean_force).epsilon(1e-10));
    CHECK(res.energy < 0.5 * e0);
    CHECK(res.energy > 0.0);  // phi = 0.8 stays jammed
    CHECK(res.evaluations == ff.evaluations());
    CHECK(res.evaluations >= res.steps);
    CHECK(res.list_builds >= 1);
    CHECK(res.wall_time >= 0.0);
  }
}

TEST_CASE("a minimiser started in a minimum stops at step 0", "[minimize]") {
  // Two separated spheres: no contact, zero force.
  Positions x(2, 3);
  x << 1.0, 1.0, 1.0, 3.0, 3.0, 3.0;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(2, 0.5);
  const Box box(Vec3::Constant(5.0), {true, true, true});
  ForceField<Harmonic> ff(Harmonic{1.0}, r, box, 0.1);
  forcehet::StopCriteria stop;
  const auto fire = forcehet::minimize_fire(ff, x, stop);
  CHECK(fire.converged);
  CHECK(fire.steps == 0);
  const auto cg = forcehet::minimize_cg(ff, x, stop);
  CHECK(cg.converged);
  CHECK(cg.steps == 0);
}

TEST_CASE("max_steps and interruption are reported", "[minimize]") {
  const Scene s = random_packing(7, 64, 0.8);
  forcehet::StopCriteria stop;
  stop.max_steps = 5;
  for (int method = 0; method < 2; ++method) {
    ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
    Positions x = s.x;
    const auto res =
        method == 0 ? forcehet::minimize_fire(ff, x, stop) : forcehet::minimize_cg(ff, x, stop);
    CHECK_FALSE(res.converged);
    CHECK(res.stopped_by == "max_steps");
    CHECK(res.steps == 5);
  }
  stop.max_steps = 100000;
  stop.progress_every = 4;
  for (int method = 0; method < 2; ++method) {
    ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
    Positions x = s.x;
    std::vector<long> steps;
    const forcehet::ProgressFn cb = [&](const forcehet::Progress& p) {
      steps.push_back(p.step);
      CHECK(std::isfinite(p.energy));
      CHECK(p.max_force > 0.0);
      CHECK(p.evaluations >= p.step);
      return steps.size() < 3;
    };
    const auto res = method == 0 ? forcehet::minimize_fire(ff, x, stop, {}, cb)
                                 : forcehet::minimize_cg(ff, x, stop, {}, cb);
    CHECK_FALSE(res.converged);
    CHECK(res.stopped_by == "interrupted");
    CHECK(steps == std::vector<long>{4, 8, 12});
    CHECK(res.steps == 12);
  }
}

TEST_CASE("parameters are checked", "[minimize]") {
  using forcehet::InvalidArgument;
  forcehet::StopCriteria stop;
  stop.ftol = 0.0;
  CHECK_THROWS_AS(stop.validate(), InvalidArgument);
  stop.ftol = 1.0;
  CHECK_THROWS_AS(stop.validate(), InvalidArgument);
  stop = {};
  stop.max_steps = 0;
  CHECK_THROWS_AS(stop.validate(), InvalidArgument);
  stop = {};
  stop.force_tol = -1.0;
  CHECK_THROWS_AS(stop.validate(), InvalidArgument);
  stop = {};
  stop.progress_every = 0;
  CHECK_THROWS_AS(stop.validate(), InvalidArgument);
  CHECK_NOTHROW(forcehet::StopCriteria{}.validate());

  forcehet::FireParams fp;
  fp.dt_max = 0.5 * fp.dt_start;
  CHECK_THROWS_AS(fp.validate(), InvalidArgument);
  fp = {};
  fp.f_dec = 1.5;
  CHECK_THROWS_AS(fp.validate(), InvalidArgument);
  fp = {};
  fp.alpha_start = 0.0;
  CHECK_THROWS_AS(fp.validate(), InvalidArgument);
  CHECK_NOTHROW(forcehet::FireParams{}.validate());

  forcehet::CgParams cp;
  cp.line_tol = 1.0;
  CHECK_THROWS_AS(cp.validate(), InvalidArgument);
  cp = {};
  cp.max_move = 0.0;
  CHECK_THROWS_AS(cp.validate(), InvalidArgument);
  CHECK_NOTHROW(forcehet::CgParams{}.validate());

  // Invalid parameters are refused before anything moves.
  const Scene s = random_packing(3, 16, 0.7);
  ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
  Positions x = s.x;
  stop = {};
  stop.ftol = -1.0;
  CHECK_THROWS_AS(forcehet::minimize_fire(ff, x, stop), InvalidArgument);
  CHECK_THROWS_AS(forcehet::minimize_cg(ff, x, stop), InvalidArgument);
  CHECK(x == s.x);
}

namespace {
// A harmonic trap pulling every particle towards the box centre, with energy (c/2) |x - x0|^2.
struct Trap {
  static constexpr bool active = true;
  Vec3 centre;
  double c;
  double add(const double* x, const double*, double* f, int n) const {
    double e = 0.0;
    for (int p = 0; p < n; ++p)
      for (int a = 0; a < 3; ++a) {
        const double d = x[3 * p + a] - centre[a];
        e += 0.5 * c * d * d;
        f[3 * p + a] -= c * d;
      }
    return e;
  }
};
}  // namespace

TEST_CASE("an External term is composed into the ForceField and minimised", "[minimize]") {
  // One sphere in a big open box with a trap: the minimum is the trap centre.
  Positions x(1, 3);
  x << 1.0, 2.0, 3.0;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.5);
  const Box box(Vec3::Constant(10.0), {false, false, false});
  const Trap trap{Vec3(5.0, 5.0, 5.0), 0.3};
  ForceField<Harmonic, Trap> ff(Harmonic{1.0}, r, box, 0.1, trap);
  Positions f(1, 3);
  const auto ev = ff.compute(x, f);
  CHECK(ev.energy == Approx(0.5 * 0.3 * (16.0 + 9.0 + 4.0)));
  CHECK(f(0, 0) == Approx(0.3 * 4.0));
  forcehet::StopCriteria stop;
  stop.force_tol = 1e-10;
  const auto res = forcehet::minimize_fire(ff, x, stop);
  CHECK(res.converged);
  CHECK((x.row(0).transpose() - trap.centre).norm() < 1e-9);
}
