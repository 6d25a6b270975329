// Energy, forces and virial over a neighbour list: the one hot loop every engine shares.
//
// A ForceField is a *scene*: the pair potential (a template parameter, see potentials.hpp)
// plus any external terms (gravity, walls) the scene declares. External terms are composed at
// compile time; with the default NoExternal a periodic scene pays nothing for them.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <vector>

#include "forcehet/box.hpp"
#include "forcehet/neighbors.hpp"
#include "forcehet/potentials.hpp"
#include "forcehet/threads.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// What one evaluation measured besides the forces.
struct Evaluation {
  double energy = 0.0;         ///< total potential energy E
  Mat3 virial = Mat3::Zero();  ///< sum over contacts of F_ij n_ij (x) r_ij  (= V sigma)
  long contacts = 0;           ///< pairs with r < d_ij (a self-image pair counts once)
  double force_sum = 0.0;      ///< sum of contact force magnitudes
  bool stale = false;          ///< the neighbour list was out of date: results are invalid
  bool totals = true;          ///< energy, contacts and force_sum were summed (see Sums)
  double mean_contact_force() const { return contacts ? force_sum / contacts : 0.0; }
};

/// No external field: the scene of periodic packings.
struct NoExternal {
  static constexpr bool active = false;
  /// Adds its energy to the return value and its forces to f (N x 3, row-major).
  double add(const double*, const double*, double*, int) const { return 0.0; }
};

/// Pair energy, forces and virial of positions x over the pairs of `pairs`: the plain loop,
/// kept beside the grouped one below as the simple reference the tests compare against and
/// for one-shot evaluations.
///
/// x, f: N x 3 row-major arrays; f is overwritten. Units: k, d0 (physics.md).
template <class Pot>
Evaluation pair_forces(const Pot& pot, const std::vector<Pair>& pairs, const double* x,
                       const double* radii, double* f, int n) {
  Evaluation ev;
  std::fill(f, f + 3 * static_cast<long>(n), 0.0);
  double e = 0.0, fsum = 0.0;
  double v00 = 0, v01 = 0, v02 = 0, v11 = 0, v12 = 0, v22 = 0;
  long count = 0;
  for (const Pair& p : pairs) {
    const double* xi = x + 3 * p.i;
    const double* xj = x + 3 * p.j;
    const double dx = xj[0] - xi[0] + p.shift[0];
    const double dy = xj[1] - xi[1] + p.shift[1];
    const double dz = xj[2] - xi[2] + p.shift[2];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double dij = radii[p.i] + radii[p.j];
    if (r2 >= dij * dij) continue;
    const double r = std::sqrt(r2);
    const double fm = pot.force(r, dij);
    e += pot.energy(r, dij);
    fsum += fm;
    ++count;
    const double s = fm / r;
    const double fx = s * dx, fy = s * dy, fz = s * dz;  // force on j, along n_ij
    double* fi = f + 3 * p.i;
    double* fj = f + 3 * p.j;
    fi[0] -= fx;
    fi[1] -= fy;
    fi[2] -= fz;
    fj[0] += fx;
    fj[1] += fy;
    fj[2] += fz;
    v00 += fx * dx;
    v01 += fx * dy;
    v02 += fx * dz;
    v11 += fy * dy;
    v12 += fy * dz;
    v22 += fz * dz;
  }
  ev.energy = e;
  ev.contacts = count;
  ev.force_sum = fsum;
  ev.virial << v00, v01, v02, v01, v11, v12, v02, v12, v22;
  return ev;
}

/// What the grouped pair loop sums besides the net forces. Each running sum costs about a
/// tenth of the loop (docs/performance.md, "Core"), so engines ask only for what a step needs.
/// The threaded loop adds the forces by spans (NeighborList::SpanPlan) while at most this
/// share of them is deferred, as where particle indices follow the particles' places (a
/// lattice built in order); otherwise (indices in random order) by the second pass.
constexpr double kMaxDeferredShare = 0.25;

enum class Sums {
  forces,  ///< net forces only; Evaluation::totals is false
  totals,  ///< + energy, contact count, sum of contact forces
  all,     ///< + the pair virial
};

