// The continuum silo (MISSION.md, "The silo"): a flat-bottomed 2D silo of width W filled to
// H with grains (phase 1 of qf::vof::TwoPhase, the mu(I) law of libgranular) under air
// (phase 2), an outlet of width L centred in the bottom. The case the `silo` program, its
// tests and bench_silo run.
//
// Units d = g = rho_grains = 1: lengths in d, times in sqrt(d/g), pressures in rho g d.
//
// The scene.
//  * Domain [0, W] x [0, Y], Y = s ceil(H / s + 1/2), root boxes of side s = W / 2 (two
//    across; the air above the grains at least s / 2 deep). The finest cell is W / 2^maxlevel
//    (tree level maxlevel - 1 in boxes of W / 2), the coarsest W / 2^minlevel.
//  * The outlet [x0, x1], x0 = (W - L) / 2, on finest cell faces: an L within 0.01 d of
//    W - 2 k h (h the finest cell) is snapped to it (effective_L), one further off is refused.
//  * Walls: no-slip (free-slip selectable, all walls or the side walls only: u_n = 0,
//    d u_t / dn = 0), the pressure Neumann.
//    Open top and outlet: u Neumann, p the air's hydrostatic pressure
//    p_air(y) = rho_air g (Y - y), so that air alone stays at rest (a plain p = 0 at both
//    would let the air column fall through the uncovered outlet). Air enters through the
//    top (set_inflow: c = 0 there); the grains leave through the outlet, where c's ghost has
//    zero normal gradient, and a gauge counts the volume that crosses it.
//  * The law sees P = p - p_air(y) (TwoPhaseParams::reference_pressure): the grains' own
//    pressure. Start: at rest under the hydrostatic pressure of the two layers, so the first
//    step sees P > 0 in the pile (static: eta_max).
//  * Resolution: the wavelet criterion on c and on both velocity components every step,
//    plus the outlet region [x0 - L/2, x1 + L/2] x [0, L/2] held at maxlevel; --uniform puts
//    every cell at maxlevel.
//  * Stripes: a VOF tracer of the grains, 1 in alternate horizontal bands of H / 10 at
//    t = 0, 0 between (t = phi c): the inner deformation.
//
// Measured (granular/discharge.hpp): V(t) = the grains' volume in the domain, sampled
// every step; Qbar, its two half-window slopes, T0, the evacuated fractions, and the creep
// rate after T0 (the least-squares slope of V over [T0, end], in d^2 per time unit). The
// volume budget of every step: change = -outflow + divergence correction (to round-off);
// the outlet gauge equals the boundary term (nothing else leaves).
#pragma once

#include "../step_record.hpp"

#include <granular/discharge.hpp>
#include <granular/rheology.hpp>
#include <quadflow/adapt/wavelet.hpp>
#include <quadflow/io/snapshot.hpp>
#include <quadflow/ns/navier_stokes.hpp>
#include <quadflow/tree/iterate.hpp>
#include <quadflow/tree/tree.hpp>
#include <quadflow/vof/two_phase.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace silo {

struct Settings {
  double W = 90.0, H = 90.0, L = 14.0625;   ///< width, fill height, outlet (in d)
  double mu_s = 0.32, dmu = 0.28, i0 = 0.4; ///< the mu(I) law
  double eta_min = 1.0;                     ///< viscosity floor, rho d sqrt(g d)
  double eta_max = 0.0;                     ///< cap; 0: 1e4 eta_min
  double rho_air = 1e-2;                    ///< relative to the grains
  double eta_air = 0.0;                     ///< 0: 1e-2 eta_min
  qf::vof::Mixture mixture = qf::vof::Mixture::arithmetic;
  qf::ViscosityAt law_at = qf::ViscosityAt::stresses; ///< where the law is evaluated (--at)
  int maxlevel = 6, minlevel = 4;                     ///< finest and coarsest cells W / 2^level
  double tolerance = 1e-2;                            ///< wavelet tolerance on c (u: times sqrt(g L))
  bool uniform = false;                               ///< every cell at maxlevel
  bool free_slip = false;                             ///< walls free-slip instead of no-slip
  bool free_slip_bottom = true;               ///< with free_slip, the bottom too (else the side walls only)
  bool exit_box = false;                      ///< the region below the outlet (an exit box) in the domain
  double end = 0.0;                           ///< stop at this time; 0: at end_T0 T0
  double end_T0 = 1.5;                        ///< with end = 0, the run ends at this times T0
  double max_time = 0.0;                      ///< with end = 0, give up at this time; 0: 20 V0 / sqrt(g L^3)
  std::vector<double> profile_times = {10.0}; ///< profiles along S1, S2, H1 at these times
  double surface_every = 0.5;                 ///< the free surface saved this often (for t / T0 picks)
  double cfl = 0.5;
  // The viscous test's residual target takes the smallest density, the air's: where the
  // grains' rho / dt dominates, the error it leaves is about rho_air / rho = 1e-2 of the
  // tolerance times max |u| (an estimate). Qbar and the profiles are the same at 1e-3 and 1e-6
  // (docs/silo.md, "Speed": Qbar within 5e-8, the profiles to their 6 printed digits). The
  // divergence term of the volume budget grows as the pressure's tolerance: 1.4e-8 V0 at 1e-5.
  double viscous_tolerance = 1e-3;  ///< NSParams::viscous (velocity error / max |u|, bounded)
  double pressure_tolerance = 1e-5; ///< NSParams::pressure (absolute, see there)
  int rebuild_every = 8;            ///< NSParams::viscous_rebuild_every
  int adapt_every = 1;              ///< adapt before every this many steps
  bool viscous_guess = true;        ///< NSParams::viscous_guess_from_previous, MGParams::half_step_exit
};

