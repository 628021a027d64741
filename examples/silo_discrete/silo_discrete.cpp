// silo_discrete: the discrete reference silo, rigid disks by Contact Dynamics.
//
// A flat-bottomed 2D silo of width W, filled to H with polydisperse rigid disks (diameters
// uniform in [0.8, 1.2] d: (d_max - d_min)/d = 0.4 about the mean d) by deposition under
// gravity from a random loose state; Coulomb friction mu_c and Newton restitution e on
// grains and walls alike (smooth walls). At t = 0 an outlet of width L opens in the middle
// of the bottom; the grains fall out and are removed once their centres are 2 d below it.
// Units d = g = 1 (the grains' material density 1): lengths in d, times in sqrt(d/g).
// The module and the deposition protocol: docs/contact.md, granular/contact/silo.hpp.
//
// Expected: after a short start the silo empties at a constant rate (Beverloo: the rate
// depends on the outlet, not on the fill height), Qbar ~ C (L/d - k)^(3/2) in 2D; the
// flow stops when the heaps on both sides of the outlet reach their angle of repose, so a
// fraction of the grains stays (the evacuated fraction at T0 below 1). A small outlet
// (a few d) clogs: an arch spans it, the program says so (summary "clogged": true) instead
// of taking the stop for the end.
//
//   build/examples/silo_discrete [case.toml] [--set key=value] --out DIR [--W 90] [--H 90] [--L 14.0625]
//   [--end T]
//       [--seed 1] [--cache DIR] [--mu-c 0.5] [--e 0.5] [--dt 0.001] [--clog-time 20]
//       [--fields 1,10] [--field-window 1] [--threads N] [--set coloured=false] [--relax 1] [--cap 1000]
//       [--no-latch] [--focus 0] [--checkpoint-every T]
//   build/examples/silo_discrete --restart DIR/checkpoint.bin --out DIR2 [--end T] [--threads N]
//
// --checkpoint-every T: DIR/checkpoint.bin after the first step past each multiple of T
// (the System, the discharge's state and the outputs gathered so far, written beside and
// renamed); --restart continues it to the same bits as the run straight through, with the
// checkpoint's parameters (end, threads, out, cache and checkpoint_every may change).
// --set strips=N (2 by default): the coloured sweep in N vertical strips of grains, swept at
// once by the threads (granular/contact/solver.hpp, "Strips"); 0: one group of colours.
// --focus A (0, off, by default): between two convergence checks the sweeps go over the
// contacts beside those whose change at the check exceeded A times the mean (solver.hpp,
// "Focused sweeps"; the checks still sweep every contact); 0: every sweep over all. At
// A = 1, 32 % less time for the W = 30 d discharge on one thread and 31 % for the W = 90 d
// one on two, but the resting heaps beside the outlet sink faster: the W = 90 d discharge
// ended with an overlap of 1.22e-3 d, above the 1e-3 d asked (9.9e-4 d without;
// docs/silo_discrete.md), so a converged run keeps it off.
// --coloured (the default; `--set coloured=false` for the sequential sweep): coloured
// Gauss-Seidel sweeps (granular/contact/solver.hpp), parallel over each colour's contacts on
// --threads threads once there are Params::parallel_min of them (in strips:
// Params::strips_parallel_min); the same bits for any
// thread count, other bits than the sequential sweep, and faster on one thread too (each
// sweep streams through the contacts in colour order: 22.4 s against 28.3 s for the W = 30
// d discharge). The deposition sweeps sequentially either way. --relax: the
// Gauss-Seidel update over-relaxed (> 1) or damped (< 1), in (0, 2); the deposition keeps 1.
// --cap: the sweeps per step at most (the tolerance stays 1e-4): a converged discharge of a
// deep pile needs more than the default (docs/contact.md). --no-latch: a solve whose sweeps
// cycle goes on to the cap instead of latching its active contacts (solver.hpp, "Cycles").
// Before the outlet opens the settled pile is checked: the forces of the grains on the
// bottom and the walls, averaged over windows of 100 steps, must balance its weight to
// 1e-3 (exit 2 otherwise, as for a deposition that does not come to rest). With --cache
// DIR the settled pile is kept in DIR under a name made of W, H, seed, polydispersity,
// mu_c and dt, and a later run with the same values (another outlet, another e) starts
// from it. Discharge measures (MISSION.md): Qbar counted in bulk area (grain area over
// the initial packing fraction phi = grain area / (W H)) and in grain area, T0,
// evacuated fractions.
//
// Writes into DIR: discharge.csv (t, V_over_V0, rate, rate_grain_area, grains_in_silo,
// removed), summary.json (the measures, the costs, the resolved parameters),
// free_surfaces.csv (t_over_T0, t, x, h: the pile's top per 1 d column, at t/T0 = 0, 0.05,
// 0.1, 0.15, 0.25, ..., 0.65 and at the end), grains_*.csv (x, y, r, vx, vy, stripe: the
// band of initial height, H/10 each, at t/T0 = 0, 0.25, 0.5, 1 and at the end),
// fields_tT.csv (squares of 2 d: x, y, phi, u, v, p), fields_tT.h5 and .xmf (the same on
// a quadtree refined where the grains flow: contact/tree_fields.hpp), pressure7_tT.csv
// (squares of 7 d centred on the outlet axis: x, y, p, p_over_rho_g_H) and
// profiles_tT.csv (along S1: y = 10, S2: y = 40, H1: x = W/2; u, v normalised by their
// maxima, p by phi g H), all
// averaged over t +- --field-window (1) for each T of --fields, and perfs.tsv (a line per step of the
// discharge: its sweeps, residual, cap hit, latch, contacts, overlap). Pressures in rho_grain g d.
// Bad input: one line naming the parameter, exit 1, nothing written. A failed deposition,
// a pile out of balance or a broken run (overlaps above 1e-2 d, non-finite state, grains
// through the bottom beside the outlet): a message and exit 2.
#include "../case_file.hpp"

