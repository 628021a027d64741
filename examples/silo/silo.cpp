// silo: the continuum silo, the study's reference scene (the scene, the model and the
// measures: silo_case.hpp; MISSION.md, "The silo").
//
//   build/examples/silo [case.toml] [--set key=value ...] [flags] [--out DIR]
//
// Parameters (examples/case_file.hpp): each a key of the case file and a flag (the key with
// `_` as `-`): W 90, H 90, L 14.0625, mu_s 0.32, dmu 0.28, i0 0.4, eta_min 1, eta_max
// (0: 1e4 eta_min), rho_air 0.01, eta_air (0: 0.01 eta_min), mix arithmetic|harmonic,
// maxlevel 6, minlevel 4, tolerance 0.01, uniform false, walls
// no-slip|free-slip|free-slip-sides, exit_box false (the region below the outlet, W wide and
// W / 2 deep, open at its bottom, under a no-slip floor plate two finest cells thick: the
// authors' Gerris setup; V counts the grains above the floor), end (0: end_T0 T0), end_T0 1.5,
// profiles [10],
// fields [10, 50, 100],
// snapshots 0 (an interval, 0: none), viscous_tolerance 1e-3, pressure_tolerance 1e-5,
// cfl 0.5, adapt_every 1, viscous_guess true (the viscous solve from the last step's change,
// stopping at half steps), at stresses|cells, quiet false, out (the output directory).
// Flags and --set override the case file.
//
// Writes into DIR:
//   case.toml        the parameters as the run used them (a case file that runs it again;
//                    also in every snapshot, as the State entry "parameters")
//   discharge.csv    t, V_over_V0, rate (the outflow rate averaged over the last time unit,
//                    d^2 per sqrt(d/g)), outflow (the outlet gauge's cumulated volume)
//   summary.json     qbar, qbar_partial, qbar_first_half, qbar_second_half, T0,
//                    evacuated_fraction (at T0), evacuated_fraction_end, creep_rate,
//                    effective_L, steps, mean_leaves, seconds, cell_steps_per_s, the volume
//                    budget's figures, the solvers' tolerances and statistics, the parameters
//   profiles_tT.csv  along S1 (y = 10), S2 (y = 40) and H1 (x = W/2) at each --profiles time:
//                    line, s, x, y, u, v, p, u_norm, v_norm, p_over_rho_g_H
//   free_surfaces.csv t_over_T0, t, x, h: the grains' column height per finest column at
//                    t/T0 = 0, 0.05, 0.1, 0.15, 0.25, ..., 0.65 and at the end
//   fields_tT.csv    every leaf cell at each --fields time: x, y, h, c, u, v, p, stripes (the
//                    maps and the stripes of the plots)
//   perfs.tsv        one row per step: the time step and its limit, leaves, the solves'
//                    iterations and residuals, V/V0, wall seconds
//   snapshot_*.h5    (with --snapshots DT) every DT: every field, the stripes included, with
//                    XDMF sidecars for ParaView
// A progress line on the terminal (simulated time, percentage discharged, steps, leaves,
// the estimated time left), unless --quiet.
// Bad input: one line naming the parameter, the value and what is allowed, exit 1, nothing
// written. A run that fails (NaN, solves that keep failing): a message, exit 2, the outputs
// of what was run written.
#include "../case_file.hpp"
#include "silo_case.hpp"

#include <quadflow/io/snapshot.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

/// every leaf cell: x, y, h, c, u, v, p, stripes
void write_fields(const std::string& path, const silo::Scene& scene) {
  const qf::Tree& t = scene.tree;
  const int B = t.block_size();
  std::ofstream f(path);
  f << "x,y,h,c,u,v,p,stripes\n";
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        f << t.x(b, i) << "," << t.y(b, j) << "," << t.h(b) << "," << t.at(scene.c, b, i, j) << ","
          << t.at(scene.ns.u.x, b, i, j) << "," << t.at(scene.ns.u.y, b, i, j) << ","
          << t.at(scene.ns.p, b, i, j) << "," << t.at(scene.stripes, b, i, j) << "\n";
}

