// The Hessian against central differences of the pair forces, the exact fcc diagonal block,
// and the deflated shift-invert solver against a dense reference.
#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "forcehet/forces.hpp"
#include "forcehet/hessian.hpp"
#include "forcehet/modes.hpp"
#include "forcehet/neighbors.hpp"

using namespace forcehet;

namespace {

struct Scene {
  Positions x;
  Eigen::VectorXd radii;
  Box box;
};

// Random polydisperse spheres, overlapping (not minimised), in a periodic cube of side L.
Scene random_scene(int n, double L, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, L), rad(0.4, 0.6);
  Scene s{Positions(n, 3), Eigen::VectorXd(n), Box(Vec3(L, L, L), {true, true, true})};
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) s.x(i, a) = pos(rng);
    s.radii[i] = rad(rng);
  }
  return s;
}

// The fcc crystal of cells^3 cubic cells at phi, d = 1.
Scene fcc_scene(int cells, double phi) {
  const double a = std::cbrt(std::sqrt(2.0) * M_PI / 6.0 / phi), side = a * std::sqrt(2.0);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int n = 4 * cells * cells * cells;
  Scene s{Positions(n, 3), Eigen::VectorXd::Constant(n, 0.5),
          Box(Vec3::Constant(cells * side), {true, true, true})};
  int p = 0;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) {
          s.x.row(p++) << (i + b[0] + 0.25) * side, (j + b[1] + 0.25) * side,
              (k + b[2] + 0.25) * side;
        }
  return s;
}

Positions forces_of(const Scene& s, const Positions& x) {
  const std::vector<Pair> pairs = brute_force_pairs(x, s.radii, s.box, 0.0);
  Positions f(x.rows(), 3);
  pair_forces(Harmonic{1.0}, pairs, x.data(), s.radii.data(), f.data(), static_cast<int>(x.rows()));
  return f;
}

}  // namespace

TEST_CASE("Hessian equals -dF/dx by central differences", "[hessian]") {
  const Scene s = random_scene(30, 4.2, 3);
  const Hessian h = build_hessian(s.x, s.radii, s.box, potential_kind("harmonic"), 1.0, false);
  const Eigen::MatrixXd H(h.matrix);
  REQUIRE(H.rows() == 90);
  REQUIRE(h.contacts > 10);
  const double step = 1e-6;
  double worst = 0.0;
  for (int c = 0; c < 90; ++c) {
    Positions xp = s.x, xm = s.x;
    xp(c / 3, c % 3) += step;
    xm(c / 3, c % 3) -= step;
    const Positions df = forces_of(s, xp) - forces_of(s, xm);
    for (int r = 0; r < 90; ++r)
      worst = std::max(worst, std::abs(H(r, c) + df(r / 3, r % 3) / (2.0 * step)));
  }
  CHECK(worst < 1e-7 * H.cwiseAbs().maxCoeff());
  CHECK((H - H.transpose()).cwiseAbs().maxCoeff() == 0.0);
}

TEST_CASE("fcc diagonal block is 4 V'' + 8 V'/a", "[hessian]") {
  const double phi = 0.742, a = std::cbrt(std::sqrt(2.0) * M_PI / 6.0 / phi);
  for (int cells : {1, 2}) {
    const Scene s = fcc_scene(cells, phi);
    const Hessian h = build_hessian(s.x, s.radii, s.box, potential_kind("harmonic"), 1.0);
    REQUIRE(h.kept.size() == static_cast<std::size_t>(s.x.rows()));
    REQUIRE(h.contacts == 6 * s.x.rows());
    const double expected = 8.0 - 8.0 * 2.0 * (1.0 - a) / a;
    for (Eigen::Index r = 0; r < h.matrix.rows(); ++r) {
      CHECK(h.matrix.coeff(r, r) == Approx(expected).epsilon(1e-12));
      CHECK(h.matrix.coeff(r, (r / 3) * 3 + (r + 1) % 3) == Approx(0.0).margin(1e-12));
    }
  }
}

TEST_CASE("deflated shift-invert finds the lowest modes above the translations", "[modes]") {
  const Scene s = fcc_scene(2, 0.742);  // 32 particles, 96 rows
  const Hessian h = build_hessian(s.x, s.radii, s.box, potential_kind("harmonic"), 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> dense{Eigen::MatrixXd(h.matrix)};
  const Eigen::VectorXd all = dense.eigenvalues();
  REQUIRE(std::abs(all[2]) < 1e-12);
  REQUIRE(all[3] > 1.0);
  ModesOptions o;
  o.nev = 2;
  for (Factorization f : {Factorization::ldlt, Factorization::cholmod}) {
    if (f == Factorization::cholmod && !have_cholmod()) continue;
    o.factorization = f;
    const ModesResult r = lowest_modes(h.matrix, o);
    REQUIRE(r.eigenvalues.size() == 2);
    CHECK(r.eigenvalues[0] == Approx(all[3]).epsilon(1e-10));
    CHECK(r.residual.maxCoeff() < 1e-10);
    // Orthogonal to the translations: zero mean displacement.
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> u(
        r.eigenvectors.col(0).data(), 32, 3);
    CHECK(u.colwise().sum().norm() < 1e-10);
  }
  o.nev = 0;
  CHECK_THROWS_AS(lowest_modes(h.matrix, o), InvalidArgument);
  o.nev = 93;
  CHECK_THROWS_AS(lowest_modes(h.matrix, o), InvalidArgument);
}

TEST_CASE("participation ratio: 1 for equal amplitudes, 1/n on one particle", "[modes]") {
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(30, 2);
  for (int p = 0; p < 10; ++p) U(3 * p + (p % 3), 0) = (p % 2 ? 1.0 : -1.0);
  U(4, 1) = 1.0;
  const Eigen::VectorXd pr = participation_ratio(U);
  CHECK(pr[0] == Approx(1.0));
  CHECK(pr[1] == Approx(0.1));
}
