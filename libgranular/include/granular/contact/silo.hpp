// The discrete reference silo: a flat-bottomed box of width W filled to H with polydisperse
// rigid disks by deposition under gravity, an outlet of width L centred in its bottom.
//
// Units d = g = 1 (d the mean diameter): lengths in d, times in sqrt(d/g), the grains'
// material density 1 (mass = area). Diameters are uniform in [1 - p/2, 1 + p/2], p the
// polydispersity (d_max - d_min)/d (0.4 in the study); the mean grain area is
// pi/4 (1 + p^2/12). Walls: the bottom y = 0 and the sides x = 0 and x = W, smooth
// segments with the grains' contact law (mu, e).
//
// Deposition (deposit_pile), at the time step the silo will use (resting gaps depend on h,
// contact/solver.hpp):
//   1. a random loose state: the box divided into square cells of side >= `loose_cell`
//      (> d_max), filled row by row from the bottom, one grain of random diameter at a
//      uniformly random position inside each cell (so no overlap), with a random horizontal
//      velocity in [-0.1, 0.1]; packing about pi/4 (1 + p^2/12) / loose_cell^2 (0.51 for
//      1.25 d cells), as many grains as `overfill` times a pile of packing 0.8 filled to H;
//   2. the fall: e = 0 (the pile comes to rest in finite time: restitution plays no part in
//      the static state), velocities damped at the rate `damping` (0.5: terminal speed
//      g / damping = 2 sqrt(g d), so the landings stay gentle) with a loose solver
//      (`loose_tol` 1e-3, `loose_cap` 300), for the time the column needs to collapse at
//      the terminal speed, plus 5;
//   3. the filling to H: the grains whose centres lie above H are removed from the landed
//      pile, so all centres lie at or below H and the free surface is flat to a grain (the
//      continuum silo starts from a flat layer of height H);
//   4. the settling, at the silo's tolerance (`tol` 1e-4, `cap` 1000) with the velocities
//      damped at the rate `settle_damping` (5: the pile's residual motion dies in a fraction
//      of a time unit instead of rattling on), until the kinetic energy per grain stays
//      below `rest_energy` (1e-8 m g d) for 50 steps in a row; more than
//      `max_settle_time` (200) is a failure. The damping slows a collapse, it does not stop
//      it: at W = 20 d, H = 10 d a grain wedged between two others above the floor slid
//      down from t = 20 to t = 84 of the settling, its speed growing by 5% a time unit,
//      before the pile came to rest (it failed at the 60 allowed before). The pile may
//      still compact a little after the trim (the silo program reports the highest centre
//      at t = 0).
// Measured (docs/silo_discrete.md): W = 30 d, H = 15 d in 20 to 50 s on one core, the
// cost being the dense landing and settling (100 to 250 NLGS sweeps per step), not the
// fall. A larger time step for the fall was tried (2 and 4 dt, once each at W = 30 d,
// H = 15 d): the settling at dt then cost more than the fall saved (the resting gaps
// shrink, contacts re-form).
// The packing fraction of the pile, phi = (grain area) / (W H), converts grain area to
// bulk area (grain area / phi: W H at the start), the continuum silo's volume.
//
// A settled pile is a plain value (Pile: grains by id, impulses by key) that loads into a
// System (load_pile) and is cached on disk (write_pile, read_pile), keyed by W, H, seed,
// polydispersity and the contact law and time step it settled with. A run always starts
// from a loaded Pile, made fresh or read from the cache, so both give the same run.
//
// Opening (open_outlet): the bottom wall is cut at x_a = (W - L)/2 and x_b = (W + L)/2
// into [0, x_a] (wall 0) and [x_b, W] (wall 3); the grains resting on the remaining bottom
// keep their contact impulses (the warm start), the ones over the outlet lose theirs.
//
// Static balance (static_balance): the walls' forces equal the weight minus the rate of
// change of the grains' total momentum, at every step and whatever the solver did (the
// NLGS keeps the velocities consistent with the impulses). A solver that stalls before
// convergence leaves the grains approaching each other, the pile accelerates, and the
// walls no longer carry its weight: |mean F_walls - M g| / (M g) over a window is the
// mean acceleration of the pile in units of g. Averaged over windows of steps (100 in
// the silo program), because a single step's impulses are impulsive: a loose grain that
// stops from 1e-3 sqrt(g d) in one step of 1e-3 in a 440-grain pile is a force of 2e-3 of
// the weight for that step, and of 2e-5 over 100 steps (measured at rest: 7.6e-4 per step,
// 1.8e-5 over windows).
#pragma once

#include "granular/contact/system.hpp"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace granular::contact {

/// Indices of the silo's walls in its System.
struct SiloWalls {
  static constexpr std::size_t bottom = 0;       ///< the whole bottom; its left part once open
  static constexpr std::size_t left = 1;         ///< x = 0
  static constexpr std::size_t right = 2;        ///< x = W
  static constexpr std::size_t bottom_right = 3; ///< the bottom's right part (after open_outlet)
};

