// Split PLIC volume-of-fluid advection on the tree; the scheme and its choices are in
// vof/vof.hpp.
#include "quadflow/vof/vof.hpp"

#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/tree/iterate.hpp"
#include "quadflow/vof/geometry.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace qf::vof {

namespace {

/// Round-off excursions out of [0, 1] that are clamped; larger ones are reported.
constexpr double roundoff = 1e-12;

/// The largest block size (TreeOptions::block_size).
constexpr int max_block = 64;

/// The 3 x 3 block of fractions around a[0] (row stride P).
inline Block3 gather(const double* a, std::ptrdiff_t P) {
  Block3 blk;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) blk[j][i] = a[(i - 1) + (j - 1) * P];
  return blk;
}

/// The fraction of the rectangle that a face's velocity sweeps out of the upwind cell at a
/// (its 3 x 3 ring readable), in direction d, with Courant number s = |u_n| dt / h, out
/// through the upwind cell's right side if forward, else its left side.
inline double swept_fraction(const double* a, std::ptrdiff_t P, int d, bool forward, double s) {
  const double cu = a[0];
  if (cu <= 0.0 || cu >= 1.0) return cu;
  const Vec2 m = mixed_normal(gather(a, P));
  const double alpha = line_alpha(cu, m);
  const double lo = forward ? 0.5 - s : -0.5, hi = forward ? 0.5 : -0.5 + s;
  return d == 0 ? rectangle_fraction(m, alpha, {lo, -0.5}, {hi, 0.5})
                : rectangle_fraction(m, alpha, {-0.5, lo}, {0.5, hi});
}

/// A phase holds so little of a cell below this that its concentration t / c is noise.
constexpr double concentration_floor = 1e-3;

/// The difference of phi across the middle of three values, minmod-limited (0 at extrema).
inline double minmod(double left, double mid, double right) {
  const double a = mid - left, b = right - mid;
  if (a * b <= 0.0) return 0.0;
  return a > 0.0 ? std::min(a, b) : std::max(a, b);
}

/// The fluxes F[q] = u_n * (swept fraction) of the faces q in [begin, end) of a line of
/// faces of direction d (u[q] their normal velocities; below[q] the cell before face q in
/// direction d, above[q] the one after, rings readable; k = dt / h). Most upwind cells are
/// full or empty, where the flux is u_n c: that is done for the whole line first, without
/// branches so that it vectorises, and only the faces whose upwind cell is cut take the PLIC
/// flux, in a second pass that lines without a cut cell skip.
inline void flux_line(const double* u, const double* below, const double* above, std::ptrdiff_t P, int d,
                      double k, int begin, int end, double* F) {
  int cut = 0;
  // (omp simd: without it the selects and the reduction keep the loop scalar)
#pragma omp simd reduction(| : cut)
  for (int q = begin; q < end; ++q) {
    const double un = u[q], lo = below[q], hi = above[q];
    const double cu = un > 0.0 ? lo : hi;
    cut |= !(cu <= 0.0 || cu >= 1.0); // NaN counts as cut, as in swept_fraction
    F[q] = un == 0.0 ? 0.0 : un * cu;
  }
  if (cut == 0) return;
  for (int q = begin; q < end; ++q) {
    const double un = u[q];
    const bool forward = un > 0.0;
    const double* up = forward ? below + q : above + q;
    if (un == 0.0 || up[0] <= 0.0 || up[0] >= 1.0) continue;
    F[q] = un * swept_fraction(up, P, d, forward, std::abs(un) * k);
  }
}

/// Whether the update of a block leaves it as it is with a zero budget: its fractions and
/// indicators all +0, its fluxes F of the direction all zero (either sign) and its velocities
/// U finite (nf faces each). Then every new value is +0 - k (+-0) + 0 (+-0) = +0 and every
/// budget term a sum of zeros, bit for bit what the update would give: the empty blocks,
/// most of a uniform grid, are skipped.
inline bool dry(const double* a, const double* ind, std::ptrdiff_t P, int B, const double* F, const double* U,
                int nf) {
  std::uint64_t bits = 0;
  for (int j = 0; j < B; ++j) {
    const double* ar = a + j * P;
    const double* ir = ind + j * P;
#pragma omp simd reduction(| : bits)
    for (int i = 0; i < B; ++i)
      bits |= std::bit_cast<std::uint64_t>(ar[i]) | std::bit_cast<std::uint64_t>(ir[i]);
  }
  if (bits != 0) return false;
  constexpr std::uint64_t magnitude = ~(std::uint64_t(1) << 63);
  int finite = 1;
#pragma omp simd reduction(| : bits) reduction(& : finite)
  for (int q = 0; q < nf; ++q) {
    bits |= std::bit_cast<std::uint64_t>(F[q]) & magnitude;
    finite &= U[q] - U[q] == 0.0;
  }
  return bits == 0 && finite;
}

} // namespace

