// bench_contact: the Contact Dynamics step on a settled pile, speed with the solver converged.
//
//   build/benchmarks/bench_contact [--json FILE] [--threads N] [--steps N] [--full]
//
// A box of width W (W = 30 d; with --full also W = 90 d) filled to a height about W with
// polydisperse disks (d uniform in [0.8, 1.2] d, (d_max - d_min)/d = 0.4), mass = area,
// mu = 0.5 on grains and walls. Preparation (not timed): a staggered loose lattice falls with
// e = 0 (so that it comes to rest in finite time) at dt = 1e-3 sqrt(d/g), its velocities
// damped by a factor 0.999 per step (a quench: terminal speed about sqrt(g d), so the landing
// impacts stay gentle: the loose solver of this phase, tol 1e-3 and cap 300, then leaves
// overlaps below 1e-4 d), then settles undamped at tol 1e-4, cap 1000, for 3000 steps or
// until its kinetic energy is below 1e-8 n m g d. The same dt throughout: resting gaps
// depend on it (solver.hpp).
// Timed: `steps` steps (default 2000) of the settled pile with the silo's law, e = 0.5,
// dt = 1e-3, relative impulse change <= 1e-4 checked every 10 sweeps, cap 1000 sweeps.
// Per case: grains, mean candidate contacts, steps, seconds, mean sweeps per step, the
// fraction of steps that hit the cap, the largest interpenetration, grain-steps per second,
// threads. A run whose cap-hit fraction exceeds 1 % is not converged and is flagged.
#include "arguments.hpp"

#include <granular/contact/system.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

using namespace granular::contact;

struct Result {
  std::string name;
  std::size_t grains;
  double contacts;
  int steps;
  double seconds, mean_sweeps, cap_hit_fraction, max_interpenetration, prep_seconds;
  int threads;
};

Result run(const std::string& name, double W, int steps) {
  const auto t0 = std::chrono::steady_clock::now();
  Params p;
  p.dt = 1e-3;
  p.mu = 0.5;
  p.e = 0.0;
  p.alert = 0.2;
  p.solver.tol = 1e-3;
  p.solver.check_every = 10;
  p.solver.max_sweeps = 300;
  System s(p);
  const double H = W; // fill height
  s.add_wall(Segment{0, 0, W, 0});
  s.add_wall(Segment{0, -1, 0, 4 * H});
  s.add_wall(Segment{W, -1, W, 4 * H});
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  // rows of spacing 1.21 > d_max, every other one shifted by 0.605: the last grain of a
  // shifted row, centre 0.61 + 1.21 (per_row - 1) + 0.605, radius <= 0.6, stays inside W
  const int per_row = static_cast<int>((W - 1.815) / 1.21) + 1;
  // as many grains as fill W x H at a packing fraction 0.82 (mean grain area 0.796 d^2)
  const int n = static_cast<int>(0.82 * W * H / 0.796);
  for (int k = 0; k < n; ++k) {
    const double d = 0.8 + 0.4 * U(rng);
    const int row = k / per_row, col = k % per_row;
    const auto id =
        s.add_disk(0.61 + 1.21 * col + (row % 2) * 0.605, 0.61 + 1.05 * row, d / 2, M_PI / 4 * d * d);
    s.disks().vx[s.index_of(id)] = 0.2 * (U(rng) - 0.5);
  }
  // the column shrinks by about 0.23 H at the terminal speed ~1: 0.23 H + 5 time units
  const int prep = static_cast<int>(std::ceil((0.23 * H + 5) / p.dt));
  Disks& d = s.disks();
  for (int k = 0; k < prep; ++k) {
    s.step();
    for (std::size_t i = 0; i < d.size(); ++i) d.vx[i] *= 0.999, d.vy[i] *= 0.999, d.omega[i] *= 0.999;
  }
  const double fall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.params().solver.tol = 1e-4;
  s.params().solver.max_sweeps = 1000;
  for (int k = 0; k < 3000 && s.kinetic_energy() > 1e-8 * n; ++k) s.step();
  const double prep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "bench_contact: %s prepared in %.1f s (fall %.1f s, settle %.1f s)\n", name.c_str(),
               prep_seconds, fall_seconds, prep_seconds - fall_seconds);

  s.params().e = 0.5;
  long sweeps = 0, contacts = 0;
  int caps = 0;
  double pen = 0;
  const auto t1 = std::chrono::steady_clock::now();
  for (int k = 0; k < steps; ++k) {
    const ContactStats st = s.step();
    sweeps += st.sweeps;
    contacts += static_cast<long>(st.contacts);
    caps += st.cap_hit ? 1 : 0;
    pen = std::max(pen, st.max_interpenetration);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  return {name,
          s.disks().size(),
          static_cast<double>(contacts) / steps,
          steps,
          seconds,
          static_cast<double>(sweeps) / steps,
          static_cast<double>(caps) / steps,
          pen,
          prep_seconds,
          omp_get_max_threads()};
}

} // namespace

int main(int argc, char** argv) {
  bench::Arguments args("bench_contact");
  bool full = false;
  int steps = 2000;
  args.option("--steps", steps, 1, 100000000);
  args.flag("--full", full);
  if (!args.parse(argc, argv)) return 1;
  std::vector<std::pair<std::string, double>> cases = {{"pile_W30", 30.0}};
  if (full) cases.push_back({"pile_W90", 90.0});
  std::printf("%-9s %7s %9s %6s %8s %8s %9s %10s %14s %7s\n", "case", "grains", "contacts", "steps",
              "seconds", "sweeps", "cap_hit", "max_pen", "grain-steps/s", "threads");
  std::vector<Result> results;
  for (const auto& [name, W] : cases) {
    const Result r = run(name, W, steps);
    std::printf("%-9s %7zu %9.0f %6d %8.3f %8.1f %9.4f %10.2e %14.4g %7d%s\n", r.name.c_str(), r.grains,
                r.contacts, r.steps, r.seconds, r.mean_sweeps, r.cap_hit_fraction, r.max_interpenetration,
                static_cast<double>(r.grains) * r.steps / r.seconds, r.threads,
                r.cap_hit_fraction > 0.01 ? "  NOT CONVERGED (cap hit on > 1 % of steps)" : "");
    std::fflush(stdout);
    results.push_back(r);
  }
  {
    nlohmann::json j;
    j["cases"] = nlohmann::json::array();
    for (const auto& r : results)
      j["cases"].push_back({{"name", r.name},
                            {"grains", r.grains},
                            {"contacts", r.contacts},
                            {"steps", r.steps},
                            {"seconds", r.seconds},
                            {"mean_sweeps", r.mean_sweeps},
                            {"grain_steps_per_s", static_cast<double>(r.grains) * r.steps / r.seconds},
                            {"cap_hit_fraction", r.cap_hit_fraction},
                            {"max_interpenetration", r.max_interpenetration},
                            {"tol", 1e-4},
                            {"dt", 1e-3},
                            {"preparation_seconds", r.prep_seconds},
                            {"threads", r.threads}});
    if (!args.write(j)) return 1;
  }
  return 0;
}
