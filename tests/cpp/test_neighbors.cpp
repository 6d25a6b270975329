// The cell list + Verlet list against brute force and against a naive all-images loop written
// here, for boxes of every size (anisotropic, tiny, open axes), and the skin logic of update().
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "forcehet/neighbors.hpp"

using forcehet::Box;
using forcehet::NeighborList;
using forcehet::Pair;
using forcehet::Positions;
using forcehet::Vec3;

namespace {

using Key = std::tuple<int, int, long, long, long>;

// (i, j, integer image) with i <= j and, for i == j, the lexicographically positive image.
Key canonical(int i, int j, std::array<long, 3> q) {
  if (i > j) {
    std::swap(i, j);
    for (auto& v : q) v = -v;
  }
  if (i == j) {
    for (long v : q) {
      if (v > 0) break;
      if (v < 0) {
        for (auto& w : q) w = -w;
        break;
      }
    }
  }
  return Key{i, j, q[0], q[1], q[2]};
}

std::set<Key> keys(const std::vector<Pair>& pairs, const Box& box) {
  std::set<Key> out;
  for (const Pair& p : pairs) {
    std::array<long, 3> q{};
    for (int a = 0; a < 3; ++a) {
      const double img = p.shift[a] / box.length[a];
      q[a] = std::lround(img);
      REQUIRE(std::abs(img - static_cast<double>(q[a])) < 1e-9);  // exact multiples of L
      if (!box.periodic[a]) REQUIRE(p.shift[a] == 0.0);
    }
    const bool fresh = out.insert(canonical(p.i, p.j, q)).second;
    REQUIRE(fresh);  // no (pair, image) twice
  }
  return out;
}

// Every image within +-M boxes (M generous) of the raw difference: no folding at all.
std::set<Key> naive(const Positions& x, const Eigen::VectorXd& r, const Box& box, double skin) {
  std::set<Key> out;
  const int n = static_cast<int>(x.rows());
  std::array<long, 3> lo{}, hi{};
  const double reach = 2.0 * r.maxCoeff() + skin;
  for (int a = 0; a < 3; ++a) {
    if (!box.periodic[a]) continue;
    const double span = x.col(a).maxCoeff() - x.col(a).minCoeff();
    const long m = static_cast<long>(std::ceil((span + reach) / box.length[a])) + 1;
    lo[a] = -m;
    hi[a] = m;
  }
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j)
      for (long q0 = lo[0]; q0 <= hi[0]; ++q0)
        for (long q1 = lo[1]; q1 <= hi[1]; ++q1)
          for (long q2 = lo[2]; q2 <= hi[2]; ++q2) {
            if (i == j && q0 == 0 && q1 == 0 && q2 == 0) continue;
            const Vec3 d = (x.row(j) - x.row(i)).transpose() +
                           Vec3(q0 * box.length[0], q1 * box.length[1], q2 * box.length[2]);
            const double cut = r[i] + r[j] + skin;
            if (d.squaredNorm() < cut * cut) out.insert(canonical(i, j, {q0, q1, q2}));
          }
  return out;
}

struct Scene {
  Positions x;
  Eigen::VectorXd r;
  Box box;
};

Scene random_scene(unsigned seed, int n, Vec3 L, std::array<bool, 3> periodic, double spread) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-spread, 1.0 + spread), ur(0.35, 0.6);
  Scene s{Positions(n, 3), Eigen::VectorXd(n), Box(L, periodic)};
  for (int p = 0; p < n; ++p) {
    for (int a = 0; a < 3; ++a) s.x(p, a) = u(rng) * L[a];  // unwrapped on purpose
    s.r[p] = ur(rng);
  }
  return s;
}

}  // namespace