double prolong_fraction(const double* c, std::ptrdiff_t stride, int sx, int sy) {
  const double f = c[0];
  if (f <= 0.0 || f >= 1.0) return f;
  const Vec2 m = mixed_normal(gather(c, stride));
  const double alpha = line_alpha(f, m);
  // the quadrant [0, sx/2] x [0, sy/2] of the parent's frame (corners in either order)
  return rectangle_fraction(m, alpha, {0.0, 0.0}, {0.5 * sx, 0.5 * sy});
}

// The quadrant rectangles [0, sx/2] x [0, sy/2] scale m by +-1/2: the same magnitudes for
// the four, so one unit normal serves them, and each shifts alpha by m . (its centre), as
// rectangle_fraction computes them.
void prolong_fraction_family(const double* c, std::ptrdiff_t stride, double* out) {
  const double f = c[0];
  if (f <= 0.0 || f >= 1.0) {
    out[0] = out[1] = out[2] = out[3] = f;
    return;
  }
  const Vec2 m = mixed_normal(gather(c, stride));
  const double alpha = line_alpha(f, m);
  const auto n = detail::unit_l1({m.x * 0.5, m.y * 0.5});
  for (int q = 0; q < 4; ++q) {
    const double cx = 0.5 * (0.0 + 0.5 * ((q & 1) ? 1 : -1)), cy = 0.5 * (0.0 + 0.5 * ((q & 2) ? 1 : -1));
    out[q] = detail::area_unit(n, alpha - m.x * cx - m.y * cy);
  }
}

InterGrid intergrid_fraction() {
  InterGrid ops{"vof", restrict_average, prolong_fraction};
  ops.family = prolong_fraction_family;
  return ops;
}

namespace {

template <bool inverse>
double prolong_tracer(const double* t, const double* c, std::ptrdiff_t stride, int sx, int sy) {
  const double phase = inverse ? 1.0 - c[0] : c[0];
  if (phase <= roundoff) return t[0];
  const double child = prolong_fraction(c, stride, sx, sy);
  return t[0] / phase * (inverse ? 1.0 - child : child);
}

} // namespace

bool intergrid_by_name(const std::string& name, InterGrid& out) {
  if (name == "vof")
    out = intergrid_fraction();
  else if (name == "vof_tracer" || name == "vof_tracer_inverse")
    out = {name, restrict_average, prolong_injection};
  else
    return qf::intergrid_by_name(name, out);
  return true;
}

InterGrid intergrid_tracer(Scalar c, bool inverse) {
  InterGrid ops{inverse ? "vof_tracer_inverse" : "vof_tracer", restrict_average, prolong_injection};
  ops.weighted = inverse ? prolong_tracer<true> : prolong_tracer<false>;
  ops.weight = c.id;
  return ops;
}

void VolumeBudget::add(const VolumeBudget& o) {
  change += o.change;
  boundary += o.boundary;
  divergence += o.divergence;
  clamped += o.clamped;
  worst_excess = std::max(worst_excess, o.worst_excess);
}

PlicAdvection::PlicAdvection(Tree& tree, Scalar c, FaceVector uf) : t_(tree), c_(c), uf_(uf) {
  if (c.id < 0) throw std::invalid_argument("PlicAdvection: the fraction is required");
  if (uf.id < 0) throw std::invalid_argument("PlicAdvection: the face velocity is required");
  t_.set_intergrid(c_, intergrid_fraction());
  cc_ = t_.add_scalar(t_.unused_name(t_.name(c) + ".vof_indicator"), intergrid_injection());
  flux_ = t_.add_face_vector(t_.unused_name(t_.name(c) + ".vof_flux"));
  // both set again before each use: the indicator at each step's start, the fluxes in each
  // sweep (on every leaf face: the owners', then synchronised)
  t_.set_transient(cc_);
  t_.set_transient(flux_);
  inflow_.fill(std::numeric_limits<double>::quiet_NaN());
}

