// The Navier-Stokes time step; the equations, the stages and the choices are in
// ns/navier_stokes.hpp.
#include "quadflow/ns/navier_stokes.hpp"

#include "quadflow/tree/iterate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace qf {

namespace {

void check(const NSParams& p) {
  if (!(p.cfl > 0.0 && p.cfl <= 0.5)) throw std::invalid_argument("NavierStokes: cfl must be in (0, 0.5]");
  if (!(p.dt_max > 0.0)) throw std::invalid_argument("NavierStokes: dt_max must be positive");
  if (!(p.growth >= 1.0)) throw std::invalid_argument("NavierStokes: growth must be >= 1");
  if (!(p.hold > 0.0 && p.hold <= 1.0)) throw std::invalid_argument("NavierStokes: hold must be in (0, 1]");
  if (p.max_failed_steps < 1) throw std::invalid_argument("NavierStokes: max_failed_steps must be >= 1");
  if (p.viscous_rebuild_every < 1)
    throw std::invalid_argument("NavierStokes: viscous_rebuild_every must be >= 1");
}

std::vector<std::string> words(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

bool finite(const MGStats& st) { return std::isfinite(st.residual_after); }

/// A face field of block b times the open faces' mask (0 on the faces of an immobile solid).
void close_solid_faces(const Tree& t, FaceVector open, std::int32_t b, double* fx, double* fy) {
  const int n = t.block_size() * (t.block_size() + 1);
  const double* ox = t.face_x(open, b);
  const double* oy = t.face_y(open, b);
  for (int f = 0; f < n; ++f) {
    fx[f] *= ox[f];
    fy[f] *= oy[f];
  }
}

} // namespace

NavierStokes::NavierStokes(Tree& tree, NSParams params) : t_(tree), params_(std::move(params)) {
  check(params_);
  add_fields(nullptr);
  for (const auto f : {u.x, u.y, g.x, g.y, p, eta}) std::fill(t_.data(f).begin(), t_.data(f).end(), 0.0);
  std::fill(t_.data(rho).begin(), t_.data(rho).end(), 1.0);
  std::fill(t_.data(uf).begin(), t_.data(uf).end(), 0.0);
}

NavierStokes::NavierStokes(Tree& tree, NSParams params, const State& state)
    : t_(tree), params_(std::move(params)) {
  check(params_);
  t_.retain_fields(words(state.get<std::string>("restart.cells")),
                   words(state.get<std::string>("restart.faces")));
  add_fields(&state);
  t_now_ = state.get<double>("ns.t");
  steps_ = state.get<std::int64_t>("ns.steps");
  dt_ = state.get<double>("ns.dt");
  previous_dt_ = state.get<double>("ns.previous_dt");
  failed_steps_ = static_cast<int>(state.get<std::int64_t>("ns.failed_steps"));
}

// The solver's own fields, new or (restart) found by the names the checkpoint stored; the
// work fields new in both cases.
void NavierStokes::add_fields(const State* restart) {
  std::vector<std::string> names;
  if (restart) {
    names = words(restart->get<std::string>("ns.fields"));
    // 8: a checkpoint from before the viscous change was carried (it starts from none)
    if (names.size() != 10 && names.size() != 8)
      throw std::runtime_error("NavierStokes restart: 'ns.fields' must name 10 fields (or 8)");
  }
  const auto cell = [&](std::size_t k, const char* base) {
    if (!restart || k >= names.size()) return t_.add_scalar(t_.unused_name(base));
    const Scalar f = t_.find_scalar(names[k]);
    if (f.id < 0)
      throw std::runtime_error("NavierStokes restart: the checkpoint has no cell field '" + names[k] + "'");
    return f;
  };
  u = {cell(0, "u.x"), cell(1, "u.y")};
  g = {cell(2, "g.x"), cell(3, "g.y")};
  if (restart) {
    uf = t_.find_face_vector(names[4]);
    if (uf.id < 0)
      throw std::runtime_error("NavierStokes restart: the checkpoint has no face field '" + names[4] + "'");
  } else {
    uf = t_.add_face_vector(t_.unused_name("uf"));
  }
  p = cell(5, "p");
  rho = cell(6, "rho");
  eta = cell(7, "eta");
  alpha_ = t_.add_face_vector(t_.unused_name("alpha"));
  accel_ = t_.add_face_vector(t_.unused_name("u.acceleration"));
  rhs_ = t_.add_vector(t_.unused_name("u.rhs"));
  lambda_ = t_.add_scalar(t_.unused_name("u.lambda"));
  viscous_change_ = {cell(8, "u.viscous_change.x"), cell(9, "u.viscous_change.y")};
  advection_ = std::make_unique<Advection>(t_, uf);
}

void NavierStokes::register_state(std::string stage, std::vector<Scalar> cells, std::vector<FaceVector> faces,
                                  std::function<void(State&)> save, std::function<void(const State&)> load) {
  stage_states_.push_back(
      {std::move(stage), std::move(cells), std::move(faces), std::move(save), std::move(load)});
}

void NavierStokes::checkpoint(State& state) const {
  state.set("ns.t", t_now_);
  state.set("ns.steps", static_cast<std::int64_t>(steps_));
  state.set("ns.dt", dt_);
  state.set("ns.previous_dt", previous_dt_);
  state.set("ns.failed_steps", static_cast<std::int64_t>(failed_steps_));
  // the solver's own fields in the order add_fields reads them; all but uf are cell fields
  std::string own, cells, faces = t_.name(uf);
  for (const auto f : {u.x, u.y, g.x, g.y}) cells += t_.name(f) + " ";
  own = cells + t_.name(uf);
  for (const auto f : {p, rho, eta, viscous_change_.x, viscous_change_.y}) {
    own += " " + t_.name(f);
    cells += t_.name(f) + " ";
  }
  for (const auto& s : stage_states_) {
    for (const auto f : s.cells) cells += " " + t_.name(f);
    for (const auto f : s.faces) faces += " " + t_.name(f);
    if (s.save) s.save(state);
  }
  state.set("ns.fields", own);
  state.set("restart.cells", cells);
  state.set("restart.faces", faces);
}

void NavierStokes::resume(const State& state) {
  for (const auto& s : stage_states_)
    if (s.load) s.load(state);
  build_solvers();
}

void NavierStokes::report(const std::string& line) const {
  if (params_.log)
    params_.log(line);
  else
    std::fprintf(stderr, "quadflow: %s\n", line.c_str());
}

NavierStokes::~NavierStokes() = default;

// Whether field f differs, anywhere on the leaves, from the copy `seen` (which then takes
// its values). Bitwise: a property that comes back to the same value is not a change.
bool NavierStokes::changed(const Array& now, Array& seen) {
  if (seen.size() == now.size() && std::memcmp(seen.data(), now.data(), now.size() * sizeof(double)) == 0)
    return false;
  seen = now;
  return true;
}

// every array compared (no short-circuit), so that each copy is up to date afterwards
bool NavierStokes::viscosity_changed() {
  bool any = changed(eta, eta_seen_);
  if (stress_eta_.given()) {
    any = changed(t_.data(stress_eta_.faces), stress_faces_seen_) || any;
    any = changed(t_.data(stress_eta_.vertices), stress_vertices_seen_) || any;
  }
  return any;
}

void NavierStokes::set_stress_viscosity(StressPoints at) {
  if ((at.faces.id >= 0) != (at.vertices.id >= 0))
    throw std::invalid_argument(
        "NavierStokes::set_stress_viscosity: both the faces and the vertices, or neither");
  stress_eta_ = at;
  viscosity_.reset(); // made again, with them, at the next viscous step
}

void NavierStokes::add_hook(Stage stage, std::string name, Hook hook) {
  hooks_[static_cast<std::size_t>(stage)].emplace_back(std::move(name), std::move(hook));
}

void NavierStokes::set_solid(std::function<bool(double, double)> inside) {
  if (!inside) throw std::invalid_argument("NavierStokes::set_solid: the solid's geometry is required");
  solid_at_ = std::move(inside);
  if (solid_.id < 0) {
    solid_ = t_.add_scalar(t_.unused_name("solid"));
    pressure_lambda_ = t_.add_scalar(t_.unused_name("p.lambda"));
    open_ = t_.add_face_vector(t_.unused_name("open"));
  }
  projection_.reset(); // made again with the solid's lambda
  viscosity_.reset();
}

// The solid's cells from its geometry, the open faces (a face is closed if a cell on either
// side is solid: the ghost across a resolution jump is a prolongation, solid from 1/2), the
// pressure's lambda, and u = 0 in the solid. The lambda, -1e-6 / h^2, only makes the solid's
// rows (all of whose faces are closed) p = 0: weak, because the coarse levels average it, and
// at the strength of the Laplacian (-1 / h^2) it outweighed the coarse operator around a
// solid that cuts coarse cells (the tank of tests/unit/test_solid.cpp: the cycles stalled).
void NavierStokes::mark_solid() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t b) {
    double* s = t_.cells(solid_, b);
    double* lam = t_.cells(pressure_lambda_, b);
    double* vx = t_.cells(u.x, b);
    double* vy = t_.cells(u.y, b);
    const double h = t_.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const auto c = i + j * P;
        const bool in = solid_at_(t_.x(b, i), t_.y(b, j));
        s[c] = in ? 1.0 : 0.0;
        lam[c] = in ? -1e-6 / (h * h) : 0.0;
        if (in) vx[c] = vy[c] = 0.0;
      }
  });
  t_.restrict_all(solid_);
  t_.fill_ghosts(solid_, Halo{1, false});
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* s = t_.cells(solid_, b);
    double* ox = t_.face_x(open_, b);
    double* oy = t_.face_y(open_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) {
        const auto c = i + j * P;
        ox[i + j * (B + 1)] = s[c - 1] >= 0.5 || s[c] >= 0.5 ? 0.0 : 1.0;
      }
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) {
        const auto c = i + j * P;
        oy[i + j * B] = s[c - P] >= 0.5 || s[c] >= 0.5 ? 0.0 : 1.0;
      }
  });
}

