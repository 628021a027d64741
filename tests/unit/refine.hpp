// A test tree: refined everywhere to `base`, and to `fine` where where(x, y) holds (at a
// cell centre), balance filling the levels between.
#pragma once

#include <quadflow/tree/tree.hpp>

#include <functional>

inline void refine(qf::Tree& t, int base, int fine, const std::function<bool(double, double)>& where) {
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const int l = t.level(b);
      return l < base || (where(t.x(b, i), t.y(b, j)) && l < fine) ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
}