#include <granular/contact/coarse_grain.hpp>
#include <granular/contact/silo.hpp>
#include <granular/contact/tree_fields.hpp>
#include <granular/discharge.hpp>
#include <quadflow/io/snapshot.hpp>

#include <nlohmann/json.hpp>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace {

using namespace granular::contact;
constexpr double pi = 3.14159265358979323846;

struct Settings {
  double W = 90.0, H = 90.0, L = 14.0625;
  double end = 0.0; ///< 0: to 1.5 T0 (or empty, stopped, clogged)
  std::uint64_t seed = 1;
  double mu = 0.5, e = 0.5, dt = 1e-3, clog_time = 20.0;
  int threads = 1;
  bool coloured = true;  ///< coloured Gauss-Seidel sweeps, parallel over each colour
  bool no_latch = false; ///< let cycling solves run to the cap (SolverParams::latch_cycles off)
  int strips = 2;        ///< coloured sweeps in this many strips of grains (SolverParams::strips)
  double relax = 1.0;    ///< relaxation of each local update (SolverParams::relax)
  double focus = 0.0;    ///< focused sweeps between the checks (SolverParams::focus; 0: off)
  int cap = 1000;        ///< NLGS sweeps per step at most (SolverParams::max_sweeps)
  std::vector<double> fields = {1.0, 10.0};
  double field_window = 1.0;     ///< the fields averaged over [T - this, T + this]
  double checkpoint_every = 0.0; ///< simulated time between checkpoints (0: none)
  std::string out, cache;
};

/// What a continuation may set anew; every other parameter is the checkpoint's.
bool may_change_on_restart(const std::string& key) {
  return key == "end" || key == "threads" || key == "out" || key == "cache" || key == "checkpoint_every";
}

/// The first parameter whose resolved line differs between two resolved texts (empty: none)
/// among those a continuation keeps: its key, and its two lines.
std::string changed_parameter(const std::string& checkpoint, const std::string& now) {
  std::istringstream a(checkpoint), b(now);
  for (std::string la, lb; std::getline(a, la) && std::getline(b, lb);) {
    const std::string key = la.substr(0, la.find(' '));
    if (la != lb && !may_change_on_restart(key)) return lb + " (the checkpoint's: " + la + ")";
  }
  return "";
}

/// The pile's top per column of 1 d: the highest y + r of the grains with centres in the
/// silo (y >= 0) and in the column (0 where there is none).
std::vector<double> free_surface(const System& s, double W) {
  const auto n = static_cast<std::size_t>(std::ceil(W - 1e-9));
  std::vector<double> h(n, 0.0);
  const Disks& d = s.disks();
  for (std::size_t k = 0; k < d.size(); ++k) {
    if (d.y[k] < 0.0) continue;
    const auto c = std::min(n - 1, static_cast<std::size_t>(std::max(0.0, d.x[k])));
    h[c] = std::max(h[c], d.y[k] + d.r[k]);
  }
  return h;
}

/// A grain as a snapshot keeps it.
struct Dot {
  float x, y, r, vx, vy;
  std::uint32_t id;
};

std::vector<Dot> dots(const System& s) {
  const Disks& d = s.disks();
  std::vector<Dot> out(d.size());
  for (std::size_t k = 0; k < d.size(); ++k)
    out[k] = {static_cast<float>(d.x[k]),  static_cast<float>(d.y[k]),  static_cast<float>(d.r[k]),
              static_cast<float>(d.vx[k]), static_cast<float>(d.vy[k]), d.id[k]};
  return out;
}

/// The quadtree of the fields: one root box W wide (root cells of W / 8, blocks of 8), as
/// many boxes up as reach `top`, its finest cells W / 2^L the largest not above 2 d (1.41 d
/// at W = 90: the continuum silo's cells at maxlevel 6).
struct FieldTree {
  qf::Domain domain;
  int max_level;
};

/// The field tree's criterion: the wavelet detail of u and v, in sqrt(g d). The outflow
/// reaches a few sqrt(g d) over the outlet and the creeping bulk moves at about 1e-2: the
/// leaves are finest where the velocity's detail is a few percent of the outflow's.
constexpr double velocity_tolerance = 0.05;

FieldTree field_tree(double W, double top) {
  const int ny = std::max(1, static_cast<int>(std::ceil(top / W)));
  const int level = std::max(3, static_cast<int>(std::ceil(std::log2(W / 2.0) - 1e-12)));
  return {qf::Domain{0.0, 0.0, W, 1, ny}, level};
}

/// The fields of one instant: a 2 d grid from x = 0, a 7 d grid centred on x = W/2 and the
/// finest cells of the field tree, sampled every 10 steps over [T - w, T + w] (w the
/// field_window, 1 by default).
struct FieldWindow {
  double T;
  CoarseGrainer fine, coarse, tree;
  FieldTree layout;
};

