// The Newton minimiser (newton.hpp): the sparse factor and its preconditioned CG solve against
// dense Eigen, the same minimum as CG on a jammed packing, the fall-back from an indefinite
// start, interruption and the parameter checks.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "forcehet/newton.hpp"

using forcehet::Box;
using forcehet::ForceField;
using forcehet::Harmonic;
using forcehet::Positions;
using forcehet::SparseMatrix;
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

// A random sparse symmetric matrix, diagonally dominant (SPD) when dominant is true, with a
// negative diagonal entry otherwise; both triangles and the whole diagonal stored.
SparseMatrix random_symmetric(int n, bool dominant, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Triplet<double, int>> t;
  Eigen::VectorXd rowsum = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < std::min(n, i + 4); ++j) {
      const double v = u(rng);
      t.emplace_back(i, j, v);
      t.emplace_back(j, i, v);
      rowsum[i] += std::abs(v);
      rowsum[j] += std::abs(v);
    }
  for (int i = 0; i < n; ++i) t.emplace_back(i, i, rowsum[i] + 0.5);
  if (!dominant) t.emplace_back(n / 2, n / 2, -2.0 * rowsum[n / 2] - 5.0);
  SparseMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  a.makeCompressed();
  return a;
}

}  // namespace

TEST_CASE("the factor solves an SPD system and CG with it converges at once", "[newton]") {
  const SparseMatrix a = random_symmetric(60, true, 1);
  forcehet::NewtonStats stats;
  forcehet::SpdFactor factor;
  REQUIRE(factor.factorize(a, 0.25, stats));
  CHECK(stats.factorizations == 1);
  CHECK(stats.analyses == 1);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd b(60);
  for (int i = 0; i < 60; ++i) b[i] = u(rng);
  const Eigen::MatrixXd dense = Eigen::MatrixXd(a) + 0.25 * Eigen::MatrixXd::Identity(60, 60);
  const Eigen::VectorXd exact = dense.ldlt().solve(b);
  Eigen::VectorXd y;
  factor.solve(b, y);
  CHECK((y - exact).norm() <= 1e-12 * exact.norm());
  // CG on the same shifted matrix, preconditioned with its exact factor: one iteration.
  Eigen::VectorXd d;
  const auto sol = forcehet::solve_shifted(a, 0.25, factor, b, d, 1e-10, 5);
  CHECK(sol.converged);
  CHECK(sol.iterations == 1);
  CHECK((d - exact).norm() <= 1e-10 * exact.norm());
  // With a stale preconditioner (another shift) it still converges, in more iterations.
  const auto sol2 = forcehet::solve_shifted(a, 1.0, factor, b, d, 1e-12, 100);
  CHECK(sol2.converged);
  CHECK(sol2.iterations > 1);
  const Eigen::VectorXd exact2 =
      (Eigen::MatrixXd(a) + Eigen::MatrixXd::Identity(60, 60)).ldlt().solve(b);
  CHECK((d - exact2).norm() <= 1e-10 * exact2.norm());
  // The same pattern again: no new analysis.
  REQUIRE(factor.factorize(a, 0.5, stats));
  CHECK(stats.analyses == 1);
  CHECK(stats.factorizations == 2);
}

TEST_CASE("the factor refuses an indefinite matrix", "[newton]") {
  const SparseMatrix a = random_symmetric(40, false, 3);
  forcehet::NewtonStats stats;
  forcehet::SpdFactor factor;
  CHECK_FALSE(factor.factorize(a, 0.0, stats));
  CHECK_FALSE(factor.valid());
  CHECK(stats.failed_factorizations == 1);
}

TEST_CASE("Newton reaches the minimum CG reaches on a jammed packing", "[newton]") {
  const Scene s = random_packing(11, 128, 0.80);
  forcehet::StopCriteria stop;
  stop.ftol = 1e-4;
  Positions start = s.x;
  {
    ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
    REQUIRE(forcehet::minimize_cg(ff, start, stop).converged);
  }
  stop.ftol = 1e-13;
  Positions x_cg = start, x_newton = start;
  ForceField<Harmonic> ff_cg(Harmonic{1.0}, s.r, s.box, 0.1);
  const auto cg = forcehet::minimize_cg(ff_cg, x_cg, stop);
  ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
  forcehet::NewtonStats stats;
  const auto newton = forcehet::minimize_newton(ff, x_newton, stop, {}, {}, {}, {}, &stats);
  REQUIRE(cg.converged);
  REQUIRE(newton.converged);
  CHECK(newton.stopped_by == "force");
  CHECK(stats.newton_steps >= 1);
  CHECK(stats.factorizations >= 1);
  CHECK(newton.energy == Approx(cg.energy).epsilon(1e-12));
  CHECK((x_newton - x_cg).cwiseAbs().maxCoeff() <= 1e-8);
  CHECK(newton.evaluations < cg.evaluations);
}

TEST_CASE("Newton from an indefinite start falls back and converges", "[newton]") {
  const Scene s = random_packing(5, 96, 0.70);
  forcehet::StopCriteria stop;
  forcehet::NewtonParams np;
  np.switch_ftol = 0.99;  // try Newton at once, far from any minimum
  np.descent_steps = 20;
  for (const char* descent : {"lbfgs", "fire"}) {
    np.descent = descent;
    ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
    Positions x = s.x;
    forcehet::NewtonStats stats;
    const auto res = forcehet::minimize_newton(ff, x, stop, {}, {}, np, {}, &stats);
    INFO(descent << ": " << res.stopped_by << " after " << res.steps);
    REQUIRE(res.converged);
    CHECK(stats.fallbacks >= 1);
    CHECK(res.max_force <= stop.ftol * res.mean_contact_force);
  }
}

TEST_CASE("Newton is interrupted by its progress callback", "[newton]") {
  const Scene s = random_packing(7, 64, 0.8);
  forcehet::StopCriteria stop;
  stop.progress_every = 3;
  ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
  Positions x = s.x;
  long calls = 0;
  const forcehet::ProgressFn cb = [&](const forcehet::Progress&) { return ++calls < 2; };
  const auto res = forcehet::minimize_newton(ff, x, stop, {}, {}, {}, cb);
  CHECK(res.stopped_by == "interrupted");
  CHECK(res.steps == 6);
}

TEST_CASE("Newton parameters are checked", "[newton]") {
  using forcehet::InvalidArgument;
  using forcehet::NewtonParams;
  const auto bad = [](auto set) {
    NewtonParams p;
    set(p);
    return p;
  };
  CHECK_NOTHROW(NewtonParams{}.validate());
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.descent = "cg"; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.switch_ftol = 0.0; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.shift = -1.0; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.max_shift = 1e-12; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.max_move = NAN; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.max_backtracks = 0; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.solve_tol = 1.0; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.max_cg = 0; }).validate(), InvalidArgument);
  CHECK_THROWS_AS(bad([](NewtonParams& p) { p.descent_steps = -1; }).validate(), InvalidArgument);
}