/// What is refused: one line naming the parameter (by its case-file key), the value and what
/// is allowed.
inline std::string check(const Settings& s) {
  char line[256];
  const auto bad = [&](const char* name, double v, const char* allowed) {
    std::snprintf(line, sizeof line, "%s = %g: %s", name, v, allowed);
    return std::string(line);
  };
  if (!(s.W > 0 && std::isfinite(s.W))) return bad("W", s.W, "must be a positive width");
  if (!(s.H > 0 && std::isfinite(s.H))) return bad("H", s.H, "must be a positive fill height");
  if (!(s.L > 0 && s.L < s.W)) {
    std::snprintf(line, sizeof line, "L = %g: must be in (0, W = %g)", s.L, s.W);
    return line;
  }
  if (!(s.mu_s >= 0 && std::isfinite(s.mu_s))) return bad("mu_s", s.mu_s, "must be >= 0");
  if (!(s.dmu >= 0 && std::isfinite(s.dmu))) return bad("dmu", s.dmu, "must be >= 0");
  if (!(s.i0 > 0 && std::isfinite(s.i0))) return bad("i0", s.i0, "must be > 0");
  if (!(s.eta_min > 0 && std::isfinite(s.eta_min))) return bad("eta_min", s.eta_min, "must be > 0");
  if (s.eta_max != 0.0 && !(s.eta_max > s.eta_min && std::isfinite(s.eta_max)))
    return bad("eta_max", s.eta_max, "must be above eta_min (0: 1e4 eta_min)");
  if (!(s.rho_air > 0 && s.rho_air < 1)) return bad("rho_air", s.rho_air, "must be in (0, 1)");
  if (s.eta_air != 0.0 && !(s.eta_air > 0 && std::isfinite(s.eta_air)))
    return bad("eta_air", s.eta_air, "must be > 0");
  if (!(s.maxlevel >= 5 && s.maxlevel <= 11)) return bad("maxlevel", s.maxlevel, "must be in 5..11");
  if (!(s.minlevel >= 4 && s.minlevel <= s.maxlevel))
    return bad("minlevel", s.minlevel, "must be in 4..maxlevel (4: cells of W / 16, the root blocks')");
  if (!(s.tolerance > 0 && std::isfinite(s.tolerance))) return bad("tolerance", s.tolerance, "must be > 0");
  if (s.exit_box && s.free_slip && s.free_slip_bottom)
    return "exit_box = true: the floor above the box is a no-slip plate; walls must be no-slip or "
           "free-slip-sides with it";
  if (!(s.end >= 0 && std::isfinite(s.end))) return bad("end", s.end, "must be >= 0 (0: 1.5 T0)");
  if (!(s.cfl > 0 && s.cfl <= 0.5)) return bad("cfl", s.cfl, "must be in (0, 0.5]");
  if (!(s.viscous_tolerance > 0 && s.viscous_tolerance < 1))
    return bad("viscous_tolerance", s.viscous_tolerance, "must be in (0, 1)");
  if (!(s.pressure_tolerance > 0 && s.pressure_tolerance < 1))
    return bad("pressure_tolerance", s.pressure_tolerance, "must be in (0, 1)");
  if (!(s.adapt_every >= 1 && s.adapt_every <= 64))
    return bad("adapt_every", s.adapt_every, "must be in 1..64");
  if (!(s.end_T0 >= 1.0 && std::isfinite(s.end_T0)))
    return bad("end_T0", s.end_T0, "must be at least 1 (T0 is known once it has passed)");
  const double h = s.W / (1 << s.maxlevel);
  const double k = std::round((s.W - s.L) / (2.0 * h));
  if (std::abs(s.W - 2.0 * k * h - s.L) > 0.01) {
    std::snprintf(line, sizeof line,
                  "L = %g: the outlet's edges must fall on faces of the finest cells (W / 2^maxlevel = %g): "
                  "the nearest widths are %g and %g",
                  s.L, h, s.W - 2.0 * k * h, s.W - 2.0 * (k - 1) * h);
    return line;
  }
  return {};
}

/// The outlet width on finest faces (check() has accepted L).
inline double effective_L(const Settings& s) {
  const double h = s.W / (1 << s.maxlevel);
  return s.W - 2.0 * std::round((s.W - s.L) / (2.0 * h)) * h;
}