int PlicAdvection::add_tracer(Scalar t, bool inverse) {
  if (t.id < 0) throw std::invalid_argument("PlicAdvection::add_tracer: the tracer is required");
  t_.set_intergrid(t, intergrid_tracer(c_, inverse));
  const std::string base = t_.name(t);
  tracers_.push_back({t,
                      inverse,
                      t_.add_scalar(t_.unused_name(base + ".vof_start"), intergrid_injection()),
                      t_.add_scalar(t_.unused_name(base + ".vof_concentration"), intergrid_injection()),
                      t_.add_face_vector(t_.unused_name(base + ".vof_flux")),
                      {},
                      {}});
  // the start concentration set at each step's start, the concentration (ring included:
  // fill_ghosts restricts what the ring reads) and the fluxes in each sweep
  const auto& tr = tracers_.back();
  t_.set_transient(tr.start);
  t_.set_transient(tr.phi);
  t_.set_transient(tr.flux);
  return static_cast<int>(tracers_.size()) - 1;
}

double PlicAdvection::tracer_amount(int k) const { return integral(t_, tracers_[k].t, scratch_); }

void PlicAdvection::set_inflow(Side side, double c_in) {
  if (!(c_in >= 0.0 && c_in <= 1.0))
    throw std::invalid_argument("PlicAdvection::set_inflow: c_in = " + std::to_string(c_in) +
                                " is not a fraction in [0, 1]");
  inflow_[static_cast<std::size_t>(side)] = c_in;
}

int PlicAdvection::add_gauge(Side side, double begin, double end) {
  if (!(begin < end))
    throw std::invalid_argument("PlicAdvection::add_gauge: the range [" + std::to_string(begin) + ", " +
                                std::to_string(end) + ") is empty");
  gauges_.push_back({side, begin, end, 0.0});
  return static_cast<int>(gauges_.size()) - 1;
}

VolumeBudget PlicAdvection::step(double dt) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* a = t_.cells(c_, b);
    double* ind = t_.cells(cc_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) ind[i + j * P] = a[i + j * P] > 0.5 ? 1.0 : 0.0;
    for (const auto& tr : tracers_) {
      const double* t = t_.cells(tr.t, b);
      double* tc = t_.cells(tr.start, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int q = i + j * static_cast<int>(P);
          // the phase's indicator is 1 only where the phase fills more than half the cell
          const bool in_phase = tr.inverse ? ind[q] == 0.0 : ind[q] == 1.0;
          tc[q] = in_phase ? t[q] / (tr.inverse ? 1.0 - a[q] : a[q]) : 0.0;
        }
    }
  });
  for (auto& tr : tracers_) tr.step = VolumeBudget{};
  VolumeBudget budget;
  const bool x_first = steps_ % 2 == 0;
  sweep(x_first ? 0 : 1, dt, budget);
  sweep(x_first ? 1 : 0, dt, budget);
  ++steps_;
  total_.add(budget);
  for (auto& tr : tracers_) tr.total.add(tr.step);
  return budget;
}

