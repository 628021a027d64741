// bench_vof: the reversed vortex (examples/reversed/reversed_case.hpp), the VOF advection's
// curve of speed against error, uniform and adapted.
//
//   build/benchmarks/bench_vof [--json FILE] [--threads N] [--max-n N] [--adapt-every K]
//                              [--block B]
//
// N = 64, 128, 256, 512 cells across (up to --max-n), each uniform and adapted by the
// wavelet criterion on c (levels max - 2 to max, as the published adaptive
// case; blocks of 8 x 8 cells uniform, B x B adapted: 4 by default, the fastest; 2 is the
// cell tree, about 40% fewer leaves at about twice the cost per leaf). The
// adaptive tolerance falls with the finest level, tol = 5e-3 (64 / N)^2 (5e-3 at 64, the
// published adaptive case's): with 5e-3 at every N the adaptive error stops following the
// uniform one (measured at N = 256: L1 2.11e-3, against 4.17e-4 with the scaled 3.1e-4).
// The adapted runs adapt before every K-th step (4 by default; 1 is the published case's
// every step): the interface moves at most half a cell a step and the refined band is wider
// than 2 cells, so adapting every 4 steps keeps the error (measured at N = 256: L1 4.21e-4
// against 4.16e-4 every step, 9.8 s against 15.4 s).
// Per case: leaves (the mean over the steps), steps, wall seconds of the time stepping
// (adaptation included), cell-steps per second, the L1 error at t = T against the initial
// disk, the relative volume error, threads.
#include "../examples/reversed/reversed_case.hpp"
#include "arguments.hpp"

#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <string>

int main(int argc, char** argv) {
  bench::Arguments args("bench_vof");
  int max_n = 512, every = 4, block = 4;
  args.option("--max-n", max_n, 64, 512);
  args.option("--adapt-every", every, 1, 64);
  args.option("--block", block, 2, 8);
  if (!args.parse(argc, argv)) return 1;
  if ((block & (block - 1)) != 0) {
    std::fprintf(stderr, "bench_vof: --block %d: must be 2, 4 or 8\n", block);
    return 1;
  }
  nlohmann::json j;
  j["cases"] = nlohmann::json::array();
  std::printf("%-18s %5s %9s %10s %7s %9s %14s %11s %11s %7s\n", "case", "n", "tolerance", "leaves", "steps",
              "seconds", "cell-steps/s", "L1", "volume", "threads");
  for (int level = 6; (1 << level) <= max_n; ++level)
    for (const bool adaptive : {false, true}) {
      const int n = 1 << level;
      const double tolerance = adaptive ? 5e-3 * (64.0 / n) * (64.0 / n) : 0.0;
      const auto r = adaptive ? reversed::wavelet(level, tolerance, std::max(3, level - 2), 0.5, every, block)
                              : reversed::uniform(level);
      const double rate = r.mean_leaves * static_cast<double>(r.steps) / r.seconds;
      const std::string name = "reversed_" + std::string(adaptive ? "adaptive_" : "") + std::to_string(n);
      std::printf("%-18s %5d %9.2e %10.0f %7lld %9.2f %14.3e %11.4e %11.3e %7d\n", name.c_str(), n, tolerance,
                  r.mean_leaves, static_cast<long long>(r.steps), r.seconds, rate, r.l1_error, r.volume_error,
                  omp_get_max_threads());
      std::fflush(stdout);
      j["cases"].push_back({{"name", name},
                            {"n", n},
                            {"adaptive", adaptive},
                            {"tolerance", tolerance},
                            {"min_level", adaptive ? std::max(3, level - 2) : level},
                            {"adapt_every", adaptive ? every : 0},
                            {"block_size", adaptive ? block : 8},
                            {"mean_leaves", r.mean_leaves},
                            {"max_leaves", r.max_leaves},
                            {"steps", r.steps},
                            {"seconds", r.seconds},
                            {"cell_steps_per_s", rate},
                            {"l1_error", r.l1_error},
                            {"volume_error", r.volume_error},
                            {"threads", omp_get_max_threads()}});
    }
  if (!args.write(j)) return 1;
  return 0;
}
