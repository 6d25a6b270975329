// Pair potentials, one small evaluator struct each (the HOOMD-blue pattern): the generic pair
// loop in forces.hpp is templated on the evaluator, and every run-time use of a potential
// (the name from Python, the dispatch to a compiled loop, the MD time-step bound) is derived
// from the one list PairPotentials below. Adding a potential is one struct and one entry in
// that list.
//
// Every evaluator is a function of the centre distance r and the contact distance
// d = r_i + r_j, and is zero for r >= d. It provides
//   name            the name Python passes (static constexpr const char*)
//   k               the stiffness scale; times of the minimisers and MD are in sqrt(m / k)
//   energy(r, d)    V(r)
//   force(r, d)     -dV/dr   (> 0: repulsive)
//   stiffness(r, d) d2V/dr2
//   md_stiffness()  the contact stiffness kappa that bounds the MD time step (integrate.hpp)
// energy and force are templates over the number type, so that the pair loop can evaluate two
// pairs at once (lanes.hpp); write them with lane_sqrt rather than std::sqrt.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>

#include "forcehet/lanes.hpp"
#include "forcehet/types.hpp"

namespace forcehet {

/// V(r) = k (d - r)^2 for r < d (physics.md: no factor 1/2), so F = 2 k (d - r), V'' = 2 k.
struct Harmonic {
  static constexpr const char* name = "harmonic";
  double k = 1.0;
  template <class T>
  T energy(T r, T d) const {
    const T h = d - r;
    return k * h * h;
  }
  template <class T>
  T force(T r, T d) const {
    return 2.0 * k * (d - r);
  }
  double stiffness(double, double) const { return 2.0 * k; }
  /// V'' = 2 k at every overlap.
  double md_stiffness() const { return 2.0 * k; }
};

/// Hertzian contact V(r) = k (d - r)^{5/2} for r < d.
struct Hertzian {
  static constexpr const char* name = "hertzian";
  double k = 1.0;
  template <class T>
  T energy(T r, T d) const {
    const T h = d - r;
    return k * h * h * lane_sqrt(h);
  }
  template <class T>
  T force(T r, T d) const {
    const T h = d - r;
    return 2.5 * k * h * lane_sqrt(h);
  }
  double stiffness(double r, double d) const { return 3.75 * k * std::sqrt(d - r); }
  /// V'' grows with the overlap: taken at an overlap of 0.1 d0, far beyond any packing made
  /// here.
  double md_stiffness() const { return stiffness(0.9, 1.0); }
};

template <class... Ts>
struct TypeList {
  static constexpr std::size_t size = sizeof...(Ts);
};

/// Every pair potential the package offers, in the order of _core.potentials.
using PairPotentials = TypeList<Harmonic, Hertzian>;

namespace detail {

template <class Pot, class... Ts>
constexpr std::size_t index_in(TypeList<Ts...>) {
  std::size_t i = 0, found = sizeof...(Ts);
  ((std::is_same_v<Pot, Ts> ? (found = i, ++i) : ++i), ...);
  return found;
}

template <class... Ts>
constexpr std::array<const char*, sizeof...(Ts)> names_of(TypeList<Ts...>) {
  return {Ts::name...};
}

}  // namespace detail

/// The names of PairPotentials, in list order.
inline constexpr auto potential_names = detail::names_of(PairPotentials{});

/// A run-time choice of pair potential: its position in PairPotentials. Made only from a
/// name (potential_kind) or a type (of<Pot>), so it always names an entry of the list.
class PotentialKind {
 public:
  template <class Pot>
  static constexpr PotentialKind of() {
    constexpr std::size_t i = detail::index_in<Pot>(PairPotentials{});
    static_assert(i < PairPotentials::size, "not an entry of PairPotentials");
    return PotentialKind(i);
  }
  static constexpr PotentialKind at(std::size_t index) { return PotentialKind(index); }
  constexpr std::size_t index() const { return index_; }
  const char* name() const { return potential_names[index_]; }
  friend constexpr bool operator==(PotentialKind a, PotentialKind b) {
    return a.index_ == b.index_;
  }
  friend constexpr bool operator!=(PotentialKind a, PotentialKind b) { return !(a == b); }

 private:
  constexpr explicit PotentialKind(std::size_t index) : index_(index) {}
  std::size_t index_;
};

/// "'harmonic', 'hertzian'": the names for messages.
inline std::string potential_name_list() {
  std::string out;
  for (const char* name : potential_names) {
    if (!out.empty()) out += ", ";
    out += std::string("'") + name + "'";
  }
  return out;
}

/// The evaluator a name refers to; an unknown name is an InvalidArgument listing the names.
inline PotentialKind potential_kind(std::string_view name) {
  for (std::size_t i = 0; i < potential_names.size(); ++i)
    if (name == potential_names[i]) return PotentialKind::at(i);
  throw InvalidArgument("potential must be one of " + potential_name_list() + ", got '" +
                        std::string(name) + "'");
}

namespace detail {

template <class F, class... Ts>
decltype(auto) with_potential_in(TypeList<Ts...>, std::size_t index, double k, F&& f) {
  using R = decltype(f(std::declval<const std::tuple_element_t<0, std::tuple<Ts...>>&>()));
  static_assert((std::is_same_v<R, decltype(f(std::declval<const Ts&>()))> && ...),
                "with_potential: f must return the same type for every evaluator");
  // A fold over the list: the one evaluator whose position is `index` is called.
  std::size_t i = 0;
  if constexpr (std::is_void_v<R>) {
    const bool hit = ((index == i++ ? (f(Ts{k}), true) : false) || ...);
    if (!hit) throw InvalidArgument("potential index out of range");
  } else {
    std::optional<R> out;
    const bool hit = ((index == i++ ? (out.emplace(f(Ts{k})), true) : false) || ...);
    if (!hit) throw InvalidArgument("potential index out of range");
    return R(std::move(*out));
  }
}

}  // namespace detail

/// Call f(evaluator) with the evaluator struct that `kind` names, so that run-time choice
/// (from Python) still reaches a loop compiled for that one potential.
template <class F>
decltype(auto) with_potential(PotentialKind kind, double k, F&& f) {
  return detail::with_potential_in(PairPotentials{}, kind.index(), k, std::forward<F>(f));
}

/// kappa of the evaluator `kind` names at stiffness k: the bound on the MD time step.
inline double md_contact_stiffness(PotentialKind kind, double k) {
  return with_potential(kind, k, [](const auto& pot) { return pot.md_stiffness(); });
}

}  // namespace forcehet