void PlicAdvection::sweep(int d, double dt, VolumeBudget& budget) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(c_, Halo{2, true});
  // the tracers' concentrations, their ghosts by injection (at a resolution jump a ghost
  // has its coarse cell's concentration, whatever the fraction's prolongation gives it)
  for (const auto& tr : tracers_) {
    for_each_leaf(t_, [&](std::int32_t b) {
      const double* a = t_.cells(c_, b);
      const double* t = t_.cells(tr.t, b);
      double* phi = t_.cells(tr.phi, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int q = i + j * static_cast<int>(P);
          const double phase = tr.inverse ? 1.0 - a[q] : a[q];
          phi[q] = phase > roundoff ? t[q] / phase : 0.0;
        }
    });
    t_.fill_ghosts(tr.phi, Halo{2, false});
  }
  const auto& topo = t_.topology();
  const bool periodic = d == 0 ? t_.domain().periodic_x : t_.domain().periodic_y;
  const double inflow_low = inflow_[2 * d], inflow_high = inflow_[2 * d + 1];
  const int ntr = static_cast<int>(tracers_.size());

  // 1. the fluxes through the faces of direction d, each by its owner, a line of faces at a
  // time (a row of x-faces, or of y-faces, contiguous in memory)
  for_each_leaf(t_, [&](std::int32_t b) {
    const auto o = t_.owned_faces(b);
    const double* a = t_.cells(c_, b);
    const double k = dt / t_.h(b);
    const auto& key = topo.key(b);
    const bool low = !periodic && key.x[d] == 0,
               high = !periodic && key.x[d] + 1 == topo.extent(key.level, d);
    // where the flow enters through a side with an inflow fraction: u_n c_in
    auto inflow = [&](int face, double un, double F) {
      if (face == 0 && low && un > 0.0 && inflow_low == inflow_low) return un * inflow_low;
      if (face == B && high && un < 0.0 && inflow_high == inflow_high) return un * inflow_high;
      return F;
    };
    // the tracers' fluxes through face f, whose upwind cell is at offset `up` in the
    // padded block, from the face's volume flux F (next: the cell offset along d)
    auto tracer_fluxes = [&](int f, std::ptrdiff_t up, std::ptrdiff_t next, double un, double F, bool forward,
                             double s) {
      for (const auto& tr : tracers_) {
        double* tf = d == 0 ? t_.face_x(tr.flux, b) : t_.face_y(tr.flux, b);
        const double phase_flux = tr.inverse ? un - F : F;
        if (phase_flux == 0.0) {
          tf[f] = 0.0;
          continue;
        }
        const double* phi = t_.cells(tr.phi, b);
        auto phase = [&](std::ptrdiff_t q) { return tr.inverse ? 1.0 - a[q] : a[q]; };
        double slope = 0.0;
        if (phase(up) >= concentration_floor && phase(up - next) >= concentration_floor &&
            phase(up + next) >= concentration_floor && std::abs(phase_flux) * k <= 0.5 * phase(up))
          slope = minmod(phi[up - next], phi[up], phi[up + next]);
        tf[f] = phase_flux * (phi[up] + (forward ? 0.5 : -0.5) * (1.0 - s) * slope);
      }
    };
    if (d == 0) {
      const double* ux = t_.face_x(uf_, b);
      double* fx = t_.face_x(flux_, b);
      for (int j = 0; j < B; ++j)
        flux_line(ux + j * (B + 1), a + j * P - 1, a + j * P, P, 0, k, o.xbegin, o.xend, fx + j * (B + 1));
    } else {
      const double* uy = t_.face_y(uf_, b);
      double* fy = t_.face_y(flux_, b);
      for (int j = o.ybegin; j < o.yend; ++j)
        flux_line(uy + j * B, a + (j - 1) * P, a + j * P, P, 1, k, 0, B, fy + j * B);
    }
    // the sides with an inflow fraction, and the tracers' fluxes from the faces' volume fluxes
    if ((low && inflow_low == inflow_low) || (high && inflow_high == inflow_high) || ntr > 0)
      for (int line = 0; line < B; ++line)
        for (int face = d == 0 ? o.xbegin : o.ybegin; face < (d == 0 ? o.xend : o.yend); ++face) {
          // face `face` along direction d on line `line` across it
          const int f = d == 0 ? face + line * (B + 1) : line + face * B;
          double* F = d == 0 ? t_.face_x(flux_, b) : t_.face_y(flux_, b);
          const double un = d == 0 ? t_.face_x(uf_, b)[f] : t_.face_y(uf_, b)[f];
          F[f] = inflow(face, un, F[f]);
          if (ntr == 0) continue;
          const bool forward = un > 0.0;
          const int cell = forward ? face - 1 : face;
          const std::ptrdiff_t up = d == 0 ? cell + line * P : line + cell * P;
          tracer_fluxes(f, up, d == 0 ? 1 : P, un, F[f], forward, std::abs(un) * k);
        }
  });
  // the update reads the leaves' faces of direction d only
  t_.sync_leaf_faces(flux_, d);
  for (const auto& tr : tracers_) t_.sync_leaf_faces(tr.flux, d);

  // 2. the update, and each leaf's share of the budget
  const auto leaves = t_.leaves();
  const auto n = static_cast<std::int64_t>(leaves.size());
  slots_.assign(static_cast<std::size_t>(n), VolumeBudget{});
  tracer_slots_.assign(static_cast<std::size_t>(n * ntr), VolumeBudget{});
  for_each_owned(
      t_.topology(), n, [&](std::int64_t q) { return leaves[q]; },
      [&](std::int64_t q) {
        const std::int32_t b = leaves[q];
        VolumeBudget s;
        double* a = t_.cells(c_, b);
        const double* ind = t_.cells(cc_, b);
        const double h = t_.h(b), h2 = h * h, k = dt / h;
        // faces of cell (i, j) in direction d: left at fl, right at fl + next
        const double* F = d == 0 ? t_.face_x(flux_, b) : t_.face_y(flux_, b);
        const double* U = d == 0 ? t_.face_x(uf_, b) : t_.face_y(uf_, b);
        const int row = d == 0 ? B + 1 : B; // face index stride between rows
        const int next = d == 0 ? 1 : B;    // from the left face to the right face
        // an empty block whose faces move nothing keeps its zeros and adds nothing to the budget
        if (!dry(a, ind, P, B, F, U, B * (B + 1))) {
          // The budget terms are summed per column i over the rows, then over the columns (a
          // fixed order, so the same bits for any thread count), and the clamp is a select: the
          // row loop then has no branch and no carried dependence across i, and vectorises.
          double div[max_block], chg[max_block], clp[max_block], worst[max_block];
          for (int i = 0; i < B; ++i) div[i] = chg[i] = clp[i] = worst[i] = 0.0;
          for (int j = 0; j < B; ++j) {
            double* ar = a + j * P;
            const double* ir = ind + j * P;
            const double* Fr = F + j * row;
            const double* Ur = U + j * row;
#pragma omp simd
            for (int i = 0; i < B; ++i) {
              const int fl = i;
              const double old = ar[i];
              const double corr = ir[i] * k * (Ur[fl + next] - Ur[fl]);
              const double v = old - k * (Fr[fl + next] - Fr[fl]) + corr;
              div[i] += corr * h2;
              // the excursion out of [0, 1], max(-v, v - 1, 0), NaN if v is
              const double e1 = -v < v - 1.0 ? v - 1.0 : -v;
              const double excess = e1 < 0.0 ? 0.0 : e1;
              worst[i] = (excess > worst[i] || excess != excess) ? excess : worst[i];
              const bool small = excess > 0.0 && excess < roundoff;
              const double kept = small ? (v < 0.0 ? 0.0 : 1.0) : v;
              // kept - v is 0 unless clamped, NaN if v is not finite (then nothing is clamped)
              const double dv = kept - v;
              clp[i] += (dv == dv ? dv : 0.0) * h2;
              chg[i] += (kept - old) * h2;
              ar[i] = kept;
            }
          }
          for (int i = 0; i < B; ++i) {
            s.divergence += div[i];
            s.change += chg[i];
            s.clamped += clp[i];
            if (worst[i] > s.worst_excess || worst[i] != worst[i]) s.worst_excess = worst[i];
          }
        } // the fraction's update
        const auto& key = topo.key(b);
        const bool low = !periodic && key.x[d] == 0,
                   high = !periodic && key.x[d] + 1 == topo.extent(key.level, d);
        // the net outflow of a face field through the block's faces on the domain's sides
        auto outflow = [&](const double* G) {
          double out = 0.0;
          for (int t = 0; t < B; ++t) {
            // face 0 and face B of line t across direction d
            const int f0 = d == 0 ? t * (B + 1) : t;
            const int fB = d == 0 ? B + t * (B + 1) : t + B * B;
            if (low) out -= dt * h * G[f0];
            if (high) out += dt * h * G[fB];
          }
          return out;
        };
        s.boundary = outflow(F);
        slots_[q] = s;
        for (int m = 0; m < ntr; ++m) {
          const auto& tr = tracers_[m];
          VolumeBudget ts;
          double* t = t_.cells(tr.t, b);
          const double* tc = t_.cells(tr.start, b);
          const double* TF = d == 0 ? t_.face_x(tr.flux, b) : t_.face_y(tr.flux, b);
          for (int j = 0; j < B; ++j)
            for (int i = 0; i < B; ++i) {
              const int c = i + j * static_cast<int>(P);
              const int fl = i + j * row;
              const double corr = tc[c] * k * (U[fl + next] - U[fl]);
              const double old = t[c];
              double v = old - k * (TF[fl + next] - TF[fl]) + corr;
              ts.divergence += corr * h2;
              // a cell the phase has left keeps no tracer: what round-off left there is
              // clamped (and reported), or its concentration would be t over nothing
              if ((tr.inverse ? 1.0 - a[c] : a[c]) <= 0.0 && v != 0.0) {
                ts.clamped -= v * h2;
                v = 0.0;
              }
              ts.change += (v - old) * h2;
              t[c] = v;
            }
          ts.boundary = outflow(TF);
          tracer_slots_[static_cast<std::size_t>(q * ntr + m)] = ts;
        }
      });
  for (const auto& s : slots_) budget.add(s);
  for (std::int64_t q = 0; q < n; ++q)
    for (int m = 0; m < ntr; ++m) tracers_[m].step.add(tracer_slots_[static_cast<std::size_t>(q * ntr + m)]);
  if (!gauges_.empty()) boundary_fluxes(d, dt);
}

