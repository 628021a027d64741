// bench_kernels: the tree's inner operations one at a time, under Google Benchmark's
// statistics (repetitions, confidence), for measuring an optimisation before and after.
//
//   build/benchmarks/bench_kernels [--json FILE] [Google Benchmark flags]
//
// Each benchmark reports items/s in leaf cells (or child cells) per second. The tree is the
// unit square at cell level 9 (512^2 cells), uniform or refined to level 11 along a circle.
#include <quadflow/quadflow.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

std::unique_ptr<qf::Tree> make_tree(int block_size, bool circle) {
  const int max_level = circle ? 11 : 9;
  auto t = std::make_unique<qf::Tree>(qf::Domain{}, qf::TreeOptions{block_size, max_level});
  for (;;) {
    const auto st = t->adapt_cells([&](std::int32_t b, int i, int j) {
      if (t->level(b) >= max_level) return qf::Decision::keep;
      const double d = std::hypot(t->x(b, i) - 0.5, t->y(b, j) - 0.5) - 0.25;
      return !circle || std::abs(d) < 2.0 * t->h(b) ? qf::Decision::refine : qf::Decision::keep;
    });
    if (st.refined == 0) break;
  }
  auto s = t->add_scalar("s");
  const int B = t->block_size();
  for (std::int32_t b = 0; b < t->blocks(); ++b)
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) t->at(s, b, i, j) = std::sin(5.0 * t->x(b, i)) * std::cos(3.0 * t->y(b, j));
  for (auto side : {qf::Side::left, qf::Side::right, qf::Side::bottom, qf::Side::top})
    t->set_bc(s, side, qf::dirichlet(0.0));
  return t;
}

void fill_ghosts(benchmark::State& state, bool circle, qf::Halo halo) {
  auto t = make_tree(static_cast<int>(state.range(0)), circle);
  const qf::Scalar s{0};
  for (auto _ : state) {
    t->fill_ghosts(s, halo);
    benchmark::DoNotOptimize(t->data(s).data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * t->leaf_cells());
}

void restrict_all(benchmark::State& state) {
  auto t = make_tree(static_cast<int>(state.range(0)), true);
  const qf::Scalar s{0};
  for (auto _ : state) {
    t->restrict_all(s);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * t->leaf_cells());
}

void readapt(benchmark::State& state) {
  auto t = make_tree(static_cast<int>(state.range(0)), true);
  std::vector<qf::Decision> refine, coarsen;
  for (auto _ : state) {
    // refine every leaf once and coarsen back: two full rebuilds carrying one field
    state.PauseTiming();
    refine.assign(static_cast<std::size_t>(t->blocks()), qf::Decision::refine);
    state.ResumeTiming();
    t->adapt(refine);
    state.PauseTiming();
    coarsen.assign(static_cast<std::size_t>(t->blocks()), qf::Decision::coarsen);
    state.ResumeTiming();
    t->adapt(coarsen);
  }
  state.SetItemsProcessed(state.iterations() * 2 * t->leaf_cells());
}

void point_kernels(benchmark::State& state) {
  std::vector<double> c(144);
  for (std::size_t k = 0; k < c.size(); ++k) c[k] = std::sin(0.37 * static_cast<double>(k));
  double sum = 0.0;
  for (auto _ : state) {
    for (int j = 2; j < 10; ++j)
      for (int i = 2; i < 10; ++i) {
        sum += qf::prolong_bilinear(c.data() + i + 12 * j, 12, (i & 1) ? 1 : -1, (j & 1) ? 1 : -1);
        sum += qf::restrict_average(c.data() + i + 12 * j, 12);
      }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * 64);
}

} // namespace

BENCHMARK_CAPTURE(fill_ghosts, uniform_5point, false, qf::Halo{1, false})->Arg(8)->Arg(16);
BENCHMARK_CAPTURE(fill_ghosts, uniform_full, false, qf::Halo{})->Arg(8)->Arg(16);
BENCHMARK_CAPTURE(fill_ghosts, circle_5point, true, qf::Halo{1, false})->Arg(8)->Arg(16);
BENCHMARK_CAPTURE(fill_ghosts, circle_full, true, qf::Halo{})->Arg(8)->Arg(16);
BENCHMARK(restrict_all)->Arg(8)->Arg(16);
BENCHMARK(readapt)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(point_kernels);

// `--json FILE` as every quadflow benchmark takes it, mapped onto Google Benchmark's output
// flags; everything else goes to Google Benchmark.
int main(int argc, char** argv) {
  std::vector<std::string> args;
  for (int a = 0; a < argc; ++a) {
    if (std::strcmp(argv[a], "--json") == 0 && a + 1 < argc) {
      args.push_back(std::string("--benchmark_out=") + argv[++a]);
      args.emplace_back("--benchmark_out_format=json");
    } else {
      args.emplace_back(argv[a]);
    }
  }
  std::vector<char*> cargs;
  for (auto& s : args) cargs.push_back(s.data());
  int n = static_cast<int>(cargs.size());
  benchmark::Initialize(&n, cargs.data());
  if (benchmark::ReportUnrecognizedArguments(n, cargs.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