void write_outputs(const std::string& out, const silo::Settings& s, const silo::Result& r, double snapshots,
                   const std::string& restart) {
  const auto& m = r.measures;
  { // discharge.csv
    std::ofstream f(out + "/discharge.csv");
    f << "t,V_over_V0,rate,outflow\n";
    std::size_t back = 0;
    for (std::size_t k = 0; k < r.t.size(); ++k) {
      while (r.t[back] < r.t[k] - 1.0) ++back;
      const double span = r.t[k] - r.t[back];
      const double rate = span > 0.0 ? (r.v[back] - r.v[k]) * r.V0 / span : 0.0;
      f << r.t[k] << "," << r.v[k] << "," << rate << "," << r.outflow[k] << "\n";
    }
  }
  { // free_surfaces.csv: the saved surface nearest each t/T0
    std::ofstream f(out + "/free_surfaces.csv");
    f << "t_over_T0,t,x,h\n";
    const bool has_T0 = std::isfinite(m.T0);
    std::vector<const silo::Surface*> picks;
    if (has_T0)
      for (const double q : {0.0, 0.05, 0.1, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65}) {
        const silo::Surface* best = &r.surfaces.front();
        for (const auto& sf : r.surfaces)
          if (std::abs(sf.t - q * m.T0) < std::abs(best->t - q * m.T0)) best = &sf;
        picks.push_back(best);
      }
    else
      picks.push_back(&r.surfaces.front());
    picks.push_back(&r.surfaces.back());
    for (const auto* sf : picks)
      for (std::size_t k = 0; k < sf->height.size(); ++k)
        f << (has_T0 ? sf->t / m.T0 : granular::DischargeMeasures::nan) << "," << sf->t << ","
          << (k + 0.5) * r.finest_h << "," << sf->height[k] << "\n";
  }
  for (std::size_t q = 0; q < r.profiles.size(); ++q) { // profiles_tT.csv
    char name[64];
    std::snprintf(name, sizeof name, "/profiles_t%g.csv", s.profile_times[q]);
    std::ofstream f(out + name);
    f << "line,s,x,y,u,v,p,u_norm,v_norm,p_over_rho_g_H\n";
    for (const char* line : {"S1", "S2", "H1"}) {
      double umax = 0.0, vmax = 0.0;
      for (const auto& p : r.profiles[q])
        if (std::string(p.line) == line) {
          umax = std::max(umax, std::abs(p.u));
          vmax = std::max(vmax, std::abs(p.v));
        }
      for (const auto& p : r.profiles[q])
        if (std::string(p.line) == line)
          f << line << "," << p.s << "," << p.x << "," << p.y << "," << p.u << "," << p.v << "," << p.p << ","
            << (umax > 0 ? p.u / umax : 0.0) << "," << (vmax > 0 ? p.v / vmax : 0.0) << "," << p.p / s.H
            << "\n";
    }
  }
  { // perfs.tsv
    std::ofstream f(out + "/perfs.tsv");
    f << "step\tt\tdt\tlimit\tleaves\tviscous_cycles\tviscous_iterations\tviscous_residual\tviscous_retried\t"
         "pressure_cycles\tpressure_iterations\tpressure_residual\tpressure_retried\tV_over_V0\tseconds\n";
    for (const auto& row : r.table)
      f << row.step << "\t" << row.t << "\t" << row.dt << "\t" << row.limit << "\t" << row.leaves << "\t"
        << row.viscous.cycles << "\t" << row.viscous.iterations << "\t" << row.viscous.residual_after << "\t"
        << row.viscous_retried << "\t" << row.pressure.cycles << "\t" << row.pressure.iterations << "\t"
        << row.pressure.residual_after << "\t" << row.pressure_retried << "\t" << row.v_over_v0 << "\t"
        << row.seconds << "\n";
  }
  // summary.json
  const auto number_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  double viscous_iterations = 0.0, pressure_cycles = 0.0;
  int viscous_most = 0, pressure_most = 0;
  for (const auto& row : r.table) {
    viscous_iterations += row.viscous.iterations;
    pressure_cycles += row.pressure.cycles;
    viscous_most = std::max(viscous_most, row.viscous.iterations);
    pressure_most = std::max(pressure_most, row.pressure.cycles);
  }
  const double steps = std::max(1.0, static_cast<double>(r.table.size()));
  nlohmann::json j;
  j["qbar"] = number_or_null(m.qbar);
  j["qbar_partial"] = m.partial;
  j["qbar_first_half"] = number_or_null(m.qbar_first_half);
  j["qbar_second_half"] = number_or_null(m.qbar_second_half);
  j["T0"] = number_or_null(m.T0);
  j["evacuated_fraction"] = number_or_null(m.evacuated_fraction);
  j["evacuated_fraction_end"] = number_or_null(m.evacuated_fraction_end);
  j["creep_rate"] = number_or_null(r.creep_rate);
  j["effective_L"] = r.effective_L;
  j["steps"] = r.steps;
  j["end_time"] = r.time;
  j["mean_leaves"] = r.mean_leaves;
  j["max_leaves"] = r.max_leaves;
  j["seconds"] = r.seconds; // a continuation: since its restart
  j["restarted_from"] = restart.empty() ? nlohmann::json() : nlohmann::json(restart);
  j["cell_steps_per_s"] = r.seconds > 0 ? r.leaf_steps_timed / r.seconds : 0.0;
  j["failed"] = r.failed;
  if (r.failed) j["failure"] = r.failure;
  j["volume"] = {{"V0", r.V0},
                 {"budget_worst_residual", r.worst_residual},
                 {"gauge_worst_gap", r.worst_gauge_gap},
                 {"divergence_total", r.divergence_total},
                 {"divergence_total_over_V0", r.divergence_total / r.V0},
                 {"worst_excess", r.worst_excess},
                 {"outflow", r.outflow.back()}};
  j["solvers"] = {{"viscous_tolerance", s.viscous_tolerance},
                  {"pressure_tolerance", s.pressure_tolerance},
                  {"cfl", s.cfl},
                  {"every_solve_converged", r.every_solve_converged},
                  {"viscous_iterations_mean", viscous_iterations / steps},
                  {"viscous_iterations_most", viscous_most},
                  {"pressure_cycles_mean", pressure_cycles / steps},
                  {"pressure_cycles_most", pressure_most}};
  j["parameters"] = {{"W", s.W},
                     {"H", s.H},
                     {"L", s.L},
                     {"mu_s", s.mu_s},
                     {"dmu", s.dmu},
                     {"i0", s.i0},
                     {"eta_min", s.eta_min},
                     {"eta_max", r.eta_max},
                     {"rho_air", s.rho_air},
                     {"eta_air", r.eta_air},
                     {"mix", s.mixture == qf::vof::Mixture::harmonic ? "harmonic" : "arithmetic"},
                     {"maxlevel", s.maxlevel},
                     {"minlevel", s.minlevel},
                     {"finest_cell", r.finest_h},
                     {"tolerance", s.tolerance},
                     {"uniform", s.uniform},
                     {"walls", !s.free_slip         ? "no-slip"
                               : s.free_slip_bottom ? "free-slip"
                                                    : "free-slip-sides"},
                     {"exit_box", s.exit_box},
                     {"end", s.end},
                     {"snapshots", snapshots}};
  std::ofstream(out + "/summary.json") << j.dump(2) << "\n";
}

} // namespace

