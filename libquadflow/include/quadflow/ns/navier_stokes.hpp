// Incompressible variable-density Navier-Stokes on the tree, as a time step made of named
// stages (Basilisk's events, Gerris's): what a case or a model adds (VOF on advection, the
// granular law on properties, output) is a hook on a stage, and the solver knows nothing of
// it.
//
//     rho (du/dt + u.grad u) = -grad p + div(2 eta D(u)) + rho a,      div(u) = 0
//
// One step, of length dt = min(CFL limit (none if NSParams::stokes), dt_max, growth x the
// previous dt), or the previous dt while it is within [hold, 1] of that (which limit was
// active is in the step's statistics):
//   interface   hooks move what the properties depend on (a VOF fraction, by uf, the face
//               velocity of the last projection), and may advect the momentum with it
//               (then set_velocity_advection(false): vof/two_phase.hpp);
//   properties  hooks set rho and eta (cell fields, 1 and 0 by default) from the moved
//               interface; also run by adapted(), so that new cells get their own values;
//   advection   u advected by uf (Bell-Colella-Glaz, conservative, ns/advection.hpp),
//               unless the interface stage did it or the flow is Stokes (NSParams::stokes);
//   viscosity   if eta is not zero: backward Euler, implicit with its cross terms,
//               div(2 eta D(u*)) - rho u* / dt = -rho (u + dt g) / dt, then u* - dt g
//               (g = a - grad p / rho of the last step, so that the viscous solve sees
//               the whole momentum balance); Galerkin BiCGStab (solvers/viscosity.hpp);
//               L-stable, so stiff (high-eta) modes are damped, not left oscillating;
//   projection  uf = the face mean of u (the boundary faces from u's conditions) + dt a on
//               the faces (not on walls: on the boundary faces where p is prescribed),
//               projected with alpha = 1 / (the face mean of rho) (ns/projection.hpp);
//               u corrected by dt g, g = the cell mean of a - alpha grad p on the faces
//               (Basilisk's centered_gradient), so that a fluid at rest stays at rest;
//   adapt, output, end_of_step   hooks only.
// The pressure p is the full pressure (its conditions are the caller's: Neumann at walls,
// Dirichlet at open boundaries). Each solve's statistics are kept in the step's StepStats.
//
// Failed solves. A solve that reaches its cap is logged (NSParams::log) and retried with
// a preconditioned Krylov method (NSParams::viscous_retry, CG; pressure_retry, BiCGStab; from
// a zero pressure, or from the step's start velocity, if the first attempt left non-finite
// values). A step whose solve still failed
// counts as failed; after max_failed_steps failed steps in a row, or at once if the velocity
// is not finite, step() throws SolveFailure before the output stage, so that the last good
// output stays the program's (which then exits with code 2).
//
// Restart. checkpoint(state) puts into a snapshot's State what the next step depends on
// besides the fields: time, step count, the last dt, the failure count, the names of the
// fields a restart keeps, and what each stage registered (register_state). A run read back
// with read_snapshot continues bitwise: NavierStokes(tree, params, state) drops the work
// fields the snapshot carried and finds its own by name, then (hooks and stage states
// registered again, boundary conditions set again) resume(state) in place of refresh().
#pragma once

#include "quadflow/io/state.hpp"
#include "quadflow/ns/advection.hpp"
#include "quadflow/ns/projection.hpp"
#include "quadflow/solvers/viscosity.hpp"
#include "quadflow/tree/tree.hpp"

#include <array>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace qf {

enum class Stage : int {
  interface = 0,
  properties,
  advection,
  viscosity,
  projection,
  adapt,
  output,
  end_of_step,
  count
};

