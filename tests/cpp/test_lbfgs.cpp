// The L-BFGS memory (lbfgs.hpp): its two-loop direction against the dense inverse-Hessian
// recursion it stands for, with the ring full and wrapped, a pair refused for its curvature,
// and on several threads.
#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <cmath>
#include <random>
#include <vector>

#include "forcehet/lbfgs.hpp"

using forcehet::Positions;
using forcehet::detail::LbfgsMemory;

namespace {

Positions random_array(std::mt19937_64& rng, int n) {
  std::normal_distribution<double> g(0.0, 1.0);
  Positions a(n, 3);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) a(i, c) = g(rng);
  return a;
}

Eigen::VectorXd flat(const Positions& a) {
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.size());
}

// H f for the BFGS inverse Hessian built densely from the pairs (oldest first), starting from
// gamma I with gamma = s.y / y.y of the newest pair: H <- V^T H V + rho s s^T, V = I - rho y s^T.
Eigen::VectorXd dense_direction(const std::vector<Positions>& s, const std::vector<Positions>& y,
                                const Positions& f) {
  const Eigen::Index dim = f.size();
  const Eigen::VectorXd sn = flat(s.back()), yn = flat(y.back());
  Eigen::MatrixXd h = sn.dot(yn) / yn.dot(yn) * Eigen::MatrixXd::Identity(dim, dim);
  for (std::size_t p = 0; p < s.size(); ++p) {
    const Eigen::VectorXd sp = flat(s[p]), yp = flat(y[p]);
    const double rho = 1.0 / sp.dot(yp);
    const Eigen::MatrixXd v = Eigen::MatrixXd::Identity(dim, dim) - rho * yp * sp.transpose();
    h = v.transpose() * h * v + rho * sp * sp.transpose();
  }
  return h * flat(f);
}

// Offers the pair (s, y) through the memory's spare slot, as LbfgsMethod does.
bool offer(LbfgsMemory& memory, const Positions& s, const Positions& y) {
  memory.spare_s() = s;
  memory.spare_y() = y;
  return memory.push_spare(flat(s).dot(flat(y)), flat(y).dot(flat(y)));
}

void check_direction(int n, int threads) {
  forcehet::set_num_threads(threads);
  std::mt19937_64 rng(7);
  const long m = 3;
  LbfgsMemory memory(m, n);
  std::vector<Positions> kept_s, kept_y;  // what the memory should hold, oldest first
  for (int p = 0; p < 6; ++p) {
    Positions s = random_array(rng, n);
    Positions y = s + 0.3 * random_array(rng, n);  // s.y > 0 for these sizes
    REQUIRE(offer(memory, s, y));
    kept_s.push_back(s);
    kept_y.push_back(y);
    if (p == 3) {  // a pair of negative curvature is refused and changes nothing
      REQUIRE_FALSE(offer(memory, s, -y));
    }
  }
  REQUIRE(memory.size() == m);
  kept_s.erase(kept_s.begin(), kept_s.end() - m);
  kept_y.erase(kept_y.begin(), kept_y.end() - m);
  const Positions f = random_array(rng, n);
  Positions d(n, 3);
  const double fd = memory.direction(f, d);
  const Eigen::VectorXd want = dense_direction(kept_s, kept_y, f);
  CHECK((flat(d) - want).norm() <= 1e-11 * want.norm());
  CHECK(std::abs(fd - flat(f).dot(flat(d))) <= 1e-12 * std::abs(fd) + 1e-300);
  forcehet::set_num_threads(0);
}

}  // namespace

TEST_CASE("L-BFGS two-loop direction equals the dense BFGS inverse Hessian", "[lbfgs]") {
  check_direction(7, 1);
}

TEST_CASE("L-BFGS direction over several blocks on several threads", "[lbfgs][threads]") {
  // 2,500 particles: three blocks, so the fused passes' block sums are exercised; dense
  // matrices of 7,500^2 would be too large, so the single-block reference is the check: the
  // same memory gives the same bits on 1 and 3 threads, and the direction solves the secant
  // equation of the newest pair, H y = s.
  const int n = 2500;
  std::vector<Positions> dirs;
  for (int threads : {1, 3}) {
    forcehet::set_num_threads(threads);
    std::mt19937_64 rng(11);
    LbfgsMemory memory(2, n);
    Positions s = random_array(rng, n), y = s + 0.2 * random_array(rng, n);
    REQUIRE(offer(memory, s, y));
    Positions s2 = random_array(rng, n), y2 = s2 + 0.2 * random_array(rng, n);
    REQUIRE(offer(memory, s2, y2));
    Positions d(n, 3);
    memory.direction(y2, d);  // H applied to the newest y
    CHECK((flat(d) - flat(s2)).norm() <= 1e-10 * flat(s2).norm());
    dirs.push_back(d);
  }
  forcehet::set_num_threads(0);
  CHECK(dirs[0] == dirs[1]);
}
