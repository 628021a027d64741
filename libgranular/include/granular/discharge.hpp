// The measures of a silo's discharge, from its curve V(t)/V0 (the continuum silo and the
// discrete one alike; MISSION.md's definitions). Units d = g = 1, so a rate in units of V0
// per sqrt(d/g) times V0 (an area, d^2) is Qbar = Q / (sqrt(g) d^(3/2)).
//
//   Qbar       the least-squares slope of -V(t) over the samples with 0.9 >= V/V0 >= 0.4,
//              times V0; `partial` when the curve ends before V/V0 reaches 0.4 (the slope
//              is then over what there is, from V/V0 = 0.9)
//   halves     the same slope over the first and the second half (in time) of that window:
//              a constant rate makes them agree
//   T0         after V/V0 < 0.4, the first sample time t at which the outflow averaged over
//              [t - 5, t], (V(t - 5) - V(t)) / 5, falls below Qbar / 4 (NaN if none)
//   evacuated  1 - V/V0 at T0 (NaN without T0) and at the last sample
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

namespace granular {

struct DischargeMeasures {
  static constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  double qbar = nan;                   ///< the rate in the window, area per unit time
  double qbar_first_half = nan;        ///< over the window's first half (in time)
  double qbar_second_half = nan;       ///< over its second half
  bool partial = true;                 ///< the curve did not reach V/V0 = 0.4
  double window_start = nan;           ///< first sample time with V/V0 <= 0.9
  double window_end = nan;             ///< last sample time with V/V0 >= 0.4
  std::size_t window_samples = 0;      ///< samples in the window
  double T0 = nan;                     ///< the discharge duration
  double evacuated_fraction = nan;     ///< 1 - V(T0)/V0
  double evacuated_fraction_end = nan; ///< 1 - V(t_end)/V0
};

/// Least-squares slope of y against t over [first, last) (NaN with fewer than 2 samples).
double least_squares_slope(const std::vector<double>& t, const std::vector<double>& y, std::size_t first,
                           std::size_t last);

/// V(t)/V0 at time t, linear between samples (clamped to the ends); t ascending.
double interpolate(const std::vector<double>& t, const std::vector<double>& y, double at);

/// The measures of the curve (t ascending, v = V/V0 at those times), rates counted in
/// units of V0 (the caller's: grain area or bulk area). `average` is T0's averaging time.
DischargeMeasures measure_discharge(const std::vector<double>& t, const std::vector<double>& v, double V0,
                                    double average = 5.0);

} // namespace granular