// After the properties hooks: the solid's density, 1e10 times the fluid's largest, so that
// the viscous step's -rho / dt holds u = 0 there against any viscous coupling.
void NavierStokes::solid_properties(std::vector<double>& scratch) {
  if (solid_.id < 0) return;
  const int B = t_.block_size();
  const auto P = t_.stride();
  const double largest = max_over_leaves(t_, scratch, [&](std::int32_t b) {
    const double* r = t_.cells(rho, b);
    const double* s = t_.cells(solid_, b);
    double m = 0.0;
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        if (s[i + j * P] < 0.5) m = std::max(m, r[i + j * P]);
    return m;
  });
  const double dense = 1e10 * (largest > 0.0 ? largest : 1.0);
  for_each_leaf(t_, [&](std::int32_t b) {
    double* r = t_.cells(rho, b);
    const double* s = t_.cells(solid_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i)
        if (s[i + j * P] >= 0.5) r[i + j * P] = dense;
  });
}

void NavierStokes::build_solvers() {
  if (solid_.id >= 0) {
    mark_solid();
    std::vector<double> scratch;
    solid_properties(scratch);
  }
  rho_seen_.clear(); // the tree's shape may have changed: every solver is made again below
  eta_seen_.clear();
  lambda_seen_.clear();
  stress_faces_seen_.clear();
  stress_vertices_seen_.clear();
  changed(rho, rho_seen_);
  set_alpha();
  set_acceleration();
  if (!projection_)
    projection_ = std::make_unique<Projection>(t_, uf, p, alpha_, pressure_lambda_);
  else
    projection_->refresh();
  // the viscous solver is made at the first step that has a viscosity (an inviscid run
  // never factors its coarsest level, whose operator would be zero)
}

