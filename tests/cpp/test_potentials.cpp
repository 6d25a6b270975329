// The pair evaluators (energy, force = -dV/dr, stiffness = d2V/dr2) by hand and by finite
// differences, and the pair loop: forces = -grad E, Newton's third law, virial = -dE/dstrain.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "forcehet/forces.hpp"
#include "forcehet/neighbors.hpp"
#include "forcehet/potentials.hpp"

using forcehet::Box;
using forcehet::Harmonic;
using forcehet::Hertzian;
using forcehet::Pair;
using forcehet::Positions;
using forcehet::Vec3;

namespace {

template <class Pot>
void check_derivatives(const Pot& pot) {
  const double d = 0.93, h = 1e-6;
  for (double r : {0.5, 0.8, 0.9, 0.92, 0.925}) {  // h >= 5e-3: FD error (1e-6 / h)^2
    const double dv = (pot.energy(r + h, d) - pot.energy(r - h, d)) / (2 * h);
    CHECK(pot.force(r, d) == Approx(-dv).epsilon(1e-6));
    const double df = (pot.force(r + h, d) - pot.force(r - h, d)) / (2 * h);
    CHECK(pot.stiffness(r, d) == Approx(-df).epsilon(1e-5));
    CHECK(pot.force(r, d) > 0.0);  // repulsive
  }
  CHECK(pot.energy(d, d) == 0.0);
  CHECK(pot.force(d, d) == 0.0);
}

struct Scene {
  Positions x;
  Eigen::VectorXd r;
  Box box;
};

Scene random_scene(unsigned seed, int n, Vec3 L, std::array<bool, 3> periodic) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.35, 0.6);
  Scene s{Positions(n, 3), Eigen::VectorXd(n), Box(L, periodic)};
  for (int p = 0; p < n; ++p) {
    for (int a = 0; a < 3; ++a) s.x(p, a) = u(rng) * L[a];
    s.r[p] = ur(rng);
  }
  return s;
}

template <class Pot>
forcehet::Evaluation eval(const Pot& pot, const Positions& x, const Eigen::VectorXd& r,
                          const Box& box, Positions& f) {
  const std::vector<Pair> pairs = forcehet::brute_force_pairs(x, r, box, 0.0);
  f.resize(x.rows(), 3);
  return forcehet::pair_forces(pot, pairs, x.data(), r.data(), f.data(),
                               static_cast<int>(x.rows()));
}

// Energy of the affinely strained branch vectors b -> (I + eps) b of a fixed pair list.
template <class Pot>
double strained_energy(const Pot& pot, const std::vector<Pair>& pairs, const Positions& x,
                       const Eigen::VectorXd& r, const forcehet::Mat3& eps) {
  double e = 0.0;
  for (const Pair& p : pairs) {
    const Vec3 b =
        (forcehet::Mat3::Identity() + eps) * ((x.row(p.j) - x.row(p.i)).transpose() + p.shift);
    const double dij = r[p.i] + r[p.j];
    if (b.norm() < dij) e += pot.energy(b.norm(), dij);
  }
  return e;
}

template <class Pot>
void check_pair_loop(const Pot& pot, const Scene& s) {
  Positions f;
  const forcehet::Evaluation ev = eval(pot, s.x, s.r, s.box, f);
  REQUIRE(ev.contacts > 0);
  // Newton's third law.
  const Vec3 net = f.colwise().sum().transpose();
  CHECK(net.norm() < 1e-12 * f.cwiseAbs().maxCoeff() * s.x.rows());
  // forces = -grad E, central differences of the pair loop's own energy.
  const double h = 1e-6;
  double worst = 0.0;
  for (int p = 0; p < s.x.rows(); ++p)
    for (int a = 0; a < 3; ++a) {
      Positions xp = s.x, xm = s.x, g;
      xp(p, a) += h;
      xm(p, a) -= h;
      const double fd =
          -(eval(pot, xp, s.r, s.box, g).energy - eval(pot, xm, s.r, s.box, g).energy) / (2 * h);
      worst = std::max(worst, std::abs(fd - f(p, a)));
    }
  CHECK(worst < 1e-6 * f.cwiseAbs().maxCoeff());
  // virial = -dE/d(strain), all nine components.
  const std::vector<Pair> pairs = forcehet::brute_force_pairs(s.x, s.r, s.box, 0.1);
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      forcehet::Mat3 eps = forcehet::Mat3::Zero();
      eps(a, b) = h;
      const double de =
          strained_energy(pot, pairs, s.x, s.r, eps) - strained_energy(pot, pairs, s.x, s.r, -eps);
      CHECK(ev.virial(a, b) ==
            Approx(-de / (2 * h)).epsilon(1e-6).margin(1e-9 * ev.virial.cwiseAbs().maxCoeff()));
    }
  // The contact count and force sum agree with a direct count.
  long count = 0;
  double fsum = 0.0;
  for (const Pair& p : pairs) {
    const double r = ((s.x.row(p.j) - s.x.row(p.i)).transpose() + p.shift).norm();
    if (r < s.r[p.i] + s.r[p.j]) {
      ++count;
      fsum += pot.force(r, s.r[p.i] + s.r[p.j]);
    }
  }
  CHECK(ev.contacts == count);
  CHECK(ev.force_sum == Approx(fsum).epsilon(1e-13));
}

}  // namespace

