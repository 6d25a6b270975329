// Threads inside one call, and the fixed blocks that keep results independent of how many
// there are.
//
// Every parallel loop of the core runs over blocks of kBlock particles. Each block's partial
// sums are taken in one fixed order by whichever thread runs it, and the blocks' partials are
// then added in block order by one thread; the block size does not depend on the thread
// count, so a run gives the same bits on 1, 2 or 64 threads. Loops without a reduction
// (x <- x + a d) are split the same way.
//
// The threads are a small pool (threads.cpp), not OpenMP's fork-join teams: the calling
// thread takes blocks itself, helpers take the rest as they wake up, and the call returns when
// every block is done, without waiting for helpers that had not started. On a machine busy
// with other work an OpenMP team waits at every loop's end for its slowest thread to be
// scheduled (docs/performance.md, "Threads inside one call"); here a helper that does not
// get a core costs nothing.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <type_traits>
#include <vector>

namespace forcehet {

/// Particles per block of every parallel loop and reduction (fixed: see the file comment).
constexpr long kBlock = 1024;
/// Below this many particles a loop runs on the calling thread alone: waking a helper costs
/// a few microseconds, more than such a loop takes.
constexpr long kMinParallel = 2 * kBlock;
/// At most this many threads.
constexpr int kMaxThreads = 1024;

/// Threads a parallel loop of the core uses: the count set by set_num_threads, or else
/// OMP_NUM_THREADS (its first entry) if set, or else the cores this process may run on.
int num_threads();

/// Sets the thread count of the core's loops (1 <= n <= kMaxThreads), or with n = 0 returns
/// to the default (OMP_NUM_THREADS, else the cores).
void set_num_threads(int n);

/// True when set_num_threads chose the count.
bool num_threads_set();

namespace detail {
/// Runs body(ctx, b) for b in [0, nb) on up to `threads` threads, the caller included, and
/// returns when all are done. With p = min(threads, nb) participants, participant t (the
/// caller is 0) first takes the blocks [nb t / p, nb (t + 1) / p). body must not throw.
void run_blocks(long nb, int threads, void (*body)(void*, long), void* ctx);
}  // namespace detail

/// Number of blocks of n particles.
inline long block_count(long n) {
  return (n + kBlock - 1) / kBlock;
}

/// Threads for a loop over n particles.
inline int threads_for(long n) {
  return n >= kMinParallel ? num_threads() : 1;
}

/// body(b, begin, end) for each block b of particles [begin, end) of n, on `threads` threads
/// (each thread claims the blocks of its share first, the same from one call to the next,
/// then helps with those left: a core slowed by other work takes fewer). body must not
/// throw.
///
/// Each block runs a copy of body, a local of its own: the caller's closure is reached
/// through a pointer, every store of the loop might alias it, and the compiler would reload
/// each captured pointer and scalar for each element. A body that captures the pointers and
/// scalars its loop reads by value (not by reference) thus runs from registers on every
/// path; bodies are copied once a block, so they capture nothing larger.
template <class Body>
void for_blocks(long n, int threads, Body&& body) {
  using Fn = std::remove_cv_t<std::remove_reference_t<Body>>;
  const long nb = block_count(n);
  if (threads <= 1 || nb <= 1) {
    for (long b = 0; b < nb; ++b) {
      Fn local = body;
      local(b, b * kBlock, std::min(n, (b + 1) * kBlock));
    }
    return;
  }
  struct Ctx {
    const Fn* body;
    long n;
  } ctx{&body, n};
  detail::run_blocks(
      nb, threads,
      [](void* c, long b) {
        const Ctx& k = *static_cast<Ctx*>(c);
        Fn local = *k.body;
        local(b, b * kBlock, std::min(k.n, (b + 1) * kBlock));
      },
      &ctx);
}

/// body(t) for each task t in [0, tasks) on `threads` threads, claimed as for_blocks claims
/// blocks: for work cut into a few fixed parts rather than blocks of particles. body must
/// not throw.
template <class Body>
void for_tasks(long tasks, int threads, Body&& body) {
  if (threads <= 1 || tasks <= 1) {
    for (long t = 0; t < tasks; ++t) body(t);
    return;
  }
  using Fn = std::remove_reference_t<Body>;
  detail::run_blocks(
      tasks, threads, [](void* c, long t) { (*static_cast<Fn*>(c))(t); },
      const_cast<void*>(static_cast<const void*>(&body)));
}

/// partial(begin, end) over the blocks of n particles, folded in block order with add(acc, p)
/// from init: the same result whatever the thread count.
template <class T, class Partial, class Add>
T reduce_blocks(long n, T init, Partial&& partial, Add&& add) {
  const long nb = block_count(n);
  std::vector<T> parts(static_cast<std::size_t>(nb));
  T* const out = parts.data();
  for_blocks(n, threads_for(n),
             [out, partial](long b, long begin, long end) { out[b] = partial(begin, end); });
  for (const T& p : parts) init = add(init, p);
  return init;
}

/// Sums over N x 3 row-major arrays (3 n doubles), blocked by particle as above.
namespace vec {

/// The sum of term(k) over the components k in [k, stop) in four interleaved partial sums (a
/// fixed pattern), term called once per k in increasing k: every blocked sum below and in
/// vector_passes.hpp sums this way.
template <class Term>
double lane_sum(long k, long stop, Term&& term) {
  double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
  for (; k + 3 < stop; k += 4) {
    s0 += term(k);
    s1 += term(k + 1);
    s2 += term(k + 2);
    s3 += term(k + 3);
  }
  for (; k < stop; ++k) s0 += term(k);
  return (s0 + s1) + (s2 + s3);
}

/// The sum over the 3 n components k of term(k): lane_sum per block, the blocks in block
/// order.
template <class Term>
double sum(long n, Term&& term) {
  return reduce_blocks(
      n, 0.0, [&](long begin, long end) { return lane_sum(3 * begin, 3 * end, term); },
      [](double x, double y) { return x + y; });
}

/// a . b.
inline double dot(const double* a, const double* b, long n) {
  return sum(n, [&](long k) { return a[k] * b[k]; });
}

/// a . (a - b), the numerator of the Polak-Ribiere beta.
inline double dot_diff(const double* a, const double* b, long n) {
  return sum(n, [&](long k) { return a[k] * (a[k] - b[k]); });
}

/// max_i |a_i| over the rows a_i; NaN when any component is NaN.
inline double max_row_norm(const double* a, long n) {
  struct Part {
    double max2 = 0.0;
    bool nan = false;  // std::max drops a NaN: carried here
  };
  const Part p = reduce_blocks(
      n, Part{},
      [&](long begin, long end) {
        Part q;
        for (long i = begin; i < end; ++i) {
          const double* r = a + 3 * i;
          const double r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
          q.max2 = std::max(q.max2, r2);
          q.nan |= std::isnan(r2);
        }
        return q;
      },
      [](Part x, const Part& y) {
        x.max2 = std::max(x.max2, y.max2);
        x.nan |= y.nan;
        return x;
      });
  return p.nan ? NAN : std::sqrt(p.max2);
}

/// op(k) for every component k of 3 n (elementwise: any split gives the same result). op is
/// copied into each block (for_blocks): capture the arrays and scalars by value.
template <class Op>
void each(long n, Op&& op) {
  for_blocks(n, threads_for(n), [op](long, long begin, long end) {
    for (long k = 3 * begin; k < 3 * end; ++k) op(k);
  });
}

}  // namespace vec

}  // namespace forcehet
