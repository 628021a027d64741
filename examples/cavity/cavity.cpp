// cavity: the lid-driven cavity, the flow solver's first validation.
//
// A unit square of incompressible fluid (rho = 1, eta = 1 / Re), no-slip walls, the lid at
// y = 1 sliding at u = 1; from rest to a steady state (the largest change of u per unit
// time below 1e-5). At Re = 100 the primary vortex sits at about (0.617, 0.734) with
// psi_min = -0.1034 (Ghia, Ghia & Shin 1982); the centreline velocities are tabulated there
// (tests/reference/ghia1982-*.csv).
//
//   build/examples/cavity [case.toml] [--set key=value] [flags]; the flags:
//   build/examples/cavity --re RE --level N --out DIR                 uniform, 2^N across
//   build/examples/cavity --re RE --maxlevel N --tolerance TOL [--minlevel M] --out DIR
//                                                                      adaptive
// The adaptive run refines by the wavelet criterion on u (tolerance TOL on the interpolation
// error of each component, quadflow/adapt/wavelet.hpp) between levels M (default 4) and N,
// every 5 steps.
// Writes DIR/u_centerline.csv (y,u on x = 0.5), DIR/v_centerline.csv (x,v on y = 0.5) and
// DIR/summary.json (psi_min, psi_min_x, psi_min_y, steps, seconds, leaves (at the end),
// mean_leaves (over the steps), re, level, tolerance, steady). Bad input: one line naming the parameter, exit
// code 1, nothing written. A run that fails (NaN, solves that keep failing): a message and exit code 2.
#include "../case_file.hpp"
#include "cavity_case.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

int main(int argc, char** argv) {
  cavity::Settings s;
  std::string out;
  int level = s.level, maxlevel = s.level;
  const case_file::Range levels{3.0, 11.0, false, false, "a whole number from 3 to 11"};
  case_file::Parameters parameters("cavity");
  parameters.number("re", s.re, {0.0, 1e4, true, false, "a number in (0, 10000]"});
  parameters.whole("level", level, levels);
  parameters.whole("maxlevel", maxlevel, levels);
  parameters.whole("minlevel", s.min_level, levels);
  parameters.number("tolerance", s.tolerance, {0.0, 1.0, true, true, "a number in (0, 1)"});
  parameters.text("out", out);
  if (const auto code = parameters.exit_code(argc, argv)) return *code;
  const bool uniform = parameters.origin("level") != "default";
  const bool adaptive = parameters.origin("maxlevel") != "default";
  s.level = adaptive ? maxlevel : level;
  if (uniform && (adaptive || s.tolerance > 0.0)) {
    std::fprintf(
        stderr,
        "cavity: --level N is the uniform run; --maxlevel and --tolerance the adaptive one: not both\n");
    return 1;
  }
  if (adaptive != (s.tolerance > 0.0)) {
    std::fprintf(stderr, "cavity: the adaptive run needs both --maxlevel N and --tolerance TOL\n");
    return 1;
  }
  if (adaptive && s.min_level > s.level) {
    std::fprintf(stderr, "cavity: --minlevel %d: must not exceed --maxlevel %d\n", s.min_level, s.level);
    return 1;
  }
  if (!cli::make_directory("cavity", "--out", out)) return 1;
  s.progress = [](const qf::StepStats& st, double change, std::int64_t leaves) {
    std::fprintf(stderr,
                 "\rt %.2f  dt %.2e (%s)  change %.2e  leaves %lld  pressure %d cycles  viscous %d cycles  ",
                 st.t + st.dt, st.dt, st.dt_limit, change, static_cast<long long>(leaves), st.pressure.cycles,
                 st.viscous.cycles);
  };
  const auto r = cavity::run(s);
  std::fprintf(stderr, "\n");
  if (r.failed) {
    std::fprintf(stderr, "cavity: the run failed, nothing written: %s\n", r.failure.c_str());
    return 2;
  }
  auto write_line = [&](const std::string& name, const char* header, const auto& line) {
    std::ofstream f(out + "/" + name);
    f << header << "\n";
    for (const auto& [pos, value] : line) f << pos << "," << value << "\n";
    return static_cast<bool>(f);
  };
  nlohmann::json summary = {
      {"re", s.re},           {"level", s.level},         {"tolerance", s.tolerance},    {"steady", r.steady},
      {"psi_min", r.psi_min}, {"psi_min_x", r.psi_min_x}, {"psi_min_y", r.psi_min_y},    {"steps", r.steps},
      {"seconds", r.seconds}, {"leaves", r.leaves},       {"mean_leaves", r.mean_leaves}};
  std::ofstream f(out + "/summary.json");
  f << summary.dump(2) << "\n";
  if (!f || !write_line("u_centerline.csv", "y,u", r.u_line) ||
      !write_line("v_centerline.csv", "x,v", r.v_line)) {
    std::fprintf(stderr, "cavity: cannot write into %s\n", out.c_str());
    return 2;
  }
  std::printf("Re %g, %s%d^2: %s after %ld steps (t = %.2f, %.1f s, %.0f leaves on average); psi_min %.6f at "
              "(%.4f, %.4f)\n",
              s.re, maxlevel ? "adaptive to " : "", 1 << s.level, r.steady ? "steady" : "not steady", r.steps,
              r.t, r.seconds, r.mean_leaves, r.psi_min, r.psi_min_x, r.psi_min_y);
  return r.steady ? 0 : 2;
}