TEST_CASE("harmonic evaluator: V = k (d - r)^2, F = 2 k (d - r), V'' = 2 k", "[potentials]") {
  const Harmonic pot{1.5};
  CHECK(pot.energy(0.9, 1.0) == Approx(1.5 * 0.01).epsilon(1e-13));
  CHECK(pot.force(0.9, 1.0) == Approx(2 * 1.5 * 0.1).epsilon(1e-13));
  CHECK(pot.stiffness(0.9, 1.0) == 3.0);
  check_derivatives(pot);
}

TEST_CASE("Hertzian evaluator: V = k (d - r)^(5/2)", "[potentials]") {
  const Hertzian pot{2.0};
  CHECK(pot.energy(0.9, 1.0) == Approx(2.0 * std::pow(0.1, 2.5)).epsilon(1e-13));
  CHECK(pot.force(0.9, 1.0) == Approx(2.5 * 2.0 * std::pow(0.1, 1.5)).epsilon(1e-13));
  CHECK(pot.stiffness(0.9, 1.0) == Approx(3.75 * 2.0 * std::sqrt(0.1)).epsilon(1e-13));
  check_derivatives(pot);
}

TEST_CASE("with_potential dispatches to the evaluator named", "[potentials]") {
  using forcehet::potential_kind;
  const double e_h = forcehet::with_potential(potential_kind("harmonic"), 1.0,
                                              [](const auto& p) { return p.energy(0.9, 1.0); });
  const double e_z = forcehet::with_potential(potential_kind("hertzian"), 1.0,
                                              [](const auto& p) { return p.energy(0.9, 1.0); });
  CHECK(e_h == Approx(0.01));
  CHECK(e_z == Approx(std::pow(0.1, 2.5)));
}

namespace {

// For every entry of the list: its name finds it, its kind dispatches to it, and its MD
// stiffness is its own.
template <class... Ts>
void check_list(forcehet::TypeList<Ts...>) {
  using forcehet::PotentialKind;
  std::size_t i = 0;
  auto check_one = [&](auto tag) {
    using Pot = typename decltype(tag)::type;
    const PotentialKind kind = forcehet::potential_kind(Pot::name);
    CHECK(kind.index() == i);
    CHECK(kind == PotentialKind::of<Pot>());
    CHECK(std::string(forcehet::potential_names[i]) == Pot::name);
    CHECK(std::string(kind.name()) == Pot::name);
    const bool same_type = forcehet::with_potential(kind, 2.0, [](const auto& pot) {
      return std::is_same_v<std::decay_t<decltype(pot)>, Pot> && pot.k == 2.0;
    });
    CHECK(same_type);
    CHECK(forcehet::md_contact_stiffness(kind, 2.0) == Pot{2.0}.md_stiffness());
    ++i;
  };
  (check_one(std::common_type<Ts>{}), ...);
}

}  // namespace

TEST_CASE("the list of pair potentials, their names and the lookup agree", "[potentials]") {
  check_list(forcehet::PairPotentials{});
  CHECK(forcehet::potential_names.size() == forcehet::PairPotentials::size);
  CHECK(std::string(forcehet::potential_names[0]) == "harmonic");
  CHECK(std::string(forcehet::potential_names[1]) == "hertzian");
  CHECK(forcehet::md_contact_stiffness(forcehet::potential_kind("harmonic"), 3.0) == 6.0);
  CHECK(forcehet::md_contact_stiffness(forcehet::potential_kind("hertzian"), 1.0) ==
        Approx(3.75 * std::sqrt(0.1)));
  try {
    forcehet::potential_kind("lennard-jones");
    FAIL("an unknown name must throw");
  } catch (const forcehet::InvalidArgument& e) {
    const std::string what = e.what();
    CHECK(what.find("'harmonic', 'hertzian'") != std::string::npos);
    CHECK(what.find("'lennard-jones'") != std::string::npos);
  }
}

