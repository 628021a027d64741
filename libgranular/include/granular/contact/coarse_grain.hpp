// Continuum fields from the grains: averages over the squares of a grid and over samples
// in time, so that the discrete silo's fields can be laid beside the continuum's.
//
// Per square of area A (its part inside the region [x_lo, x_hi] x [y_lo, oo)), summed over
// the samples s = 1 .. S:
//   solid fraction   phi = sum_s sum_{centres in the square} pi r^2 / (S A)
//   velocity         u = sum m v / sum m over the same grains and samples
//   contact stress   sigma_c = sum_s sum_{contacts} f (x) l / (S A), compression positive,
//                    with f = P / h the contact force on body j (P its impulse over the
//                    last step, contact/solver.hpp), l the branch vector x_j - x_i
//                    (r_i n for a wall: the grain's half), each contact counted in the
//                    square of its contact point x_i + r_i n (Love-Weber)
//   kinetic stress   sigma_k = sum_s sum_{centres} m v' (x) v' / (S A), v' = v - u the
//                    velocity about the square's mean over the samples (the momentum the
//                    grains carry across the square's faces on top of the mean flow's,
//                    which the continuum's u u stands for); computed as
//                    (sum m v (x) v - (sum m) u (x) u) / (S A)
//   pressure         p = (sigma_xx + sigma_yy) / 2 of sigma_c + sigma_k, in rho_grain g d
//                    (mass = area); p_contact and p_kinetic its two parts
// The kinetic part counts every velocity difference within a square and a time window,
// the mean flow's change across the square and over the window included: it is the
// fluctuation about the averages as sampled, as in any coarse graining of that width.
// Squares with no grain sampled have u = v = 0 and phi = 0.
#pragma once

#include "granular/contact/system.hpp"

#include <cstddef>
#include <vector>

namespace granular::contact {

/// One square's averages.
struct CoarseCell {
  double x, y;          ///< centre of the square
  double area;          ///< its part inside the region
  double phi;           ///< solid fraction
  double u, v;          ///< mass-averaged velocity
  double sxx, syy, sxy; ///< contact stress (compression positive)
  double kxx, kyy, kxy; ///< kinetic stress (compression positive)
  double p_contact() const { return 0.5 * (sxx + syy); }
  double p_kinetic() const { return 0.5 * (kxx + kyy); }
  double p() const { return p_contact() + p_kinetic(); }
};

/// Squares of side `cell` from (x0, y0), nx by ny, clipped to [x_lo, x_hi] x [y_lo, oo).
class CoarseGrainer {
public:
  CoarseGrainer(double x0, double y0, double cell, int nx, int ny, double x_lo, double x_hi, double y_lo);

  /// Add one sample of the System's current state (positions, velocities, the last step's
  /// contact impulses).
  void add(const System& s);
  int samples() const { return samples_; }
  /// The averages so far, row by row from (x0, y0).
  std::vector<CoarseCell> cells() const;
  /// The averages over the n x n squares from square (i, j) taken as one square of side
  /// n cell (its part inside the region and the grid): the sums are added before they are
  /// divided, so this is what a grainer of side n cell gives on that square, not a mean of
  /// the small squares' averages.
  CoarseCell average(int i, int j, int n) const;
  /// The sums so far, for a checkpoint; `restore` reads them into a grainer made with the
  /// same layout (std::runtime_error otherwise).
  void save(StateWriter& w) const;
  void restore(StateReader& r);
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cell() const { return cell_; }
  double x0() const { return x0_; }
  double y0() const { return y0_; }

private:
  long index(double x, double y) const;
  double x0_, y0_, cell_;
  int nx_, ny_;
  double x_lo_, x_hi_, y_lo_;
  int samples_ = 0;
  std::vector<double> mass_, mvx_, mvy_, mvxx_, mvyy_, mvxy_, area_, sxx_, syy_, sxy_;
};

/// A field of `cells` (row by row, nx across) at (x, y): bilinear between square centres,
/// constant beyond the outer centres. `value` picks the quantity from a cell.
template <class F>
double sample_field(const std::vector<CoarseCell>& cells, int nx, int ny, double x0, double y0, double cell,
                    double x, double y, F&& value) {
  auto clampi = [](double v, int n) { return v < 0 ? 0.0 : (v > n - 1 ? n - 1.0 : v); };
  const double fx = clampi((x - x0) / cell - 0.5, nx), fy = clampi((y - y0) / cell - 0.5, ny);
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  const int i1 = i + 1 < nx ? i + 1 : i, j1 = j + 1 < ny ? j + 1 : j;
  const double a = fx - i, b = fy - j;
  auto at = [&](int ii, int jj) { return value(cells[static_cast<std::size_t>(jj) * nx + ii]); };
  return (1 - a) * (1 - b) * at(i, j) + a * (1 - b) * at(i1, j) + (1 - a) * b * at(i, j1) +
         a * b * at(i1, j1);
}

} // namespace granular::contact
