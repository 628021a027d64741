// bench_tree: what the tree's data layout costs, per leaf cell.
//
//   build/benchmarks/bench_tree [--json FILE] [--repeat N] [--quick] [--block-size B] [--case NAME]
//
// Two cases, each for block sizes B = 4, 8, 16, 32 (the default layout, B = 8, is the one
// reported under the case's plain name):
//   uniform10  the unit square refined uniformly to cell level 10 (1024^2 leaf cells)
//   circle12   refined to cell level 12 within two cells of a circle (r = 0.25), coarse
//              elsewhere: most leaves sit at resolution jumps' reach
// Figures, per leaf cell:
//   bytes_per_leaf         everything the tree holds (all levels, ghost rings, topology and
//                          caches, one scalar field) / leaf cells
//   adapt_ns_per_leaf      one adapt call (refine + balance + coarsen + rebuild, carrying
//                          the scalar) in a steady run / leaf cells before the call:
//                          circle12's circle moves one finest cell per call (16 calls),
//                          uniform10 coarsens to level 9 and refines back (2 calls)
//   build_ns_per_leaf      the adapt calls that build the case from its root blocks / final
//                          leaf cells (mostly first touches of new memory)
//   laplacian_ns_per_leaf  one 5-point Laplacian sweep over all leaves, single thread,
//                          including the fill of every ghost it reads (fill_ghosts with
//                          the 5-point halo: restriction, copies, prolongation at jumps,
//                          boundary conditions) / leaf cells; median of the repeats
//   fill_ns_per_leaf       that fill alone
#include <quadflow/quadflow.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Result {
  std::string name;
  int block_size;
  std::int64_t leaves, blocks;
  double bytes_per_leaf, adapt_ns_per_leaf, build_ns_per_leaf, laplacian_ns_per_leaf, fill_ns_per_leaf,
      checksum;
};

/// 5-point Laplacian of a into out on leaf block b (ghosts of a filled)
void laplacian(qf::Tree& t, qf::Scalar a, qf::Scalar out, std::int32_t b) {
  const int B = t.block_size();
  const auto P = t.stride();
  const double* s = t.cells(a, b);
  double* d = t.cells(out, b);
  const double inv_h2 = 1.0 / (t.h(b) * t.h(b));
  for (int j = 0; j < B; ++j) {
    const double* r = s + j * P;
    double* o = d + j * P;
#pragma omp simd
    for (int i = 0; i < B; ++i) o[i] = ((r[i - 1] + r[i + 1]) + (r[i - P] + r[i + P]) - 4.0 * r[i]) * inv_h2;
  }
}

Result run(const std::string& name, int B, int repeat) {
  const bool circle = name == "circle12";
  const int max_level = circle ? 12 : 10;
  qf::Tree t(qf::Domain{0.0, 0.0, 1.0, 1, 1}, {B, max_level});
  auto s = t.add_scalar("s");
  // The policy's decisions are taken before the clock starts: they are the user's cost,
  // not the tree's. `cx` moves the circle.
  double cx = 0.5;
  const auto band = [&](std::int32_t b, int i, int j) {
    return std::abs(std::hypot(t.x(b, i) - cx, t.y(b, j) - 0.5) - 0.25) < 2.0 * t.h(b);
  };
  std::vector<qf::Decision> decisions;
  const auto decide = [&](bool coarsen_outside) {
    decisions.assign(static_cast<std::size_t>(t.blocks()), qf::Decision::keep);
    for (const auto b : t.leaves()) {
      bool in = !circle;
      for (int j = 0; j < B && !in; ++j)
        for (int i = 0; i < B && !in; ++i) in = band(b, i, j);
      if (in && t.level(b) < max_level) decisions[static_cast<std::size_t>(b)] = qf::Decision::refine;
      if (!in && coarsen_outside) decisions[static_cast<std::size_t>(b)] = qf::Decision::coarsen;
    }
  };
  // build from the root blocks
  double build_seconds = 0.0;
  for (;;) {
    decide(false);
    const auto t0 = Clock::now();
    const auto st = t.adapt(decisions);
    build_seconds += seconds_since(t0);
    if (st.refined == 0) break;
  }
  const double built_cells = static_cast<double>(t.leaf_cells());
  const double bytes = static_cast<double>(t.memory_bytes()) / built_cells;
  // steady adaptation, as in a run: the circle moves by one finest cell per call (refining
  // ahead, coarsening behind); uniform10 coarsens everything one level and refines it back
  double adapt_seconds = 0.0, adapted_cells = 0.0;
  const int calls = circle ? 16 : 2;
  for (int n = 0; n < calls; ++n) {
    if (circle) {
      cx += std::ldexp(1.0, -max_level);
      decide(true);
    } else {
      decisions.assign(static_cast<std::size_t>(t.blocks()),
                       n % 2 ? qf::Decision::refine : qf::Decision::coarsen);
    }
    adapted_cells += static_cast<double>(t.leaf_cells());
    const auto t0 = Clock::now();
    t.adapt(decisions);
    adapt_seconds += seconds_since(t0);
  }
  const auto P = t.stride();
  for (const auto b : t.leaves())
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        t.cells(s, b)[i + j * P] = std::sin(6.0 * t.x(b, i)) * std::cos(5.0 * t.y(b, j));
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
    t.set_bc(s, side, qf::dirichlet(0.0));
  auto lap = t.add_scalar("laplacian"); // not counted in the bytes: the kernel's output

  std::vector<double> sweep, fill;
  const auto kernel = [&] {
    for (const auto b : t.leaves()) laplacian(t, s, lap, b);
  };
  const qf::Halo five_point{1, false}; // what the 5-point stencil reads
  t.fill_ghosts(s, five_point);        // warm up
  kernel();
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = Clock::now();
    t.fill_ghosts(s, five_point);
    fill.push_back(seconds_since(t0));
    kernel();
    sweep.push_back(seconds_since(t0));
  }
  std::sort(sweep.begin(), sweep.end());
  std::sort(fill.begin(), fill.end());
  std::vector<double> scratch;
  const double checksum = qf::integral(t, lap, scratch);
  const double cells = static_cast<double>(t.leaf_cells());
  return {name,
          B,
          t.leaf_cells(),
          t.blocks(),
          bytes,
          1e9 * adapt_seconds / adapted_cells,
          1e9 * build_seconds / built_cells,
          1e9 * sweep[sweep.size() / 2] / cells,
          1e9 * fill[fill.size() / 2] / cells,
          checksum};
}

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

} // namespace