/// The silo's tree: the domain (root boxes of W / 2, two across; with the exit box one row
/// more, below y = 0) and the options (the finest cell W / 2^maxlevel).
inline std::pair<qf::Domain, qf::TreeOptions> tree_layout(const Settings& s) {
  const double box = 0.5 * s.W;
  const int ny = static_cast<int>(std::ceil(s.H / box + 0.5));
  const int below = s.exit_box ? 1 : 0;
  return {qf::Domain{0.0, -below * box, box, 2, ny + below}, qf::TreeOptions{8, s.maxlevel - 1}};
}

/// With the exit box, the silo's floor: a plate two finest cells thick under y = 0, on both
/// sides of the outlet [x0, x1] (an immobile solid: NavierStokes::set_solid), at cell
/// centres (x, y).
inline bool in_floor_plate(double x, double y, double x0, double x1, double h_min) {
  return y < 0.0 && y > -2.0 * h_min && (x < x0 || x > x1);
}

/// Whether a checkpoint's tree is this silo's (the same layout).
inline bool same_layout(const qf::Tree& t, const Settings& s) {
  const auto [d, o] = tree_layout(s);
  const auto& td = t.domain();
  return td.box == d.box && td.nx == d.nx && td.ny == d.ny && td.y0 == d.y0 && t.max_level() == o.max_level &&
         t.block_size() == o.block_size;
}

/// One row of the per-step table (perfs.tsv).
struct StepRow : step_record::StepRecord {
  double v_over_v0 = 0.0;
  double seconds = 0.0; ///< wall time of the step, adaptation included
};

/// Values along a line at one time: S1 (y = 10), S2 (y = 40) or H1 (x = W / 2).
struct ProfilePoint {
  const char* line;
  double s, x, y, u, v, p; ///< s: the coordinate along the line
};

struct Surface {
  double t = 0.0;
  std::vector<double> height; ///< the grains' column height per finest column (c integrated over y)
};

struct Result {
  bool failed = false;
  std::string failure;
  double effective_L = 0.0, eta_max = 0.0, eta_air = 0.0;
  double V0 = 0.0;
  std::vector<double> t, v;    ///< V/V0 after every step (and at t = 0)
  std::vector<double> outflow; ///< the gauge's cumulated volume at those times
  granular::DischargeMeasures measures;
  double creep_rate = std::numeric_limits<double>::quiet_NaN(); ///< -dV/dt after T0 (d^2 per time)
  double divergence_total = 0.0; ///< the cumulated divergence-correction term of the budget
  double worst_residual = 0.0;   ///< the largest |budget residual| of a step
  double worst_gauge_gap = 0.0;  ///< largest |gauge - boundary term| of a step
  double worst_excess = 0.0;     ///< the largest excursion of c out of [0, 1]
  bool every_solve_converged = true;
  long steps = 0;
  double mean_leaves = 0.0;
  std::int64_t max_leaves = 0;
  double seconds = 0.0, time = 0.0; ///< wall seconds of this run (a continuation: since its restart)
  double leaf_steps_timed = 0.0;    ///< the leaves summed over the steps of those seconds
  std::vector<StepRow> table;
  std::vector<std::vector<ProfilePoint>> profiles; ///< at Settings::profile_times reached
  std::vector<double> profile_times;
  std::vector<Surface> surfaces; ///< every surface_every, and the last state
  double finest_h = 0.0;
};

/// What the program's per-step callback sees.
struct Scene {
  qf::Tree& tree;
  qf::NavierStokes& ns;
  qf::Scalar c, stripes;
  const Result& result;
  double end; ///< the run's end if known (0 until T0 is found when end is 1.5 T0)
};

/// The grains' column height per finest column: sum of c h over the cells above it in the
/// silo (y > 0: not the exit box's).
inline std::vector<double> column_heights(const qf::Tree& t, qf::Scalar c, double W, double h_finest) {
  const int n = static_cast<int>(std::lround(W / h_finest));
  std::vector<double> height(n, 0.0);
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    const int span = static_cast<int>(std::lround(h / h_finest));
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double a = t.y(b, j) > 0.0 ? t.at(c, b, i, j) * h : 0.0;
        if (a == 0.0) continue;
        const int first = static_cast<int>(std::lround((t.x(b, i) - 0.5 * h) / h_finest));
        for (int k = first; k < first + span; ++k) height[k] += a;
      }
  }
  return height;
}

/// The cells a line crosses (cell centres' values), ordered along it.
inline std::vector<ProfilePoint> profile(const qf::Tree& t, const qf::NavierStokes& ns, const char* name,
                                         bool vertical, double at) {
  std::vector<ProfilePoint> out;
  const int B = t.block_size();
  for (const auto b : t.leaves()) {
    const double h = t.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const double x = t.x(b, i), y = t.y(b, j);
        const double across = vertical ? x : y;
        // the cell whose span [centre - h/2, centre + h/2) holds the line
        if (!(across - 0.5 * h <= at && at < across + 0.5 * h)) continue;
        out.push_back({name, vertical ? y : x, x, y, t.at(ns.u.x, b, i, j), t.at(ns.u.y, b, i, j),
                       t.at(ns.p, b, i, j)});
      }
  }
  std::sort(out.begin(), out.end(), [](const ProfilePoint& a, const ProfilePoint& b) { return a.s < b.s; });
  return out;
}