int main(int argc, char** argv) {
  silo::Settings s;
  std::string out, mix = "arithmetic", walls = "no-slip", at = "stresses";
  double snapshots = 0.0, checkpoint_every = 0.0;
  std::vector<double> field_times = {10.0, 50.0, 100.0};
  bool quiet = false;
  case_file::Parameters parameters("silo");
  parameters.number("W", s.W);
  parameters.number("H", s.H);
  parameters.number("L", s.L);
  parameters.number("mu_s", s.mu_s);
  parameters.number("dmu", s.dmu);
  parameters.number("i0", s.i0);
  parameters.number("eta_min", s.eta_min);
  parameters.number("eta_max", s.eta_max);
  parameters.number("rho_air", s.rho_air);
  parameters.number("eta_air", s.eta_air);
  parameters.word("mix", mix, {"arithmetic", "harmonic"});
  parameters.whole("maxlevel", s.maxlevel);
  parameters.whole("minlevel", s.minlevel);
  parameters.number("tolerance", s.tolerance);
  parameters.toggle("uniform", s.uniform);
  parameters.word("walls", walls, {"no-slip", "free-slip", "free-slip-sides"});
  parameters.toggle("exit_box", s.exit_box);
  parameters.number("end", s.end);
  parameters.number("end_T0", s.end_T0);
  parameters.times("profiles", s.profile_times);
  parameters.times("fields", field_times);
  parameters.number("snapshots", snapshots);
  parameters.number("checkpoint_every", checkpoint_every);
  parameters.number("viscous_tolerance", s.viscous_tolerance);
  parameters.number("pressure_tolerance", s.pressure_tolerance);
  parameters.number("cfl", s.cfl);
  parameters.whole("adapt_every", s.adapt_every);
  parameters.toggle("viscous_guess", s.viscous_guess);
  parameters.word("at", at, {"stresses", "cells"});
  parameters.toggle("quiet", quiet);
  parameters.text("out", out);
  // --restart FILE: the checkpoint's parameters first, then the case file, --set and flags
  std::string restart;
  std::optional<qf::Snapshot> checkpoint; // read once: its parameters here, its tree and State in run()
  std::vector<char*> args(argv, argv + argc);
  if (!cli::take_option("silo", args, "--restart", restart, "a checkpoint file")) return 1;
  if (!restart.empty()) {
    try {
      checkpoint = qf::read_snapshot(restart, qf::vof::intergrid_by_name);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "silo: --restart %s: cannot read the checkpoint (%s)\n", restart.c_str(),
                   e.what());
      return 1;
    }
    if (!checkpoint->state.has("parameters") || !checkpoint->state.has("silo.next_field")) {
      std::fprintf(stderr, "silo: --restart %s: not a checkpoint of the silo program\n", restart.c_str());
      return 1;
    }
    if (!parameters.read_text(checkpoint->state.get<std::string>("parameters"), restart)) return 1;
  }
  if (const auto code = parameters.exit_code(static_cast<int>(args.size()), args.data())) return *code;
  s.mixture = mix == "harmonic" ? qf::vof::Mixture::harmonic : qf::vof::Mixture::arithmetic;
  s.law_at = at == "cells" ? qf::ViscosityAt::cells : qf::ViscosityAt::stresses;
  s.free_slip = walls != "no-slip";
  s.free_slip_bottom = walls == "free-slip";
  // a value out of range: the message names the key, the program adds where it was set
  const auto refuse = [&](const std::string& e) {
    const std::string key = e.substr(0, e.find(' '));
    const std::string& origin = parameters.origin(key);
    std::fprintf(stderr, "silo: %s (%s%s)\n", e.c_str(), origin == "default" ? "" : "set by ",
                 origin == "default" ? "the default" : origin.c_str());
    return 1;
  };
  if (const auto e = silo::check(s); !e.empty()) return refuse(e);
  if (checkpoint && !silo::same_layout(checkpoint->tree, s)) {
    std::fprintf(stderr, "silo: --restart %s: the checkpoint is of another silo (W, H or maxlevel differ)\n",
                 restart.c_str());
    return 1;
  }
  for (const auto& [key, value] :
       {std::pair{"snapshots", snapshots}, std::pair{"checkpoint_every", checkpoint_every}})
    if (!(value >= 0.0 && std::isfinite(value))) {
      char line[128];
      std::snprintf(line, sizeof line, "%s = %g: must be a time interval >= 0 (0: none)", key, value);
      return refuse(line);
    }
  if (out.empty()) {
    std::fprintf(stderr,
                 "silo: the output directory is required (--out DIR, or out = \"DIR\" in the case file)\n");
    return 1;
  }
  if (!cli::make_directory("silo", "--out", out)) return 1;
  const std::string resolved = parameters.resolved_text();
  std::ofstream(out + "/case.toml") << "# the parameters of this run: silo " << out
                                    << "/case.toml runs it again\n"
                                    << resolved;

  const auto start = std::chrono::steady_clock::now();
  auto last_print = start;
  double next_snapshot = checkpoint ? checkpoint->state.get<double>("silo.next_snapshot") : 0.0;
  std::sort(field_times.begin(), field_times.end());
  std::size_t next_field =
      checkpoint ? static_cast<std::size_t>(checkpoint->state.get<std::int64_t>("silo.next_field")) : 0;
  const auto each_step = [&](const silo::Scene& scene) {
    const double t = scene.ns.time();
    for (; next_field < field_times.size() && t >= field_times[next_field]; ++next_field) {
      char name[64];
      std::snprintf(name, sizeof name, "/fields_t%g.csv", field_times[next_field]);
      write_fields(out + name, scene);
    }
    if (snapshots > 0.0 && t >= next_snapshot - 1e-12) {
      char name[64];
      std::snprintf(name, sizeof name, "/snapshot_%06.1f.h5", t);
      qf::State state;
      state.set("t", t);
      state.set("parameters", resolved);
      qf::write_snapshot(out + name, scene.tree, state);
      next_snapshot += snapshots;
    }
    const auto now = std::chrono::steady_clock::now();
    if (quiet || std::chrono::duration<double>(now - last_print).count() < 1.0) return;
    last_print = now;
    const double wall = std::chrono::duration<double>(now - start).count();
    const double discharged = 100.0 * (1.0 - scene.result.v.back());
    char eta[32] = "?";
    if (scene.end > 0.0 && t > 0.0) std::snprintf(eta, sizeof eta, "%.0f s", wall * (scene.end - t) / t);
    std::fprintf(stderr, "\rsilo: t = %7.2f%s  discharged %5.1f%%  step %6ld  leaves %7lld  left %s     ", t,
                 scene.end > 0.0 ? "" : " (to 1.5 T0)", discharged, scene.ns.steps(),
                 static_cast<long long>(scene.tree.leaf_cells()), eta);
  };
  silo::Result r;
  try {
    silo::Continuation continuation;
    continuation.checkpoint_every = checkpoint_every;
    continuation.checkpoint = out + "/checkpoint.h5";
    continuation.restart = restart;
    continuation.restart_snapshot = checkpoint ? &*checkpoint : nullptr;
    continuation.final_snapshot = out + "/final.h5";
    continuation.save = [&](qf::State& st) {
      st.set("parameters", resolved);
      st.set("silo.next_snapshot", next_snapshot);
      st.set("silo.next_field", static_cast<std::int64_t>(next_field));
    };
    r = silo::run(s, each_step, continuation);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nsilo: %s\n", e.what());
    return 2;
  }
  if (!quiet) std::fprintf(stderr, "\n");
  write_outputs(out, s, r, snapshots, restart);
  if (r.failed) {
    std::fprintf(stderr, "silo: the run failed at t = %g: %s (outputs of the run so far in %s)\n", r.time,
                 r.failure.c_str(), out.c_str());
    return 2;
  }
  std::printf(
      "silo: W %g, H %g, L %g (finest cell %g d): Qbar %.4g%s (halves %.4g, %.4g), T0 %.4g, evacuated "
      "%.3f at T0; %ld steps, %.0f leaves on average, %.1f s; outputs in %s\n",
      s.W, s.H, r.effective_L, r.finest_h, r.measures.qbar, r.measures.partial ? " (partial)" : "",
      r.measures.qbar_first_half, r.measures.qbar_second_half, r.measures.T0, r.measures.evacuated_fraction,
      r.steps, r.mean_leaves, r.seconds, out.c_str());
  return 0;
}
