// bench_poisson: the multigrid Poisson solve, speed beside error.
//
//   build/benchmarks/bench_poisson [--json FILE] [--threads N] [--nrelax N] [--quick]
//
// lap a = -18 pi^2 cos(3 pi x) cos(3 pi y) on [-0.5, 0.5]^2, Dirichlet data from the exact
// solution, from a zero guess to a 1e-8 reduction of the residual's max norm, V(0, 4)
// cycles (V(0, N) with --nrelax N). Cases: uniform8 ... uniform11 (2^L cells across) and adaptive9 ...
// adaptive12 (level L inside a circle of radius 0.25, L - 3 outside; balance fills the levels between). Per
// case: leaves, cycles, relaxations per level and cycle, wall seconds of the solve (setup excluded: it is the
// direct factorisation of the root grid, reported apart), the solve's ns per leaf and per leaf and cycle, the
// max error, threads.
#include "arguments.hpp"

#include <quadflow/quadflow.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace {

constexpr double pi = M_PI;
double exact(double x, double y) { return std::cos(3 * pi * x) * std::cos(3 * pi * y); }

struct Result {
  std::string name;
  std::int64_t leaves;
  int cycles, nrelax, threads;
  double seconds, setup_seconds, max_error;
};

Result run(const std::string& name, int level, int inner, int nrelax) {
  const int top = std::max(level, inner);
  qf::Tree t(qf::Domain{-0.5, -0.5, 1.0, 1, 1}, {8, top});
  for (;;) {
    const auto st = t.adapt_cells([&](std::int32_t b, int i, int j) {
      const int l = t.level(b);
      const bool in = std::hypot(t.x(b, i), t.y(b, j)) < 0.25;
      return l < level || (in && l < inner) ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  auto a = t.add_scalar("a");
  auto b = t.add_scalar("b");
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i) t.at(b, blk, i, j) = -18 * pi * pi * exact(t.x(blk, i), t.y(blk, j));
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
    t.set_bc(a, side, qf::dirichlet(exact));
  const auto t0 = std::chrono::steady_clock::now();
  qf::Poisson poisson(t, a, b);
  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  qf::MGParams params;
  params.nrelax = nrelax;
  const auto st = poisson.solve(params);
  double err = 0.0;
  for (const auto blk : t.leaves())
    for (int j = 0; j < 8; ++j)
      for (int i = 0; i < 8; ++i)
        err = std::max(err, std::abs(t.at(a, blk, i, j) - exact(t.x(blk, i), t.y(blk, j))));
  return {name, t.leaf_cells(), st.cycles, params.nrelax, omp_get_max_threads(), st.seconds, setup, err};
}

} // namespace

int main(int argc, char** argv) {
  bench::Arguments args("bench_poisson");
  bool quick = false;
  int nrelax = 4;
  args.option("--nrelax", nrelax, 1, 16);
  args.flag("--quick", quick);
  if (!args.parse(argc, argv)) return 1;
  std::vector<Result> results;
  std::printf("%-11s %9s %6s %6s %9s %12s %14s %10s %7s\n", "case", "leaves", "cycles", "nrelax", "seconds",
              "ns/leaf", "ns/leaf/cycle", "max error", "threads");
  const int last = quick ? 9 : 11;
  std::vector<std::pair<std::string, std::pair<int, int>>> cases;
  for (int l = 8; l <= last; ++l) cases.push_back({"uniform" + std::to_string(l), {l, 0}});
  for (int l = 9; l <= last + 1; ++l) cases.push_back({"adaptive" + std::to_string(l), {l - 3, l}});
  for (const auto& [name, levels] : cases) {
    const auto r = run(name, levels.first, levels.second, nrelax);
    const double per_leaf = 1e9 * r.seconds / static_cast<double>(r.leaves);
    std::printf("%-11s %9lld %6d %6d %9.4f %12.1f %14.1f %10.3e %7d\n", r.name.c_str(),
                static_cast<long long>(r.leaves), r.cycles, r.nrelax, r.seconds, per_leaf,
                per_leaf / r.cycles, r.max_error, r.threads);
    std::fflush(stdout);
    results.push_back(r);
  }
  {
    nlohmann::json j;
    j["cases"] = nlohmann::json::array();
    for (const auto& r : results) {
      const double per_leaf = 1e9 * r.seconds / static_cast<double>(r.leaves);
      j["cases"].push_back({{"name", r.name},
                            {"leaves", r.leaves},
                            {"cycles", r.cycles},
                            {"nrelax", r.nrelax},
                            {"seconds", r.seconds},
                            {"setup_seconds", r.setup_seconds},
                            {"ns_per_leaf_solve", per_leaf},
                            {"ns_per_leaf_per_cycle", per_leaf / r.cycles},
                            {"max_error", r.max_error},
                            {"threads", r.threads}});
    }
    if (!args.write(j)) return 1;
  }
  return 0;
}
