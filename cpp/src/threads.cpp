// The thread pool behind threads.hpp's loops.
//
// A job is a count of blocks, split into one contiguous range per participant (the caller and
// the helpers it wants), each with its own claim counter, and a done counter. The caller posts
// it, wakes the helpers and claims the blocks of its range; a helper claims those of its own.
// Whoever runs out takes the blocks left in the other ranges, so a helper that gets no core
// costs nothing. The same block goes to the same thread from one loop to the next while
// each keeps up: the data of a block stays in that core's cache between the force loop and
// the vector passes, which otherwise move between the cores at every step. The caller returns once
// every block is done: a helper that wakes after the last block was claimed finds nothing and
// touches only the job's counters, which live as long as anyone holds the job (a shared pointer),
// never the caller's body.
#include "forcehet/threads.hpp"

#include "forcehet/types.hpp"

#include <pthread.h>
#include <sched.h>

#include <condition_variable>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace forcehet {
namespace {

std::atomic<int> requested{0};  // 0: the default

int default_threads() {
  if (const char* env = std::getenv("OMP_NUM_THREADS")) {
    // OpenMP's syntax: a list "n[,m...]" whose first entry applies to the outermost level.
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && v >= 1) return static_cast<int>(std::min<long>(v, kMaxThreads));
  }
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

inline void cpu_relax() {
#if defined(__SSE2__)
  _mm_pause();
#endif
}

// One participant's blocks [next, end), on a cache line of its own: each is claimed often.
struct alignas(64) Range {
  std::atomic<long> next{0};
  long end = 0;
};

struct Job {
  long blocks = 0;
  int helpers = 0;  // helpers 0 .. helpers-1 may join; participant 0 is the caller
  void (*body)(void*, long) = nullptr;
  void* ctx = nullptr;
  std::unique_ptr<Range[]> ranges;  // helpers + 1 ranges: participant p's is [b_p, b_{p+1})
  std::atomic<long> done{0};        // blocks finished
  std::mutex m;
  std::condition_variable finished;
};

class Pool {
 public:
  void run(long nb, int threads, void (*body)(void*, long), void* ctx) {
    auto job = std::make_shared<Job>();
    job->blocks = nb;
    job->helpers = static_cast<int>(std::min<long>(threads - 1, nb - 1));
    job->body = body;
    job->ctx = ctx;
    const int parts = job->helpers + 1;
    job->ranges.reset(new Range[parts]);
    for (int p = 0; p < parts; ++p) {
      job->ranges[p].next.store(nb * p / parts, std::memory_order_relaxed);
      job->ranges[p].end = nb * (p + 1) / parts;
    }
    {
      std::lock_guard<std::mutex> lock(m_);
      while (static_cast<int>(started_) < job->helpers) {
        const int index = started_++;
        std::thread([this, index] { helper(index); }).detach();
      }
      job_ = job;
      ++generation_;
    }
    wake_.notify_all();
    work(*job, 0);
    // Every block claimed: wait for those a helper still runs (briefly spinning first).
    for (int spin = 0; spin < 4000 && job->done.load(std::memory_order_acquire) < nb; ++spin)
      cpu_relax();
    if (job->done.load(std::memory_order_acquire) < nb) {
      std::unique_lock<std::mutex> lock(job->m);
      job->finished.wait(lock, [&] { return job->done.load(std::memory_order_acquire) >= nb; });
    }
    std::lock_guard<std::mutex> lock(m_);
    if (job_ == job) job_.reset();
  }

 private:
  // Participant `me` claims the blocks of its range, then those left in the others.
  static void work(Job& job, int me) {
    const int parts = job.helpers + 1;
    for (int q = 0; q < parts; ++q) {
      Range& r = job.ranges[(me + q) % parts];
      for (;;) {
        const long b = r.next.fetch_add(1, std::memory_order_relaxed);
        if (b >= r.end) break;
        job.body(job.ctx, b);
        if (job.done.fetch_add(1, std::memory_order_acq_rel) + 1 == job.blocks) {
          std::lock_guard<std::mutex> lock(job.m);  // the caller may be about to wait
          job.finished.notify_all();
        }
      }
    }
  }

  void helper(int index) {
    unsigned long seen = 0;
    for (;;) {
      std::shared_ptr<Job> job;
      {
        // A short spin first: loops often follow one another within microseconds.
        for (int spin = 0; spin < 2000; ++spin) {
          if (generation_.load(std::memory_order_acquire) != seen) break;
          cpu_relax();
        }
        std::unique_lock<std::mutex> lock(m_);
        wake_.wait(lock, [&] { return generation_.load(std::memory_order_relaxed) != seen; });
        seen = generation_.load(std::memory_order_relaxed);
        job = job_;
      }
      if (job && index < job->helpers) work(*job, index + 1);
    }
  }

  std::mutex m_;
  std::condition_variable wake_;
  std::atomic<unsigned long> generation_{0};
  std::shared_ptr<Job> job_;
  int started_ = 0;
};

// Never destroyed (helpers may still wait on it at exit); replaced in a forked child, which
// has the pool's memory but none of its threads.
Pool* pool = nullptr;
std::once_flag pool_once;

Pool& the_pool() {
  std::call_once(pool_once, [] {
    pool = new Pool;
    pthread_atfork(nullptr, nullptr, [] { pool = new Pool; });
  });
  return *pool;
}

}  // namespace

int num_threads() {
  const int n = requested.load(std::memory_order_relaxed);
  if (n > 0) return n;
  static const int fallback = default_threads();
  return fallback;
}

void set_num_threads(int n) {
  require(n >= 0 && n <= kMaxThreads, "threads: n must be in [0, " + std::to_string(kMaxThreads) +
                                          "], got " + std::to_string(n));
  requested.store(n, std::memory_order_relaxed);
}

bool num_threads_set() {
  return requested.load(std::memory_order_relaxed) > 0;
}

namespace detail {
void run_blocks(long nb, int threads, void (*body)(void*, long), void* ctx) {
  if (threads <= 1 || nb <= 1) {
    for (long b = 0; b < nb; ++b) body(ctx, b);
    return;
  }
  the_pool().run(nb, threads, body, ctx);
}
}  // namespace detail

}  // namespace forcehet
