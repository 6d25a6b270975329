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
#endif

}  // namespace forcehet