struct NSParams {
  double cfl = 0.5;          ///< advective Courant number of the time step (<= 1/2)
  double dt_max = 1e30;      ///< the user's largest time step
  double growth = 1.1;       ///< the step grows by at most this factor from one to the next
  double hold = 0.9;         ///< the previous step is kept while it is within [hold, 1] of the limits
  double ax = 0.0, ay = 0.0; ///< body acceleration (gravity)
  /// Stokes flow (Basilisk's `stokes`): no u.grad u, and no CFL limit on the step (dt =
  /// dt_max, growth and hold still apply). For creeping flows, and for parallel flows whose
  /// advection vanishes identically (u = (u(y), 0), the inclined layer), whose steady state
  /// it reaches in a few large implicit steps. Interface hooks (VOF) still need their own
  /// limit: this drops only the solver's.
  bool stokes = false;
  /// the solves' parameters. Pressure: an absolute 1e-6 on div(alpha grad p) - div(uf*) / dt,
  /// so that |div uf| <= 1e-6 dt after the projection (a relative tolerance fails near a
  /// steady state, where div(uf*) itself is at the round-off floor). Viscous: Galerkin
  /// BiCGStab, a "relative" tolerance 1e-6 meaning a residual below 1e-6 min(rho) max|u| / dt
  /// (a velocity error below 1e-6 max|u|: NavierStokes::viscous_tolerance); absolute if
  /// relative is false.
  MGParams pressure, viscous;
  Method pressure_method = Method::multigrid, viscous_method = Method::bicgstab;
  /// the second attempt of a solve that reached its cap: the preconditioned CG where the
  /// problem allows it (the viscous one: lambda = -rho / dt makes it definite); the pressure
  /// of a closed box is singular, which CG's Galerkin preconditioner cannot take, so its
  /// retry is the multigrid-preconditioned BiCGStab
  Method pressure_retry = Method::bicgstab, viscous_retry = Method::cg;
  /// the retry's cycle cap is the first attempt's times this: a retry is the slower, surer
  /// method, and one that stops at the first attempt's cap fails where more cycles converge
  /// (measured: the silo with L = 11.25 d at maxlevel 6, CG at 1.3e-6 against its 1e-6
  /// target after 30 cycles, converged within 120, where the run stopped at t = 3.6 before)
  int retry_cycles_factor = 4;
  int max_failed_steps = 3; ///< failed steps in a row before step() throws SolveFailure
  /// While eta (or rho / dt) changes on an unchanged tree, the viscous solver's coarse levels
  /// (the Galerkin stencils, the coarsest factorisation) are made again only at the steps s
  /// with (s - 1) % viscous_rebuild_every == 0, after every adaptation and before a retry;
  /// in between the leaves' coefficients follow eta and the cycle is a preconditioner built
  /// for a nearby eta (the Krylov solve still meets its tolerance on the current operator).
  /// 1: every step. A run whose eta changes everywhere at every step (a granular flow) spends
  /// a third of its time in those builds: the silo at 8 takes a third less time for 3% more
  /// iterations (docs/navier-stokes.md). A checkpoint continues bitwise when it is taken
  /// after a step that is a multiple of this.
  int viscous_rebuild_every = 1;
  /// The viscous solve starts from u* + dt g plus the previous step's viscous change (the
  /// solution less its guess) rather than from u* + dt g alone. Where the flow is steady the
  /// viscous term takes back about the same dt g and advection every step, and the guess is
  /// then right to O(dt^2): the silo at maxlevel 7 needs 20% fewer cycles (docs/silo.md).
  /// The tolerance is the same, but the solves then end just below it instead of well below
  /// it, and a run integrated to a steady state settles only to it: off by default.
  bool viscous_guess_from_previous = false;
  /// where failed solves are reported (empty: standard error, one line each)
  std::function<void(const std::string&)> log;
  NSParams() {
    pressure.relative = false;
    pressure.tolerance = 1e-6;
    viscous.galerkin = true;
    viscous.tolerance = 1e-6;
  }
};

struct StepStats {
  double t = 0.0, dt = 0.0;
  const char* dt_limit = ""; ///< "cfl", "dt_max", "growth" or "held"
  MGStats pressure, viscous; ///< the last attempt of each solve
  bool pressure_retried = false, viscous_retried = false;
  bool failed = false;          ///< a solve failed even when retried
  bool viscous_rebuilt = false; ///< the viscous solver's coefficients and levels were made again
};

/// A run that cannot go on: non-finite velocities, or solves that kept failing.
class SolveFailure : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

class NavierStokes {
public:
  using Hook = std::function<void(NavierStokes&)>;

  /// Adds its fields to the tree: u (cell velocity), uf (face velocity), p (pressure), g
  /// (-grad p / rho at the cells), rho and eta. Set their boundary conditions, the initial
  /// u, and call refresh() before the first step (and after every adaptation).
  NavierStokes(Tree& tree, NSParams params = {});
  /// A restart: `tree` and `state` read from a checkpoint (read_snapshot). The tree keeps
  /// only the fields the checkpoint listed (other handles into it are stale: find them
  /// again by name); then register the hooks and stage states, set the boundary
  /// conditions, and call resume(state).
  NavierStokes(Tree& tree, NSParams params, const State& state);
  ~NavierStokes();