/// Checkpoints and restarts. A checkpoint is a snapshot (qf::write_snapshot) of the tree,
/// every field a continuation needs, the solvers' State and the measures so far; it is
/// taken after the first step past each multiple of checkpoint_every whose count is a
/// multiple of Settings::rebuild_every (the viscous coarse levels are made at those steps,
/// so the continuation makes them at the same steps: the same bits). Each replaces the one
/// before; a run that fails keeps the last.
struct Continuation {
  double checkpoint_every = 0.0; ///< simulated time between checkpoints (0: none)
  std::string checkpoint;        ///< the checkpoint's path
  std::string restart;           ///< continue the run of this checkpoint (empty: start at rest)
  /// the restart's checkpoint if the caller has read it already (run() takes its tree and
  /// State); null: run() reads `restart`
  qf::Snapshot* restart_snapshot = nullptr;
  std::string final_snapshot;           ///< the last state, written here at the end (empty: not written)
  std::function<void(qf::State&)> save; ///< the caller's own entries, into every file written
};

/// What the measures need to go on, into a checkpoint's State (entries "silo.*").
inline void save_measures(const Result& r, double leaf_sum, double end, std::size_t next_profile,
                          double next_checkpoint, qf::State& st) {
  st.set("silo.V0", r.V0);
  st.set("silo.t", r.t);
  st.set("silo.v", r.v);
  st.set("silo.outflow", r.outflow);
  st.set("silo.divergence_total", r.divergence_total);
  st.set("silo.worst", std::vector<double>{r.worst_residual, r.worst_gauge_gap, r.worst_excess});
  st.set("silo.every_solve_converged", std::int64_t(r.every_solve_converged));
  st.set("silo.leaf_sum", leaf_sum);
  st.set("silo.max_leaves", std::int64_t(r.max_leaves));
  st.set("silo.end", end);
  st.set("silo.next_profile", std::int64_t(next_profile));
  st.set("silo.next_checkpoint", next_checkpoint);
  std::vector<double> surface_t, heights;
  for (const auto& sf : r.surfaces) {
    surface_t.push_back(sf.t);
    heights.insert(heights.end(), sf.height.begin(), sf.height.end());
  }
  st.set("silo.surface_t", surface_t);
  st.set("silo.surface_height", heights);
  std::vector<double> profile_sizes, points;
  for (const auto& pr : r.profiles) {
    profile_sizes.push_back(static_cast<double>(pr.size()));
    for (const auto& q : pr) {
      const std::string line = q.line;
      points.insert(points.end(), {line == "S1"   ? 0.0
                                   : line == "S2" ? 1.0
                                                  : 2.0,
                                   q.s, q.x, q.y, q.u, q.v, q.p});
    }
  }
  st.set("silo.profile_times", r.profile_times);
  st.set("silo.profile_sizes", profile_sizes);
  st.set("silo.profile_points", points);
  // the per-step table, a column per entry (not the wall seconds: a snapshot holds what
  // the same input reproduces, bit for bit)
  std::vector<double> col[15];
  for (const auto& row : r.table) {
    const double values[15] = {static_cast<double>(row.step),
                               row.t,
                               row.dt,
                               static_cast<double>(row.leaves),
                               static_cast<double>(row.viscous.cycles),
                               static_cast<double>(row.viscous.iterations),
                               row.viscous.residual_after,
                               static_cast<double>(row.viscous_retried),
                               static_cast<double>(row.pressure.cycles),
                               static_cast<double>(row.pressure.iterations),
                               row.pressure.residual_after,
                               static_cast<double>(row.pressure_retried),
                               row.v_over_v0,
                               static_cast<double>(row.viscous.converged + 2 * row.pressure.converged),
                               static_cast<double>(row.failed)};
    for (int k = 0; k < 15; ++k) col[k].push_back(values[k]);
  }
  for (int k = 0; k < 15; ++k) st.set("silo.table." + std::to_string(k), col[k]);
  std::string joined;
  for (const auto& row : r.table) joined += row.limit + "\n";
  st.set("silo.table.limit", joined);
}

