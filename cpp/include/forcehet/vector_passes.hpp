// Fused passes over N x 3 arrays for the minimisers' vector work (minimize.hpp, lbfgs.hpp).
//
// Away from the force loop a minimiser's time goes to passes over its 3 N-double arrays, which
// at N ~ 1e4 and beyond stream from outside the core's cache: an update followed by a dot
// product reads the arrays twice. Each kernel here does such a sequence in one pass, with the
// same sums in the same order as the sequence (vec::dot's pattern: four interleaved partial
// sums per block, the blocks in block order), so a minimiser gives the same bits with or
// without them, on any thread count. The block kernels take restrict-qualified arrays so that
// their loops vectorise; the callers guarantee that the arrays do not overlap.
#pragma once

#include <array>

#include "forcehet/threads.hpp"

namespace forcehet {
namespace vec {

/// One block [k, stop) of components of d <- (src + c y) scale, src being f (FromF) or d
/// itself, returning w . (new d) in vec::dot's pattern: the update and the next dot product
/// of the two-loop recursion. The block is updated first and then summed while it is still
/// in the core's first-level cache (a block of kBlock particles is 24 kB an array), so memory
/// is read once; two simple loops vectorise where one loop with both did not.
template <bool FromF, bool Scaled>
double update_dot_block(double* __restrict d, const double* __restrict f, double c,
                        const double* __restrict y, double scale, const double* __restrict w,
                        long k, long stop) {
  for (long i = k; i < stop; ++i) {
    double v = (FromF ? f[i] : d[i]) + c * y[i];
    if constexpr (Scaled) v *= scale;
    d[i] = v;
  }
  return lane_sum(k, stop, [&](long i) { return w[i] * d[i]; });
}

/// update_dot_block over the blocks of n particles (N x 3 arrays), summed in block order.
template <bool FromF, bool Scaled = false>
double update_dot(double* d, const double* f, double c, const double* y, const double* w, long n,
                  double scale = 1.0) {
  return reduce_blocks(
      n, 0.0,
      [&](long begin, long end) {
        return update_dot_block<FromF, Scaled>(d, f, c, y, scale, w, 3 * begin, 3 * end);
      },
      [](double u, double v) { return u + v; });
}

/// One block [k, stop) of x0 <- x, x <- x0 + a d: the first step of a line search.
inline void copy_and_step_block(double* __restrict x, double* __restrict x0,
                                const double* __restrict d, double a, long k, long stop) {
  for (; k < stop; ++k) {
    const double v = x[k];
    x0[k] = v;
    x[k] = v + a * d[k];
  }
}

/// One block of s <- a d, y <- f - f_new (g_new - g_old = -(f_new - f)), returning
/// (s . y, y . y), summed from the cache as in update_dot_block.
inline std::array<double, 2> new_pair_block(double* __restrict s, double* __restrict y, double a,
                                            const double* __restrict d, const double* __restrict f,
                                            const double* __restrict f_new, long k, long stop) {
  for (long i = k; i < stop; ++i) {
    s[i] = a * d[i];
    y[i] = f[i] - f_new[i];
  }
  return {lane_sum(k, stop, [&](long i) { return s[i] * y[i]; }),
          lane_sum(k, stop, [&](long i) { return y[i] * y[i]; })};
}

/// One block of d <- f + beta d, returning f . (new d), as update_dot_block.
inline double mix_dot_block(double* __restrict d, const double* __restrict f, double beta, long k,
                            long stop) {
  for (long i = k; i < stop; ++i) d[i] = f[i] + beta * d[i];
  return lane_sum(k, stop, [&](long i) { return f[i] * d[i]; });
}

/// d <- f + beta d, returning f . (new d): the conjugate-gradient direction and its slope.
inline double mix_dot(double* d, const double* f, double beta, long n) {
  return reduce_blocks(
      n, 0.0, [&](long begin, long end) { return mix_dot_block(d, f, beta, 3 * begin, 3 * end); },
      [](double u, double v) { return u + v; });
}

/// s <- a d, y <- f - f_new, returning (s . y, y . y): a new L-BFGS pair as it is written.
inline std::array<double, 2> new_pair(double* s, double* y, double a, const double* d,
                                      const double* f, const double* f_new, long n) {
  return reduce_blocks(
      n, std::array<double, 2>{0.0, 0.0},
      [&](long begin, long end) {
        return new_pair_block(s, y, a, d, f, f_new, 3 * begin, 3 * end);
      },
      [](std::array<double, 2> u, const std::array<double, 2>& v) {
        return std::array<double, 2>{u[0] + v[0], u[1] + v[1]};
      });
}

/// x0 <- x, x <- x0 + a d over the blocks of n particles.
inline void copy_and_step(double* x, double* x0, const double* d, double a, long n) {
  for_blocks(n, threads_for(n), [&](long, long begin, long end) {
    copy_and_step_block(x, x0, d, a, 3 * begin, 3 * end);
  });
}

}  // namespace vec
}  // namespace forcehet
