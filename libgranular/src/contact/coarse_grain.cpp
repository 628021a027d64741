// Coarse-grained fields from the grains: see contact/coarse_grain.hpp.
#include "granular/contact/coarse_grain.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace granular::contact {

CoarseGrainer::CoarseGrainer(double x0, double y0, double cell, int nx, int ny, double x_lo, double x_hi,
                             double y_lo)
    : x0_(x0), y0_(y0), cell_(cell), nx_(std::max(nx, 1)), ny_(std::max(ny, 1)), x_lo_(x_lo), x_hi_(x_hi),
      y_lo_(y_lo) {
  const auto n = static_cast<std::size_t>(nx_) * ny_;
  for (auto* v : {&mass_, &mvx_, &mvy_, &mvxx_, &mvyy_, &mvxy_, &area_, &sxx_, &syy_, &sxy_})
    v->assign(n, 0.0);
}

void CoarseGrainer::save(StateWriter& w) const {
  w.put(nx_), w.put(ny_), w.put(samples_);
  for (const auto* v : {&mass_, &mvx_, &mvy_, &mvxx_, &mvyy_, &mvxy_, &area_, &sxx_, &syy_, &sxy_}) w.put(*v);
}

void CoarseGrainer::restore(StateReader& r) {
  if (r.get<int>() != nx_ || r.get<int>() != ny_) throw std::runtime_error("coarse graining of another grid");
  r.get(samples_);
  const auto n = static_cast<std::size_t>(nx_) * ny_;
  for (auto* v : {&mass_, &mvx_, &mvy_, &mvxx_, &mvyy_, &mvxy_, &area_, &sxx_, &syy_, &sxy_}) {
    r.get(*v);
    if (v->size() != n) throw std::runtime_error("coarse graining of another grid");
  }
}

long CoarseGrainer::index(double x, double y) const {
  if (x < x_lo_ || x > x_hi_ || y < y_lo_) return -1;
  const auto i = static_cast<long>(std::floor((x - x0_) / cell_)),
             j = static_cast<long>(std::floor((y - y0_) / cell_));
  if (i < 0 || j < 0 || i >= nx_ || j >= ny_) return -1;
  return j * nx_ + i;
}

void CoarseGrainer::add(const System& s) {
  constexpr double pi = 3.14159265358979323846;
  const Disks& d = s.disks();
  for (std::size_t k = 0; k < d.size(); ++k) {
    const long c = index(d.x[k], d.y[k]);
    if (c < 0) continue;
    const auto u = static_cast<std::size_t>(c);
    const double m = d.m[k], vx = d.vx[k], vy = d.vy[k];
    mass_[u] += m, mvx_[u] += m * vx, mvy_[u] += m * vy;
    mvxx_[u] += m * vx * vx, mvyy_[u] += m * vy * vy, mvxy_[u] += m * vx * vy;
    area_[u] += pi * d.r[k] * d.r[k];
  }
  const double inv_h = 1.0 / s.params().dt;
  const std::size_t n = d.size();
  for (const Contact& c : s.contacts()) {
    if (c.pn == 0.0 && c.pt == 0.0) continue;
    const std::size_t i = c.i;
    const double fx = (c.pn * c.nx - c.pt * c.ny) * inv_h, fy = (c.pn * c.ny + c.pt * c.nx) * inv_h;
    const double px = d.x[i] + d.r[i] * c.nx, py = d.y[i] + d.r[i] * c.ny; // contact point
    double lx = d.r[i] * c.nx, ly = d.r[i] * c.ny;
    if (!c.is_wall() && c.j < n) lx = d.x[c.j] - d.x[i], ly = d.y[c.j] - d.y[i];
    const long cell = index(px, py);
    if (cell < 0) continue;
    const auto u = static_cast<std::size_t>(cell);
    sxx_[u] += fx * lx, syy_[u] += fy * ly, sxy_[u] += 0.5 * (fx * ly + fy * lx);
  }
  ++samples_;
}

std::vector<CoarseCell> CoarseGrainer::cells() const {
  std::vector<CoarseCell> out;
  out.reserve(mass_.size());
  for (int j = 0; j < ny_; ++j)
    for (int i = 0; i < nx_; ++i) out.push_back(average(i, j, 1));
  return out;
}

CoarseCell CoarseGrainer::average(int i, int j, int n) const {
  const double S = std::max(samples_, 1);
  const int i1 = std::min(i + n, nx_), j1 = std::min(j + n, ny_);
  double mass = 0, mvx = 0, mvy = 0, mvxx = 0, mvyy = 0, mvxy = 0, grains = 0, sxx = 0, syy = 0, sxy = 0;
  for (int q = std::max(j, 0); q < j1; ++q)
    for (int k = std::max(i, 0); k < i1; ++k) {
      const auto u = static_cast<std::size_t>(q) * nx_ + k;
      mass += mass_[u], mvx += mvx_[u], mvy += mvy_[u];
      mvxx += mvxx_[u], mvyy += mvyy_[u], mvxy += mvxy_[u];
      grains += area_[u], sxx += sxx_[u], syy += syy_[u], sxy += sxy_[u];
    }
  // the square's part inside the region and the grid
  const double xa = std::max(x0_ + i * cell_, x_lo_), xb = std::min(x0_ + i1 * cell_, x_hi_);
  const double ya = std::max(y0_ + j * cell_, y_lo_), yb = y0_ + j1 * cell_;
  const double area = std::max(xb - xa, 0.0) * std::max(yb - ya, 0.0);
  CoarseCell c{};
  c.x = x0_ + (i + 0.5 * n) * cell_, c.y = y0_ + (j + 0.5 * n) * cell_, c.area = area;
  if (area > 0.0) {
    c.phi = grains / (S * area);
    c.sxx = sxx / (S * area), c.syy = syy / (S * area), c.sxy = sxy / (S * area);
  }
  if (mass > 0.0) {
    c.u = mvx / mass, c.v = mvy / mass;
    if (area > 0.0) {
      const double SA = S * area;
      c.kxx = (mvxx - mass * c.u * c.u) / SA, c.kyy = (mvyy - mass * c.v * c.v) / SA;
      c.kxy = (mvxy - mass * c.u * c.v) / SA;
    }
  }
  return c;
}

} // namespace granular::contact
