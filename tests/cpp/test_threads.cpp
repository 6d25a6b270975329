// Threads inside one call (threads.hpp): the force loop, the neighbour list, the minimisers,
// MD and the Hessian give the same bits on 1, 2, 3 and 8 threads, and both ways of the
// threaded force loop (by spans, or with the second pass) give the one-pass loop's forces.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "forcehet/hessian.hpp"
#include "forcehet/integrate.hpp"
#include "forcehet/lbfgs.hpp"
#include "forcehet/minimize.hpp"
#include "forcehet/threads.hpp"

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

// N random centres at packing fraction phi in a box of aspect (ax, 1, 1), radii 0.5 or 0.7
// (seeded). N is above kMinParallel, so that the loops do start threads.
Scene scene(unsigned seed, int n, double phi, double ax = 1.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::VectorXd r(n);
  double vol = 0.0;
  for (int p = 0; p < n; ++p) {
    r[p] = u(rng) < 0.5 ? 0.5 : 0.7;
    vol += 4.0 / 3.0 * std::acos(-1.0) * r[p] * r[p] * r[p];
  }
  const double L = std::cbrt(vol / phi / ax);
  Scene s{Positions(n, 3), r, Box(Vec3(ax * L, L, L), {true, true, true})};
  for (int p = 0; p < n; ++p)
    for (int a = 0; a < 3; ++a) s.x(p, a) = u(rng) * s.box.length[a];
  return s;
}

// The scene with its particles renumbered in order of height (z), as a lattice built layer by
// layer numbers them: the rows of neighbouring spans then meet in few places, and the threaded
// loop adds the forces by spans; in the random order it takes the second pass.
Scene by_height(Scene s) {
  std::vector<int> order(static_cast<std::size_t>(s.x.rows()));
  for (std::size_t p = 0; p < order.size(); ++p) order[p] = static_cast<int>(p);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return s.x(a, 2) < s.x(b, 2); });
  Scene out{Positions(s.x.rows(), 3), Eigen::VectorXd(s.x.rows()), s.box};
  for (std::size_t p = 0; p < order.size(); ++p) {
    out.x.row(static_cast<long>(p)) = s.x.row(order[p]);
    out.r[static_cast<long>(p)] = s.r[order[p]];
  }
  return out;
}

// The share of a list's forces the threaded loop defers when split into `spans` spans.
double deferred_share(const forcehet::NeighborList& list, int spans) {
  const auto& plan = list.prepare_spans(spans);
  return static_cast<double>(plan.deferred_first.back()) / static_cast<double>(plan.entries);
}

bool same_bits(const Positions& a, const Positions& b) {
  return a.rows() == b.rows() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

// Everything a run produced, to compare across thread counts.
struct Outcome {
  Positions x;
  double energy = 0.0, fmax = 0.0;
  long steps = 0;
  bool operator==(const Outcome& o) const {
    return same_bits(x, o.x) && std::memcmp(&energy, &o.energy, sizeof energy) == 0 &&
           std::memcmp(&fmax, &o.fmax, sizeof fmax) == 0 && steps == o.steps;
  }
};

Outcome minimise(const Scene& s, const std::string& method) {
  ForceField ff(Harmonic{1.0}, s.r, s.box, 0.1);
  Positions x = s.x;
  forcehet::StopCriteria stop;
  stop.max_steps = 200;
  forcehet::MinimizeResult r;
  if (method == "fire") r = forcehet::minimize_fire(ff, x, stop);
  if (method == "cg") r = forcehet::minimize_cg(ff, x, stop);
  if (method == "lbfgs") r = forcehet::minimize_lbfgs(ff, x, stop);
  return {x, r.energy, r.max_force, r.steps};
}

Outcome md(const Scene& s) {
  ForceField ff(Harmonic{1.0}, s.r, s.box, 0.1);
  Positions x = s.x, v = Positions::Zero(s.x.rows(), 3);
  forcehet::MdParams p;
  p.dt = 0.05;
  p.damping = 0.1;
  p.temperature = 1e-4;
  p.seed = 3;
  p.max_steps = 100;
  const auto r = forcehet::run_md(ff, x, v, p, 1.0, 1.0);
  return {x, r.energy, r.max_force, r.steps};
}

// Restores the default thread count when a test ends.
struct Threads {
  explicit Threads(int n) { forcehet::set_num_threads(n); }
  ~Threads() { forcehet::set_num_threads(0); }
};

}  // namespace

TEST_CASE("minimisers and MD give the same bits on any thread count", "[threads]") {
  // Cubic (cell pairs) and thin (per-particle scan over images) boxes.
  const Scene cubic = scene(7, 3000, 0.66), thin = scene(9, 2600, 0.55, 0.02);
  REQUIRE(thin.box.length[0] < 3 * 1.5);
  for (const Scene* s : {&cubic, &thin}) {
    std::vector<Outcome> runs[4];
    for (const int n : {1, 2, 3, 8}) {
      Threads t(n);
      REQUIRE(forcehet::num_threads() == n);
      runs[0].push_back(minimise(*s, "fire"));
      runs[1].push_back(minimise(*s, "cg"));
      runs[2].push_back(minimise(*s, "lbfgs"));
      runs[3].push_back(md(*s));
    }
    for (auto& r : runs) {
      REQUIRE(r[0].steps > 0);
      for (std::size_t q = 1; q < r.size(); ++q) CHECK(r[q] == r[0]);
    }
  }
}