/// What a pile is made of and with (the key of the cache).
struct PileSpec {
  double W = 30.0;             ///< width
  double H = 30.0;             ///< fill height: all grain centres at or below H
  double polydispersity = 0.4; ///< (d_max - d_min) / d, diameters uniform about d = 1
  std::uint64_t seed = 1;      ///< the loose state's random numbers
  double dt = 1e-3;            ///< time step of the deposition (the silo's)
  double mu = 0.5;             ///< Coulomb friction, grains and walls
  double alert = 0.2;          ///< alert distance of the detection
};

/// The deposition protocol's settings (see the header comment).
struct DepositionControl {
  double loose_cell = 1.25;     ///< side of the loose state's cells (> d_max)
  double overfill = 1.1;        ///< grains deposited / grains of a pile of packing 0.8 filled to H
  double damping = 0.5;         ///< velocity damping rate (terminal speed g / damping)
  double settle_damping = 5.0;  ///< velocity damping rate of the settling
  double loose_tol = 1e-3;      ///< NLGS tolerance during the fall
  int loose_cap = 300;          ///< NLGS cap during the fall
  double tol = 1e-4;            ///< NLGS tolerance of the settling (the silo's)
  int cap = 1000;               ///< NLGS cap of the settling
  double rest_energy = 1e-8;    ///< at rest: kinetic energy per grain below this (m g d)
  double max_settle_time = 200; ///< settling longer than this (each of the two) is a failure
  /// called about every time unit: (phase, time, grains, kinetic energy per grain)
  std::function<void(const char*, double, std::size_t, double)> progress;
};

/// How the deposition went.
struct DepositionStats {
  bool settled = false;              ///< at rest and filled to H
  std::string failure;               ///< why not
  std::size_t deposited = 0;         ///< grains of the loose state
  std::size_t grains = 0;            ///< grains kept (centres <= H)
  std::uint64_t steps = 0;           ///< all steps
  double time = 0.0;                 ///< simulated time (sqrt(d/g))
  double seconds = 0.0;              ///< wall time
  double kinetic_energy = 0.0;       ///< at the end, per grain (m g d)
  double max_interpenetration = 0.0; ///< over the settling steps
  int settle_cap_hits = 0;           ///< settling steps that hit the cap
  std::uint64_t fall_steps = 0;      ///< steps of the fall
  double fall_mean_sweeps = 0.0;     ///< NLGS sweeps per step of the fall
  double fall_seconds = 0.0;         ///< wall time of the loose state and the fall
  std::uint64_t settle_steps = 0;    ///< steps of the settling
  long settle_sweeps = 0;            ///< NLGS sweeps of the settling
};

/// A settled pile: the grains (id = index, ids 0 .. n-1), the impulses of their contacts by
/// key of those ids, the box.
struct Pile {
  double W = 0.0, H = 0.0; ///< width, fill height
  double wall_top = 0.0;   ///< top of the side walls
  std::vector<Grain> grains;
  std::vector<KeyedImpulse> impulses;

  double grain_area() const;
  /// grain area / (W H)
  double packing_fraction() const { return grain_area() / (W * H); }
};

/// Deposit a pile per `spec` (see the header comment). `stats->settled` says whether it
/// came to rest and reached H; the pile is returned either way (for a look at it).
Pile deposit_pile(const PileSpec& spec, const DepositionControl& control, DepositionStats* stats);

/// The contact law and solver of a silo run on a pile made with `spec`: its time step,
/// friction and alert distance, restitution e, and the settling's tolerance and cap (the
/// silo's solver, converged as the speed figures require).
Params silo_params(const PileSpec& spec, double e, const DepositionControl& control = {});

/// The closed silo holding `pile`: walls bottom, left, right (SiloWalls), the grains (ids
/// 0 .. n-1 as in the pile) and their impulses as the warm start. `p` gives the time
/// step, the law and the solver.
System load_pile(const Pile& pile, const Params& p);

/// The pile a System holds now: grains by id renumbered 0 .. n-1, impulses re-keyed.
Pile snapshot(const System& s, double W, double H, double wall_top);

/// Open an outlet of width L centred in the bottom (see the header comment).
void open_outlet(System& s, double W, double L);

/// The walls' balance of the weight (see the header comment).
struct BalanceStats {
  int steps = 0;
  double max_error = 0.0;      ///< max over the windows of |mean F_walls + M g| / (M g)
  double max_step_error = 0.0; ///< the same for single steps (impulsive: a rattler's bounce shows)
  double max_speed = 0.0;      ///< largest grain speed at the end
  double kinetic_energy = 0.0; ///< per grain at the end (m g d)
  double mean_sweeps = 0.0;    ///< NLGS sweeps per step
  int cap_hits = 0;            ///< steps that hit the NLGS cap
  double max_interpenetration = 0.0;
};

