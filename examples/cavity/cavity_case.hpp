// The lid-driven cavity: a unit square of fluid (rho = 1, eta = 1 / Re) under a lid that
// slides at u = 1, no-slip walls, run from rest to a steady state. The case the `cavity`
// program and `bench_cavity` run; the physics, the expected result and the references are
// in cavity.cpp.
#pragma once

#include <quadflow/quadflow.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

namespace cavity {

struct Settings {
  double re = 100.0;
  int level = 7;          ///< 2^level cells across (the finest level when adaptive)
  double tolerance = 0.0; ///< > 0: adaptive, by the wavelet criterion on u with this tolerance
  int min_level = 4;      ///< the coarsest level when adaptive
  int adapt_every = 5;    ///< steps between adaptations
  double steady = 1e-5;   ///< steady when the largest change of u per unit time is below this
  long max_steps = 200000;
  /// every 200 steps: the step's statistics (dt, its active limit, the solves), the change
  /// of u per unit time, the leaf cells
  std::function<void(const qf::StepStats&, double, std::int64_t)> progress;
};

struct Result {
  bool steady = false, failed = false; ///< failed: a NaN, or solves that kept failing
  std::string failure;                 ///< what failed
  long steps = 0;
  double t = 0.0, seconds = 0.0;
  std::int64_t leaves = 0;  ///< leaf cells at the end
  double mean_leaves = 0.0; ///< leaf cells, the mean over the steps
  double psi_min = 0.0, psi_min_x = 0.0, psi_min_y = 0.0;
  std::vector<std::pair<double, double>> u_line, v_line; ///< (y, u) on x = 1/2, (x, v) on y = 1/2
};

/// A centreline value at cell-centre positions: the two cells beside the line, averaged.
inline std::vector<std::pair<double, double>> centreline(qf::Tree& t, qf::Scalar f, bool vertical) {
  std::vector<std::pair<double, double>> line;
  for (const auto b : t.leaves()) {
    const int B = t.block_size();
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double across = vertical ? t.x(b, i) : t.y(b, j), along = vertical ? t.y(b, j) : t.x(b, i);
        if (std::abs(across - 0.5 + 0.5 * h) < 1e-12) { // the cell just below the line
          const double other = vertical ? t.at(f, b, i + 1, j) : t.at(f, b, i, j + 1);
          line.push_back({along, 0.5 * (t.at(f, b, i, j) + other)});
        }
      }
  }
  std::sort(line.begin(), line.end());
  return line;
}