TEST_CASE("cell list equals brute force and a naive all-images loop", "[neighbors]") {
  struct Case {
    int n;
    Vec3 L;
    std::array<bool, 3> periodic;
  };
  const std::vector<Case> cases = {
      {60, {4.0, 4.0, 4.0}, {true, true, true}},     // 3 cells a side: the half stencil
      {400, {8.0, 7.0, 9.0}, {true, true, true}},    // 6-7 cells a side
      {300, {8.0, 7.0, 6.0}, {false, true, false}},  // half stencil, open and periodic
      {80, {7.0, 3.1, 2.3}, {true, true, true}},     // anisotropic, < 3 cells along z
      {12, {1.5, 1.5, 1.5}, {true, true, true}},     // shorter than twice the reach
      {5, {0.8, 2.0, 0.9}, {true, true, true}},      // particles touch their own images
      {3, {0.6, 0.6, 0.6}, {true, true, true}},      // many images per pair
      {50, {5.0, 4.0, 3.0}, {true, true, false}},    // open z
      {30, {3.0, 3.0, 3.0}, {false, false, false}}, {20, {1.2, 8.0, 1.1}, {true, false, true}},
  };
  unsigned seed = 1;
  for (const Case& c : cases)
    for (double skin : {0.0, 0.25}) {
      const Scene s = random_scene(seed++, c.n, c.L, c.periodic, 0.5);
      NeighborList list(skin);
      list.build(s.x, s.r, s.box);
      const auto ref = naive(s.x, s.r, s.box, skin);
      CHECK(!ref.empty());
      CHECK(keys(list.pairs(), s.box) == ref);
      CHECK(keys(forcehet::brute_force_pairs(s.x, s.r, s.box, skin), s.box) == ref);
      // Each listed pair is within its cutoff with the shift it carries.
      for (const Pair& p : list.pairs()) {
        const Vec3 d = (s.x.row(p.j) - s.x.row(p.i)).transpose() + p.shift;
        CHECK(d.norm() < s.r[p.i] + s.r[p.j] + skin);
      }
    }
}

TEST_CASE("fcc with one cell: 4 particles, 12 images of the other 3 each", "[neighbors]") {
  const double a =
      std::cbrt(std::sqrt(2.0) * std::acos(-1.0) / 6.0 / 0.742);  // nearest-neighbour distance
  const double side = a * std::sqrt(2.0);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Positions x(4, 3);
  for (int p = 0; p < 4; ++p)
    for (int c = 0; c < 3; ++c) x(p, c) = (basis[p][c] + 0.25) * side;
  const Eigen::VectorXd r = Eigen::VectorXd::Constant(4, 0.5);
  const Box box(Vec3::Constant(side), {true, true, true});
  NeighborList list(0.0);
  list.build(x, r, box);
  REQUIRE(list.pairs().size() == 24);
  std::array<int, 4> z{};
  std::array<std::array<int, 4>, 4> per_pair{};
  for (const Pair& p : list.pairs()) {
    CHECK(p.i != p.j);
    ++z[p.i];
    ++z[p.j];
    ++per_pair[p.i][p.j];
    const Vec3 d = (x.row(p.j) - x.row(p.i)).transpose() + p.shift;
    CHECK(d.norm() == Approx(a).epsilon(1e-13));
  }
  for (int p = 0; p < 4; ++p) CHECK(z[p] == 12);
  for (int p = 0; p < 4; ++p)
    for (int q = p + 1; q < 4; ++q) CHECK(per_pair[p][q] + per_pair[q][p] == 4);
}