namespace detail {

/// One block's running sums of the grouped loop (summed over its rows in row order).
struct PairSums {
  double e = 0.0, fsum = 0.0;
  double v00 = 0, v01 = 0, v02 = 0, v11 = 0, v12 = 0, v22 = 0;
  long count = 0;
  void add(const PairSums& o) {
    e += o.e;
    fsum += o.fsum;
    v00 += o.v00;
    v01 += o.v01;
    v02 += o.v02;
    v11 += o.v11;
    v12 += o.v12;
    v22 += o.v22;
    count += o.count;
  }
};

/// Where a row of the grouped loop puts the forces on the partners and its own sum.
enum class RowOut {
  scatter,  ///< added to f at once (the single-threaded loop)
  pair_q,   ///< each pair's F / r to q[k], the row's own sum written to f[i]; gather() adds
            ///< the partners' forces afterwards
  span,     ///< added to f at once where the span owns the particle, else deferred
};

/// A span's view of its NeighborList::SpanPlan while its rows run.
struct SpanOut {
  const int* owner;
  int span;
  NeighborList::DeferredForce* next;  ///< the span's next deferred force
};

/// The rows of the grouped loop. row<O>(i, ...) evaluates the pairs of row i, with the
/// forces on the partners and the row's own sum placed as RowOut O says. Each of the three
/// ways adds every particle's forces in the order of the single-threaded loop, so all give
/// the same bits.
template <Sums S, class Pot>
struct PairRows {
  static constexpr bool totals = S != Sums::forces;
  Pot pot;
  const int* first;
  const int* unshifted_end;
  const int* partner;
  const std::uint16_t* image;
  const Vec3* shifts;
  const double* x;
  const double* radii;
  double* __restrict f;
  const double* reference;
  double max_move2;

  PairRows(const Pot& pot_in, const NeighborList& list, const double* x_in, const double* radii_in,
           double* f_in, const double* reference_in, double max_move)
      : pot(pot_in),
        first(list.first().data()),
        unshifted_end(list.unshifted_end().data()),
        partner(list.partner().data()),
        image(list.image().data()),
        shifts(list.shifts().data()),
        x(x_in),
        radii(radii_in),
        f(f_in),
        reference(reference_in),
        max_move2(max_move * max_move) {}