FieldWindow make_window(double T, double W, double top) {
  const int ny2 = static_cast<int>(std::ceil(top / 2.0)), nx2 = static_cast<int>(std::ceil(W / 2.0));
  const double x7 = W / 2 - 3.5 - 7.0 * std::ceil((W / 2 - 3.5) / 7.0);
  const int nx7 = static_cast<int>(std::ceil((W - x7) / 7.0)), ny7 = static_cast<int>(std::ceil(top / 7.0));
  const FieldTree layout = field_tree(W, top);
  return {T, CoarseGrainer(0.0, 0.0, 2.0, nx2, ny2, 0.0, W, 0.0),
          CoarseGrainer(x7, 0.0, 7.0, nx7, ny7, 0.0, W, 0.0),
          granular::contact::finest_cell_grainer(layout.domain, layout.max_level, 0.0, W, 0.0), layout};
}

std::string fmt_time(double T) {
  std::ostringstream o;
  o << T;
  return o.str();
}

int fail(const std::string& what) {
  std::fprintf(stderr, "silo_discrete: %s\n", what.c_str());
  return 2;
}

/// The checkpoint file's first bytes (then the resolved parameters, the opening's figures,
/// the System, the discharge's state and the outputs gathered so far).
constexpr char checkpoint_magic[8] = {'Q', 'F', 'D', 'S', 'I', 'L', 'O', '1'};

/// What was known when the outlet opened: the summary's figures of the pile.
struct Opening {
  double phi = 0.0, top_centre = 0.0;
  bool cache_hit = false;
  std::string cache_file;
  std::size_t deposited = 0;
  std::uint64_t deposition_steps = 0;
  double deposition_time = 0.0, deposition_energy = 0.0, deposition_overlap = 0.0, deposition_seconds = 0.0;
  BalanceStats balance;
  std::vector<int> stripe; ///< per grain id: the band of initial height, H/10 each
};

/// One line of perfs.tsv: a step's solver figures.
struct StepRow {
  double t;
  ContactStats stats;
  std::size_t grains;
};

/// What the discharge's observer gathers as the run goes.
struct Outputs {
  std::vector<std::pair<double, std::vector<double>>> surfaces; ///< the free surface every 0.25
  std::vector<std::pair<double, std::vector<Dot>>> snapshots;   ///< the grains every time unit
  std::vector<FieldWindow> windows;                             ///< the fields being averaged
  std::vector<StepRow> perfs;
  long step = 0;           ///< the discharge's steps so far
  double progress_t = 0.0; ///< the time of the next progress line
};

void write_opening(StateWriter& w, const Opening& o) {
  w.put(o.phi), w.put(o.top_centre), w.put(o.cache_hit), w.put(o.cache_file);
  w.put(o.deposited), w.put(o.deposition_steps), w.put(o.deposition_time), w.put(o.deposition_energy);
  w.put(o.deposition_overlap), w.put(o.deposition_seconds), w.put(o.balance), w.put(o.stripe);
}

void read_opening(StateReader& r, Opening& o) {
  r.get(o.phi), r.get(o.top_centre), r.get(o.cache_hit), r.get(o.cache_file);
  r.get(o.deposited), r.get(o.deposition_steps), r.get(o.deposition_time), r.get(o.deposition_energy);
  r.get(o.deposition_overlap), r.get(o.deposition_seconds), r.get(o.balance), r.get(o.stripe);
}

template <class T>
void write_series(StateWriter& w, const std::vector<std::pair<double, std::vector<T>>>& v) {
  w.put(static_cast<std::uint64_t>(v.size()));
  for (const auto& [t, values] : v) w.put(t), w.put(values);
}

template <class T> void read_series(StateReader& r, std::vector<std::pair<double, std::vector<T>>>& v) {
  v.resize(static_cast<std::size_t>(std::min(r.get<std::uint64_t>(), StateReader::max_length)));
  for (auto& [t, values] : v) r.get(t), r.get(values);
}

void write_outputs(StateWriter& w, const Outputs& o) {
  write_series(w, o.surfaces);
  write_series(w, o.snapshots);
  w.put(static_cast<std::uint64_t>(o.windows.size()));
  for (const FieldWindow& f : o.windows) w.put(f.T), f.fine.save(w), f.coarse.save(w), f.tree.save(w);
  w.put(o.perfs), w.put(o.step), w.put(o.progress_t);
}

/// into outputs whose windows are made for the run's --fields
void read_outputs(StateReader& r, Outputs& o) {
  read_series(r, o.surfaces);
  read_series(r, o.snapshots);
  if (r.get<std::uint64_t>() != o.windows.size()) throw std::runtime_error("fields of another run");
  for (FieldWindow& f : o.windows) {
    if (r.get<double>() != f.T) throw std::runtime_error("fields of another run");
    f.fine.restore(r), f.coarse.restore(r), f.tree.restore(r);
  }
  r.get(o.perfs), r.get(o.step), r.get(o.progress_t);
  if (o.surfaces.empty() || o.snapshots.empty()) throw std::runtime_error("no outputs of the opening");
}

/// The checkpoint: written beside and renamed, so the last good one stays whole.
bool write_checkpoint(const std::string& path, const std::string& parameters, const Opening& open,
                      const System& sys, const DischargeState& state, const Outputs& kept) {
  const std::string part = path + ".part";
  {
    std::ofstream f(part, std::ios::binary | std::ios::trunc);
    f.write(checkpoint_magic, sizeof checkpoint_magic);
    StateWriter w(f);
    w.put(parameters);
    write_opening(w, open);
    sys.save(w);
    state.save(w);
    write_outputs(w, kept);
    if (!f) return false;
  }
  return std::rename(part.c_str(), path.c_str()) == 0;
}

} // namespace