void PlicAdvection::boundary_fluxes(int d, double dt) {
  const int B = t_.block_size();
  const auto& topo = t_.topology();
  for (auto& g : gauges_) {
    if (normal_direction(g.side) != d) continue;
    const bool high = static_cast<int>(g.side) % 2 == 1;
    double out = 0.0;
    for (const auto b : t_.leaves()) {
      const auto& key = topo.key(b);
      if (high ? key.x[d] + 1 != topo.extent(key.level, d) : key.x[d] != 0) continue;
      const double h = t_.h(b);
      const double* F = d == 0 ? t_.face_x(flux_, b) : t_.face_y(flux_, b);
      for (int t = 0; t < B; ++t) {
        // the face's centre along the side
        const double along = d == 0 ? t_.y(b, t) : t_.x(b, t);
        if (along < g.begin || along >= g.end) continue;
        const int f = d == 0 ? (high ? B : 0) + t * (B + 1) : t + (high ? B * B : 0);
        out += (high ? 1.0 : -1.0) * dt * h * F[f];
      }
    }
    g.volume += out;
  }
}

namespace {

std::vector<double> budget_values(const VolumeBudget& b) {
  return {b.change, b.boundary, b.divergence, b.clamped, b.worst_excess};
}

VolumeBudget budget_from(const std::vector<double>& v, const std::string& name) {
  if (v.size() != 5) throw std::invalid_argument("PlicAdvection::load: entry '" + name + "' is not a budget");
  VolumeBudget b;
  b.change = v[0];
  b.boundary = v[1];
  b.divergence = v[2];
  b.clamped = v[3];
  b.worst_excess = v[4];
  return b;
}

} // namespace