void NavierStokes::refresh() {
  build_solvers();
  face_velocity(0.0); // the face velocity of u as it is (its boundary faces from u's conditions)
}

void NavierStokes::adapted() {
  for (auto& [name, hook] : hooks_[static_cast<std::size_t>(Stage::properties)]) hook(*this);
  build_solvers(); // the solid marked again, its density set
  face_velocity(0.0);
  const Array pressure = t_.data(p);
  const MGStats st = projection_->project(dt_ > 0.0 ? dt_ : 1.0, params_.pressure);
  if (!st.converged) {
    char line[160];
    std::snprintf(line, sizeof line,
                  "step %ld (t = %.6g): the projection after the adaptation reached its cap (residual %.3e)",
                  steps_, t_now_, st.residual_after);
    report(line);
  }
  t_.data(p) = pressure;
}

// The viscous stopping test in velocity units. Every eigenvalue of -(div(2 eta D) - rho / dt)
// is at least min(rho) / dt, so a residual below tol min(rho) max|u| / dt bounds the solve's
// velocity error by tol max|u|, whatever the contrast of eta. A tolerance relative to the
// initial residual does not: that residual is dominated by the stiff cells' eta / h^2 terms,
// and at a contrast of 1e6 with a resolution jump one solve returned a velocity farther from
// the solution than its guess, a loop that grew by 13% a step
// (tests/unit/test_layered_couette.cpp). The target is kept above the round-off floor of
// the residual, near eps eta_max max|u| / h_min^2 (measured 3e-6 in that test): at ten times
// that. At rest (max|u| = 0: moved only by boundary data) the relative test stays.
MGParams NavierStokes::viscous_tolerance(double eta_max, std::vector<double>& scratch) {
  MGParams mp = params_.viscous;
  if (!mp.relative) return mp;
  const int B = t_.block_size();
  const auto P = t_.stride();
  const double umax = max_over_leaves(t_, scratch, [&](std::int32_t b) {
    double m = 0.0;
    for (const auto f : {u.x, u.y}) {
      const double* v = t_.cells(f, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) m = std::max(m, std::abs(v[i + j * P]));
    }
    return m;
  });
  if (!(umax > 0.0) || !std::isfinite(umax)) return mp;
  double rho_min = std::numeric_limits<double>::infinity(), h_min = rho_min;
  for (const auto b : t_.leaves()) {
    h_min = std::min(h_min, t_.h(b));
    const double* r = t_.cells(rho, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) rho_min = std::min(rho_min, r[i + j * P]);
  }
  const double floor = 10.0 * std::numeric_limits<double>::epsilon() * eta_max / (h_min * h_min) * umax;
  mp.relative = false;
  mp.tolerance = std::max(params_.viscous.tolerance * rho_min * umax / dt_, floor);
  return mp;
}

