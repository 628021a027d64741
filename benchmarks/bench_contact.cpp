// bench_contact: the Contact Dynamics step on a settled pile, speed with the solver converged.
//
//   build/benchmarks/bench_contact [--json FILE] [--threads N] [--steps N] [--full]
//
// The discrete silo's pile before its outlet opens (granular/contact/silo.hpp,
// deposit_pile): a box of width W (W = 30 d; with --full also W = 90 d) filled to H = W with
// polydisperse disks (d uniform in [0.8, 1.2] d, (d_max - d_min)/d = 0.4), mass = area,
// mu = 0.5 on grains and walls, deposited under gravity from a random loose state at
// dt = 1e-3 sqrt(d/g) (damped fall with e = 0, the grains above H removed, damped settling
// until at rest). Not timed.
// Timed: `steps` steps (default 2000) of the settled pile with the silo's law, e = 0.5,
// dt = 1e-3, relative impulse change <= 1e-4 checked every 10 sweeps, cap 1000 sweeps.
// Per case: grains, mean candidate contacts, steps, seconds, mean sweeps per step, the
// fraction of steps that hit the cap, the largest interpenetration, grain-steps per second,
// threads. A run whose cap-hit fraction exceeds 1 % is not converged and is flagged.
#include "arguments.hpp"

#include <granular/contact/silo.hpp>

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
  PileSpec spec;
  spec.W = W, spec.H = W;
  DepositionStats dep;
  const Pile pile = deposit_pile(spec, DepositionControl{}, &dep);
  std::fprintf(stderr, "bench_contact: %s prepared in %.1f s (fall %.1f s, settling %.1f s)%s\n",
               name.c_str(), dep.seconds, dep.fall_seconds, dep.seconds - dep.fall_seconds,
               dep.settled ? "" : (", NOT SETTLED: " + dep.failure).c_str());
  const double prep_seconds = dep.seconds;
  System s = load_pile(pile, silo_params(spec, 0.5));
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
