// bench_viscosity: the implicit viscous solve div(2 eta D(u)) + lambda u = b, speed beside
// error, and what the Galerkin coarse levels buy at high viscosity contrasts.
//
//   build/benchmarks/bench_viscosity [--json FILE] [--threads N] [--quick]
//
// smooth7 ... smooth9: a manufactured solution with eta = 1 + sin(x + 2y) / 2 and lambda =
// -3 on uniform 2^L grids, plain V(0, 4) cycles to a 1e-8 reduction, max error. disk and
// layer cases: eta = contrast inside a disk of radius 0.2 (stiff, floating) or a wavy layer
// on the bottom wall (stiff, crossing resolution jumps), 1 elsewhere, lambda = -100, no-slip
// walls, level 7 refined to 9 along the disk's circle; BiCGStab preconditioned by the
// sawtooth on rediscretised or on Galerkin coarse levels, to 1e-5 (the round-off floor of
// the max-norm residual grows as eta / h^2: at eta = 1e6 and h = 1/512 it is near 1.2e-6). Per case: leaves,
// iterations, cycles, whether it converged, solve seconds, setup seconds (the solver's construction and the
// Galerkin build), ns per leaf for the solve and per leaf and cycle, max error (smooth cases), threads.
#include "arguments.hpp"

#include <quadflow/quadflow.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

namespace {

using Fn = std::function<double(double, double)>;
double U(double x, double y) { return std::sin(2 * x) * std::cos(y) + x * y; }
double V(double x, double y) { return std::cos(x) * y * y - 0.5 * x; }
double smooth_eta(double x, double y) { return 1.0 + 0.5 * std::sin(x + 2 * y); }
constexpr double smooth_lambda = -3.0;
constexpr double d = 1e-4; // central differences of the exact fields, error ~1e-8
double dx(const Fn& f, double x, double y) { return (f(x + d, y) - f(x - d, y)) / (2 * d); }
double dy(const Fn& f, double x, double y) { return (f(x, y + d) - f(x, y - d)) / (2 * d); }
double shear(double x, double y) { return smooth_eta(x, y) * (dy(U, x, y) + dx(V, x, y)); }

struct Result {
  std::string name, preconditioner;
  std::int64_t leaves = 0;
  int iterations = 0, cycles = 0, threads = 1;
  bool converged = false;
  double seconds = 0.0, setup_seconds = 0.0, max_error = -1.0;
};

qf::Tree make_tree(int level, int inner) {
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, std::max(level, inner)});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const bool band = std::abs(std::hypot(t.x(b, i), t.y(b, j)) - 0.2) < 0.05;
      return t.level(b) < level || (band && t.level(b) < inner) ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  return t;
}

Result smooth(int level) {
  qf::Tree t = make_tree(level, 0);
  auto u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto e = t.add_scalar("eta");
  auto lam = t.add_scalar("lambda");
  const Fn sxx = [](double x, double y) { return 2 * smooth_eta(x, y) * dx(U, x, y); };
  const Fn syy = [](double x, double y) { return 2 * smooth_eta(x, y) * dy(V, x, y); };
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        t.at(b.x, blk, i, j) = dx(sxx, x, y) + dy(shear, x, y) + smooth_lambda * U(x, y);
        t.at(b.y, blk, i, j) = dx(shear, x, y) + dy(syy, x, y) + smooth_lambda * V(x, y);
        t.at(e, blk, i, j) = smooth_eta(x, y);
        t.at(lam, blk, i, j) = smooth_lambda;
      }
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    t.set_bc(u.x, side, qf::dirichlet(U));
    t.set_bc(u.y, side, qf::dirichlet(V));
    t.set_bc(e, side, qf::dirichlet(smooth_eta));
  }
  const auto t0 = std::chrono::steady_clock::now();
  qf::Viscosity viscosity(t, u, b, e, lam);
  Result r;
  r.setup_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto st = viscosity.solve();
  r.name = "smooth" + std::to_string(level);
  r.preconditioner = "none (V(0, 4) cycles)";
  r.leaves = t.leaf_cells();
  r.cycles = st.cycles;
  r.converged = st.converged;
  r.seconds = st.seconds;
  r.max_error = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        r.max_error = std::max({r.max_error, std::abs(t.at(u.x, blk, i, j) - U(x, y)),
                                std::abs(t.at(u.y, blk, i, j) - V(x, y))});
      }
  return r;
}

