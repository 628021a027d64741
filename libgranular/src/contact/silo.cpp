// The discrete silo's pile: deposition, loading, opening, static balance, cache. See
// contact/silo.hpp.
#include "granular/contact/silo.hpp"
#include "granular/contact/detection.hpp"
#include "granular/discharge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>

namespace granular::contact {
namespace {

constexpr double pi = 3.14159265358979323846;

/// Kinetic energy per grain.
double energy_per_grain(const System& s) {
  return s.disks().size() > 0 ? s.kinetic_energy() / static_cast<double>(s.disks().size()) : 0.0;
}

/// Walls are counted down from 2^32 - 1 in the low word of their keys (detection.hpp).
bool is_wall_key(std::uint64_t key) { return (key & 0xffffffffu) >= 0xffff0000u; }

/// Settle at the current law until the kinetic energy per grain stays below `rest` for 50
/// steps in a row; false after `max_time`.
bool settle(System& s, const DepositionControl& c, const char* phase, DepositionStats* st) {
  const double h = s.params().dt;
  const auto max_steps = static_cast<long>(std::ceil(c.max_settle_time / h));
  const long report = std::max(1L, static_cast<long>(std::lround(1.0 / h)));
  const double keep = 1.0 - c.settle_damping * h;
  Disks& d = s.disks();
  int quiet = 0;
  for (long k = 0; k < max_steps; ++k) {
    const ContactStats cs = s.step();
    st->settle_sweeps += cs.sweeps;
    ++st->settle_steps;
    for (std::size_t i = 0; i < d.size(); ++i) d.vx[i] *= keep, d.vy[i] *= keep, d.omega[i] *= keep;
    ++st->steps;
    st->max_interpenetration = std::max(st->max_interpenetration, cs.max_interpenetration);
    st->settle_cap_hits += cs.cap_hit ? 1 : 0;
    const double e = energy_per_grain(s);
    quiet = e < c.rest_energy ? quiet + 1 : 0;
    if (c.progress && k % report == 0) c.progress(phase, s.time(), s.disks().size(), e);
    if (quiet >= 50) return true;
  }
  return false;
}

} // namespace

double Pile::grain_area() const {
  double a = 0.0;
  for (const Grain& g : grains) a += pi * g.r * g.r;
  return a;
}

Pile deposit_pile(const PileSpec& spec, const DepositionControl& c, DepositionStats* stats) {
  DepositionStats local;
  DepositionStats* st = stats ? stats : &local;
  *st = DepositionStats{};
  const auto start = std::chrono::steady_clock::now();
  const double W = spec.W, H = spec.H, poly = spec.polydispersity;
  const double d_max = 1.0 + poly / 2;

  // 1. the loose state
  const int per_row = std::max(1, static_cast<int>(std::floor(W / std::max(c.loose_cell, d_max + 1e-3))));
  const double ax = W / per_row, ay = std::max(c.loose_cell, d_max + 1e-3);
  const double mean_area = pi / 4 * (1 + poly * poly / 12);
  const auto n = static_cast<std::size_t>(std::ceil(c.overfill * 0.8 * W * H / mean_area));
  const double loose_top = std::ceil(static_cast<double>(n) / per_row) * ay;
  const double wall_top = loose_top + 5.0;

  Params p;
  p.dt = spec.dt;
  p.mu = spec.mu;
  p.e = 0.0;
  p.alert = spec.alert;
  p.solver.tol = c.loose_tol;
  p.solver.max_sweeps = c.loose_cap;
  System s(p);
  s.add_wall(Segment{0, 0, W, 0});
  s.add_wall(Segment{0, 0, 0, wall_top});
  s.add_wall(Segment{W, 0, W, wall_top});
  std::mt19937_64 rng(spec.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    const double d = 1.0 + poly * (U(rng) - 0.5), r = d / 2;
    const auto row = static_cast<double>(k / per_row), col = static_cast<double>(k % per_row);
    const double x = col * ax + r + U(rng) * (ax - d);
    const double y = row * ay + r + U(rng) * (ay - d);
    const auto id = s.add_disk(x, y, r, pi / 4 * d * d);
    s.disks().vx[s.index_of(id)] = 0.2 * (U(rng) - 0.5);
  }
  st->deposited = n;

  // 2. the damped fall
  const double v_terminal = 1.0 / std::max(c.damping, 1e-12);
  // the column collapses from loose_top to about the height of a pile of packing 0.8
  const double settled_top = static_cast<double>(n) * mean_area / (0.8 * W);
  const double fall_time = std::max(0.0, loose_top - settled_top) / v_terminal + 5.0;
  {
    const double h = p.dt;
    const auto steps = static_cast<long>(std::ceil(fall_time / h));
    const double keep = 1.0 - c.damping * h;
    const long report = std::max(1L, static_cast<long>(std::lround(1.0 / h)));
    Disks& d = s.disks();
    long sweeps = 0;
    for (long k = 0; k < steps; ++k) {
      sweeps += s.step().sweeps;
      ++st->steps;
      for (std::size_t i = 0; i < d.size(); ++i) d.vx[i] *= keep, d.vy[i] *= keep, d.omega[i] *= keep;
      if (c.progress && k % report == 0) c.progress("fall", s.time(), d.size(), energy_per_grain(s));
    }
    st->fall_steps = static_cast<std::uint64_t>(steps);
    st->fall_mean_sweeps = steps > 0 ? static_cast<double>(sweeps) / static_cast<double>(steps) : 0.0;
    st->fall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // 3. filled to H: the landed pile (still compacting) loses the grains above H
  double top = 0.0;
  for (std::size_t k = 0; k < s.disks().size(); ++k) top = std::max(top, s.disks().y[k]);
  bool ok = true;
  if (top < H) {
    ok = false;
    char buf[160];
    std::snprintf(buf, sizeof buf, "the deposited pile reaches only y = %.2f < H = %.2f", top, H);
    st->failure = buf;
  } else {
    s.remove_if([H](const Grain& g) { return g.y > H; });
  }

  // 4. settling at the silo's tolerance
  s.params().solver.tol = c.tol;
  s.params().solver.max_sweeps = c.cap;
  if (ok && !settle(s, c, "settle", st)) {
    ok = false;
    st->failure = "the pile did not come to rest within the settling time";
  }
  st->settled = ok;
  st->grains = s.disks().size();
  st->time = s.time();
  st->kinetic_energy = energy_per_grain(s);
  st->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return snapshot(s, W, H, wall_top);
}

Pile snapshot(const System& s, double W, double H, double wall_top) {
  Pile pile;
  pile.W = W, pile.H = H, pile.wall_top = wall_top;
  const Disks& d = s.disks();
  pile.grains.reserve(d.size());
  for (std::size_t k = 0; k < d.size(); ++k) pile.grains.push_back(d.grain(k));
  std::sort(pile.grains.begin(), pile.grains.end(),
            [](const Grain& a, const Grain& b) { return a.id < b.id; });
  // old id -> rank (ids ascend, so the map is monotone and keeps (smaller, larger) keys)
  std::vector<std::uint32_t> old_ids(pile.grains.size());
  for (std::size_t k = 0; k < pile.grains.size(); ++k) {
    old_ids[k] = pile.grains[k].id;
    pile.grains[k].id = static_cast<std::uint32_t>(k);
  }
  auto rank = [&](std::uint32_t id) {
    return static_cast<std::uint32_t>(std::lower_bound(old_ids.begin(), old_ids.end(), id) - old_ids.begin());
  };
  for (const KeyedImpulse& k : s.impulses()) {
    const auto hi = static_cast<std::uint32_t>(k.key >> 32),
               lo = static_cast<std::uint32_t>(k.key & 0xffffffffu);
    const std::uint64_t key =
        is_wall_key(k.key) ? wall_key(rank(hi), 0xffffffffu - lo) : contact_key(rank(hi), rank(lo));
    pile.impulses.push_back({key, k.pn, k.pt});
  }
  return pile;
}

Params silo_params(const PileSpec& spec, double e, const DepositionControl& control) {
  Params p;
  p.dt = spec.dt;
  p.mu = spec.mu;
  p.e = e;
  p.alert = spec.alert;
  p.solver.tol = control.tol;
  p.solver.max_sweeps = control.cap;
  return p;
}

System load_pile(const Pile& pile, const Params& p) {
  System s(p);
  s.add_wall(Segment{0, 0, pile.W, 0});
  s.add_wall(Segment{0, 0, 0, pile.wall_top});
  s.add_wall(Segment{pile.W, 0, pile.W, pile.wall_top});
  for (const Grain& g : pile.grains) {
    const auto id = s.add_disk(g.x, g.y, g.r, g.m);
    const std::size_t k = s.index_of(id);
    Disks& d = s.disks();
    d.phi[k] = g.phi, d.vx[k] = g.vx, d.vy[k] = g.vy, d.omega[k] = g.omega;
  }
  s.set_impulses(pile.impulses);
  return s;
}

void open_outlet(System& s, double W, double L) {
  const double xa = (W - L) / 2, xb = (W + L) / 2;
  std::vector<KeyedImpulse> imp = s.impulses();
  const std::uint32_t bottom = SiloWalls::bottom;
  std::vector<KeyedImpulse> kept;
  kept.reserve(imp.size());
  for (const KeyedImpulse& k : imp) {
    if (k.key != wall_key(static_cast<std::uint32_t>(k.key >> 32), bottom)) {
      kept.push_back(k);
      continue;
    }
    const auto id = static_cast<std::uint32_t>(k.key >> 32);
    const double x = s.disks().x[s.index_of(id)];
    if (x <= xa)
      kept.push_back(k);
    else if (x >= xb)
      kept.push_back({wall_key(id, static_cast<std::uint32_t>(SiloWalls::bottom_right)), k.pn, k.pt});
    // over the outlet: no support any more
  }
  s.set_wall(SiloWalls::bottom, Segment{0, 0, xa, 0});
  s.add_wall(Segment{xb, 0, W, 0});
  s.set_impulses(std::move(kept));
}

BalanceStats static_balance(System& s, int windows, int window_steps) {
  BalanceStats b;
  double weight = 0.0;
  const double g = std::hypot(s.params().gx, s.params().gy);
  for (std::size_t k = 0; k < s.disks().size(); ++k) weight += s.disks().m[k] * g;
  const double wx = weight * s.params().gx / g, wy = weight * s.params().gy / g;
  long sweeps = 0;
  for (int w = 0; w < windows; ++w) {
    double sx = 0.0, sy = 0.0;
    for (int n = 0; n < window_steps; ++n) {
      const ContactStats cs = s.step();
      sweeps += cs.sweeps;
      b.cap_hits += cs.cap_hit ? 1 : 0;
      b.max_interpenetration = std::max(b.max_interpenetration, cs.max_interpenetration);
      double fx = 0.0, fy = 0.0;
      for (std::size_t k = 0; k < s.walls().size(); ++k) {
        const Force f = s.wall_force(k);
        fx += f.fx, fy += f.fy;
      }
      // the grains push the walls with their weight: F = M g
      b.max_step_error = std::max(b.max_step_error, std::hypot(fx - wx, fy - wy) / weight);
      sx += fx, sy += fy;
    }
    const double err = std::hypot(sx / window_steps - wx, sy / window_steps - wy) / weight;
    b.max_error = std::max(b.max_error, err);
  }
  const Disks& d = s.disks();
  for (std::size_t k = 0; k < d.size(); ++k)
    b.max_speed = std::max(b.max_speed, std::hypot(d.vx[k], d.vy[k]));
  b.kinetic_energy = d.size() > 0 ? s.kinetic_energy() / static_cast<double>(d.size()) : 0.0;
  b.steps = windows * window_steps;
  b.mean_sweeps = b.steps > 0 ? static_cast<double>(sweeps) / b.steps : 0.0;
  return b;
}

DischargeRun discharge(System& s, double W, const DischargeSpec& spec,
                       const std::function<void(const System&, double)>& observe, DischargeState* state,
                       const std::function<void(const System&, const DischargeState&)>& after_step) {
  using clock = std::chrono::steady_clock;
  DischargeState own;
  DischargeState& st = state ? *state : own;
  DischargeRun& run = st.run;
  const Disks& d = s.disks();
  const double h = s.params().dt, xc = W / 2;
  auto sample = [&](double t) {
    double a = 0.0;
    std::size_t in = 0;
    for (std::size_t k = 0; k < d.size(); ++k)
      if (d.y[k] >= 0.0) a += pi * d.r[k] * d.r[k], ++in;
    if (!run.in_silo.empty() && in < run.in_silo.back()) run.t_last_outflow = t;
    run.t.push_back(t), run.area.push_back(a), run.in_silo.push_back(in),
        run.removed.push_back(run.removed_total);
  };
  if (!st.started) {
    st = DischargeState{};
    st.started = true;
    st.t_open = s.time();
    for (std::size_t k = 0; k < d.size(); ++k) st.r_max = std::max(st.r_max, d.r[k]);
    st.rebuilds_open = s.rebuilds();
    run.grains = d.size();
    sample(0.0);
    run.V0 = run.area.front();
    st.fraction = {1.0};
  }
  // a grain resting over the outlet farther than a diameter from its edges needs an arch
  const double span = std::max(spec.L / 2 - 2 * st.r_max, 0.0);
  const auto every = std::max(1L, static_cast<long>(std::lround(spec.sample_every / h)));
  const double seconds_before = run.seconds;
  double observer_seconds = 0.0;
  const auto start = clock::now();
  const auto elapsed = [&] {
    return seconds_before + std::chrono::duration<double>(clock::now() - start).count() - observer_seconds;
  };
  for (;;) {
    const ContactStats cs = s.step();
    run.grain_steps += static_cast<double>(d.size());
    st.sweeps += cs.sweeps, st.caps += cs.cap_hit ? 1 : 0, st.latches += cs.latched ? 1 : 0;
    st.contacts += static_cast<long>(cs.contacts);
    run.max_sweeps = std::max(run.max_sweeps, cs.sweeps);
    run.max_interpenetration = std::max(run.max_interpenetration, cs.max_interpenetration);
    // a grain below the bottom that did not fall through the outlet went through a wall:
    // the step failed (a diverged solve), and the run stops rather than count it as outflow
    std::size_t escaped = 0;
    run.removed_total += s.remove_if([&](const Grain& g) {
      if (!(g.y < -spec.removal_depth)) return false;
      escaped += std::abs(g.x - xc) > spec.L / 2 + 2 * st.r_max ? 1 : 0;
      return true;
    });
    const auto step = static_cast<long>(++run.steps);
    const double t = s.time() - st.t_open;
    if (escaped > 0) {
      run.escaped = escaped;
      run.end_reason = "escaped";
      break;
    }
    if (observe) {
      const auto o = clock::now();
      observe(s, t);
      observer_seconds += std::chrono::duration<double>(clock::now() - o).count();
    }
    if (step % every == 0) {
      sample(t);
      const double v = run.area.back() / run.V0;
      st.fraction.push_back(v);
      st.crossed = st.crossed || v < 0.4;
      if (st.crossed && st.T0 < 0.0) {
        const DischargeMeasures m = measure_discharge(run.t, st.fraction, 1.0);
        if (std::isfinite(m.T0)) st.T0 = m.T0;
      }
      if (run.in_silo.back() == 0) {
        run.end_reason = "empty";
        break;
      }
      if (t - run.t_last_outflow >= spec.clog_time) {
        bool arch = false;
        for (std::size_t k = 0; k < d.size() && !arch; ++k)
          arch = d.y[k] >= 0.0 && std::abs(d.x[k] - xc) < span;
        run.clogged = arch;
        run.end_reason = arch ? "clogged" : "stopped";
        break;
      }
      if (spec.end > 0.0 && t >= spec.end - 0.5 * h) {
        run.end_reason = "end time";
        break;
      }
      if (spec.end <= 0.0 && st.T0 > 0.0 && t >= spec.tail * st.T0 - 0.5 * h) {
        run.end_reason = "tail";
        break;
      }
      if (v < spec.stop_below) {
        run.end_reason = "stop below";
        break;
      }
      if (t >= spec.max_time) {
        run.end_reason = "max time";
        break;
      }
    }
    if (after_step) {
      const auto o = clock::now();
      run.seconds = elapsed();
      after_step(s, st);
      observer_seconds += std::chrono::duration<double>(clock::now() - o).count();
    }
  }
  run.seconds = elapsed();
  run.t_end = run.t.back();
  run.in_domain = d.size();
  run.rebuilds = s.rebuilds() - st.rebuilds_open;
  const auto steps = static_cast<double>(std::max<std::uint64_t>(run.steps, 1));
  run.mean_sweeps = static_cast<double>(st.sweeps) / steps;
  run.cap_hit_fraction = static_cast<double>(st.caps) / steps;
  run.latched_fraction = static_cast<double>(st.latches) / steps;
  run.mean_contacts = static_cast<double>(st.contacts) / steps;
  return run;
}

void DischargeState::save(StateWriter& w) const {
  w.put(run.t), w.put(run.area), w.put(run.in_silo), w.put(run.removed);
  w.put(run.V0), w.put(run.grains), w.put(run.removed_total), w.put(run.t_last_outflow);
  w.put(run.steps), w.put(run.seconds), w.put(run.grain_steps);
  w.put(run.max_sweeps), w.put(run.max_interpenetration);
  w.put(fraction), w.put(t_open), w.put(r_max), w.put(rebuilds_open);
  w.put(sweeps), w.put(caps), w.put(latches), w.put(contacts);
  w.put(T0), w.put(crossed), w.put(started);
}

DischargeState DischargeState::load(StateReader& r) {
  DischargeState st;
  DischargeRun& run = st.run;
  r.get(run.t), r.get(run.area), r.get(run.in_silo), r.get(run.removed);
  r.get(run.V0), r.get(run.grains), r.get(run.removed_total), r.get(run.t_last_outflow);
  r.get(run.steps), r.get(run.seconds), r.get(run.grain_steps);
  r.get(run.max_sweeps), r.get(run.max_interpenetration);
  r.get(st.fraction), r.get(st.t_open), r.get(st.r_max), r.get(st.rebuilds_open);
  r.get(st.sweeps), r.get(st.caps), r.get(st.latches), r.get(st.contacts);
  r.get(st.T0), r.get(st.crossed), r.get(st.started);
  const std::size_t n = run.t.size();
  if (!st.started || n == 0 || run.area.size() != n || run.in_silo.size() != n || run.removed.size() != n ||
      st.fraction.size() != n)
    throw std::runtime_error("an inconsistent discharge state");
  return st;
}

std::string pile_cache_name(const PileSpec& sp) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "pile_W%g_H%g_p%g_seed%llu_mu%g_dt%g_alert%g.bin", sp.W, sp.H,
                sp.polydispersity, static_cast<unsigned long long>(sp.seed), sp.mu, sp.dt, sp.alert);
  return buf;
}