/// Step `windows` x `window_steps` times and measure the balance of the weight by all the
/// walls: the wall forces averaged over each window against the weight.
BalanceStats static_balance(System& s, int windows, int window_steps);

/// The discharge's settings.
struct DischargeSpec {
  double L = 14.0625;         ///< outlet width (already open in the System)
  double end = 0.0;           ///< > 0: run to this time; 0: to tail x T0 (or empty, stopped)
  double tail = 1.5;          ///< the default end, in units of T0
  double clog_time = 20.0;    ///< no grain out for this long: stopped (clogged or at rest)
  double removal_depth = 2.0; ///< grains go once their centre is below y = -removal_depth
  double sample_every = 0.1;  ///< V(t) sampling interval
  double max_time = 1e4;      ///< a run never goes past this
  double stop_below = 0.0;    ///< > 0: stop once V/V0 < stop_below (a rate measurement only)
};

/// The discharge's curve and costs.
struct DischargeRun {
  std::vector<double> t;            ///< sample times (t = 0 at the opening)
  std::vector<double> area;         ///< grain area with centres in the silo (y >= 0)
  std::vector<std::size_t> in_silo; ///< grains with centres in the silo
  std::vector<std::size_t> removed; ///< grains removed so far
  double V0 = 0.0;                  ///< grain area at t = 0
  std::size_t grains = 0;           ///< grains at t = 0
  std::size_t removed_total = 0;    ///< removed by the end
  std::size_t in_domain = 0;        ///< grains in the System at the end
  bool clogged = false;             ///< stopped with grains resting over the outlet
  std::size_t escaped = 0;          ///< grains that left through a wall (end_reason "escaped")
  std::string end_reason;           ///< "end time", "tail", "empty", "stopped", "clogged", "max time",
                                    ///< "stop below", "escaped" (a failed step: grains through a wall)
  double t_end = 0.0;               ///< time of the last step
  double t_last_outflow = 0.0;      ///< last sample at which a grain had left the silo
  std::uint64_t steps = 0;
  double seconds = 0.0;     ///< stepping and removal (the observer's time excluded)
  double grain_steps = 0.0; ///< sum over the steps of the grains in the System
  double mean_sweeps = 0.0, cap_hit_fraction = 0.0, max_interpenetration = 0.0;
  double latched_fraction = 0.0; ///< steps whose solve found a cycle and latched (solver.hpp)
  int max_sweeps = 0;            ///< the most sweeps of any step
  double mean_contacts = 0.0;    ///< candidates per step
  std::uint64_t rebuilds = 0;    ///< detection rebuilds during the discharge
};

/// What a discharge carries from step to step. Saved with the System (System::save) after
/// a step, it continues the run to the same bits: discharge() given a started state resumes
/// it instead of opening a new curve.
struct DischargeState {
  DischargeRun run;                ///< the curve and the counters so far (seconds: of the steps so far)
  std::vector<double> fraction;    ///< V/V0 at the samples
  double t_open = 0.0;             ///< the System's time at the opening
  double r_max = 0.0;              ///< the largest radius at the opening
  std::uint64_t rebuilds_open = 0; ///< the System's rebuilds at the opening
  long sweeps = 0, caps = 0, latches = 0, contacts = 0;
  double T0 = -1.0;     ///< once V/V0 has crossed 0.4 (else < 0)
  bool crossed = false; ///< V/V0 < 0.4 reached
  bool started = false; ///< false: discharge() starts a new curve

  void save(StateWriter& w) const;
  /// throws std::runtime_error on a truncated or inconsistent state
  static DischargeState load(StateReader& r);
};

/// Run the discharge of an opened silo of width W: step, remove the grains below the outlet,
/// sample V(t), stop per `spec`. `observe(s, t)` is called after every step (outputs,
/// progress); its time is not counted in `seconds`. With `state`, the run's state lives
/// there (resumed when it has started), and `after_step(s, state)` is called after every
/// step that does not end the run, the state then complete (a checkpoint's moment; its time
/// not counted either).
DischargeRun discharge(System& s, double W, const DischargeSpec& spec,
                       const std::function<void(const System&, double)>& observe = {},
                       DischargeState* state = nullptr,
                       const std::function<void(const System&, const DischargeState&)>& after_step = {});

/// The cache file name of a spec: pile_W.._H.._p.._seed.._mu.._dt.._alert...bin
std::string pile_cache_name(const PileSpec& spec);
/// Write a pile (binary, with its spec); false if the file cannot be written.
bool write_pile(const std::string& path, const PileSpec& spec, const Pile& pile);
/// Read a pile written for the same spec; nothing if absent, unreadable or for another spec.
std::optional<Pile> read_pile(const std::string& path, const PileSpec& spec);

} // namespace granular::contact
