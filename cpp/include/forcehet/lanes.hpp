// Two doubles at once for the pair loop: SSE2, which every x86-64 CPU has, so the portable
// build gets it too. The lane type supports + - * / with doubles and itself (a GCC and Clang
// vector type), so the potential evaluators are written once, as templates over double and
// Lanes2. Every lane operation is the IEEE operation of the scalar path: results are the same
// bits either way.
#pragma once

#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#define FORCEHET_LANES2 1
#else
#define FORCEHET_LANES2 0
#endif

namespace forcehet {

inline double lane_sqrt(double x) {
  return std::sqrt(x);
}

#if FORCEHET_LANES2
using Lanes2 = __m128d;
inline Lanes2 lane_sqrt(Lanes2 x) {
  return _mm_sqrt_pd(x);
}
/// (lo, hi) in lanes 0 and 1.
inline Lanes2 lanes(double lo, double hi) {
  return _mm_set_pd(hi, lo);
}
/// std::min(a, b) lane by lane, with std::min's rule: b < a ? b : a.
inline Lanes2 lane_min(Lanes2 a, Lanes2 b) {
  return _mm_min_pd(b, a);
}
/// p[0], p[1] (unaligned) and back.
inline Lanes2 load2(const double* p) {
  return _mm_loadu_pd(p);
}
inline void store2(double* p, Lanes2 v) {
  _mm_storeu_pd(p, v);
}
/// (a[0], b[0]) and (a[1], b[1]).
inline Lanes2 low_lanes(Lanes2 a, Lanes2 b) {
  return _mm_unpacklo_pd(a, b);
}
inline Lanes2 high_lanes(Lanes2 a, Lanes2 b) {
  return _mm_unpackhi_pd(a, b);
}
#endif

}  // namespace forcehet