Result contrast(const std::string& name, double eta_in, bool layer, bool galerkin) {
  qf::Tree t = make_tree(7, 9);
  auto u = t.add_vector("u");
  auto b = t.add_vector("b");
  auto e = t.add_scalar("eta");
  auto lam = t.add_scalar("lambda");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) {
        const double x = t.x(blk, i), y = t.y(blk, j);
        const bool inside = layer ? y < -0.1 + 0.1 * std::sin(6 * x) : std::hypot(x, y) < 0.2;
        t.at(b.x, blk, i, j) = std::exp(-20 * (x * x + y * y));
        t.at(b.y, blk, i, j) = x;
        t.at(e, blk, i, j) = inside ? eta_in : 1.0;
        t.at(lam, blk, i, j) = -100.0;
      }
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top}) {
    t.set_bc(u.x, side, qf::dirichlet(0.0));
    t.set_bc(u.y, side, qf::dirichlet(0.0));
  }
  const auto t0 = std::chrono::steady_clock::now();
  qf::Viscosity viscosity(t, u, b, e, lam);
  qf::MGParams params;
  params.galerkin = galerkin;
  params.tolerance = 1e-5;
  params.max_cycles = 40;
  const auto st = viscosity.solve_bicgstab(params);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Result r;
  r.name = name;
  r.preconditioner = galerkin ? "Galerkin sawtooth" : "rediscretised sawtooth";
  r.leaves = t.leaf_cells();
  r.iterations = st.iterations;
  r.cycles = st.cycles;
  r.converged = st.converged;
  r.seconds = st.seconds;
  r.setup_seconds = total - st.seconds;
  return r;
}

} // namespace

int main(int argc, char** argv) {
  bench::Arguments args("bench_viscosity");
  bool quick = false;
  args.flag("--quick", quick);
  if (!args.parse(argc, argv)) return 1;
  std::vector<std::function<Result()>> cases;
  for (int l = 7; l <= (quick ? 8 : 9); ++l) cases.push_back([l] { return smooth(l); });
  const std::vector<std::pair<std::string, std::pair<double, bool>>> jumps = {{"disk1e2", {1e2, false}},
                                                                              {"disk1e4", {1e4, false}},
                                                                              {"disk1e6", {1e6, false}},
                                                                              {"layer1e6", {1e6, true}}};
  for (const auto& [name, c] : jumps)
    for (const bool galerkin : {false, true})
      cases.push_back([name = name, c = c, galerkin] { return contrast(name, c.first, c.second, galerkin); });
  std::printf("%-9s %-24s %8s %5s %6s %4s %9s %9s %10s %14s %10s %7s\n", "case", "preconditioner", "leaves",
              "iter", "cycles", "conv", "seconds", "setup s", "ns/leaf", "ns/leaf/cycle", "max error",
              "threads");
  std::vector<Result> results;
  for (const auto& run : cases) {
    Result r = run();
    r.threads = omp_get_max_threads();
    const double per_leaf = 1e9 * r.seconds / static_cast<double>(r.leaves);
    char error[32] = "-";
    if (r.max_error >= 0.0) std::snprintf(error, sizeof error, "%.3e", r.max_error);
    std::printf("%-9s %-24s %8lld %5d %6d %4s %9.4f %9.4f %10.1f %14.1f %10s %7d\n", r.name.c_str(),
                r.preconditioner.c_str(), static_cast<long long>(r.leaves), r.iterations, r.cycles,
                r.converged ? "yes" : "no", r.seconds, r.setup_seconds, per_leaf, per_leaf / r.cycles, error,
                r.threads);
    std::fflush(stdout);
    results.push_back(r);
  }
  {
    nlohmann::json j;
    j["cases"] = nlohmann::json::array();
    for (const auto& r : results) {
      const double per_leaf = 1e9 * r.seconds / static_cast<double>(r.leaves);
      nlohmann::json c = {{"name", r.name},
                          {"preconditioner", r.preconditioner},
                          {"leaves", r.leaves},
                          {"iterations", r.iterations},
                          {"cycles", r.cycles},
                          {"converged", r.converged},
                          {"seconds", r.seconds},
                          {"setup_seconds", r.setup_seconds},
                          {"ns_per_leaf_solve", per_leaf},
                          {"ns_per_leaf_per_cycle", per_leaf / r.cycles},
                          {"threads", r.threads}};
      c["max_error"] = r.max_error >= 0.0 ? nlohmann::json(r.max_error) : nlohmann::json();
      j["cases"].push_back(c);
    }
    if (!args.write(j)) return 1;
  }
  return 0;
}
