// Kernels of the observables: hand-built contact sets with known angles and stresses, and
// the g(r) cell list against a direct double loop.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <stdexcept>

#include "forcehet/observables.hpp"

using namespace forcehet;

TEST_CASE("contact angles of a hand-built star", "[observables]") {
  // Particle 0 touches 1 (+x), 2 (+y) and 3 (-x): angles 90, 180, 90 at particle 0; the
  // others have one contact each and no pair.
  std::vector<int> ci{0, 0, 3}, cj{1, 2, 0};
  Positions n(3, 3);
  n << 1, 0, 0, 0, 1, 0, 1, 0, 0;  // 3 -> 0 points along +x, so 0 -> 3 is -x
  std::vector<char> keep(4, 1);
  const auto h = contact_angle_histogram(ci, cj, n, keep, 5);  // 36-degree bins
  REQUIRE(h.size() == 5);
  CHECK(h[0] + h[1] + h[3] == 0);
  CHECK(h[2] == 2);  // 90 degrees: [72, 108)
  CHECK(h[4] == 1);  // 180 goes into the last bin
  keep[2] = 0;       // drop particle 2: only the pair (1, 3) at 180 degrees is left
  const auto h2 = contact_angle_histogram(ci, cj, n, keep, 5);
  CHECK(h2[4] == 1);
  CHECK(h2[0] + h2[1] + h2[2] + h2[3] == 0);
}

TEST_CASE("contact angle histogram rejects bad input", "[observables]") {
  std::vector<int> ci{0}, cj{5};
  Positions n(1, 3);
  n << 1, 0, 0;
  std::vector<char> keep(2, 1);
  CHECK_THROWS_AS(contact_angle_histogram(ci, cj, n, keep, 10), InvalidArgument);
  cj[0] = 1;
  CHECK_THROWS_AS(contact_angle_histogram(ci, cj, n, keep, 0), InvalidArgument);
}

TEST_CASE("contact angle histogram polls on vast contact numbers", "[observables]") {
  // 3,000 contacts of particle 0 with particle 1's images: 4.5e6 pairs at particle 0 and as
  // many at particle 1, past kAnglePollPairs, so the poll runs and may end the call.
  const int c = 3000;
  std::vector<int> ci(c, 0), cj(c, 1);
  Positions n(c, 3);
  std::mt19937 rng(1);
  std::normal_distribution<double> g;
  for (int q = 0; q < c; ++q) {
    const Vec3 u(g(rng), g(rng), g(rng));
    n.row(q) = u.normalized().transpose();
  }
  const std::vector<char> keep(2, 1);
  int polls = 0;
  const auto h = contact_angle_histogram(ci, cj, n, keep, 18, [&] { return ++polls > 0; });
  long long total = 0;
  for (long long v : h) total += v;
  CHECK(total == 2LL * c * (c - 1) / 2);
  CHECK(polls >= 2);
  CHECK(h == contact_angle_histogram(ci, cj, n, keep, 18));  // the poll changes no count
  CHECK_THROWS_AS(contact_angle_histogram(ci, cj, n, keep, 18,
                                          []() -> bool { throw std::runtime_error("stop"); }),
                  std::runtime_error);
}

TEST_CASE("pair distance histogram: cell list equals the direct loop", "[observables]") {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int n = 500;
  const Vec3 L(7.0, 8.0, 9.0);
  Positions x(n, 3);
  for (int p = 0; p < n; ++p)
    for (int a = 0; a < 3; ++a) x(p, a) = (u(rng) * 3.0 - 1.0) * L[a];  // also outside the box
  std::vector<char> keep(n, 1);
  for (int p = 0; p < n; p += 7) keep[p] = 0;
  const Box box(L, {true, true, true});
  const double r_max = 2.3;
  const int nbins = 23;
  const auto h = pair_distance_histogram(x, keep, box, r_max, nbins);
  std::vector<long long> ref(nbins, 0);
  for (int p = 0; p < n; ++p)
    for (int q = p + 1; q < n; ++q) {
      if (!keep[p] || !keep[q]) continue;
      Vec3 d = (x.row(q) - x.row(p)).transpose();
      for (int a = 0; a < 3; ++a) d[a] -= L[a] * std::round(d[a] / L[a]);
      const double r = d.norm();
      if (r < r_max) ++ref[static_cast<int>(r / r_max * nbins)];
    }
  CHECK(h == ref);
  CHECK_THROWS_AS(pair_distance_histogram(x, keep, box, 3.6, nbins), InvalidArgument);
  const Box open(L, {true, true, false});
  CHECK_THROWS_AS(pair_distance_histogram(x, keep, open, 1.0, nbins), InvalidArgument);
}

TEST_CASE("per-particle stress of one contact", "[observables]") {
  // Two particles, branch r = (0.6, 0.8, 0) (|r| = 1), force F = 2: each gets
  // (F / 2) n (x) r / v = r (x) r / v.
  std::vector<int> ci{0}, cj{1};
  std::vector<double> f{2.0};
  Positions r(1, 3);
  r << 0.6, 0.8, 0.0;
  std::vector<char> use{1};
  Eigen::VectorXd v(2);
  v << 2.0, 4.0;
  const auto s = particle_stress(ci, cj, f, r, use, v);
  CHECK(s(0, 0) == Approx(0.36 / 2.0));
  CHECK(s(0, 1) == Approx(0.48 / 2.0));
  CHECK(s(0, 4) == Approx(0.64 / 2.0));
  CHECK(s(1, 1) == Approx(0.48 / 4.0));
  CHECK(s(1, 3) == Approx(0.48 / 4.0));
  CHECK(s(0, 8) == 0.0);
  use[0] = 0;
  CHECK(particle_stress(ci, cj, f, r, use, v).cwiseAbs().maxCoeff() == 0.0);
  v[1] = 0.0;
  CHECK_THROWS_AS(particle_stress(ci, cj, f, r, use, v), InvalidArgument);
}