TEST_CASE("the threaded force loop gives the one-pass loop's forces", "[threads]") {
  const Scene s = scene(11, 5000, 0.70);
  forcehet::NeighborList list(0.1);
  list.build(s.x, s.r, s.box);
  Positions f1(s.x.rows(), 3), f4(s.x.rows(), 3);
  forcehet::Evaluation e1, e4;
  {
    Threads t(1);
    e1 = forcehet::pair_forces(Harmonic{1.0}, list, s.x.data(), s.r.data(), f1.data(), 5000);
  }
  {
    Threads t(4);
    e4 = forcehet::pair_forces(Harmonic{1.0}, list, s.x.data(), s.r.data(), f4.data(), 5000);
  }
  CHECK(same_bits(f1, f4));
  CHECK(e1.energy == e4.energy);
  CHECK(e1.contacts == e4.contacts);
  CHECK(e1.virial == e4.virial);
  REQUIRE(e1.contacts > 1000);
  // And the plain reference loop agrees to round-off (it sums in another order).
  Positions fr(s.x.rows(), 3);
  const auto er =
      forcehet::pair_forces(Harmonic{1.0}, list.pairs(), s.x.data(), s.r.data(), fr.data(), 5000);
  CHECK((fr - f4).cwiseAbs().maxCoeff() <= 1e-12 * f4.cwiseAbs().maxCoeff());
  CHECK(std::abs(er.energy - e4.energy) <= 1e-12 * er.energy);
}

TEST_CASE("the threaded force loop by spans gives the one-pass loop's forces", "[threads]") {
  const Scene random = scene(23, 8000, 0.70), s = by_height(random);
  forcehet::NeighborList list(0.1), random_list(0.1);
  list.build(s.x, s.r, s.box);
  random_list.build(random.x, random.r, random.box);
  // The two orders take the two ways of the threaded loop.
  CHECK(deferred_share(list, 2) <= forcehet::kMaxDeferredShare);
  CHECK(deferred_share(list, 3) <= forcehet::kMaxDeferredShare);
  CHECK(deferred_share(random_list, 2) > forcehet::kMaxDeferredShare);
  // Every particle is added to at once by one span or deferred, and the runs of deferred
  // forces follow the spans.
  const auto& plan = list.prepare_spans(3);
  REQUIRE(plan.begin.front() == 0);
  REQUIRE(plan.begin.back() == 8000);
  for (int j = 0; j < 8000; ++j) CHECK(plan.owner[j] >= -1);
  for (int q = 0; q < 3; ++q) CHECK(plan.deferred_first[q] <= plan.deferred_first[q + 1]);
  CHECK(plan.deferred_first.back() > 0);
  // Each span's inner rows, which run without the ownership test, are its longest run of
  // rows that own their particle and every partner.
  auto clean = [&](long i, int q) {
    if (plan.owner[i] != q) return false;
    for (int k = list.first()[i]; k < list.first()[i + 1]; ++k)
      if (plan.owner[list.partner()[k]] != q) return false;
    return true;
  };
  for (int q = 0; q < 3; ++q) {
    long longest = 0, run = 0;
    for (long i = plan.begin[q]; i < plan.begin[q + 1]; ++i) {
      run = clean(i, q) ? run + 1 : 0;
      longest = std::max(longest, run);
    }
    CHECK(plan.inner_begin[q] >= plan.begin[q]);
    CHECK(plan.inner_end[q] <= plan.begin[q + 1]);
    CHECK(plan.inner_end[q] - plan.inner_begin[q] == longest);
    CHECK(longest > (plan.begin[q + 1] - plan.begin[q]) / 4);  // this scene: a third to a half
    for (long i = plan.inner_begin[q]; i < plan.inner_end[q]; ++i) CHECK(clean(i, q));
  }
  Positions f1(8000, 3), fn(8000, 3);
  forcehet::Evaluation e1;
  {
    Threads t(1);
    e1 = forcehet::pair_forces(Harmonic{1.0}, list, s.x.data(), s.r.data(), f1.data(), 8000);
  }
  REQUIRE(e1.contacts > 1000);
  for (const int n : {2, 3, 8}) {
    Threads t(n);
    fn.setConstant(NAN);
    const auto en =
        forcehet::pair_forces(Harmonic{1.0}, list, s.x.data(), s.r.data(), fn.data(), 8000);
    CHECK(same_bits(f1, fn));
    CHECK(std::memcmp(&e1.energy, &en.energy, sizeof(double)) == 0);
    CHECK(e1.contacts == en.contacts);
    CHECK(e1.virial == en.virial);
  }
  // A particle moved too far is caught on the span path too, in a span's inner rows or not.
  for (const int n : {2, 3}) {
    const auto& split = list.prepare_spans(n);
    const long inner = (split.inner_begin[n - 1] + split.inner_end[n - 1]) / 2;
    for (const long i : {7999L, inner}) {
      Positions moved = s.x;
      moved(i, 0) += 0.2;
      Threads t(n);
      const auto ev =
          forcehet::pair_forces(Harmonic{1.0}, list, moved.data(), s.r.data(), fn.data(), 8000,
                                list.reference().data(), list.max_move());
      CHECK(ev.stale);
    }
  }
  // And whole runs: FIRE, CG, L-BFGS and MD on the renumbered scene.
  std::vector<Outcome> runs[4];
  for (const int n : {1, 2, 3}) {
    Threads t(n);
    runs[0].push_back(minimise(s, "fire"));
    runs[1].push_back(minimise(s, "cg"));
    runs[2].push_back(minimise(s, "lbfgs"));
    runs[3].push_back(md(s));
  }
  for (auto& r : runs) {
    REQUIRE(r[0].steps > 0);
    for (std::size_t q = 1; q < r.size(); ++q) CHECK(r[q] == r[0]);
  }
}