/// The entries of save_measures back into r and the loop's variables.
inline void load_measures(const qf::State& st, Result& r, double& leaf_sum, double& end,
                          std::size_t& next_profile, double& next_checkpoint, std::size_t columns) {
  r.V0 = st.get<double>("silo.V0");
  r.t = st.get<std::vector<double>>("silo.t");
  r.v = st.get<std::vector<double>>("silo.v");
  r.outflow = st.get<std::vector<double>>("silo.outflow");
  r.divergence_total = st.get<double>("silo.divergence_total");
  const auto& worst = st.get<std::vector<double>>("silo.worst");
  r.worst_residual = worst.at(0);
  r.worst_gauge_gap = worst.at(1);
  r.worst_excess = worst.at(2);
  r.every_solve_converged = st.get<std::int64_t>("silo.every_solve_converged") != 0;
  leaf_sum = st.get<double>("silo.leaf_sum");
  r.max_leaves = st.get<std::int64_t>("silo.max_leaves");
  end = st.get<double>("silo.end");
  next_profile = static_cast<std::size_t>(st.get<std::int64_t>("silo.next_profile"));
  next_checkpoint = st.get<double>("silo.next_checkpoint");
  const auto& surface_t = st.get<std::vector<double>>("silo.surface_t");
  const auto& heights = st.get<std::vector<double>>("silo.surface_height");
  if (heights.size() != surface_t.size() * columns)
    throw std::runtime_error("silo restart: the checkpoint's free surfaces do not fit this silo's columns");
  r.surfaces.clear();
  for (std::size_t k = 0; k < surface_t.size(); ++k)
    r.surfaces.push_back(
        {surface_t[k],
         std::vector<double>(heights.begin() + static_cast<std::ptrdiff_t>(k * columns),
                             heights.begin() + static_cast<std::ptrdiff_t>((k + 1) * columns))});
  r.profile_times = st.get<std::vector<double>>("silo.profile_times");
  const auto& sizes = st.get<std::vector<double>>("silo.profile_sizes");
  const auto& points = st.get<std::vector<double>>("silo.profile_points");
  r.profiles.clear();
  std::size_t at = 0;
  static const char* const lines[] = {"S1", "S2", "H1"};
  for (const double n : sizes) {
    std::vector<ProfilePoint> pr;
    for (std::size_t q = 0; q < static_cast<std::size_t>(n); ++q, at += 7)
      pr.push_back({lines[static_cast<int>(points.at(at))], points.at(at + 1), points.at(at + 2),
                    points.at(at + 3), points.at(at + 4), points.at(at + 5), points.at(at + 6)});
    r.profiles.push_back(std::move(pr));
  }
  std::vector<std::vector<double>> col(15);
  for (int k = 0; k < 15; ++k) col[k] = st.get<std::vector<double>>("silo.table." + std::to_string(k));
  std::istringstream limits(st.get<std::string>("silo.table.limit"));
  r.table.clear();
  for (std::size_t n = 0; n < col[0].size(); ++n) {
    StepRow row;
    row.step = static_cast<long>(col[0][n]);
    row.t = col[1][n];
    row.dt = col[2][n];
    row.leaves = static_cast<std::int64_t>(col[3][n]);
    row.viscous.cycles = static_cast<int>(col[4][n]);
    row.viscous.iterations = static_cast<int>(col[5][n]);
    row.viscous.residual_after = col[6][n];
    row.viscous_retried = col[7][n] != 0.0;
    row.pressure.cycles = static_cast<int>(col[8][n]);
    row.pressure.iterations = static_cast<int>(col[9][n]);
    row.pressure.residual_after = col[10][n];
    row.pressure_retried = col[11][n] != 0.0;
    row.v_over_v0 = col[12][n];
    row.seconds = std::numeric_limits<double>::quiet_NaN(); // timed by the run before
    const int converged = static_cast<int>(col[13][n]);
    row.viscous.converged = converged & 1;
    row.pressure.converged = (converged & 2) != 0;
    row.failed = col[14][n] != 0.0;
    std::getline(limits, row.limit);
    r.table.push_back(row);
  }
}