int main(int argc, char** argv) {
  Settings s;
  double seed = static_cast<double>(s.seed);
  case_file::Parameters parameters("silo_discrete");
  const case_file::Range size{5.0, 1000.0, false, false, "a number of grain diameters in [5, 1000]"};
  const case_file::Range time{0.0, 1e4, true, false, "a time in (0, 10000] sqrt(d/g)"};
  parameters.number("W", s.W, size);
  parameters.number("H", s.H, size);
  parameters.number("L", s.L, {0.0, 1000.0, true, false, "a number of grain diameters in (0, W)"});
  // 0 is the default's value (to 1.5 T0), so that a checkpoint's parameters read back
  parameters.number("end", s.end, {0.0, 1e4, false, false, "a time in [0, 10000] sqrt(d/g) (0: to 1.5 T0)"});
  parameters.number("seed", seed, {0.0, 4e9, false, false, "a whole number in [0, 4e9]"});
  parameters.number("mu_c", s.mu, {0.0, 10.0, false, false, "a friction coefficient in [0, 10]"});
  parameters.number("e", s.e, {0.0, 1.0, false, false, "a restitution coefficient in [0, 1]"});
  parameters.number("dt", s.dt, {0.0, 1e-2, true, false, "a time step in (0, 0.01] sqrt(d/g)"});
  parameters.number("clog_time", s.clog_time, time);
  parameters.whole("threads", s.threads, {1.0, 1024.0, false, false, "a whole number in [1, 1024]"});
  parameters.toggle("coloured", s.coloured);
  parameters.toggle("no_latch", s.no_latch);
  parameters.whole("strips", s.strips,
                   {0.0, 8.0, false, false, "a whole number of strips in [0, 8] (0: none)"});
  parameters.number("relax", s.relax, {0.0, 2.0, true, true, "a relaxation factor in (0, 2)"});
  parameters.number("focus", s.focus,
                    {0.0, 1000.0, false, false, "0 (off) or a factor of the mean change in (0, 1000]"});
  parameters.whole("cap", s.cap, {1.0, 1e7, false, false, "a whole number of sweeps in [1, 1e7]"});
  parameters.times("fields", s.fields);
  parameters.number("field_window", s.field_window,
                    {0.0, 1e3, true, false, "a half-width in (0, 1000] sqrt(d/g)"});
  parameters.number("checkpoint_every", s.checkpoint_every,
                    {0.0, 1e4, false, false, "a time in [0, 10000] sqrt(d/g) (0: none)"});
  parameters.text("out", s.out);
  parameters.text("cache", s.cache);
  // --restart FILE: the checkpoint's parameters first, then the case file, --set and flags
  std::string restart, checkpoint_parameters;
  std::ifstream checkpoint;
  std::vector<char*> args(argv, argv + argc);
  if (!cli::take_option("silo_discrete", args, "--restart", restart, "a checkpoint file")) return 1;
  if (!restart.empty()) {
    checkpoint.open(restart, std::ios::binary);
    char magic[sizeof checkpoint_magic] = {};
    checkpoint.read(magic, sizeof magic);
    if (!checkpoint || std::memcmp(magic, checkpoint_magic, sizeof magic) != 0) {
      std::fprintf(stderr, "silo_discrete: --restart %s: not a checkpoint of silo_discrete\n",
                   restart.c_str());
      return 1;
    }
    try {
      StateReader in(checkpoint);
      in.get(checkpoint_parameters);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "silo_discrete: --restart %s: cannot read the checkpoint (%s)\n", restart.c_str(),
                   e.what());
      return 1;
    }
    if (!parameters.read_text(checkpoint_parameters, restart)) return 1;
  }
  if (const auto code = parameters.exit_code(static_cast<int>(args.size()), args.data())) return *code;
  if (!restart.empty())
    if (const std::string changed = changed_parameter(checkpoint_parameters, parameters.resolved_text());
        !changed.empty()) {
      std::fprintf(stderr,
                   "silo_discrete: --restart %s: %s: a continuation keeps the run's parameters (only end, "
                   "threads, out, cache and checkpoint_every may change)\n",
                   restart.c_str(), changed.c_str());
      return 1;
    }
  if (seed != std::floor(seed)) {
    std::fprintf(stderr, "silo_discrete: seed = %g: must be a whole number in [0, 4e9] (set by %s)\n", seed,
                 parameters.origin("seed").c_str());
    return 1;
  }
  s.seed = static_cast<std::uint64_t>(seed);
  for (const double t : s.fields)
    if (t > 1e4) {
      std::fprintf(stderr, "silo_discrete: fields: %g: must be times in [0, 10000]\n", t);
      return 1;
    }
  if (s.out.empty()) {
    std::fprintf(stderr, "silo_discrete: --out DIR is required\n");
    return 1;
  }
  if (!(s.L < s.W - 2.0)) {
    std::fprintf(stderr, "silo_discrete: --L %g: must be below W - 2 = %g (a bottom on both sides)\n", s.L,
                 s.W - 2.0);
    return 1;
  }
  // the run's state: made at the opening, or the checkpoint's
  PileSpec spec;
  spec.W = s.W, spec.H = s.H, spec.seed = s.seed, spec.mu = s.mu, spec.dt = s.dt;
  Opening open;
  System sys;
  DischargeState discharge_state;
  Outputs kept; // what the observer keeps
  for (double T : s.fields) kept.windows.push_back(make_window(T, s.W, s.H + 2.0));
  auto& surfaces = kept.surfaces;
  auto& snapshots = kept.snapshots;
  auto& windows = kept.windows;
  auto& perfs = kept.perfs;
  long& step = kept.step;
  double& progress_t = kept.progress_t;
  if (!restart.empty()) try {
      StateReader in(checkpoint);
      read_opening(in, open);
      sys = System::load(in);
      discharge_state = DischargeState::load(in);
      read_outputs(in, kept);
      if (open.stripe.empty() || sys.disks().size() > open.stripe.size())
        throw std::runtime_error("an inconsistent opening");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "silo_discrete: --restart %s: cannot read the checkpoint (%s)\n", restart.c_str(),
                   e.what());
      return 1;
    }
  if (!cli::make_directory("silo_discrete", "--out", s.out)) return 1;
  if (!s.cache.empty() && !cli::make_directory("silo_discrete", "--cache", s.cache)) return 1;
  omp_set_num_threads(s.threads);

  if (restart.empty()) {
    // the pile: from the cache, or deposited (and cached)
    const std::string cache_file = s.cache.empty() ? "" : s.cache + "/" + pile_cache_name(spec);
    std::optional<Pile> pile = cache_file.empty() ? std::nullopt : read_pile(cache_file, spec);
    open.cache_file = cache_file;
    open.cache_hit = pile.has_value();
    DepositionStats dep;
    if (!pile) {
      DepositionControl control;
      control.progress = [](const char* phase, double t, std::size_t n, double ke) {
        std::fprintf(stderr, "\rdeposition: %-6s t %7.1f  grains %6zu  kinetic energy per grain %.2e   ",
                     phase, t, n, ke);
      };
      pile = deposit_pile(spec, control, &dep);
      std::fprintf(stderr, "\n");
      if (!dep.settled) return fail("the deposition failed: " + dep.failure);
      if (!cache_file.empty() && !write_pile(cache_file, spec, *pile))
        std::fprintf(stderr, "silo_discrete: warning: cannot write the cache file %s\n", cache_file.c_str());
    }
    if (!open.cache_hit) {
      open.deposited = dep.deposited, open.deposition_steps = dep.steps, open.deposition_time = dep.time;
      open.deposition_energy = dep.kinetic_energy, open.deposition_overlap = dep.max_interpenetration;
      open.deposition_seconds = dep.seconds;
    }
    open.phi = pile->packing_fraction();
    for (const Grain& g : pile->grains) open.top_centre = std::max(open.top_centre, g.y);

    Params p = silo_params(spec, s.e);
    p.solver.coloured = s.coloured;
    p.solver.latch_cycles = !s.no_latch;
    p.solver.relax = s.relax;
    p.solver.focus = static_cast<float>(s.focus);
    p.solver.max_sweeps = s.cap;
    p.solver.strips = s.strips;
    sys = load_pile(*pile, p);

    // the settled pile carries its weight on the walls (with the run's law and solver)
    const BalanceStats balance = open.balance = static_balance(sys, 4, 100);
    std::fprintf(stderr, "static balance: %.2e (windows of 100 steps), %.2e per step, largest speed %.1e\n",
                 balance.max_error, balance.max_step_error, balance.max_speed);
    if (!(balance.max_error <= 1e-3))
      return fail("the settled pile is not in balance: the walls carry its weight to " +
                  std::to_string(balance.max_error) + " > 1e-3 (not settled, or the solver not converged)");

    // stripes: the band of initial height, H/10 each
    open.stripe.resize(pile->grains.size());
    for (std::size_t k = 0; k < pile->grains.size(); ++k)
      open.stripe[k] = std::clamp(static_cast<int>(std::floor(10.0 * pile->grains[k].y / s.H)), 0, 9);

    open_outlet(sys, s.W, s.L);
    surfaces.push_back({0.0, free_surface(sys, s.W)});
    snapshots.push_back({0.0, dots(sys)});
  }
  const double phi = open.phi;
  const std::vector<int>& stripe = open.stripe;
  const Params& p = sys.params();
  DischargeSpec ds;
  ds.L = s.L, ds.end = s.end, ds.clog_time = s.clog_time;

  const double surface_every = 0.25, snapshot_every = 1.0;
  const long surface_steps = std::lround(surface_every / s.dt),
             snapshot_steps = std::lround(snapshot_every / s.dt);
  bool broken = false;
  std::string broken_why;
  const auto t_start = std::chrono::steady_clock::now();
  auto observe = [&](const System& st, double t) {
    ++step;
    perfs.push_back({t, st.last_stats(), st.disks().size()});
    if (step % surface_steps == 0) surfaces.push_back({t, free_surface(st, s.W)});
    if (step % snapshot_steps == 0) snapshots.push_back({t, dots(st)});
    if (step % 10 == 0)
      for (FieldWindow& w : windows)
        if (std::abs(t - w.T) <= s.field_window + 1e-9) w.fine.add(st), w.coarse.add(st), w.tree.add(st);
    if (t >= progress_t) {
      progress_t += 1.0;
      double a = 0.0;
      std::size_t in = 0;
      for (std::size_t k = 0; k < st.disks().size(); ++k)
        if (st.disks().y[k] >= 0.0) a += pi * st.disks().r[k] * st.disks().r[k], ++in;
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      std::fprintf(stderr, "\rdischarge: t %7.1f  V/V0 %.3f  grains in the silo %6zu  %.0f s   ", t,
                   a / (phi * s.W * s.H), in, secs);
      for (std::size_t k = 0; k < st.disks().size(); ++k)
        if (!std::isfinite(st.disks().x[k]) || !std::isfinite(st.disks().y[k])) {
          broken = true;
          broken_why = "a grain's position is not finite";
        }
    }
  };
  // checkpoints: after the first step past each multiple of checkpoint_every
  double next_checkpoint = std::numeric_limits<double>::infinity();
  if (s.checkpoint_every > 0)
    next_checkpoint =
        s.checkpoint_every * (std::floor((sys.time() - discharge_state.t_open) / s.checkpoint_every) + 1);
  const std::string checkpoint_file = s.out + "/checkpoint.bin";
  auto after_step = [&](const System& st, const DischargeState& ds_now) {
    const double t = st.time() - ds_now.t_open;
    if (!(t >= next_checkpoint - 0.5 * s.dt)) return;
    while (next_checkpoint <= t + 0.5 * s.dt) next_checkpoint += s.checkpoint_every;
    if (!write_checkpoint(checkpoint_file, parameters.resolved_text(), open, st, ds_now, kept))
      std::fprintf(stderr, "\nsilo_discrete: warning: cannot write the checkpoint %s\n",
                   checkpoint_file.c_str());
  };
  const DischargeRun run = discharge(sys, s.W, ds, observe, &discharge_state, after_step);
  std::fprintf(stderr, "\n");
  if (broken) return fail("the run failed: " + broken_why);
  if (run.end_reason == "escaped") {
    char why[160];
    std::snprintf(
        why, sizeof why,
        "the run failed: %zu grains went through the bottom in step %llu (t = %.3f): the contact solve "
        "diverged (a --relax too large?)",
        run.escaped, static_cast<unsigned long long>(run.steps), static_cast<double>(run.steps) * s.dt);
    return fail(why);
  }
  if (run.max_interpenetration > 1e-2)
    return fail("the run failed: interpenetration " + std::to_string(run.max_interpenetration) +
                " d > 1e-2 d");

  // measures: V/V0 is the same in grain and bulk area; rates in bulk area (V0 = W H)
  std::vector<double> v(run.t.size());
  for (std::size_t k = 0; k < v.size(); ++k) v[k] = run.area[k] / run.V0;
  const double V0_bulk = run.V0 / phi;
  const granular::DischargeMeasures m = granular::measure_discharge(run.t, v, V0_bulk);
  const bool has_T0 = std::isfinite(m.T0) && !(run.clogged && m.T0 > run.t_last_outflow);
  const double T0 = has_T0 ? m.T0 : granular::DischargeMeasures::nan;

  // discharge.csv: the rate centred over 1 time unit
  {
    std::ofstream f(s.out + "/discharge.csv");
    f << "t,V_over_V0,rate,rate_grain_area,grains_in_silo,removed\n";
    for (std::size_t k = 0; k < run.t.size(); ++k) {
      const double t = run.t[k];
      const double ta = std::max(run.t.front(), t - 0.5), tb = std::min(run.t.back(), t + 0.5);
      const double rate =
          tb > ta ? (granular::interpolate(run.t, v, ta) - granular::interpolate(run.t, v, tb)) / (tb - ta)
                  : 0.0;
      f << t << "," << v[k] << "," << rate * V0_bulk << "," << rate * run.V0 << "," << run.in_silo[k] << ","
        << run.removed[k] << "\n";
    }
    if (!f) return fail("cannot write into " + s.out);
  }

  // perfs.tsv: which steps cost what (the steps that reach the cap among them)
  {
    std::ofstream f(s.out + "/perfs.tsv");
    f << "step\tt\tsweeps\tresidual\tcap_hit\tlatched\tcontacts\tactive\tmax_overlap\trebuilt\tgrains\n";
    for (std::size_t k = 0; k < perfs.size(); ++k) {
      const StepRow& r = perfs[k];
      f << k + 1 << "\t" << r.t << "\t" << r.stats.sweeps << "\t" << r.stats.residual << "\t"
        << r.stats.cap_hit << "\t" << r.stats.latched << "\t" << r.stats.contacts << "\t" << r.stats.active
        << "\t" << r.stats.max_interpenetration << "\t" << r.stats.rebuilt << "\t" << r.grains << "\n";
    }
    if (!f) return fail("cannot write into " + s.out);
  }

  // instants relative to T0 (or to the run's end when there is no T0)
  const double scale = has_T0 ? T0 : run.t_end;
  auto nearest = [](const auto& series, double t) {
    std::size_t best = 0;
    for (std::size_t k = 0; k < series.size(); ++k)
      if (std::abs(series[k].first - t) < std::abs(series[best].first - t)) best = k;
    return best;
  };
  {
    std::ofstream f(s.out + "/free_surfaces.csv");
    f << "t_over_T0,t,x,h\n";
    std::vector<double> fractions = {0, 0.05, 0.1, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65};
    std::vector<std::size_t> picked;
    for (double q : fractions) picked.push_back(nearest(surfaces, q * scale));
    picked.push_back(surfaces.size() - 1);
    for (std::size_t k : picked) {
      const auto& [t, h] = surfaces[k];
      for (std::size_t c = 0; c < h.size(); ++c)
        f << (has_T0 ? t / T0 : granular::DischargeMeasures::nan) << "," << t << "," << c + 0.5 << "," << h[c]
          << "\n";
    }
    if (!f) return fail("cannot write into " + s.out);
  }
  nlohmann::json snap_list = nlohmann::json::array();
  {
    std::vector<std::pair<std::string, std::size_t>> picked;
    for (double q : {0.0, 0.25, 0.5, 1.0}) {
      std::ostringstream name;
      name << "grains_" << (has_T0 ? "tT0_" : "tend_") << q << ".csv";
      picked.push_back({name.str(), nearest(snapshots, q * scale)});
    }
    picked.push_back({"grains_end.csv", snapshots.size() - 1});
    for (const auto& [name, k] : picked) {
      std::ofstream f(s.out + "/" + name);
      f << "x,y,r,vx,vy,stripe\n";
      for (const Dot& g : snapshots[k].second)
        f << g.x << "," << g.y << "," << g.r << "," << g.vx << "," << g.vy << "," << stripe[g.id] << "\n";
      if (!f) return fail("cannot write into " + s.out);
      const double t = snapshots[k].first;
      snap_list.push_back(
          {{"file", name}, {"t", t}, {"t_over_T0", has_T0 ? t / T0 : granular::DischargeMeasures::nan}});
    }
  }
  nlohmann::json field_list = nlohmann::json::array();
  for (const FieldWindow& w : windows) {
    if (w.fine.samples() == 0) continue;
    const std::string tag = fmt_time(w.T);
    const auto fine = w.fine.cells(), coarse = w.coarse.cells();
    const double rho_g_H = phi * s.H; // the bulk's hydrostatic pressure at the bottom
    {
      std::ofstream f(s.out + "/fields_t" + tag + ".csv");
      f << "x,y,phi,u,v,p,p_contact,p_kinetic\n";
      for (const CoarseCell& c : fine)
        f << c.x << "," << c.y << "," << c.phi << "," << c.u << "," << c.v << "," << c.p() << ","
          << c.p_contact() << "," << c.p_kinetic() << "\n";
      if (!f) return fail("cannot write into " + s.out);
    }
    {
      std::ofstream f(s.out + "/pressure7_t" + tag + ".csv");
      f << "x,y,p,p_over_rho_g_H,p_contact,p_kinetic\n";
      for (const CoarseCell& c : coarse)
        f << c.x << "," << c.y << "," << c.p() << "," << c.p() / rho_g_H << "," << c.p_contact() << ","
          << c.p_kinetic() << "\n";
      if (!f) return fail("cannot write into " + s.out);
    }
    {
      // profiles: u, v from the 2 d squares, p from the 7 d squares, bilinear
      auto at = [&](const std::vector<CoarseCell>& cells, const CoarseGrainer& g, double x, double y,
                    auto pick) {
        return sample_field(cells, g.nx(), g.ny(), g.x0(), g.y0(), g.cell(), x, y, pick);
      };
      std::ofstream f(s.out + "/profiles_t" + tag + ".csv");
      f << "line,s,x,y,u,v,p,u_norm,v_norm,p_over_rho_g_H\n";
      struct Line {
        const char* name;
        bool vertical;
        double at;
      };
      for (const Line& line : {Line{"S1", false, 10.0}, Line{"S2", false, 40.0}, Line{"H1", true, s.W / 2}}) {
        if (!line.vertical && line.at > s.H) continue;
        const double length = line.vertical ? s.H : s.W;
        double umax = 0.0, vmax = 0.0;
        std::vector<std::array<double, 6>> pts; // s, x, y, u, v, p
        for (double q = 0.5; q < length; q += 1.0) {
          const double x = line.vertical ? line.at : q, y = line.vertical ? q : line.at;
          const double u = at(fine, w.fine, x, y, [](const CoarseCell& c) { return c.u; });
          const double vv = at(fine, w.fine, x, y, [](const CoarseCell& c) { return c.v; });
          const double pp = at(coarse, w.coarse, x, y, [](const CoarseCell& c) { return c.p(); });
          umax = std::max(umax, std::abs(u)), vmax = std::max(vmax, std::abs(vv));
          pts.push_back({q, x, y, u, vv, pp});
        }
        for (const auto& r : pts)
          f << line.name << "," << r[0] << "," << r[1] << "," << r[2] << "," << r[3] << "," << r[4] << ","
            << r[5] << "," << (umax > 0 ? r[3] / umax : 0.0) << "," << (vmax > 0 ? r[4] / vmax : 0.0) << ","
            << r[5] / rho_g_H << "\n";
      }
      if (!f) return fail("cannot write into " + s.out);
    }
    // the quadtree: refined where the grains flow (velocity_tolerance), HDF5 + XDMF as the
    // continuum's snapshots
    const FieldTree& layout = w.layout;
    qf::Tree tree(layout.domain, qf::TreeOptions{8, layout.max_level});
    const auto tree_fields = granular::contact::add_grain_fields(tree);
    const auto adapted = granular::contact::coarse_grain_onto(tree, tree_fields, w.tree, velocity_tolerance);
    qf::State state;
    state.set("t", w.T);
    state.set("window", std::vector<double>{w.T - s.field_window, w.T + s.field_window});
    state.set("samples", static_cast<std::int64_t>(w.tree.samples()));
    state.set("velocity_tolerance", velocity_tolerance);
    try {
      qf::write_snapshot(s.out + "/fields_t" + tag + ".h5", tree, state);
    } catch (const std::exception& e) {
      return fail(e.what());
    }
    field_list.push_back({{"t", w.T},
                          {"window", {w.T - s.field_window, w.T + s.field_window}},
                          {"samples", w.fine.samples()},
                          {"tree_leaf_cells", tree.leaf_cells()},
                          {"tree_finest_cell", layout.domain.box / (1 << layout.max_level)},
                          {"tree_adapted", adapted.converged}});
  }

  const double nan = granular::DischargeMeasures::nan;
  double mean_surface0 = 0.0;
  for (double h : surfaces.front().second)
    mean_surface0 += h / static_cast<double>(surfaces.front().second.size());
  nlohmann::json summary = {{"qbar", m.qbar},
                            {"qbar_partial", m.partial},
                            {"qbar_first_half", m.qbar_first_half},
                            {"qbar_second_half", m.qbar_second_half},
                            {"qbar_window", {m.window_start, m.window_end}},
                            {"T0", T0},
                            {"evacuated_fraction", has_T0 ? m.evacuated_fraction : nan},
                            {"evacuated_fraction_end", m.evacuated_fraction_end},
                            {"qbar_grain_area", m.qbar * phi},
                            {"qbar_grain_area_first_half", m.qbar_first_half * phi},
                            {"qbar_grain_area_second_half", m.qbar_second_half * phi},
                            {"packing_fraction", phi},
                            {"highest_centre_t0", open.top_centre},
                            {"mean_free_surface_t0", mean_surface0},
                            {"seconds", run.seconds},
                            {"deposition_seconds", open.cache_hit ? 0.0 : open.deposition_seconds},
                            {"steps", run.steps},
                            {"grain_steps_per_s", run.grain_steps / run.seconds},
                            {"mean_sweeps", run.mean_sweeps},
                            {"max_sweeps", run.max_sweeps},
                            {"cap_hit_fraction", run.cap_hit_fraction},
                            {"latched_fraction", run.latched_fraction},
                            {"max_interpenetration", run.max_interpenetration},
                            {"mean_contacts", run.mean_contacts},
                            {"grains", run.grains},
                            {"grains_removed", run.removed_total},
                            {"grains_in_domain_end", run.in_domain},
                            {"clogged", run.clogged},
                            {"end_reason", run.end_reason},
                            {"t_end", run.t_end},
                            {"t_last_outflow", run.t_last_outflow},
                            {"static_balance", open.balance.max_error},
                            {"static_balance_per_step", open.balance.max_step_error},
                            {"static_balance_max_speed", open.balance.max_speed},
                            {"units",
                             "lengths in d, times in sqrt(d/g), rates in d^2 per sqrt(d/g) (qbar: bulk area, "
                             "qbar_grain_area: the grains' own area), pressures in rho_grain g d"},
                            {"cache", {{"file", open.cache_file}, {"hit", open.cache_hit}}},
                            {"deposition",
                             {{"deposited", open.deposited},
                              {"steps", open.deposition_steps},
                              {"time", open.deposition_time},
                              {"kinetic_energy_per_grain", open.deposition_energy},
                              {"max_interpenetration", open.deposition_overlap},
                              {"from_cache", open.cache_hit}}},
                            {"restarted_from", restart.empty() ? nlohmann::json() : nlohmann::json(restart)},
                            {"snapshots", snap_list},
                            {"fields", field_list},
                            {"parameters",
                             {{"W", s.W},
                              {"H", s.H},
                              {"L", s.L},
                              {"end", s.end > 0 ? nlohmann::json(s.end) : nlohmann::json("1.5 T0")},
                              {"seed", s.seed},
                              {"mu_c", s.mu},
                              {"e", s.e},
                              {"dt", s.dt},
                              {"polydispersity", spec.polydispersity},
                              {"clog_time", s.clog_time},
                              {"removal_depth", ds.removal_depth},
                              {"alert", spec.alert},
                              {"tol", p.solver.tol},
                              {"check_every", p.solver.check_every},
                              {"max_sweeps", p.solver.max_sweeps},
                              {"theta", p.theta},
                              {"threads", s.threads},
                              {"coloured", s.coloured},
                              {"strips", s.coloured ? s.strips : 0},
                              {"latch_cycles", !s.no_latch},
                              {"relax", s.relax},
                              {"focus", s.coloured ? s.focus : 0.0},
                              {"fields", s.fields},
                              {"field_window", s.field_window}}}};
  std::ofstream f(s.out + "/summary.json");
  f << summary.dump(2) << "\n";
  if (!f) return fail("cannot write into " + s.out);
  std::printf(
      "W %g, H %g, L %g: %zu grains (phi %.4f), %s at t = %.1f; Qbar %.3f bulk (%.3f grain area)%s, "
      "halves %.3f / %.3f, T0 %.1f, evacuated %.3f (end %.3f); %llu steps in %.1f s (%.3g grain-steps/s), "
      "%.1f sweeps per step, cap hit on %.2f %%, latched on %.2f %%\n",
      s.W, s.H, s.L, run.grains, phi, run.end_reason.c_str(), run.t_end, m.qbar, m.qbar * phi,
      m.partial ? " (partial)" : "", m.qbar_first_half, m.qbar_second_half, T0,
      has_T0 ? m.evacuated_fraction : nan, m.evacuated_fraction_end,
      static_cast<unsigned long long>(run.steps), run.seconds, run.grain_steps / run.seconds, run.mean_sweeps,
      100 * run.cap_hit_fraction, 100 * run.latched_fraction);
  return 0;
}