void PlicAdvection::save(State& state, const std::string& prefix) const {
  state.set(prefix + ".steps", steps_);
  state.set(prefix + ".budget", budget_values(total_));
  for (std::size_t k = 0; k < tracers_.size(); ++k)
    state.set(prefix + ".tracer" + std::to_string(k) + ".budget", budget_values(tracers_[k].total));
  std::vector<double> gauges;
  for (const auto& g : gauges_) gauges.push_back(g.volume);
  state.set(prefix + ".gauges", gauges);
}

void PlicAdvection::load(const State& state, const std::string& prefix) {
  steps_ = state.get<std::int64_t>(prefix + ".steps");
  total_ = budget_from(state.get<std::vector<double>>(prefix + ".budget"), prefix + ".budget");
  for (std::size_t k = 0; k < tracers_.size(); ++k) {
    const std::string name = prefix + ".tracer" + std::to_string(k) + ".budget";
    tracers_[k].total = budget_from(state.get<std::vector<double>>(name), name);
  }
  const auto& gauges = state.get<std::vector<double>>(prefix + ".gauges");
  if (gauges.size() != gauges_.size())
    throw std::invalid_argument("PlicAdvection::load: " + std::to_string(gauges.size()) + " gauges saved, " +
                                std::to_string(gauges_.size()) + " added");
  for (std::size_t k = 0; k < gauges.size(); ++k) gauges_[k].volume = gauges[k];
}

double PlicAdvection::max_dt(double cfl) const { return courant_dt(t_, uf_, cfl, scratch_); }

double PlicAdvection::volume() const { return integral(t_, c_, scratch_); }

} // namespace qf::vof
