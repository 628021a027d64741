// bench_contact: the Contact Dynamics step on a settled pile and in a discharging silo,
// speed with the solver converged.
//
//   build/benchmarks/bench_contact [--json FILE] [--threads N] [--steps N] [--discharge T]
//                                  [--parallel-min N] [--full] [--cache DIR]
//
// The discrete silo's pile before its outlet opens (granular/contact/silo.hpp,
// deposit_pile): a box of width W (W = 30 d; with --full also W = 90 d) filled to H = W with
// polydisperse disks (d uniform in [0.8, 1.2] d, (d_max - d_min)/d = 0.4), mass = area,
// mu = 0.5 on grains and walls, deposited under gravity from a random loose state at
// dt = 1e-3 sqrt(d/g) (damped fall with e = 0, the grains above H removed, damped settling
// until at rest). Not timed. With --cache DIR the settled piles are kept in DIR (the silo
// program's cache files, granular/contact/silo.hpp) and read back by later runs.
// Timed, with the silo's law (e = 0.5, dt = 1e-3, relative impulse change <= 1e-4 checked
// every 10 sweeps, cap 1000 sweeps), each with sequential sweeps, coloured ones
// (SolverParams::coloured, `_coloured`) and coloured ones in 2 strips of grains
// (SolverParams::strips, `_strips2`), and these with focused sweeps between the checks
// (SolverParams::focus = 1, `_strips2_focus`, the silo program's default):
//   pile_W..   `steps` steps (default 2000) of the settled pile;
//   silo_W..   the outlet L = 14.0625 d opened, the first T time units of the discharge
//              (default 5: 5000 steps), grains removed below the outlet.
// Per case: grains (at the start), mean candidate contacts, steps, seconds, mean sweeps per
// step, the fraction of steps that hit the cap, the largest interpenetration, grain-steps
// per second, threads. A run whose cap-hit fraction exceeds 1 % is not converged and is
// flagged. Loops over fewer than `--parallel-min` items (default Params::parallel_min) run
// on one thread; 0 puts every loop on all threads. The sweep in strips keeps its own
// threshold, Params::strips_parallel_min (4096 contacts).
#include "arguments.hpp"

#include <granular/contact/silo.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace granular::contact;

struct Result {
  std::string name;
  std::size_t grains;
  double contacts;
  std::uint64_t steps;
  double seconds, mean_sweeps, cap_hit_fraction, max_interpenetration, grain_steps, prep_seconds;
  bool coloured;
  int strips;
  float focus;
  int threads;
};

struct Setup {
  int steps = 2000;            ///< steps of the pile at rest
  double discharge_time = 5.0; ///< time units of the discharge
  std::ptrdiff_t parallel_min = Params{}.parallel_min;
};

/// The sweep of a case: sequential, or coloured in `strips` strips (0: one group), focused
/// between the checks by `focus` (0: not).
struct Sweep {
  bool coloured;
  int strips;
  float focus;
};

/// The pile in its closed silo with the silo's law, the sweep and the parallel threshold.
System loaded(const Pile& pile, const PileSpec& spec, const Setup& setup, Sweep sweep) {
  Params p = silo_params(spec, 0.5);
  p.solver.coloured = sweep.coloured;
  p.solver.strips = sweep.strips;
  p.solver.focus = sweep.focus;
  p.parallel_min = setup.parallel_min;
  return load_pile(pile, p);
}

Result pile_case(const std::string& name, const Pile& pile, const PileSpec& spec, const Setup& setup,
                 Sweep sweep, double prep_seconds) {
  System s = loaded(pile, spec, setup, sweep);
  long sweeps = 0, contacts = 0;
  int caps = 0;
  double pen = 0;
  const auto t1 = std::chrono::steady_clock::now();
  for (int k = 0; k < setup.steps; ++k) {
    const ContactStats st = s.step();
    sweeps += st.sweeps;
    contacts += static_cast<long>(st.contacts);
    caps += st.cap_hit ? 1 : 0;
    pen = std::max(pen, st.max_interpenetration);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
  const auto n = static_cast<double>(setup.steps);
  return {name,
          s.disks().size(),
          static_cast<double>(contacts) / n,
          static_cast<std::uint64_t>(setup.steps),
          seconds,
          static_cast<double>(sweeps) / n,
          static_cast<double>(caps) / n,
          pen,
          static_cast<double>(s.disks().size()) * n,
          prep_seconds,
          sweep.coloured,
          sweep.strips,
          sweep.focus,
          omp_get_max_threads()};
}

Result silo_case(const std::string& name, const Pile& pile, const PileSpec& spec, const Setup& setup,
                 Sweep sweep, double prep_seconds) {
  System s = loaded(pile, spec, setup, sweep);
  DischargeSpec d;
  d.L = 14.0625;
  d.end = setup.discharge_time;
  open_outlet(s, spec.W, d.L);
  const std::size_t grains = s.disks().size();
  const DischargeRun r = discharge(s, spec.W, d);
  return {name,
          grains,
          r.mean_contacts,
          r.steps,
          r.seconds,
          r.mean_sweeps,
          r.cap_hit_fraction,
          r.max_interpenetration,
          r.grain_steps,
          prep_seconds,
          sweep.coloured,
          sweep.strips,
          sweep.focus,
          omp_get_max_threads()};
}

} // namespace