  /// False (and nothing summed) when particle i moved more than max_move from reference.
  /// Always inlined: in a span's task (run through the pool's function pointer) the compiler
  /// kept it out of line, a call per row on the threaded loop's path alone
  /// (docs/performance.md, "Threads inside one call").
  template <RowOut O>
  [[gnu::always_inline]] bool row(int i, double* __restrict q_out, PairSums& acc,
                                  SpanOut* span = nullptr) const {
    // Locals shadowing the members: through the pointers, every store to f might alias the
    // members (and the sums and the potential's parameters), and the compiler would reload
    // them for each pair.
    const int* const partner = this->partner;
    const std::uint16_t* const image = this->image;
    const Vec3* const shifts = this->shifts;
    const double* const x = this->x;
    const double* const radii = this->radii;
    double* __restrict const f = this->f;
    const double xi = x[3 * i], yi = x[3 * i + 1], zi = x[3 * i + 2];
    if (reference) {
      const double* ri0 = reference + 3 * i;
      const double ux = xi - ri0[0], uy = yi - ri0[1], uz = zi - ri0[2];
      if (ux * ux + uy * uy + uz * uz > max_move2) return false;
    }
    const Pot p = pot;
    double e = acc.e, fsum = acc.fsum;
    double v00 = acc.v00, v01 = acc.v01, v02 = acc.v02, v11 = acc.v11, v12 = acc.v12, v22 = acc.v22;
    long count = acc.count;
    const double ri = radii[i];
    double fix = 0.0, fiy = 0.0, fiz = 0.0;
    // In a span: the force (fx, fy, fz) on partner j, added at once if the span owns j, else
    // deferred in row order. (Locals again, so that the compiler keeps them in registers.)
    const int* const owner = O == RowOut::span ? span->owner : nullptr;
    const int span_id = O == RowOut::span ? span->span : 0;
    NeighborList::DeferredForce* __restrict next = O == RowOut::span ? span->next : nullptr;
    auto span_add = [&](int j, double fx, double fy, double fz) {
      if (owner[j] == span_id) {
        f[3 * j] += fx;
        f[3 * j + 1] += fy;
        f[3 * j + 2] += fz;
      } else {
        next->f[0] = fx;
        next->f[1] = fy;
        next->f[2] = fz;
        next->j = j;
        ++next;
      }
    };
#if FORCEHET_LANES2
    // The same with (fx, fy) as one lane pair, loaded, added and stored as the scatter row
    // does: taking the lanes apart into scalars cost the span path instructions per partner.
    auto span_add2 = [&](int j, Lanes2 fxy, double fz) {
      if (owner[j] == span_id) {
        store2(f + 3 * j, load2(f + 3 * j) + fxy);
        f[3 * j + 2] += fz;
      } else {
        store2(next->f, fxy);
        next->f[2] = fz;
        next->j = j;
        ++next;
      }
    };
#endif
    // One pair (i, j) with branch vector (dx, dy, dz), entry k; inlined into the loops below.
    auto pair = [&](int k, int j, double dx, double dy, double dz) {
      const double r2 = dx * dx + dy * dy + dz * dz;
      const double dij = ri + radii[j];
      // Branch-free: pairs out of contact run the same arithmetic with r clamped to d, where
      // every evaluator gives zero. A branch that skipped them mispredicts whenever contacts
      // and misses mix (amorphous packings); this form is faster even when every pair
      // touches (docs/performance.md, "Core").
      const double r = std::sqrt(r2);
      const double rc = std::min(r, dij);
      const double fm = p.force(rc, dij);
      if constexpr (totals) {
        e += p.energy(rc, dij);
        count += r2 < dij * dij;
        fsum += fm;
      }
      const double q = fm / r;
      const double fx = q * dx, fy = q * dy, fz = q * dz;  // force on j, along n_ij
      fix -= fx;
      fiy -= fy;
      fiz -= fz;
      if constexpr (O == RowOut::scatter) {
        f[3 * j] += fx;
        f[3 * j + 1] += fy;
        f[3 * j + 2] += fz;
      } else if constexpr (O == RowOut::pair_q) {
        q_out[k] = q;
      } else {
        span_add(j, fx, fy, fz);
      }
      if constexpr (S == Sums::all) {
        v00 += fx * dx;
        v01 += fx * dy;
        v02 += fx * dz;
        v11 += fy * dy;
        v12 += fy * dz;
        v22 += fz * dz;
      }
    };
    const int mid = unshifted_end[i];
    int k = first[i];
#if FORCEHET_LANES2
    // Two partners at once: the square roots and divisions, the loop's most expensive
    // operations, run two to an instruction (8% off the loop, measured); the lanes are then
    // accumulated in the scalar order, so the sums are the scalar loop's bit for bit.
    const Lanes2 xi2 = lanes(xi, yi);  // (x_i, y_i): positions and forces are loaded and
    Lanes2 fixy = lanes(0.0, 0.0);     // stored as (x, y) pairs plus z
    for (; k + 1 < mid; k += 2) {
      const int j0 = partner[k], j1 = partner[k + 1];
      const Lanes2 a0 = load2(x + 3 * j0) - xi2, a1 = load2(x + 3 * j1) - xi2;  // (dx, dy)
      const Lanes2 dx = low_lanes(a0, a1), dy = high_lanes(a0, a1);
      const Lanes2 dz = lanes(x[3 * j0 + 2] - zi, x[3 * j1 + 2] - zi);
      const Lanes2 r2 = dx * dx + dy * dy + dz * dz;
      const Lanes2 dij = ri + lanes(radii[j0], radii[j1]);
      const Lanes2 r = lane_sqrt(r2);
      const Lanes2 rc = lane_min(r, dij);
      const Lanes2 fm = p.force(rc, dij);
      if constexpr (totals) {
        const Lanes2 el = p.energy(rc, dij);
        e += el[0];
        e += el[1];
        count += r2[0] < dij[0] * dij[0];
        count += r2[1] < dij[1] * dij[1];
        fsum += fm[0];
        fsum += fm[1];
      }
      const Lanes2 q = fm / r;
      const Lanes2 fx = q * dx, fy = q * dy, fz = q * dz;
      const Lanes2 f0 = low_lanes(fx, fy), f1 = high_lanes(fx, fy);  // (fx, fy) of j0, j1
      fixy -= f0;
      fixy -= f1;
      fiz -= fz[0];
      fiz -= fz[1];
      if constexpr (O == RowOut::scatter) {
        store2(f + 3 * j0, load2(f + 3 * j0) + f0);
        f[3 * j0 + 2] += fz[0];
        store2(f + 3 * j1, load2(f + 3 * j1) + f1);
        f[3 * j1 + 2] += fz[1];
      } else if constexpr (O == RowOut::pair_q) {
        store2(q_out + k, q);
      } else {
        span_add2(j0, f0, fz[0]);
        span_add2(j1, f1, fz[1]);
      }
      if constexpr (S == Sums::all) {
        for (int l = 0; l < 2; ++l) {
          v00 += fx[l] * dx[l];
          v01 += fx[l] * dy[l];
          v02 += fx[l] * dz[l];
          v11 += fy[l] * dy[l];
          v12 += fy[l] * dz[l];
          v22 += fz[l] * dz[l];
        }
      }
    }
    fix += fixy[0];  // fix was 0: the same bits as accumulating there
    fiy += fixy[1];
#endif
    for (; k < mid; ++k) {
      const int j = partner[k];
      pair(k, j, x[3 * j] - xi, x[3 * j + 1] - yi, x[3 * j + 2] - zi);
    }
    for (k = mid; k < first[i + 1]; ++k) {
      const int j = partner[k];
      const Vec3& s = shifts[image[k]];
      pair(k, j, x[3 * j] - xi + s[0], x[3 * j + 1] - yi + s[1], x[3 * j + 2] - zi + s[2]);
    }
    double* fi = f + 3 * i;
    if constexpr (O == RowOut::scatter) {
      fi[0] += fix;
      fi[1] += fiy;
      fi[2] += fiz;
    } else if constexpr (O == RowOut::pair_q) {
      fi[0] = fix;
      fi[1] = fiy;
      fi[2] = fiz;
    } else {
      span_add(i, fix, fiy, fiz);
      span->next = next;
    }
    acc.e = e;
    acc.fsum = fsum;
    acc.v00 = v00;
    acc.v01 = v01;
    acc.v02 = v02;
    acc.v11 = v11;
    acc.v12 = v12;
    acc.v22 = v22;
    acc.count = count;
    return true;
  }

