// The measures of a silo's discharge: see granular/discharge.hpp.
#include "granular/discharge.hpp"

#include <algorithm>
#include <cmath>

namespace granular {

double least_squares_slope(const std::vector<double>& t, const std::vector<double>& y, std::size_t first,
                           std::size_t last) {
  if (last <= first + 1) return DischargeMeasures::nan;
  const auto n = static_cast<double>(last - first);
  double mt = 0.0, my = 0.0;
  for (std::size_t k = first; k < last; ++k) mt += t[k], my += y[k];
  mt /= n, my /= n;
  double stt = 0.0, sty = 0.0;
  for (std::size_t k = first; k < last; ++k)
    stt += (t[k] - mt) * (t[k] - mt), sty += (t[k] - mt) * (y[k] - my);
  return stt > 0.0 ? sty / stt : DischargeMeasures::nan;
}

double interpolate(const std::vector<double>& t, const std::vector<double>& y, double at) {
  if (t.empty()) return DischargeMeasures::nan;
  if (at <= t.front()) return y.front();
  if (at >= t.back()) return y.back();
  const auto k = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), at) - t.begin());
  const double s = (at - t[k - 1]) / (t[k] - t[k - 1]);
  return y[k - 1] + s * (y[k] - y[k - 1]);
}

DischargeMeasures measure_discharge(const std::vector<double>& t, const std::vector<double>& v, double V0,
                                    double average) {
  DischargeMeasures m;
  const std::size_t n = std::min(t.size(), v.size());
  if (n == 0) return m;
  m.evacuated_fraction_end = 1.0 - v[n - 1];
  // the window: from the first sample at or below 0.9 to the last at or above 0.4 (V only
  // decreases in a discharge; the bounds are taken as first/last crossings all the same)
  std::size_t first = n, last = 0;
  for (std::size_t k = 0; k < n; ++k)
    if (v[k] <= 0.9) {
      first = k;
      break;
    }
  if (first == n) return m;
  for (std::size_t k = first; k < n; ++k)
    if (v[k] >= 0.4) last = k + 1;
  m.partial = !(v[n - 1] < 0.4);
  if (last <= first + 1) return m;
  m.window_start = t[first], m.window_end = t[last - 1];
  m.window_samples = last - first;
  m.qbar = -V0 * least_squares_slope(t, v, first, last);
  const double mid = 0.5 * (m.window_start + m.window_end);
  std::size_t split = first;
  while (split < last && t[split] < mid) ++split;
  m.qbar_first_half = -V0 * least_squares_slope(t, v, first, split);
  m.qbar_second_half = -V0 * least_squares_slope(t, v, split, last);
  if (m.partial || !(m.qbar > 0.0)) return m;
  // T0: after V/V0 < 0.4, the first time the outflow over the last `average` time units
  // falls below Qbar / 4
  for (std::size_t k = last; k < n; ++k) {
    if (!(v[k] < 0.4) || t[k] - average < t.front()) continue;
    const double rate = V0 * (interpolate(t, v, t[k] - average) - v[k]) / average;
    if (rate < 0.25 * m.qbar) {
      m.T0 = t[k];
      m.evacuated_fraction = 1.0 - v[k];
      break;
    }
  }
  return m;
}

} // namespace granular
