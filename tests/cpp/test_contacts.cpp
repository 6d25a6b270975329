// The contact network: find_contacts on the fcc crystal (exact values of physics.md),
// coordination numbers, and iterative rattler removal on graphs whose cascade is known.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "forcehet/contacts.hpp"

using forcehet::Box;
using forcehet::Positions;
using forcehet::Vec3;

namespace {

// fcc with `cells`^3 conventional cells at phi = 0.742, d = 1.
struct Crystal {
  Positions x;
  Eigen::VectorXd r;
  Box box;
  double a;
};

Crystal fcc(int cells) {
  const double a = std::cbrt(std::sqrt(2.0) * std::acos(-1.0) / 6.0 / 0.742);
  const double side = a * std::sqrt(2.0);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  const int n = 4 * cells * cells * cells;
  Crystal c{Positions(n, 3), Eigen::VectorXd::Constant(n, 0.5),
            Box(Vec3::Constant(cells * side), {true, true, true}), a};
  int p = 0;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) {
          c.x.row(p++) =
              Vec3((i + b[0] + 0.25) * side, (j + b[1] + 0.25) * side, (k + b[2] + 0.25) * side)
                  .transpose();
        }
  return c;
}

}  // namespace

TEST_CASE("fcc contacts: 6 N contacts with the force of physics.md, z = 12", "[contacts]") {
  for (int cells : {1, 2, 3}) {
    const Crystal c = fcc(cells);
    const int n = static_cast<int>(c.x.rows());
    const auto cl =
        forcehet::find_contacts(c.x, c.r, c.box, forcehet::potential_kind("harmonic"), 1.0);
    REQUIRE(cl.size() == static_cast<std::size_t>(6 * n));
    for (std::size_t q = 0; q < cl.size(); ++q) {
      CHECK(cl.force[q] == Approx(1.3661713706e-3).epsilon(1e-9));
      CHECK(cl.overlap[q] == Approx(1.0 - c.a).epsilon(1e-10));
      CHECK(cl.distance[q] == Approx(c.a).epsilon(1e-13));
      CHECK(cl.contact_distance[q] == 1.0);
      CHECK(cl.normal.row(q).norm() == Approx(1.0).epsilon(1e-14));
      CHECK((cl.branch.row(q) - cl.distance[q] * cl.normal.row(q)).norm() < 1e-14);
    }
    const auto z = forcehet::coordination(cl.i, cl.j, n);
    for (int p = 0; p < n; ++p) CHECK(z[p] == 12);
    const auto rattlers = forcehet::find_rattlers(cl.i, cl.j, n);
    for (int p = 0; p < n; ++p) CHECK(rattlers[p] == 0);
  }
}

TEST_CASE("Hertzian contact forces", "[contacts]") {
  const Crystal c = fcc(2);
  const auto cl =
      forcehet::find_contacts(c.x, c.r, c.box, forcehet::potential_kind("hertzian"), 2.0);
  REQUIRE(cl.size() == 6u * 32u);
  for (double f : cl.force) CHECK(f == Approx(2.5 * 2.0 * std::pow(1.0 - c.a, 1.5)).epsilon(1e-9));
}

TEST_CASE("rattler removal cascades along a chain", "[contacts]") {
  // K5 (every node has 4 contacts: stable) and a chain 5..10 where each node touches the
  // three before it: the tip has 3 contacts, and each removal leaves the previous node with 3.
  std::vector<int> ci, cj;
  for (int a = 0; a < 5; ++a)
    for (int b = a + 1; b < 5; ++b) {
      ci.push_back(a);
      cj.push_back(b);
    }
  std::array<int, 3> prev{0, 1, 2};
  for (int q = 5; q <= 10; ++q) {
    for (int p : prev) {
      ci.push_back(p);
      cj.push_back(q);
    }
    prev = {prev[1], prev[2], q};
  }
  const int n = 11;
  const auto z = forcehet::coordination(ci, cj, n);
  CHECK(z[10] == 3);
  CHECK(z[9] == 4);
  int below = 0;
  for (int p = 0; p < n; ++p) below += z[p] < 4;
  CHECK(below == 1);  // a single pass would remove only the tip
  const auto mask = forcehet::find_rattlers(ci, cj, n);
  for (int p = 0; p < 5; ++p) CHECK(mask[p] == 0);
  for (int p = 5; p < n; ++p) CHECK(mask[p] == 1);
  // The kept set is a fixed point: every kept node has >= 4 kept partners.
  std::vector<int> kept_z(n, 0);
  for (std::size_t q = 0; q < ci.size(); ++q)
    if (!mask[ci[q]] && !mask[cj[q]]) {
      ++kept_z[ci[q]];
      ++kept_z[cj[q]];
    }
  for (int p = 0; p < n; ++p)
    if (!mask[p]) CHECK(kept_z[p] >= 4);
  // With threshold 3 nobody goes; with 5 the K5 goes too.
  for (char m : forcehet::find_rattlers(ci, cj, n, 3)) CHECK(m == 0);
  for (char m : forcehet::find_rattlers(ci, cj, n, 5)) CHECK(m == 1);
}

TEST_CASE("a self-image contact counts twice", "[contacts]") {
  Positions x(1, 3);
  x << 0.3, 1.0, 1.0;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(1, 0.5);
  const Box box(Vec3(0.9, 3.0, 3.0), {true, true, true});
  const auto cl = forcehet::find_contacts(x, r, box, forcehet::potential_kind("harmonic"), 1.0);
  REQUIRE(cl.size() == 1);
  CHECK(cl.i[0] == 0);
  CHECK(cl.j[0] == 0);
  CHECK(cl.distance[0] == Approx(0.9));
  CHECK(forcehet::coordination(cl.i, cl.j, 1)[0] == 2);
}

TEST_CASE("bad contact graphs are refused", "[contacts]") {
  using forcehet::InvalidArgument;
  const std::vector<int> i{0, 1, 2}, j{1, 2, 0}, short_j{1, 2};
  CHECK_THROWS_AS(forcehet::find_rattlers(i, short_j, 3), InvalidArgument);
  CHECK_THROWS_AS(forcehet::coordination(i, short_j, 3), InvalidArgument);
  CHECK_THROWS_AS(forcehet::find_rattlers(i, j, 2), InvalidArgument);  // index 2 >= n
  CHECK_THROWS_AS(forcehet::find_rattlers({0, -1}, {1, 2}, 3), InvalidArgument);
  CHECK(forcehet::find_rattlers({}, {}, 0).empty());
  const auto lonely = forcehet::find_rattlers({}, {}, 4);
  for (char m : lonely) CHECK(m == 1);
}

TEST_CASE("centres at one point are refused, at once or as periodic images", "[contacts]") {
  Crystal c = fcc(2);
  const auto kind = forcehet::potential_kind("harmonic");
  c.x.row(5) = c.x.row(3);
  CHECK_THROWS_AS(forcehet::find_contacts(c.x, c.r, c.box, kind, 1.0), forcehet::InvalidArgument);
  // One box length apart along a periodic axis: the same point of the periodic system (0.5
  // and 0.5 + L so that the image's difference is exact).
  c = fcc(2);
  c.x.row(3) = Vec3(0.5, 0.5, 0.5).transpose();
  c.x.row(5) = Vec3(0.5 + c.box.length[0], 0.5, 0.5).transpose();
  CHECK_THROWS_AS(forcehet::find_contacts(c.x, c.r, c.box, kind, 1.0), forcehet::InvalidArgument);
}