int main(int argc, char** argv) {
  std::string json_path;
  int repeat = 21;
  std::vector<int> sizes = {4, 8, 16, 32};
  std::string only;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--json" && a + 1 < argc) {
      json_path = argv[++a];
    } else if (arg == "--repeat" && a + 1 < argc) {
      repeat = std::atoi(argv[++a]);
      if (repeat < 1) {
        std::fprintf(stderr, "bench_tree: --repeat %s: must be a whole number >= 1\n", argv[a]);
        return 1;
      }
    } else if (arg == "--quick") {
      repeat = 3;
      sizes = {8};
    } else if (arg == "--block-size" && a + 1 < argc) {
      const int B = std::atoi(argv[++a]);
      if (B < 4 || B > 64 || (B & (B - 1))) {
        std::fprintf(stderr, "bench_tree: --block-size %s: must be a power of two in [4, 64]\n", argv[a]);
        return 1;
      }
      sizes = {B};
    } else if (arg == "--case" && a + 1 < argc) {
      only = argv[++a];
      if (only != "uniform10" && only != "circle12") {
        std::fprintf(stderr, "bench_tree: --case %s: allowed: uniform10, circle12\n", only.c_str());
        return 1;
      }
    } else {
      std::fprintf(stderr,
                   "bench_tree: unknown argument '%s' (allowed: --json FILE, --repeat N, --quick, "
                   "--block-size B, --case NAME)\n",
                   arg.c_str());
      return 1;
    }
  }
  omp_set_num_threads(1); // the figures are single-thread

  const int default_block = 8;
  std::vector<Result> results;
  std::printf("%-10s %4s %10s %8s %10s %9s %9s %9s %9s\n", "case", "B", "leaves", "blocks", "bytes/leaf",
              "build ns", "adapt ns", "fill ns", "lapl ns");
  for (const char* name : {"uniform10", "circle12"})
    for (int B : sizes) {
      if (!only.empty() && only != name) continue;
      const auto r = run(name, B, repeat);
      std::printf("%-10s %4d %10lld %8lld %10.1f %9.2f %9.2f %9.2f %9.2f\n", r.name.c_str(), r.block_size,
                  static_cast<long long>(r.leaves), static_cast<long long>(r.blocks), r.bytes_per_leaf,
                  r.build_ns_per_leaf, r.adapt_ns_per_leaf, r.fill_ns_per_leaf, r.laplacian_ns_per_leaf);
      std::fflush(stdout);
      results.push_back(r);
    }

  if (!json_path.empty()) {
    nlohmann::json j;
    j["machine"] = {{"cpu", cpu_model()},
                    {"threads", 1},
                    {"compiler", __VERSION__},
#ifdef NDEBUG
                    {"build", "release"}
#else
                    {"build", "debug"}
#endif
    };
    j["default_block_size"] = default_block;
    auto entry = [](const Result& r) {
      return nlohmann::json{{"name", r.name},
                            {"block_size", r.block_size},
                            {"leaves", r.leaves},
                            {"blocks", r.blocks},
                            {"bytes_per_leaf", r.bytes_per_leaf},
                            {"adapt_ns_per_leaf", r.adapt_ns_per_leaf},
                            {"build_ns_per_leaf", r.build_ns_per_leaf},
                            {"fill_ns_per_leaf", r.fill_ns_per_leaf},
                            {"laplacian_ns_per_leaf", r.laplacian_ns_per_leaf}};
    };
    j["cases"] = nlohmann::json::array();
    j["layouts"] = nlohmann::json::array();
    for (const auto& r : results) {
      j["layouts"].push_back(entry(r));
      if (r.block_size == default_block) j["cases"].push_back(entry(r));
    }
    std::ofstream out(json_path);
    if (!out) {
      std::fprintf(stderr, "bench_tree: cannot write '%s'\n", json_path.c_str());
      return 1;
    }
    out << j.dump(2) << "\n";
  }
  return 0;
}
