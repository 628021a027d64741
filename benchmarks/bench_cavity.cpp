// bench_cavity: the lid-driven cavity at Re = 100, from rest to a steady state, against
// Ghia, Ghia & Shin (1982): the flow solver's first curve of speed against error.
//
//   build/benchmarks/bench_cavity [--json FILE] [--threads N] [--full]
//
// Uniform levels 5 to 7 (32^2 to 128^2; --full adds 256^2), and one adaptive run to level
// 7 (the wavelet criterion on u, tolerance 3e-3, from level 4). Per case: leaves (the mean
// over the steps), steps to steady (the largest change of u per unit time below 1e-5),
// wall seconds, cell-steps per second (the leaves of every step summed, over the seconds),
// the largest deviation of the centreline velocities from Ghia's tables (u on x = 0.5, v
// on y = 0.5), psi_min, threads.
#include "../examples/cavity/cavity_case.hpp"
#include "arguments.hpp"

#include <nlohmann/json.hpp>
#include <omp.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#ifndef QF_REFERENCE_DIR
#error "QF_REFERENCE_DIR: the folder of the reference data"
#endif

int main(int argc, char** argv) {
  bench::Arguments args("bench_cavity");
  bool full = false;
  args.flag("--full", full);
  if (!args.parse(argc, argv)) return 1;
  const std::string ref = QF_REFERENCE_DIR;
  nlohmann::json j;
  j["cases"] = nlohmann::json::array();
  std::printf("%-20s %8s %7s %9s %16s %12s %10s %7s\n", "case", "leaves", "steps", "seconds", "cell-steps/s",
              "max dev", "psi_min", "threads");
  std::vector<cavity::Settings> cases;
  for (int level = 5; level <= (full ? 8 : 7); ++level) {
    cavity::Settings s;
    s.level = level;
    cases.push_back(s);
  }
  cavity::Settings adaptive;
  adaptive.level = 7;
  adaptive.min_level = 4;
  adaptive.tolerance = 3e-3;
  cases.push_back(adaptive);
  for (const auto& s : cases) {
    const auto r = cavity::run(s);
    const double dev = cavity::ghia_deviation(r, ref, 100.0).max();
    const double rate = r.mean_leaves * static_cast<double>(r.steps) / r.seconds;
    const std::string name =
        "re100_" + std::string(s.tolerance > 0.0 ? "adaptive_" : "") + std::to_string(1 << s.level);
    std::printf("%-20s %8.0f %7ld %9.2f %16.3e %12.4f %10.6f %7d\n", name.c_str(), r.mean_leaves, r.steps,
                r.seconds, rate, dev, r.psi_min, omp_get_max_threads());
    std::fflush(stdout);
    j["cases"].push_back({{"name", name},
                          {"leaves", r.mean_leaves},
                          {"final_leaves", r.leaves},
                          {"tolerance", s.tolerance},
                          {"steps", r.steps},
                          {"seconds", r.seconds},
                          {"cell_steps_per_s", rate},
                          {"max_dev_ghia", dev},
                          {"psi_min", r.psi_min},
                          {"steady", r.steady},
                          {"threads", omp_get_max_threads()}});
  }
  if (!args.write(j)) return 1;
  return 0;
}
