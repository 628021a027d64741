// cavity: the lid-driven cavity, the flow solver's first validation.
//
// A unit square of incompressible fluid (rho = 1, eta = 1 / Re), no-slip walls, the lid at
// y = 1 sliding at u = 1; from rest to a steady state (the largest change of u per unit
// time below 1e-5). At Re = 100 the primary vortex sits at about (0.617, 0.734) with
// psi_min = -0.1034 (Ghia, Ghia & Shin 1982); the centreline velocities are tabulated there
// (tests/reference/ghia1982-*.csv).
//
//   build/examples/cavity --re RE --level N --out DIR
//
// writes DIR/u_centerline.csv (y,u on x = 0.5), DIR/v_centerline.csv (x,v on y = 0.5) and
// DIR/summary.json (psi_min, psi_min_x, psi_min_y, steps, seconds, leaves, re, level,
// steady). Bad input: one line naming the parameter, exit code 1, nothing written. A run
// that fails (NaN, solves that keep failing): a message and exit code 2.
#include "cavity_case.hpp"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace {

bool number(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(out);
}

} // namespace

int main(int argc, char** argv) {
  cavity::Settings s;
  std::string out;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const bool has_value = a + 1 < argc;
    double v = 0.0;
    if (arg == "--re" && has_value) {
      if (!number(argv[++a], v) || v <= 0.0 || v > 1e4) {
        std::fprintf(stderr, "cavity: --re %s: must be a number in (0, 10000]\n", argv[a]);
        return 1;
      }
      s.re = v;
    } else if (arg == "--level" && has_value) {
      if (!number(argv[++a], v) || v != std::floor(v) || v < 3 || v > 11) {
        std::fprintf(stderr, "cavity: --level %s: must be a whole number from 3 to 11\n", argv[a]);
        return 1;
      }
      s.level = static_cast<int>(v);
    } else if (arg == "--out" && has_value) {
      out = argv[++a];
    } else {
      std::fprintf(stderr, "cavity: unknown argument '%s' (allowed: --re RE, --level N, --out DIR)\n",
                   arg.c_str());
      return 1;
    }
  }
  if (out.empty()) {
    std::fprintf(stderr, "cavity: --out DIR is required\n");
    return 1;
  }
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec || !std::filesystem::is_directory(out)) {
    std::fprintf(stderr, "cavity: --out %s: cannot make that directory\n", out.c_str());
    return 1;
  }
  s.progress = [](long step, double t, double change) {
    std::fprintf(stderr, "\rstep %ld  t %.2f  change %.2e  ", step, t, change);
  };
  const auto r = cavity::run(s);
  std::fprintf(stderr, "\n");
  if (r.failed) {
    std::fprintf(stderr,
                 "cavity: the run failed at step %ld (t = %.3f): NaN or repeated unconverged solves\n",
                 r.steps, r.t);
    return 2;
  }
  auto write_line = [&](const std::string& name, const char* header, const auto& line) {
    std::ofstream f(out + "/" + name);
    f << header << "\n";
    for (const auto& [pos, value] : line) f << pos << "," << value << "\n";
    return static_cast<bool>(f);
  };
  nlohmann::json summary = {{"re", s.re},           {"level", s.level},         {"steady", r.steady},
                            {"psi_min", r.psi_min}, {"psi_min_x", r.psi_min_x}, {"psi_min_y", r.psi_min_y},
                            {"steps", r.steps},     {"seconds", r.seconds},     {"leaves", r.leaves}};
  std::ofstream f(out + "/summary.json");
  f << summary.dump(2) << "\n";
  if (!f || !write_line("u_centerline.csv", "y,u", r.u_line) ||
      !write_line("v_centerline.csv", "x,v", r.v_line)) {
    std::fprintf(stderr, "cavity: cannot write into %s\n", out.c_str());
    return 2;
  }
  std::printf("Re %g, %d^2: %s after %ld steps (t = %.2f, %.1f s); psi_min %.6f at (%.4f, %.4f)\n", s.re,
              1 << s.level, r.steady ? "steady" : "not steady", r.steps, r.t, r.seconds, r.psi_min,
              r.psi_min_x, r.psi_min_y);
  return r.steady ? 0 : 2;
}