namespace {
constexpr char magic[8] = {'Q', 'F', 'P', 'I', 'L', 'E', '0', '1'};

struct FileSpec {
  double W, H, polydispersity, dt, mu, alert;
  std::uint64_t seed;
};
FileSpec file_spec(const PileSpec& s) { return {s.W, s.H, s.polydispersity, s.dt, s.mu, s.alert, s.seed}; }

template <class T> void put(std::ofstream& f, const T& v) {
  f.write(reinterpret_cast<const char*>(&v), sizeof v);
}
template <class T> bool get(std::ifstream& f, T& v) {
  return static_cast<bool>(f.read(reinterpret_cast<char*>(&v), sizeof v));
}
} // namespace

bool write_pile(const std::string& path, const PileSpec& spec, const Pile& pile) {
  // written beside and renamed: a reader never sees half a file
  const std::string tmp = path + ".part";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(magic, sizeof magic);
    put(f, file_spec(spec));
    put(f, pile.W), put(f, pile.H), put(f, pile.wall_top);
    put(f, static_cast<std::uint64_t>(pile.grains.size()));
    for (const Grain& g : pile.grains)
      for (double v : {g.x, g.y, g.phi, g.vx, g.vy, g.omega, g.r, g.m}) put(f, v);
    put(f, static_cast<std::uint64_t>(pile.impulses.size()));
    for (const KeyedImpulse& k : pile.impulses) put(f, k);
    if (!f) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

std::optional<Pile> read_pile(const std::string& path, const PileSpec& spec) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  char m[sizeof magic];
  FileSpec fs{};
  if (!f.read(m, sizeof m) || std::memcmp(m, magic, sizeof m) != 0 || !get(f, fs)) return std::nullopt;
  const FileSpec want = file_spec(spec);
  if (std::memcmp(&fs, &want, sizeof fs) != 0) return std::nullopt;
  Pile pile;
  std::uint64_t n = 0;
  if (!get(f, pile.W) || !get(f, pile.H) || !get(f, pile.wall_top) || !get(f, n) || n > (1u << 30))
    return std::nullopt;
  pile.grains.resize(n);
  for (std::size_t k = 0; k < pile.grains.size(); ++k) {
    Grain& g = pile.grains[k];
    g.id = static_cast<std::uint32_t>(k);
    for (double* v : {&g.x, &g.y, &g.phi, &g.vx, &g.vy, &g.omega, &g.r, &g.m})
      if (!get(f, *v)) return std::nullopt;
  }
  if (!get(f, n) || n > (1u << 30)) return std::nullopt;
  pile.impulses.resize(n);
  for (KeyedImpulse& k : pile.impulses)
    if (!get(f, k)) return std::nullopt;
  return pile;
}

} // namespace granular::contact