// A solve, and if it reached its cap a second one with the retry method (logged both).
template <class Solve>
MGStats NavierStokes::solve_with_retry(const char* what, Method first, Method retry, Solve&& solve,
                                       bool& retried) {
  const MGStats st = solve(first, false);
  if (st.converged) return st;
  char line[256];
  std::snprintf(line, sizeof line,
                "step %ld (t = %.6g): the %s solve (%s) %s: %d cycles, residual %.3e; retrying with %s",
                steps_, t_now_, what, method_name(first), finite(st) ? "reached its cap" : "went non-finite",
                st.cycles, st.residual_after, method_name(retry));
  report(line);
  retried = true;
  const MGStats again = solve(retry, !finite(st));
  if (!again.converged) {
    std::snprintf(line, sizeof line,
                  "step %ld (t = %.6g): the %s solve failed again (%s): %d cycles, residual %.3e", steps_,
                  t_now_, what, method_name(retry), again.cycles, again.residual_after);
    report(line);
  }
  return again;
}

// alpha = 1 / rho on the faces, rho the mean of the two cells' (a ghost's across a
// resolution jump or beyond a side), synchronised. The mean of rho, not of 1 / rho (as
// Basilisk takes the face density from the face fraction): on a face between a heavy and
// a light cell, the mean of 1 / rho would give the heavy cell's correction the light
// fluid's mobility (500 times its own at a ratio of 1e3), and a tank at rest then drifted
// away by 0.8% a step (tests/unit/test_open_boundary.cpp).
void NavierStokes::set_alpha() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(rho, Halo{1, false});
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* r = t_.cells(rho, b);
    double* ax = t_.face_x(alpha_, b);
    double* ay = t_.face_y(alpha_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i) ax[i + j * (B + 1)] = 2.0 / (r[i - 1 + j * P] + r[i + j * P]);
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i) ay[i + j * B] = 2.0 / (r[i + (j - 1) * P] + r[i + j * P]);
    if (open_.id >= 0) close_solid_faces(t_, open_, b, ax, ay);
  });
  t_.sync_faces(alpha_);
}