int main(int argc, char** argv) {
  bench::Arguments args("bench_contact");
  bool full = false;
  Setup setup;
  int discharge = 5, parallel_min = static_cast<int>(setup.parallel_min);
  args.option("--steps", setup.steps, 1, 100000000);
  args.option("--discharge", discharge, 1, 10000);
  args.option("--parallel-min", parallel_min, 0, 1000000000);
  args.flag("--full", full);
  std::string cache;
  args.text("--cache", cache);
  if (!args.parse(argc, argv)) return 1;
  std::error_code made;
  if (!cache.empty() && !std::filesystem::create_directories(cache, made) && made) {
    std::fprintf(stderr, "bench_contact: --cache %s: cannot make the directory (%s)\n", cache.c_str(),
                 made.message().c_str());
    return 1;
  }
  setup.discharge_time = discharge;
  setup.parallel_min = parallel_min;
  std::vector<double> widths = {30.0};
  if (full) widths.push_back(90.0);
  std::printf("%-24s %7s %9s %7s %8s %8s %9s %10s %14s %7s\n", "case", "grains", "contacts", "steps",
              "seconds", "sweeps", "cap_hit", "max_pen", "grain-steps/s", "threads");
  std::vector<Result> results;
  for (const double W : widths) {
    PileSpec spec;
    spec.W = W, spec.H = W;
    DepositionStats dep;
    const std::string w = std::to_string(static_cast<int>(W));
    const std::string cached = cache.empty() ? "" : cache + "/" + pile_cache_name(spec);
    std::optional<Pile> read;
    if (!cached.empty()) read = read_pile(cached, spec);
    if (read) {
      dep.settled = true;
      std::fprintf(stderr, "bench_contact: the W = %s d pile read from %s\n", w.c_str(), cached.c_str());
    } else {
      read = deposit_pile(spec, DepositionControl{}, &dep);
      std::fprintf(stderr,
                   "bench_contact: the W = %s d pile prepared in %.1f s (fall %.1f s, settling %.1f s)%s\n",
                   w.c_str(), dep.seconds, dep.fall_seconds, dep.seconds - dep.fall_seconds,
                   dep.settled ? "" : (", NOT SETTLED: " + dep.failure).c_str());
      if (!cached.empty() && dep.settled && !write_pile(cached, spec, *read))
        std::fprintf(stderr, "bench_contact: cannot write %s\n", cached.c_str());
    }
    const Pile& pile = *read;
    for (const Sweep sweep :
         {Sweep{false, 0, 0.0f}, Sweep{true, 0, 0.0f}, Sweep{true, 2, 0.0f}, Sweep{true, 2, 1.0f}}) {
      const std::string tag = std::string(!sweep.coloured     ? ""
                                          : sweep.strips == 0 ? "_coloured"
                                                              : "_strips2") +
                              (sweep.focus > 0.0f ? "_focus" : "");
      for (const Result& r : {pile_case("pile_W" + w + tag, pile, spec, setup, sweep, dep.seconds),
                              silo_case("silo_W" + w + tag, pile, spec, setup, sweep, dep.seconds)}) {
        std::printf("%-24s %7zu %9.0f %7llu %8.3f %8.1f %9.4f %10.2e %14.4g %7d%s\n", r.name.c_str(),
                    r.grains, r.contacts, static_cast<unsigned long long>(r.steps), r.seconds, r.mean_sweeps,
                    r.cap_hit_fraction, r.max_interpenetration, r.grain_steps / r.seconds, r.threads,
                    r.cap_hit_fraction > 0.01 ? "  NOT CONVERGED (cap hit on > 1 % of steps)" : "");
        std::fflush(stdout);
        results.push_back(r);
      }
    }
  }
  nlohmann::json j;
  j["cases"] = nlohmann::json::array();
  for (const auto& r : results)
    j["cases"].push_back({{"name", r.name},
                          {"grains", r.grains},
                          {"contacts", r.contacts},
                          {"steps", r.steps},
                          {"seconds", r.seconds},
                          {"mean_sweeps", r.mean_sweeps},
                          {"grain_steps_per_s", r.grain_steps / r.seconds},
                          {"cap_hit_fraction", r.cap_hit_fraction},
                          {"max_interpenetration", r.max_interpenetration},
                          {"coloured", r.coloured},
                          {"strips", r.strips},
                          {"focus", r.focus},
                          {"tol", 1e-4},
                          {"dt", 1e-3},
                          {"preparation_seconds", r.prep_seconds},
                          {"parallel_min", setup.parallel_min},
                          {"threads", r.threads}});
  if (!args.write(j)) return 1;
  return 0;
}