inline Result run(const Settings& s) {
  const auto start = std::chrono::steady_clock::now();
  const bool adaptive = s.tolerance > 0.0;
  const int start_level = adaptive ? std::min(s.min_level, s.level) : s.level;
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {8, s.level});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int, int) {
      return t.level(b) < start_level ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  const double h = 1.0 / (1 << s.level);
  qf::NSParams params;
  params.cfl = 0.4;
  params.dt_max = 0.5 * h;
  // one viscosity everywhere: plain V-cycles on rediscretised levels converge in two or
  // three (eta dt / h^2 <= 0.5 / Re h); the Galerkin levels and BiCGStab are for contrasts
  params.viscous_method = qf::Method::multigrid;
  params.viscous.galerkin = false;
  qf::NavierStokes ns(t, params);
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom})
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
  t.set_bc(ns.u.x, qf::Side::top, qf::dirichlet(1.0));
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    t.set_bc(ns.u.y, side, qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  std::fill(t.data(ns.eta).begin(), t.data(ns.eta).end(), 1.0 / s.re);
  // adaptive: the wavelet criterion on both components of u, every adapt_every steps
  bool adapted = false;
  if (adaptive)
    ns.add_hook(qf::Stage::adapt, "wavelet", [&](qf::NavierStokes& n) {
      if (n.steps() % s.adapt_every != 0) return;
      const qf::WaveletField fields[] = {{n.u.x, s.tolerance}, {n.u.y, s.tolerance}};
      qf::WaveletParams wp;
      wp.min_level = start_level;
      wp.max_level = s.level;
      const auto st = qf::adapt_wavelet(t, fields, wp);
      if (st.refined + st.coarsened == 0) return;
      // eta follows as a field; the solvers and the face velocity are made again
      n.adapted();
      adapted = true;
    });
  ns.refresh();
  Result r;
  qf::Array previous;
  double change = 1.0, leaf_sum = 0.0;
  while (ns.steps() < s.max_steps) {
    previous = t.data(ns.u.x);
    adapted = false;
    qf::StepStats st;
    try {
      st = ns.step();
    } catch (const qf::SolveFailure& e) {
      r.failed = true;
      r.failure = e.what();
      break;
    }
    leaf_sum += static_cast<double>(t.leaf_cells());
    if (adapted) continue; // the fields moved: the change is measured over steps that keep the tree
    change = 0.0;
    for (std::size_t k = 0; k < previous.size(); ++k)
      change = std::max(change, std::abs(t.data(ns.u.x)[k] - previous[k]));
    change /= st.dt;
    if (s.progress && ns.steps() % 200 == 0) s.progress(st, change, t.leaf_cells());
    if (change < s.steady) {
      r.steady = true;
      break;
    }
  }
  r.steps = ns.steps();
  r.t = ns.time();
  r.leaves = t.leaf_cells();
  r.mean_leaves = ns.steps() > 0 ? leaf_sum / static_cast<double>(ns.steps()) : static_cast<double>(r.leaves);
  // the streamfunction: lap psi = -omega, omega = dv/dx - du/dy, psi = 0 on the walls, so
  // that u = dpsi/dy, v = -dpsi/dx and the primary vortex has psi < 0
  auto psi = t.add_scalar("psi");
  auto source = t.add_scalar("minus_omega");
  t.fill_ghosts(ns.u.x, qf::Halo{1, false});
  t.fill_ghosts(ns.u.y, qf::Halo{1, false});
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double hb = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double dvdx = (t.at(ns.u.y, b, i + 1, j) - t.at(ns.u.y, b, i - 1, j)) / (2 * hb);
        const double dudy = (t.at(ns.u.x, b, i, j + 1) - t.at(ns.u.x, b, i, j - 1)) / (2 * hb);
        t.at(source, b, i, j) = -(dvdx - dudy);
      }
  }
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
    t.set_bc(psi, side, qf::dirichlet(0.0));
  qf::Poisson poisson(t, psi, source);
  poisson.solve();
  r.psi_min = 1e300;
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        if (t.at(psi, b, i, j) < r.psi_min) {
          r.psi_min = t.at(psi, b, i, j);
          r.psi_min_x = t.x(b, i);
          r.psi_min_y = t.y(b, j);
        }
  r.u_line = centreline(t, ns.u.x, true);
  r.v_line = centreline(t, ns.u.y, false);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

/// Ghia, Ghia & Shin (1982) at Re = 100 or 1000: (position, value) inside the cavity.
inline std::vector<std::pair<double, double>> ghia(const std::string& path, double re) {
  std::ifstream in(path);
  std::vector<std::pair<double, double>> rows;
  std::string line;
  std::getline(in, line);
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    double pos, re100, re1000;
    char comma;
    ss >> pos >> comma >> re100 >> comma >> re1000;
    if (pos > 0.0 && pos < 1.0) rows.push_back({pos, re == 1000.0 ? re1000 : re100});
  }
  return rows;
}

/// The largest deviation of a centreline from Ghia's values (linear between cell centres).
inline double deviation(const std::vector<std::pair<double, double>>& line,
                        const std::vector<std::pair<double, double>>& reference) {
  double worst = 0.0;
  for (const auto& [pos, value] : reference) {
    for (std::size_t k = 0; k + 1 < line.size(); ++k)
      if (line[k].first <= pos && pos <= line[k + 1].first) {
        const double w = (pos - line[k].first) / (line[k + 1].first - line[k].first);
        worst = std::max(worst, std::abs((1 - w) * line[k].second + w * line[k + 1].second - value));
        break;
      }
  }
  return worst;
}

/// The largest deviations of the two centrelines from Ghia's tables at Re (100 or 1000),
/// read from the folder `reference_dir`.
struct GhiaDeviation {
  double u = 0.0, v = 0.0; ///< u on x = 1/2, v on y = 1/2
  double max() const { return std::max(u, v); }
};
inline GhiaDeviation ghia_deviation(const Result& r, const std::string& reference_dir, double re) {
  return {deviation(r.u_line, ghia(reference_dir + "/ghia1982-u-centerline.csv", re)),
          deviation(r.v_line, ghia(reference_dir + "/ghia1982-v-centerline.csv", re))};
}

} // namespace cavity
