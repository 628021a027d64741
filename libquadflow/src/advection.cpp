// Bell-Colella-Glaz advection on the tree; the scheme and its choices are in
// ns/advection.hpp.
#include "quadflow/ns/advection.hpp"

#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/tree/iterate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace qf {

namespace {

/// The monotonised central limited difference of s across a cell from its one-sided
/// differences a (behind) and b (ahead).
inline double limited(double a, double b) {
  if (a * b <= 0.0) return 0.0;
  const double m = std::min({2.0 * std::abs(a), 0.5 * std::abs(a + b), 2.0 * std::abs(b)});
  return a > 0.0 ? m : -m;
}

/// The face value extrapolated from upwind cell c along a direction of stride `along` (1 for
/// x, P for y) with the transverse stride `across`: sign is +1 if the flow goes in the +along
/// direction (c behind the face), courant = dt u_f / h, transverse = dt v_c / h.
inline double face_value(const double* s, std::ptrdiff_t c, std::ptrdiff_t along, std::ptrdiff_t across,
                         double sign, double courant, double transverse) {
  const double g = limited(s[c] - s[c - along], s[c + along] - s[c]);
  const double dtrans = transverse < 0.0 ? s[c + across] - s[c] : s[c] - s[c - across];
  return s[c] + 0.5 * (sign - courant) * g - 0.5 * transverse * dtrans;
}

} // namespace

Advection::Advection(Tree& tree, FaceVector uf) : t_(tree), uf_(uf) {
  if (uf.id < 0) throw std::invalid_argument("Advection: the face velocity is required");
  flux_ = t_.add_face_vector(t_.unused_name(t_.name(uf) + ".advective_flux"));
  change_ = t_.add_scalar(t_.unused_name(t_.name(uf) + ".advective_change"));
}

void Advection::advect(Scalar s, double dt) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(s, Halo{2, true});
  for_each_leaf(t_, [&](std::int32_t b) {
    const auto o = t_.owned_faces(b);
    const double* a = t_.cells(s, b);
    const double* ux = t_.face_x(uf_, b);
    const double* uy = t_.face_y(uf_, b);
    double* fx = t_.face_x(flux_, b);
    double* fy = t_.face_y(flux_, b);
    const double k = dt / t_.h(b);
    // the velocity of a cell across a direction: the mean of its two faces' (a ghost cell
    // takes its neighbour's faces, the nearest known)
    auto v_of = [&](int i, int j) { // y-velocity of cell (i, j), i may be -1 or B
      const int ic = std::clamp(i, 0, B - 1), jc = std::clamp(j, 0, B - 1);
      return 0.5 * (uy[ic + jc * B] + uy[ic + (jc + 1) * B]);
    };
    auto u_of = [&](int i, int j) {
      const int ic = std::clamp(i, 0, B - 1), jc = std::clamp(j, 0, B - 1);
      return 0.5 * (ux[ic + jc * (B + 1)] + ux[ic + 1 + jc * (B + 1)]);
    };
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i) {
        const int f = i + j * (B + 1);
        const double un = ux[f];
        const bool forward = un > 0.0;
        const int up = forward ? i - 1 : i;
        const std::ptrdiff_t c = up + j * P;
        fx[f] = un * face_value(a, c, 1, P, forward ? 1.0 : -1.0, k * un, k * v_of(up, j));
      }
    for (int j = o.ybegin; j < o.yend; ++j)
      for (int i = 0; i < B; ++i) {
        const int f = i + j * B;
        const double vn = uy[f];
        const bool forward = vn > 0.0;
        const int up = forward ? j - 1 : j;
        const std::ptrdiff_t c = i + up * P;
        fy[f] = vn * face_value(a, c, P, 1, forward ? 1.0 : -1.0, k * vn, k * u_of(i, up));
      }
  });
  t_.sync_faces(flux_);
  for_each_leaf(t_, [&](std::int32_t b) {
    divergence_residual(t_, b, flux_, s, Scalar{}, Scalar{}, change_); // -div(uf s_f)
    double* a = t_.cells(s, b);
    const double* d = t_.cells(change_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) a[i + j * P] += dt * d[i + j * P];
  });
}

double Advection::max_dt(double courant) const { return courant_dt(t_, uf_, courant, scratch_); }

} // namespace qf