  void add_hook(Stage stage, std::string name, Hook hook);
  /// Solvers follow the tree's shape and the projected face velocity the initial u.
  void refresh();
  /// After an adaptation in the course of a run (an adapt-stage hook calls it): the solvers
  /// follow the new tree, and the face velocity, taken again from the cell velocity, is
  /// projected (into a copy of p, which stays the step's pressure) so that the next
  /// advection sees a divergence-free uf on the new faces as on the old.
  void adapted();
  StepStats step();
  /// Viscosities at the faces and vertices (solvers/viscosity.hpp, StressPoints) that the
  /// properties hooks set beside eta, for the viscous solver to take in place of its
  /// harmonic means of eta (a law evaluated where the stresses are: ns/rheology.hpp). The
  /// solver is made again for them at the next step; a change of their values, like one of
  /// eta, makes it refresh. None (the default): the harmonic means.
  void set_stress_viscosity(StressPoints at);
  StressPoints stress_viscosity() const { return stress_eta_; }
  /// An immobile solid inside the domain: the cells whose centre (x, y) `inside` holds (a
  /// case refines them to the resolution its walls need). Their faces are closed (uf = 0, no
  /// body force, no pressure gradient: a wall for the projection, the pressure there 0),
  /// u = 0 in them (held by a density 1e10 times the fluid's largest in the viscous step),
  /// and the faces between solid and fluid are no-slip walls for the viscous stresses
  /// (Viscosity::set_solid). Marked again on every refresh() and adapted(). Call before
  /// refresh() (or resume()); without it nothing changes (the same bits).
  void set_solid(std::function<bool(double, double)> inside);
  /// the solid's cells (1) on the leaves, if set_solid was called
  Scalar solid() const { return solid_; }
  /// Off: the advection stage leaves u to the interface hooks (which advect the momentum
  /// consistently with a VOF fraction); on by default.
  void set_velocity_advection(bool on) { advect_velocity_ = on; }

  /// What a stage needs for a bitwise restart besides the solver's fields: its own fields
  /// (kept by a restart), and values saved into / loaded from the checkpoint's State.
  void register_state(std::string stage, std::vector<Scalar> cells, std::vector<FaceVector> faces,
                      std::function<void(State&)> save = {}, std::function<void(const State&)> load = {});
  /// Put the solver's and the stages' state into `state` (with write_snapshot next).
  void checkpoint(State& state) const;
  /// After the restart constructor: the stages' states loaded, the solvers built for the
  /// tree as it is, the face velocity kept as the checkpoint had it.
  void resume(const State& state);

  Tree& tree() { return t_; }
  const NSParams& params() const { return params_; }
  double time() const { return t_now_; }
  long steps() const { return steps_; }
  /// the step being made (inside hooks), or the last one made
  double dt() const { return dt_; }

  Vector u, g;
  FaceVector uf;
  Scalar p, rho, eta;

private:
  struct StageState {
    std::string stage;
    std::vector<Scalar> cells;
    std::vector<FaceVector> faces;
    std::function<void(State&)> save;
    std::function<void(const State&)> load;
  };
  void add_fields(const State* restart);
  void build_solvers();
  void report(const std::string& line) const;
  MGParams viscous_tolerance(double eta_max, std::vector<double>& scratch);
  template <class Solve>
  MGStats solve_with_retry(const char* what, Method first, Method retry, Solve&& solve, bool& retried);
  void face_velocity(double dt);
  void mark_solid();
  void solid_properties(std::vector<double>& scratch); // scratch: the step's, reused
  void set_alpha();
  void set_acceleration();
  bool changed(const Array& now, Array& seen);
  bool changed(Scalar f, Array& seen) { return changed(t_.data(f), seen); }
  /// eta, or the stress viscosities where given, changed since the solver was last built
  bool viscosity_changed();

  Tree& t_;
  NSParams params_;
  std::array<std::vector<std::pair<std::string, Hook>>, static_cast<std::size_t>(Stage::count)> hooks_;
  FaceVector alpha_, accel_;
  Vector rhs_;
  Scalar lambda_;
  // the last viscous solve's change of u (its solution less its guess u* + dt g), carried
  // through adaptation and checkpoints: the next solve's guess is u* + dt g plus this
  Vector viscous_change_;
  std::unique_ptr<Advection> advection_;
  std::unique_ptr<Projection> projection_;
  std::unique_ptr<Viscosity> viscosity_;
  double t_now_ = 0.0, dt_ = 0.0, previous_dt_ = 0.0;
  StressPoints stress_eta_; // the hooks' face and vertex viscosities, if any
  // an immobile solid: its geometry, its cells, the faces left open (1) and the pressure's
  // lambda (-1e-6 / h^2 in the solid: p = 0 there)
  std::function<bool(double, double)> solid_at_;
  Scalar solid_, pressure_lambda_;
  FaceVector open_;
  // the values the solvers were last built for
  Array rho_seen_, eta_seen_, lambda_seen_, stress_faces_seen_, stress_vertices_seen_;
  long steps_ = 0;
  int failed_steps_ = 0;
  bool advect_velocity_ = true;
  std::vector<StageState> stage_states_;
};

} // namespace qf