  /// After row<false> over every row: f[j] <- (sum of the forces on j from the rows that list
  /// it, in entry order) + f[j], for j in [begin, end); q holds each entry's F / r.
  void gather(const NeighborList& list, const double* __restrict q, long begin, long end) const {
    const std::uint16_t* const image = this->image;
    const Vec3* const shifts = this->shifts;
    const double* const x = this->x;
    double* __restrict const f = this->f;
    const int* t_first = list.partner_first().data();
    const int* t_entry = list.partner_entry().data();
    const int* t_row = list.partner_row().data();
    for (long j = begin; j < end; ++j) {
      const double xj = x[3 * j], yj = x[3 * j + 1], zj = x[3 * j + 2];
      double fx = 0.0, fy = 0.0, fz = 0.0;
      for (int t = t_first[j]; t < t_first[j + 1]; ++t) {
        const int k = t_entry[t], i = t_row[t];
        const double qk = q[k];
        double dx = xj - x[3 * i], dy = yj - x[3 * i + 1], dz = zj - x[3 * i + 2];
        if (image[k]) {
          const Vec3& s = shifts[image[k]];
          dx += s[0];
          dy += s[1];
          dz += s[2];
        }
        fx += qk * dx;
        fy += qk * dy;
        fz += qk * dz;
      }
      double* fj = f + 3 * j;
      fj[0] = fx + fj[0];
      fj[1] = fy + fj[1];
      fj[2] = fz + fj[2];
    }
  }
};

}  // namespace detail