TEST_CASE("update() rebuilds only past half the skin, and the stale list stays complete",
          "[neighbors]") {
  const double skin = 0.2;
  Scene s = random_scene(77, 120, {5.0, 5.0, 5.0}, {true, true, true}, 0.0);
  NeighborList list(skin);
  CHECK(list.update(s.x, s.r, s.box));  // never built: builds
  CHECK(list.builds() == 1);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  // Moves of at most 0.099 < skin / 2: no rebuild, and every pair now closer than r_i + r_j
  // is still in the list with the same image (the Verlet guarantee).
  Positions y = s.x;
  for (int p = 0; p < y.rows(); ++p) {
    Vec3 v(g(rng), g(rng), g(rng));
    y.row(p) += (0.099 * v / v.norm()).transpose();
  }
  CHECK(list.max_displacement(y) <= 0.5 * skin);
  CHECK_FALSE(list.update(y, s.r, s.box));
  CHECK(list.builds() == 1);
  const auto stale = keys(list.pairs(), s.box);
  for (const Key& k : naive(y, s.r, s.box, 0.0)) CHECK(stale.count(k) == 1);
  // One particle past half the skin: rebuild, and the list equals a fresh one.
  y(3, 0) += 0.2;
  CHECK(list.max_displacement(y) > 0.5 * skin);
  CHECK(list.update(y, s.r, s.box));
  CHECK(list.builds() == 2);
  CHECK(keys(list.pairs(), s.box) == naive(y, s.r, s.box, skin));
  // A different particle count forces a rebuild too.
  Scene t = random_scene(78, 10, {5.0, 5.0, 5.0}, {true, true, true}, 0.0);
  CHECK(list.update(t.x, t.r, t.box));
  CHECK(keys(list.pairs(), t.box) == naive(t.x, t.r, t.box, skin));
}

TEST_CASE("positions many boxes away are folded correctly", "[neighbors]") {
  Scene s = random_scene(9, 40, {3.0, 4.0, 5.0}, {true, true, true}, 0.0);
  NeighborList list(0.1);
  list.build(s.x, s.r, s.box);
  const auto ref = keys(list.pairs(), s.box);
  // Shift every particle by a different whole number of boxes: the same interactions, with
  // images that compensate.
  Positions y = s.x;
  for (int p = 0; p < y.rows(); ++p)
    for (int a = 0; a < 3; ++a) y(p, a) += ((p * 7 + a * 3) % 11 - 5) * s.box.length[a];
  list.build(y, s.r, s.box);
  std::set<std::tuple<int, int, double>> a, b;
  for (const Pair& p : list.pairs()) {
    const Vec3 d = (y.row(p.j) - y.row(p.i)).transpose() + p.shift;
    b.insert({p.i, p.j, std::round(d.norm() * 1e9)});
  }
  list.build(s.x, s.r, s.box);
  for (const Pair& p : list.pairs()) {
    const Vec3 d = (s.x.row(p.j) - s.x.row(p.i)).transpose() + p.shift;
    a.insert({p.i, p.j, std::round(d.norm() * 1e9)});
  }
  CHECK(!a.empty());
  CHECK(a == b);
  CHECK(ref.size() == a.size());
}

TEST_CASE("bad input to the neighbour list", "[neighbors]") {
  CHECK_THROWS_AS(NeighborList(-0.1), forcehet::InvalidArgument);
  CHECK_THROWS_AS(NeighborList(NAN), forcehet::InvalidArgument);
  CHECK_THROWS_AS(Box(Vec3(1.0, 0.0, 1.0), {true, true, true}), forcehet::InvalidArgument);
  CHECK_THROWS_AS(Box(Vec3(1.0, -1.0, 1.0), {true, true, true}), forcehet::InvalidArgument);
  Scene s = random_scene(3, 10, {3.0, 3.0, 3.0}, {true, true, true}, 0.0);
  NeighborList list(0.1);
  const Eigen::VectorXd short_radii = s.r.head(5);
  CHECK_THROWS_AS(list.build(s.x, short_radii, s.box), forcehet::InvalidArgument);
  // Empty: no pairs, no crash.
  const Positions none(0, 3);
  const Eigen::VectorXd no_radii(0);
  list.build(none, no_radii, s.box);
  CHECK(list.pairs().empty());
  CHECK(forcehet::brute_force_pairs(none, no_radii, s.box, 0.1).empty());
}
