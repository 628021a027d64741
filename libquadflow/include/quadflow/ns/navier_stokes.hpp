// Incompressible variable-density Navier-Stokes on the tree, as a time step made of named
// stages (Basilisk's events, Gerris's): what a case or a model adds (VOF on advection, the
// granular law on properties, output) is a hook on a stage, and the solver knows nothing of
// it.
//
//     rho (du/dt + u.grad u) = -grad p + div(2 eta D(u)) + rho a,      div(u) = 0
//
// One step, of length dt = min(CFL limit, dt_max, growth x the previous dt), or the previous
// dt while it is within [hold, 1] of that (which limit was active is in the step's
// statistics):
//   properties  hooks set rho and eta (cell fields, 1 and 0 by default);
//   advection   u advected by the face velocity uf of the last projection
//               (Bell-Colella-Glaz, conservative, ns/advection.hpp);
//   viscosity   if eta is not zero: backward Euler, implicit with its cross terms,
//               div(2 eta D(u*)) - rho u* / dt = -rho (u + dt g) / dt, then u* - dt g
//               (g = a - grad p / rho of the last step, so that the viscous solve sees
//               the whole momentum balance); Galerkin BiCGStab (solvers/viscosity.hpp);
//               L-stable, so stiff (high-eta) modes are damped, not left oscillating;
//   projection  uf = the face mean of u (the boundary faces from u's conditions) + dt a on
//               the faces (not on walls: on the boundary faces where p is prescribed),
//               projected with alpha = 1 / rho (ns/projection.hpp); u corrected by dt g,
//               g = the cell mean of a - alpha grad p on the faces (Basilisk's
//               centered_gradient), so that a fluid at rest stays at rest;
//   adapt, output, end_of_step   hooks only.
// The pressure p is the full pressure (its conditions are the caller's: Neumann at walls,
// Dirichlet at open boundaries). Each solve's statistics are kept in the step's StepStats;
// a solve that reaches its cap is reported there (converged false), the caller decides.
#pragma once

#include "quadflow/ns/advection.hpp"
#include "quadflow/ns/projection.hpp"
#include "quadflow/solvers/viscosity.hpp"
#include "quadflow/tree/tree.hpp"

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace qf {

enum class Stage : int {
  properties = 0,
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
  /// the solves' parameters. Pressure: an absolute 1e-6 on div(alpha grad p) - div(uf*) / dt,
  /// so that |div uf| <= 1e-6 dt after the projection (a relative tolerance fails near a
  /// steady state, where div(uf*) itself is at the round-off floor). Viscous: Galerkin
  /// BiCGStab to 1e-6 relative.
  MGParams pressure, viscous;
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
  MGStats pressure, viscous;
};

class NavierStokes {
public:
  using Hook = std::function<void(NavierStokes&)>;

  /// Adds its fields to the tree: u (cell velocity), uf (face velocity), p (pressure), g
  /// (-grad p / rho at the cells), rho and eta. Set their boundary conditions, the initial
  /// u, and call refresh() before the first step (and after every adaptation).
  NavierStokes(Tree& tree, NSParams params = {});
  ~NavierStokes();

  void add_hook(Stage stage, std::string name, Hook hook);
  /// Solvers follow the tree's shape and the projected face velocity the initial u.
  void refresh();
  StepStats step();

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
  void face_velocity(double dt);
  void set_alpha();
  void set_acceleration();
  bool changed(Scalar f, Array& seen);

  Tree& t_;
  NSParams params_;
  std::array<std::vector<std::pair<std::string, Hook>>, static_cast<std::size_t>(Stage::count)> hooks_;
  FaceVector alpha_, accel_;
  Vector rhs_;
  Scalar lambda_;
  std::unique_ptr<Advection> advection_;
  std::unique_ptr<Projection> projection_;
  std::unique_ptr<Viscosity> viscosity_;
  double t_now_ = 0.0, dt_ = 0.0, previous_dt_ = 0.0;
  Array rho_seen_, eta_seen_, lambda_seen_; // the values the solvers were last built for
  long steps_ = 0;
};

} // namespace qf