/// The same sums over a NeighborList in its grouped (CSR) form: the hot loop of every
/// engine. Forces on i accumulate in registers over i's partners; partners without an image
/// shift come first in each row and skip the shift altogether (most pairs in a box much
/// larger than the cut-off); the others take theirs from a small table. S says which sums
/// beside the forces are taken.
///
/// Threads (threads.hpp): on one thread each pair's force is added to both particles at once.
/// On more, the rows are split into one span of blocks per thread (NeighborList::SpanPlan):
/// each span adds the forces on the particles it owns at once and defers the others, which
/// are added span by span when all are done; the longest run of a span's rows that owns its
/// particles and all their partners (most of the span where indices follow the places) runs as
/// the single-threaded loop's rows, with no ownership test per partner. Where more than
/// kMaxDeferredShare of the forces would be deferred (particle indices that do not follow the
/// particles' places), the rows instead run in parallel storing each pair's F / r, and a second
/// parallel pass adds to each particle the forces from the rows that list it. Either way every
/// particle's forces are added in the single-threaded loop's order: the forces are the same bits on
/// any number of threads. The energy and the other sums are summed per block of kBlock rows, and
/// the blocks' sums in block order, on one thread as on many.
///
/// With `reference` non-null, the loop also checks that no particle moved more than
/// `max_move` from `reference` (N x 3), the positions the list was built from; if one did,
/// it returns with `stale` set, and the result must not be used.
template <Sums S = Sums::all, class Pot>
Evaluation pair_forces(const Pot& pot, const NeighborList& list, const double* x,
                       const double* radii, double* __restrict f, int n,
                       const double* reference = nullptr, double max_move = 0.0) {
  Evaluation ev;
  ev.totals = S != Sums::forces;
  const detail::PairRows<S, Pot> rows(pot, list, x, radii, f, reference, max_move);
  const long nb = block_count(n);
  std::vector<detail::PairSums> sums(static_cast<std::size_t>(nb));
  const int threads = threads_for(n);
  if (threads <= 1) {
    std::fill(f, f + 3 * static_cast<long>(n), 0.0);
    for (long b = 0; b < nb; ++b) {
      const int end = static_cast<int>(std::min<long>(n, (b + 1) * kBlock));
      for (int i = static_cast<int>(b * kBlock); i < end; ++i)
        if (!rows.template row<detail::RowOut::scatter>(i, nullptr, sums[b])) {
          ev.stale = true;
          return ev;
        }
    }
  } else if (const NeighborList::SpanPlan& plan = list.prepare_spans(std::min<long>(threads, nb));
             plan.deferred_first.back() <= kMaxDeferredShare * plan.entries) {
    NeighborList::DeferredForce* deferred = list.deferred_scratch(plan.deferred_first.back());
    std::atomic<bool> stale{false};
    auto run_span = [&](long s) {
      if (stale.load(std::memory_order_relaxed)) return;
      std::fill(f + 3 * plan.begin[s], f + 3 * plan.begin[s + 1], 0.0);
      detail::SpanOut out{plan.owner.data(), static_cast<int>(s),
                          deferred + plan.deferred_first[s]};
      const long inner_begin = plan.inner_begin[s], inner_end = plan.inner_end[s];
      for (long b = plan.begin[s] / kBlock; b * kBlock < plan.begin[s + 1]; ++b) {
        detail::PairSums acc;  // a local: the blocks' sums share cache lines
        const long end = std::min<long>(plan.begin[s + 1], (b + 1) * kBlock);
        for (long i = b * kBlock; i < end; ++i) {
          const bool inner = i >= inner_begin && i < inner_end;
          if (!(inner
                    ? rows.template row<detail::RowOut::scatter>(static_cast<int>(i), nullptr, acc)
                    : rows.template row<detail::RowOut::span>(static_cast<int>(i), nullptr, acc,
                                                              &out))) {
            stale.store(true, std::memory_order_relaxed);
            return;
          }
        }
        sums[b] = acc;
      }
    };
    struct Ctx {
      decltype(run_span)* run;
    } ctx{&run_span};
    detail::run_blocks(
        plan.spans, threads, [](void* c, long s) { (*static_cast<Ctx*>(c)->run)(s); }, &ctx);
    if (stale.load()) {
      ev.stale = true;
      return ev;
    }
    // The deferred forces, span by span: each particle's in the single-threaded order.
    const NeighborList::DeferredForce* const end = deferred + plan.deferred_first.back();
    for (const NeighborList::DeferredForce* d = deferred; d < end; ++d) {
      double* fj = f + 3 * d->j;
      fj[0] += d->f[0];
      fj[1] += d->f[1];
      fj[2] += d->f[2];
    }
  } else {
    list.prepare_partner_index();
    double* q = list.pair_scratch();
    std::atomic<bool> stale{false};
    for_blocks(n, threads, [&](long b, long begin, long end) {
      if (stale.load(std::memory_order_relaxed)) return;
      detail::PairSums acc;  // a local: the blocks' sums share cache lines
      for (long i = begin; i < end; ++i)
        if (!rows.template row<detail::RowOut::pair_q>(static_cast<int>(i), q, acc)) {
          stale.store(true, std::memory_order_relaxed);
          return;
        }
      sums[b] = acc;
    });
    // for_blocks returns when every block is done: every q and row sum is written.
    if (!stale.load(std::memory_order_relaxed))
      for_blocks(n, threads, [&](long, long begin, long end) { rows.gather(list, q, begin, end); });
    if (stale.load()) {
      ev.stale = true;
      return ev;
    }
  }
  detail::PairSums total;
  for (const detail::PairSums& s : sums) total.add(s);
  ev.energy = total.e;
  ev.contacts = total.count;
  ev.force_sum = total.fsum;
  ev.virial << total.v00, total.v01, total.v02, total.v01, total.v11, total.v12, total.v02,
      total.v12, total.v22;
  return ev;
}