/// The silo, run as Settings says (continued from a checkpoint, and checkpointed, as
/// `continuation` says); each_step (if set) is called after every step.
inline Result run(const Settings& s, const std::function<void(const Scene&)>& each_step = {},
                  const Continuation& continuation = {}) {
  if (const auto e = check(s); !e.empty()) throw std::invalid_argument(e);
  Result r;
  r.effective_L = effective_L(s);
  r.eta_max = s.eta_max > 0 ? s.eta_max : 1e4 * s.eta_min;
  r.eta_air = s.eta_air > 0 ? s.eta_air : 1e-2 * s.eta_min;
  const auto [domain, options] = tree_layout(s);
  const double box = domain.box, Y = domain.y0 + box * domain.ny;      // Y: the top
  const int top_level = s.maxlevel - 1, bottom_level = s.minlevel - 1; // cell levels in boxes of W / 2
  const double h_min = box / (1 << top_level);
  r.finest_h = h_min;
  const double x0 = 0.5 * (s.W - r.effective_L), x1 = 0.5 * (s.W + r.effective_L);

  const bool restart = !continuation.restart.empty();
  std::unique_ptr<qf::Tree> tree;
  qf::State restart_state;
  if (restart) {
    std::optional<qf::Snapshot> read;
    if (!continuation.restart_snapshot)
      read = qf::read_snapshot(continuation.restart, qf::vof::intergrid_by_name);
    qf::Snapshot& snap = continuation.restart_snapshot ? *continuation.restart_snapshot : *read;
    if (!same_layout(snap.tree, s))
      throw std::runtime_error("silo restart: " + continuation.restart +
                               " holds another silo's tree (its W, H or maxlevel differ)");
    tree = std::make_unique<qf::Tree>(std::move(snap.tree));
    restart_state = std::move(snap.state);
  } else {
    tree = std::make_unique<qf::Tree>(domain, options);
  }
  qf::Tree& t = *tree;
  const int B = t.block_size();
  // the starting tree: uniform at the coarsest level (the root blocks' if minlevel is 4)
  const int start_level = s.uniform ? top_level : bottom_level;
  for (bool refined = !restart; refined;)
    refined = t.adapt_cells([&](std::int32_t b, int, int) {
                 return t.level(b) < start_level ? qf::Decision::refine : qf::Decision::keep;
               }).refined > 0;

  qf::NSParams params;
  params.ay = -1.0;
  params.cfl = s.cfl;
  // at rest the Courant limit is infinite: the steps are capped at the Courant number 1/2 of
  // the outlet's velocity scale sqrt(g L) on the finest cells (the first step too)
  params.dt_max = 0.5 * h_min / std::sqrt(r.effective_L);
  params.viscous.tolerance = s.viscous_tolerance;
  params.pressure.tolerance = s.pressure_tolerance;
  // Most leaves are coarse (the static bulk, the air), and the sawtooth relaxes them again
  // at every finer level; once per finer level is enough (docs/silo.md, "Speed"), for the
  // pressure too (8.45 cycles a step against 8.36; 48.5 s against 51.9 s to T0 at maxlevel 7)
  params.viscous.coarser_leaf_relaxations = 1;
  params.pressure.coarser_leaf_relaxations = 1;
  // The refined blocks' Galerkin stencils (100 coefficients a cell) are the dearest to
  // relax; 2 of each level's 4 relaxations take them in: 6% more cycles, 5% less time
  // (docs/silo.md, "Speed")
  params.viscous.refined_relaxations = 2;
  // The bulk creeps: each step's viscous change is close to the last one's, so the solve
  // starts from it and may stop at a half step (docs/silo.md, "Speed": 23% fewer cycles,
  // Qbar the same at a ten times tighter tolerance)
  params.viscous_guess_from_previous = s.viscous_guess;
  params.viscous.half_step_exit = s.viscous_guess;
  // With the exit box the plain V-cycles slow down at the end of the discharge, once air
  // flows through the outlet into the box: at maxlevel 6 44 of 1623 steps reached the cap
  // of 30 cycles (from t = 100) and were retried, where one BiCGStab iteration (two cycles)
  // took the residual to about 1e-9. BiCGStab from the first attempt needs no retry there,
  // at 8.05 cycles a step against 8.75 (Galerkin coarse levels: 310 retries).
  if (s.exit_box) params.pressure_method = qf::Method::bicgstab;
  // eta changes everywhere at every step: the viscous coarse levels are made every 8 steps
  // (a third less time, 3% more iterations, Qbar unchanged to 4 digits at maxlevel 6)
  params.viscous_rebuild_every = s.rebuild_every;
  auto owned_ns = restart ? std::make_unique<qf::NavierStokes>(t, params, restart_state)
                          : std::make_unique<qf::NavierStokes>(t, params);
  qf::NavierStokes& ns = *owned_ns;

  // walls
  for (const auto side : {qf::Side::left, qf::Side::right}) {
    t.set_bc(ns.u.x, side, qf::dirichlet(0.0));
    t.set_bc(ns.u.y, side, s.free_slip ? qf::neumann(0.0) : qf::dirichlet(0.0));
    t.set_bc(ns.p, side, qf::neumann(0.0));
  }
  t.set_bc(ns.u.x, qf::Side::bottom,
           s.free_slip && s.free_slip_bottom ? qf::neumann(0.0) : qf::dirichlet(0.0));
  t.set_bc(ns.u.y, qf::Side::bottom, qf::dirichlet(0.0));
  t.set_bc(ns.p, qf::Side::bottom, qf::neumann(0.0));
  // the outlet (with the exit box: the box's whole bottom) and the top: open at the air's
  // hydrostatic pressure
  const auto p_air = [&](double y) { return s.rho_air * (Y - y); };
  const double open_x0 = s.exit_box ? 0.0 : x0, open_x1 = s.exit_box ? s.W : x1;
  t.set_bc(ns.u.x, qf::Side::bottom, open_x0, open_x1, qf::neumann(0.0));
  t.set_bc(ns.u.y, qf::Side::bottom, open_x0, open_x1, qf::neumann(0.0));
  t.set_bc(ns.p, qf::Side::bottom, open_x0, open_x1, qf::dirichlet(p_air(domain.y0)));
  if (s.exit_box)
    ns.set_solid([x0, x1, h_min](double x, double y) { return in_floor_plate(x, y, x0, x1, h_min); });
  t.set_bc(ns.u.x, qf::Side::top, qf::neumann(0.0));
  t.set_bc(ns.u.y, qf::Side::top, qf::neumann(0.0));
  t.set_bc(ns.p, qf::Side::top, qf::dirichlet(0.0));

  const auto field = [&](const std::string& name, qf::InterGrid ops) {
    if (!restart) return t.add_scalar(name, std::move(ops));
    const auto f = t.find_scalar(name);
    if (f.id < 0) throw std::runtime_error("silo restart: the checkpoint has no field '" + name + "'");
    return f;
  };
  auto c = field("c", qf::vof::intergrid_fraction());
  const auto set_initial = [&](qf::Tree& tr) {
    for (const auto b : tr.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double y = tr.y(b, j), h = tr.h(b);
          // H falls on a cell face at every level (a multiple of W / 16) or cuts a cell; the
          // exit box (y < 0) starts empty
          const double f = y < 0.0 ? 0.0 : std::clamp((s.H - (y - 0.5 * h)) / h, 0.0, 1.0);
          tr.at(c, b, i, j) = f;
        }
  };
  const double u_scale = std::sqrt(r.effective_L); // sqrt(g L): the outlet's velocity scale
  std::vector<qf::WaveletField> criterion{
      {c, s.tolerance}, {ns.u.x, s.tolerance * u_scale}, {ns.u.y, s.tolerance * u_scale}};
  qf::WaveletParams wp;
  wp.min_level = start_level;
  wp.max_level = top_level;
  wp.forced.push_back({x0 - 0.5 * r.effective_L, s.exit_box ? -0.5 * r.effective_L : -1.0,
                       x1 + 0.5 * r.effective_L, 0.5 * r.effective_L, top_level});
  // the plate at the finest level all along (a coarser cell across it would be a hole or
  // a thicker wall): the blocks under y = 0
  if (s.exit_box) wp.forced.push_back({0.0, -1.5 * h_min, s.W, -0.5 * h_min, top_level});
  auto stripes = qf::Scalar{};
  if (restart) {
    stripes = field("stripes", qf::InterGrid{}); // the fields as the checkpoint holds them
  } else {
    if (!s.uniform) {
      const std::vector<qf::WaveletField> initial{{c, s.tolerance}};
      qf::adapt_wavelet_to(t, initial, wp, set_initial);
    } else {
      set_initial(t);
    }
    // the hydrostatic start of the two layers
    for (std::int32_t b = 0; b < t.blocks(); ++b)
      for (int j = -qf::Tree::G; j < B + qf::Tree::G; ++j)
        for (int i = -qf::Tree::G; i < B + qf::Tree::G; ++i) {
          const double y = t.y(b, j);
          t.at(ns.p, b, i, j) = y > s.H || y < 0.0 ? p_air(y) : p_air(s.H) + (s.H - y);
        }
    // stripes: bands of H / 10, alternately marked
    stripes = field("stripes", qf::InterGrid{});
    for (const auto b : t.leaves())
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int band = static_cast<int>(std::floor(t.y(b, j) / (0.1 * s.H)));
          t.at(stripes, b, i, j) = (band % 2 == 0 ? 1.0 : 0.0) * t.at(c, b, i, j);
        }
  }

  granular::MuIParams law;
  law.mu_s = s.mu_s;
  law.dmu = s.dmu;
  law.i0 = s.i0;
  law.d = 1.0;
  law.rho_grains = 1.0;
  law.eta_min = s.eta_min;
  law.eta_max = r.eta_max;
  qf::vof::TwoPhaseParams tp;
  tp.rho1 = 1.0;
  tp.rho2 = s.rho_air;
  tp.eta2 = r.eta_air;
  tp.law1 = std::make_shared<granular::MuI>(law);
  tp.reference_pressure = p_air;
  tp.mixture = s.mixture;
  tp.law1_at = s.law_at;
  qf::vof::TwoPhase grains(ns, c, tp);
  auto& vof = grains.advection();
  vof.add_tracer(stripes);
  vof.set_inflow(qf::Side::top, 0.0);
  const int gauge = vof.add_gauge(qf::Side::bottom, open_x0, open_x1);
  // the grains in the silo: with the exit box those above y = 0 (without it, the domain's
  // volume, vof.volume())
  const auto above_floor = [&] {
    double v = 0.0;
    for (const auto b : t.leaves()) {
      const double a = t.h(b) * t.h(b);
      for (int j = 0; j < B; ++j)
        if (t.y(b, j) > 0.0)
          for (int i = 0; i < B; ++i) v += a * t.at(c, b, i, j);
    }
    return v;
  };

  if (!s.uniform)
    ns.add_hook(qf::Stage::adapt, "wavelet", [&](qf::NavierStokes& n) {
      if ((n.steps() + 1) % s.adapt_every != 0) return;
      const auto st = qf::adapt_wavelet(t, criterion, wp);
      if (st.refined + st.coarsened > 0) n.adapted();
    });
  double end = s.end, leaf_sum = 0.0, next_checkpoint = continuation.checkpoint_every;
  std::size_t next_profile = 0;
  // the stripes and the measures so far go into every checkpoint
  ns.register_state(
      "silo", {stripes}, {},
      [&](qf::State& st) { save_measures(r, leaf_sum, end, next_profile, next_checkpoint, st); },
      [&](const qf::State& st) {
        load_measures(st, r, leaf_sum, end, next_profile, next_checkpoint,
                      static_cast<std::size_t>(std::lround(s.W / h_min)));
      });
  if (restart) {
    ns.resume(restart_state);
    if (s.end > 0) end = s.end; // a continuation may end elsewhere than its checkpoint's run
  } else {
    ns.refresh();
    r.V0 = s.exit_box ? above_floor() : vof.volume();
    r.t.push_back(0.0);
    r.v.push_back(1.0);
    r.outflow.push_back(0.0);
    r.surfaces.push_back({0.0, column_heights(t, c, s.W, h_min)});
  }
  const double max_time =
      s.end > 0 ? s.end : (s.max_time > 0 ? s.max_time : 20.0 * r.V0 / std::pow(r.effective_L, 1.5));
  std::vector<double> profile_times = s.profile_times;
  std::sort(profile_times.begin(), profile_times.end());
  const auto write = [&](const std::string& path) {
    qf::State st;
    ns.checkpoint(st);
    if (continuation.save) continuation.save(st);
    qf::write_snapshot(path, t, st, qf::SnapshotFields::restart);
  };
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    const double limit = end > 0 ? end : max_time;
    if (ns.time() >= limit - 1e-12) break;
    const auto step_start = std::chrono::steady_clock::now();
    const double before = vof.gauge_volume(gauge);
    StepRow row;
    if (!step_record::step(ns, row, r.failure)) {
      r.failed = true;
      break;
    }
    const auto& budget = grains.last_budget();
    r.worst_residual = std::max(r.worst_residual, std::abs(budget.residual()));
    r.worst_gauge_gap =
        std::max(r.worst_gauge_gap, std::abs(vof.gauge_volume(gauge) - before - budget.boundary));
    r.worst_excess = std::max(r.worst_excess, budget.worst_excess);
    r.divergence_total += budget.divergence;
    const double total = vof.volume(), volume = s.exit_box ? above_floor() : total;
    if (!std::isfinite(total)) {
      r.failed = true;
      r.failure = "the grains' volume is not finite at step " + std::to_string(ns.steps());
      break;
    }
    row.v_over_v0 = volume / r.V0;
    row.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
    r.every_solve_converged = r.every_solve_converged && row.viscous.converged && row.pressure.converged &&
                              !row.viscous_retried && !row.pressure_retried;
    r.table.push_back(row);
    leaf_sum += static_cast<double>(row.leaves);
    r.leaf_steps_timed += static_cast<double>(row.leaves);
    r.max_leaves = std::max(r.max_leaves, row.leaves);
    r.t.push_back(ns.time());
    r.v.push_back(volume / r.V0);
    r.outflow.push_back(vof.gauge_volume(gauge));
    if (ns.time() >= r.surfaces.back().t + s.surface_every - 1e-12)
      r.surfaces.push_back({ns.time(), column_heights(t, c, s.W, h_min)});
    while (next_profile < profile_times.size() && ns.time() >= profile_times[next_profile]) {
      std::vector<ProfilePoint> points = profile(t, ns, "S1", false, 10.0);
      for (const auto& line : {profile(t, ns, "S2", false, 40.0), profile(t, ns, "H1", true, 0.5 * s.W)})
        points.insert(points.end(), line.begin(), line.end());
      r.profiles.push_back(std::move(points));
      r.profile_times.push_back(ns.time());
      ++next_profile;
    }
    if (end == 0.0 && r.v.back() < 0.4) { // to end_T0 T0 once T0 is known
      const auto m = granular::measure_discharge(r.t, r.v, r.V0);
      if (std::isfinite(m.T0)) end = s.end_T0 * m.T0;
    }
    if (each_step) each_step(Scene{t, ns, c, stripes, r, end});
    if (continuation.checkpoint_every > 0 && ns.time() >= next_checkpoint &&
        ns.steps() % s.rebuild_every == 0) {
      while (next_checkpoint <= ns.time()) next_checkpoint += continuation.checkpoint_every;
      write(continuation.checkpoint);
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.time = ns.time();
  r.steps = ns.steps();
  r.mean_leaves = r.steps > 0 ? leaf_sum / static_cast<double>(r.steps) : static_cast<double>(t.leaf_cells());
  if (r.surfaces.back().t < ns.time()) r.surfaces.push_back({ns.time(), column_heights(t, c, s.W, h_min)});
  if (!r.failed && !continuation.final_snapshot.empty()) write(continuation.final_snapshot);
  r.measures = granular::measure_discharge(r.t, r.v, r.V0);
  if (std::isfinite(r.measures.T0)) {
    std::size_t first = 0;
    while (first < r.t.size() && r.t[first] < r.measures.T0) ++first;
    std::vector<double> volume(r.v.size());
    for (std::size_t k = 0; k < r.v.size(); ++k) volume[k] = r.v[k] * r.V0;
    if (r.t.size() - first >= 2)
      r.creep_rate = -granular::least_squares_slope(r.t, volume, first, r.t.size());
  }
  return r;
}

} // namespace silo
