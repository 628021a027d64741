// Loops of the contact module, parallel under OpenMP above a size threshold.
//
// Each index is written by exactly one iteration and the only reduction is a maximum
// (exact in floating point), so the results do not depend on the number of threads. Small
// loops run serially by a plain branch: an OpenMP region with a false `if` clause still
// costs a team set-up (microseconds), which dominates a step of a few grains.
#pragma once

#include <algorithm>
#include <cstddef>

namespace granular::contact {

/// f(k) for k in [0, n) (k passed as std::size_t), in parallel (static schedule) when `parallel`.
template <class F> void for_each_index(std::ptrdiff_t n, bool parallel, F&& f) {
  if (parallel) {
#pragma omp parallel for schedule(static)
    for (std::ptrdiff_t k = 0; k < n; ++k) f(static_cast<std::size_t>(k));
  } else {
    for (std::ptrdiff_t k = 0; k < n; ++k) f(static_cast<std::size_t>(k));
  }
}

/// max(init, max_k f(k)) for k in [0, n), in parallel when `parallel`.
template <class F> double max_over(std::ptrdiff_t n, bool parallel, double init, F&& f) {
  double m = init;
  if (parallel) {
#pragma omp parallel for schedule(static) reduction(max : m)
    for (std::ptrdiff_t k = 0; k < n; ++k) m = std::max(m, f(static_cast<std::size_t>(k)));
  } else {
    for (std::ptrdiff_t k = 0; k < n; ++k) m = std::max(m, f(static_cast<std::size_t>(k)));
  }
  return m;
}

} // namespace granular::contact