TEST_CASE("pair loop: forces, third law and virial, periodic and small boxes", "[potentials]") {
  const std::vector<Scene> scenes = {
      random_scene(1, 16, {2.4, 2.4, 2.4}, {true, true, true}),
      random_scene(2, 12, {4.5, 1.6, 1.2}, {true, true, true}),  // anisotropic, small
      random_scene(3, 3, {0.9, 1.1, 1.0}, {true, true, true}),   // self-image contacts
      random_scene(4, 14, {2.5, 2.5, 2.5}, {true, false, true}),
  };
  for (const Scene& s : scenes) {
    check_pair_loop(Harmonic{1.0}, s);
    check_pair_loop(Hertzian{1.3}, s);
  }
}

TEST_CASE("ForceField keeps agreeing with a fresh evaluation as particles move", "[potentials]") {
  Scene s = random_scene(11, 60, {3.5, 3.5, 3.5}, {true, true, true});
  forcehet::ForceField<Harmonic> ff(Harmonic{1.0}, s.r, s.box, 0.1);
  std::mt19937_64 rng(12);
  std::normal_distribution<double> g(0.0, 0.005);
  Positions x = s.x, f(60, 3), f_ref;
  for (int step = 0; step < 40; ++step) {
    for (int p = 0; p < x.rows(); ++p)
      for (int a = 0; a < 3; ++a) x(p, a) += g(rng);
    const forcehet::Evaluation ev = ff.compute(x, f);
    const forcehet::Evaluation ref = eval(Harmonic{1.0}, x, s.r, s.box, f_ref);
    CHECK(ev.energy == Approx(ref.energy).epsilon(1e-12));
    CHECK(ev.contacts == ref.contacts);
    CHECK((f - f_ref).cwiseAbs().maxCoeff() < 1e-12);
  }
  CHECK(ff.evaluations() == 40);
  CHECK(ff.list_builds() > 1);   // the drift crossed half the skin
  CHECK(ff.list_builds() < 40);  // but not at every step
}

TEST_CASE("compute_forces gives the same forces, bit for bit, without the totals", "[potentials]") {
  for (const Scene& s : {random_scene(21, 40, {3.0, 3.0, 3.0}, {true, true, true}),
                         random_scene(22, 5, {1.0, 1.2, 0.9}, {true, true, true})}) {
    forcehet::ForceField<Harmonic> a(Harmonic{1.0}, s.r, s.box, 0.2), b = a;
    Positions fa(s.x.rows(), 3), fb(s.x.rows(), 3);
    const forcehet::Evaluation full = a.compute(s.x, fa);
    const forcehet::Evaluation bare = b.compute_forces(s.x, fb);
    CHECK(full.totals);
    CHECK_FALSE(bare.totals);
    CHECK(bare.energy == 0.0);
    CHECK(bare.contacts == 0);
    CHECK(full.contacts > 0);
    CHECK((fa - fb).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("grouped list: zero-shift partners first in each row, shift 0 is zero", "[neighbors]") {
  const Scene s = random_scene(23, 30, {2.2, 2.6, 2.4}, {true, true, true});
  forcehet::NeighborList list(0.3);
  list.build(s.x, s.r, s.box);
  REQUIRE(!list.shifts().empty());
  CHECK(list.shifts()[0].isZero());
  long shifted = 0;
  for (int i = 0; i < static_cast<int>(s.x.rows()); ++i) {
    const int lo = list.first()[i], mid = list.unshifted_end()[i], hi = list.first()[i + 1];
    REQUIRE(lo <= mid);
    REQUIRE(mid <= hi);
    for (int k = lo; k < mid; ++k) CHECK(list.image()[k] == 0);
    for (int k = mid; k < hi; ++k) CHECK(list.image()[k] != 0);
    shifted += hi - mid;
  }
  CHECK(shifted > 0);  // a box this small has pairs across its faces
}