// The body acceleration on the faces: a on every face inside the domain and on the parts
// of boundary faces where p is prescribed (open boundaries: the fluid there is pushed by a
// and held by the prescribed pressure, as inside), 0 where uf is prescribed (walls: the
// homogeneous Neumann condition of p then balances a at rest, Basilisk's neumann_pressure
// without the division).
void NavierStokes::set_acceleration() {
  const int B = t_.block_size();
  const auto& topo = t_.topology();
  for_each_leaf(t_, [&](std::int32_t b) {
    double* fx = t_.face_x(accel_, b);
    double* fy = t_.face_y(accel_, b);
    for (int f = 0; f < (B + 1) * B; ++f) {
      fx[f] = params_.ax;
      fy[f] = params_.ay;
    }
    const double h = t_.h(b);
    const auto open = [&](Side s, double t0) { return t_.bc(p, s).fraction(t0, t0 + h, BCType::dirichlet); };
    const auto out = [&](int dx, int dy) {
      return topo.neighbour(b, Tree::Topo::direction({dx, dy})) == Tree::Topo::outside;
    };
    for (int j = 0; j < B; ++j) {
      const double y0 = t_.y(b, j) - 0.5 * h;
      if (out(-1, 0)) fx[j * (B + 1)] = params_.ax * open(Side::left, y0);
      if (out(1, 0)) fx[B + j * (B + 1)] = params_.ax * open(Side::right, y0);
    }
    for (int i = 0; i < B; ++i) {
      const double x0 = t_.x(b, i) - 0.5 * h;
      if (out(0, -1)) fy[i] = params_.ay * open(Side::bottom, x0);
      if (out(0, 1)) fy[i + B * B] = params_.ay * open(Side::top, x0);
    }
    if (open_.id >= 0) close_solid_faces(t_, open_, b, fx, fy);
  });
  t_.sync_faces(accel_);
}

// uf = the mean of the two cells' normal velocity (beyond a side the ghost's, so the face
// takes the boundary condition's value), plus dt a on the faces
void NavierStokes::face_velocity(double dt) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(u.x, Halo{1, false});
  t_.fill_ghosts(u.y, Halo{1, false});
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* ux = t_.cells(u.x, b);
    const double* uy = t_.cells(u.y, b);
    const double* ax = t_.face_x(accel_, b);
    const double* ay = t_.face_y(accel_, b);
    double* fx = t_.face_x(uf, b);
    double* fy = t_.face_y(uf, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i <= B; ++i)
        fx[i + j * (B + 1)] = 0.5 * (ux[i - 1 + j * P] + ux[i + j * P]) + dt * ax[i + j * (B + 1)];
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i < B; ++i)
        fy[i + j * B] = 0.5 * (uy[i + (j - 1) * P] + uy[i + j * P]) + dt * ay[i + j * B];
    if (open_.id >= 0) close_solid_faces(t_, open_, b, fx, fy);
  });
  t_.sync_faces(uf);
}