/// A scene the engines (minimisers, MD) act on: owns the neighbour list and evaluates
/// energy and forces on demand, rebuilding the list only when particles moved more than
/// half the skin.
template <class Pot, class External = NoExternal>
class ForceField {
 public:
  ForceField(const Pot& pot, const Eigen::VectorXd& radii, const Box& box, double skin,
             const External& external = External{})
      : pot_(pot), radii_(radii), box_(box), external_(external), list_(skin) {
    box_.validate();
  }

  /// E and forces at x (N x 3); f is overwritten. The virial is left zero here: its six
  /// running sums cost a third of the loop (measured), and engines need it only at the end.
  Evaluation compute(ConstPositionsRef x, PositionsRef f) { return evaluate<Sums::totals>(x, f); }

  /// Forces only (energy, contacts and force sum left zero, `totals` false): for the steps
  /// of an engine that needs nothing else.
  Evaluation compute_forces(ConstPositionsRef x, PositionsRef f) {
    return evaluate<Sums::forces>(x, f);
  }

  /// As compute, with the pair virial sum F_ij n_ij (x) r_ij filled in.
  Evaluation compute_with_virial(ConstPositionsRef x, PositionsRef f) {
    return evaluate<Sums::all>(x, f);
  }

 private:
  template <Sums S>
  Evaluation evaluate(ConstPositionsRef x, PositionsRef f) {
    const int n = static_cast<int>(x.rows());
    const double* xp = x.data();
    const double* rp = radii_.data();
    Evaluation ev;
    if constexpr (External::active) {
      list_.update(x, radii_, box_);
      ev = loop<S>(x, f, false);
      ev.energy += external_.add(xp, rp, f.data(), n);
    } else {
      if (!list_.built_for(x)) list_.build(x, radii_, box_);
      // Optimistic: evaluate with the current list while checking that it is still valid;
      // in the rare step where it is not, rebuild and evaluate again. This saves the
      // separate displacement pass of every step.
      ev = loop<S>(x, f, true);
      if (ev.stale) {
        list_.build(x, radii_, box_);
        ev = loop<S>(x, f, false);
      }
    }
    ++evaluations_;
    return ev;
  }

  template <Sums S>
  Evaluation loop(ConstPositionsRef x, PositionsRef f, bool check) {
    return pair_forces<S>(pot_, list_, x.data(), radii_.data(), f.data(),
                          static_cast<int>(x.rows()), check ? list_.reference().data() : nullptr,
                          list_.max_move());
  }

 public:
  int size() const { return static_cast<int>(radii_.size()); }
  const Box& box() const { return box_; }
  const Eigen::VectorXd& radii() const { return radii_; }
  const Pot& potential() const { return pot_; }
  const External& external() const { return external_; }
  long evaluations() const { return evaluations_; }
  long list_builds() const { return list_.builds(); }
  const NeighborList& neighbor_list() const { return list_; }

 private:
  Pot pot_;
  Eigen::VectorXd radii_;
  Box box_;
  External external_;
  NeighborList list_;
  long evaluations_ = 0;
};

/// Largest net force |F_i| over particles of a (N x 3) force array (NaN if any force is).
inline double max_force(ConstPositionsRef f) {
  return vec::max_row_norm(f.data(), f.rows());
}

}  // namespace forcehet