TEST_CASE("a stale list is detected on any thread count", "[threads]") {
  const Scene s = scene(13, 4000, 0.66);
  forcehet::NeighborList list(0.1);
  list.build(s.x, s.r, s.box);
  Positions moved = s.x, f(s.x.rows(), 3);
  moved(3500, 1) += 0.2;  // more than skin / 2, in a late block
  for (const int n : {1, 2, 8}) {
    Threads t(n);
    const auto ev = forcehet::pair_forces(Harmonic{1.0}, list, moved.data(), s.r.data(), f.data(),
                                          4000, list.reference().data(), list.max_move());
    CHECK(ev.stale);
  }
}

TEST_CASE("neighbour lists and Hessians are the same on any thread count", "[threads]") {
  const Scene cubic = scene(17, 3000, 0.70), thin = scene(19, 2600, 0.60, 0.02);
  for (const Scene* s : {&cubic, &thin}) {
    std::vector<forcehet::Pair> pairs[2];
    forcehet::Hessian h[2];
    forcehet::NeighborList lists[2] = {forcehet::NeighborList(0.1), forcehet::NeighborList(0.1)};
    int q = 0;
    for (const int n : {1, 3}) {
      Threads t(n);
      forcehet::NeighborList& list = lists[q];
      list.build(s->x, s->r, s->box);
      pairs[q] = list.pairs();
      h[q] = forcehet::build_hessian(s->x, s->r, s->box, forcehet::PotentialKind::of<Harmonic>(),
                                     1.0, false);
      ++q;
    }
    REQUIRE(pairs[0].size() == pairs[1].size());
    for (std::size_t k = 0; k < pairs[0].size(); ++k) {
      CHECK(pairs[0][k].i == pairs[1][k].i);
      CHECK(pairs[0][k].j == pairs[1][k].j);
      CHECK(pairs[0][k].shift == pairs[1][k].shift);
    }
    // The rows, built in blocks in parallel: the same arrays, and the shift table numbered in
    // the order a single pass over the pairs meets the shifts.
    CHECK(lists[0].first() == lists[1].first());
    CHECK(lists[0].unshifted_end() == lists[1].unshifted_end());
    CHECK(lists[0].partner() == lists[1].partner());
    CHECK(lists[0].image() == lists[1].image());
    REQUIRE(lists[0].shifts().size() == lists[1].shifts().size());
    std::vector<forcehet::Vec3> met{forcehet::Vec3::Zero()};
    for (const forcehet::Pair& p : pairs[1])
      if (std::find(met.begin(), met.end(), p.shift) == met.end()) met.push_back(p.shift);
    REQUIRE(met.size() == lists[1].shifts().size());
    CHECK(met.size() > 2);  // pairs across several faces of the box
    for (std::size_t k = 0; k < met.size(); ++k) {
      CHECK(lists[0].shifts()[k] == met[k]);
      CHECK(lists[1].shifts()[k] == met[k]);
    }
    REQUIRE(h[0].matrix.nonZeros() == h[1].matrix.nonZeros());
    const auto nnz = static_cast<std::size_t>(h[0].matrix.nonZeros());
    CHECK(std::memcmp(h[0].matrix.valuePtr(), h[1].matrix.valuePtr(), nnz * sizeof(double)) == 0);
    CHECK(std::memcmp(h[0].matrix.innerIndexPtr(), h[1].matrix.innerIndexPtr(),
                      nnz * sizeof(int)) == 0);
  }
}

TEST_CASE("the thread count is validated", "[threads]") {
  CHECK_THROWS_AS(forcehet::set_num_threads(-1), forcehet::InvalidArgument);
  CHECK_THROWS_AS(forcehet::set_num_threads(forcehet::kMaxThreads + 1), forcehet::InvalidArgument);
  Threads t(5);
  CHECK(forcehet::num_threads() == 5);
  CHECK(forcehet::num_threads_set());
}
