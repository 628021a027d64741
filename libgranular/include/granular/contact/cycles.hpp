// Telling a Gauss-Seidel solve that cycles from one that converges slowly.
//
// The activation test of the contact law (solver.hpp) makes the local update
// discontinuous: P_n is 0 while the predicted gap g_hat > 0 and jumps to a finite value
// where g_hat crosses 0. A few contacts with small gaps can then switch each other on and
// off, and the sweep map settles on a cycle instead of a fixed point. Such a cycle is
// attracting, so the residuals of the convergence checks repeat, over its period, ever
// more exactly (to round-off in the silo's stalled steps, docs/contact.md). A solve that
// still converges changes its residual over any period by far more: a relative change of
// 1e-5 over ten sweeps would take about 2e6 sweeps to gain one digit.
//
// The detector keeps the last `max_period` + 2 residuals in a ring (no allocation) and
// reports a cycle when the newest two both equal, to `repeat` relative, the residuals one
// same period p <= max_period checks earlier. Two in a row, so that one chance equality
// of a falling and a rising residual does not count.
#pragma once

#include <array>
#include <cmath>

namespace granular::contact {

class CycleDetector {
public:
  static constexpr int max_period = 48;  ///< in checks: 480 sweeps at check_every = 10
  static constexpr double repeat = 1e-5; ///< relative equality of two residuals

  /// record the residual of one check; true when the residuals cycle (above)
  bool cycles(double residual) {
    history_[static_cast<std::size_t>(count_ % size)] = residual;
    ++count_;
    for (int p = 1; p <= max_period && p + 2 <= count_; ++p)
      if (same(count_ - 1, p) && same(count_ - 2, p)) return true;
    return false;
  }

private:
  static constexpr int size = max_period + 2;
  bool same(int k, int p) const {
    const double a = history_[static_cast<std::size_t>(k % size)];
    const double b = history_[static_cast<std::size_t>((k - p) % size)];
    return std::abs(a - b) <= repeat * a;
  }
  std::array<double, size> history_{};
  int count_ = 0;
};

} // namespace granular::contact