StepStats NavierStokes::step() {
  if (!projection_) throw std::logic_error("NavierStokes::step: call refresh() first");
  StepStats st;
  // the time step
  const double cfl_dt =
      params_.stokes ? std::numeric_limits<double>::infinity() : advection_->max_dt(params_.cfl);
  dt_ = cfl_dt;
  st.dt_limit = "cfl";
  if (params_.dt_max < dt_) {
    dt_ = params_.dt_max;
    st.dt_limit = "dt_max";
  }
  if (previous_dt_ > 0.0) {
    const double grown = params_.growth * previous_dt_;
    if (grown < dt_) {
      dt_ = grown;
      st.dt_limit = "growth";
    }
    // the previous step kept while it is within the limits and above `hold` of them: the
    // implicit viscous operator (-rho / dt on its diagonal) and its Galerkin levels are then
    // built again only when the step really changes, not at every wobble of the CFL limit.
    // A step that must shrink shrinks to halfway into that band, so that a limit drifting
    // down (a flow speeding up) is followed in steps of (1 - hold) / 2, not at every step
    // (measured: the cavity's viscous levels were built again at 99% of its steps).
    if (previous_dt_ <= dt_ && previous_dt_ >= params_.hold * dt_) {
      dt_ = previous_dt_;
      st.dt_limit = "held";
    } else if (previous_dt_ > dt_) {
      dt_ *= 0.5 * (1.0 + params_.hold);
    }
  }
  st.dt = dt_;
  st.t = t_now_;
  auto run = [&](Stage s) {
    for (auto& [name, hook] : hooks_[static_cast<std::size_t>(s)]) hook(*this);
  };
  const int B = t_.block_size();
  const auto P = t_.stride();
  std::vector<double> scratch;

  run(Stage::interface);
  run(Stage::properties);
  solid_properties(scratch);

  if (advect_velocity_ && !params_.stokes) {
    advection_->advect(u.x, dt_);
    advection_->advect(u.y, dt_);
  }
  run(Stage::advection);

  // the largest viscosity the operator carries: of the cells, and of the faces and vertices
  // where they are given
  const bool stresses = stress_eta_.given();
  const double viscous = max_over_leaves(t_, scratch, [&](std::int32_t b) {
    const double* e = t_.cells(eta, b);
    double m = 0.0;
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) m = std::max(m, std::abs(e[i + j * P]));
    if (stresses) {
      const double* f = t_.face_x(stress_eta_.faces, b); // the x- then the y-faces
      for (int k = 0; k < 2 * B * (B + 1); ++k) m = std::max(m, std::abs(f[k]));
      const double* v = t_.cells(stress_eta_.vertices, b);
      for (int j = 0; j <= B; ++j)
        for (int i = 0; i <= B; ++i) m = std::max(m, std::abs(v[i + j * P]));
    }
    return m;
  });
  if (viscous > 0.0) {
    const bool guess_from_previous = params_.viscous_guess_from_previous;
    for_each_leaf(t_, [&](std::int32_t b) {
      const double* r = t_.cells(rho, b);
      double* lam = t_.cells(lambda_, b);
      for (int m = 0; m < 2; ++m) {
        double* v = t_.cells(m ? u.y : u.x, b);
        const double* gg = t_.cells(m ? g.y : g.x, b);
        const double* dv = t_.cells(m ? viscous_change_.y : viscous_change_.x, b);
        double* f = t_.cells(m ? rhs_.y : rhs_.x, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const int c = i + j * static_cast<int>(P);
            v[c] += dt_ * gg[c];
            f[c] = -r[c] * v[c] / dt_;
            lam[c] = -r[c] / dt_;
            if (guess_from_previous) v[c] += dv[c];
          }
      }
    });
    // eta and lambda = -rho / dt: the coefficients, the coarsest level and the Galerkin
    // stencils again only when they changed (a flow of constant properties and steady dt
    // builds them once)
    bool kept = false; // the coarse levels kept from an earlier step
    if (!viscosity_) {
      viscosity_ = std::make_unique<Viscosity>(t_, u, rhs_, eta, lambda_, stress_eta_);
      if (solid_.id >= 0) {
        viscosity_->set_solid(solid_);
        viscosity_->refresh();
      }
      viscosity_changed();
      changed(lambda_, lambda_seen_);
      st.viscous_rebuilt = true;
    } else if (const bool same_tree = !eta_seen_.empty();
               viscosity_changed() || changed(lambda_, lambda_seen_)) {
      // on an unchanged tree the coarse levels are made again on schedule only (see NSParams)
      kept = same_tree && steps_ % params_.viscous_rebuild_every != 0;
      viscosity_->refresh(kept);
      st.viscous_rebuilt = !kept;
    }
    const MGParams viscous_params = viscous_tolerance(viscous, scratch);
    int attempts = 0;
    st.viscous = solve_with_retry(
        "viscous", params_.viscous_method, params_.viscous_retry,
        [&](Method m, bool reset) {
          if (attempts++ > 0 && kept) { // a retry: with coarse levels made for the current eta
            viscosity_->refresh();
            kept = false;
            st.viscous_rebuilt = true;
          }
          if (reset) // the first attempt left non-finite values: start again from u + dt g
            for_each_leaf(t_, [&](std::int32_t b) {
              const double* r = t_.cells(rho, b);
              for (int c = 0; c < 2; ++c) {
                double* v = t_.cells(c ? u.y : u.x, b);
                const double* f = t_.cells(c ? rhs_.y : rhs_.x, b);
                for (int j = 0; j < B; ++j)
                  for (int i = 0; i < B; ++i) v[i + j * P] = -f[i + j * P] * dt_ / r[i + j * P];
              }
            });
          MGParams mp = viscous_params; // a retry may take more cycles
          if (attempts > 1) mp.max_cycles *= params_.retry_cycles_factor;
          return m == Method::multigrid ? viscosity_->solve(mp)
                 : m == Method::cg      ? viscosity_->solve_cg(mp)
                                        : viscosity_->solve_bicgstab(mp);
        },
        st.viscous_retried);
    // the change for the next step's guess: the solution less u* + dt g (= -f dt / rho);
    // none after a failed solve, whose change may be far from the next one's, nor without
    // the guess (the field then stays 0)
    const bool keep = guess_from_previous && st.viscous.converged;
    for_each_leaf(t_, [&](std::int32_t b) {
      const double* r = t_.cells(rho, b);
      for (int m = 0; m < 2; ++m) {
        double* v = t_.cells(m ? u.y : u.x, b);
        const double* gg = t_.cells(m ? g.y : g.x, b);
        const double* f = t_.cells(m ? rhs_.y : rhs_.x, b);
        double* dv = t_.cells(m ? viscous_change_.y : viscous_change_.x, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const int c = i + j * static_cast<int>(P);
            dv[c] = keep ? v[c] + f[c] * dt_ / r[c] : 0.0;
            v[c] -= dt_ * gg[c];
          }
      }
    });
    if (solid_.id >= 0) // the penalty left |u| below 1e-8 of the fluid's there: exactly 0
      for_each_leaf(t_, [&](std::int32_t b) {
        const double* s = t_.cells(solid_, b);
        double* vx = t_.cells(u.x, b);
        double* vy = t_.cells(u.y, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i)
            if (s[i + j * P] >= 0.5) vx[i + j * P] = vy[i + j * P] = 0.0;
      });
  }
  run(Stage::viscosity);

  if (changed(rho, rho_seen_)) {
    set_alpha();
    projection_->refresh();
  }
  face_velocity(dt_);
  st.pressure = solve_with_retry(
      "pressure", params_.pressure_method, params_.pressure_retry,
      [&, attempt = 0](Method m, bool reset) mutable {
        if (reset) std::fill(t_.data(p).begin(), t_.data(p).end(), 0.0);
        MGParams mp = params_.pressure; // a retry may take more cycles
        if (attempt++ > 0) mp.max_cycles *= params_.retry_cycles_factor;
        return projection_->solve(dt_, mp, m);
      },
      st.pressure_retried);
  projection_->correct(dt_, u);
  // g = the cell mean of a - alpha grad p on the faces; the projection took dt alpha grad p
  // off u already, the acceleration is added here
  const FaceVector flux = projection_->gradient();
  for_each_leaf(t_, [&](std::int32_t b) {
    const double* gx = t_.face_x(flux, b);
    const double* gy = t_.face_y(flux, b);
    const double* ax = t_.face_x(accel_, b);
    const double* ay = t_.face_y(accel_, b);
    double* cx = t_.cells(g.x, b);
    double* cy = t_.cells(g.y, b);
    double* vx = t_.cells(u.x, b);
    double* vy = t_.cells(u.y, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const int w = i + j * (B + 1), s = i + j * B, c = i + j * static_cast<int>(P);
        const double mean_ax = 0.5 * (ax[w] + ax[w + 1]), mean_ay = 0.5 * (ay[s] + ay[s + B]);
        cx[c] = mean_ax - 0.5 * (gx[w] + gx[w + 1]);
        cy[c] = mean_ay - 0.5 * (gy[s] + gy[s + B]);
        vx[c] += dt_ * mean_ax;
        vy[c] += dt_ * mean_ay;
      }
  });
  // a run that cannot go on stops here, before the stages that would write its state
  st.failed = !st.pressure.converged || (viscous > 0.0 && !st.viscous.converged);
  failed_steps_ = st.failed ? failed_steps_ + 1 : 0;
  const double largest = max_over_leaves(t_, scratch, [&](std::int32_t b) {
    double m = 0.0;
    for (const auto f : {u.x, u.y}) {
      const double* v = t_.cells(f, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const double a = std::abs(v[i + j * P]);
          m = (a > m || std::isnan(a)) ? a : m;
        }
    }
    return m;
  });
  if (!std::isfinite(largest)) {
    char line[160];
    std::snprintf(line, sizeof line, "step %ld (t = %.6g, dt = %.3e): the velocity is not finite", steps_,
                  t_now_, dt_);
    throw SolveFailure(line);
  }
  if (failed_steps_ >= params_.max_failed_steps) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "step %ld (t = %.6g): %d steps in a row whose solves failed even when retried", steps_,
                  t_now_, failed_steps_);
    throw SolveFailure(line);
  }
  run(Stage::projection);
  run(Stage::adapt);
  run(Stage::output);
  t_now_ += dt_;
  ++steps_;
  previous_dt_ = dt_;
  run(Stage::end_of_step);
  return st;
}

} // namespace qf
