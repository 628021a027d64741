// The Navier-Stokes time step; the equations, the stages and the choices are in
// ns/navier_stokes.hpp.
#include "quadflow/ns/navier_stokes.hpp"

#include "quadflow/tree/iterate.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace qf {

NavierStokes::NavierStokes(Tree& tree, NSParams params) : t_(tree), params_(params) {
  if (!(params_.cfl > 0.0 && params_.cfl <= 0.5))
    throw std::invalid_argument("NavierStokes: cfl must be in (0, 0.5]");
  if (!(params_.dt_max > 0.0)) throw std::invalid_argument("NavierStokes: dt_max must be positive");
  if (!(params_.growth >= 1.0)) throw std::invalid_argument("NavierStokes: growth must be >= 1");
  if (!(params_.hold > 0.0 && params_.hold <= 1.0))
    throw std::invalid_argument("NavierStokes: hold must be in (0, 1]");
  u = t_.add_vector(t_.unused_name("u"));
  g = t_.add_vector(t_.unused_name("g"));
  uf = t_.add_face_vector(t_.unused_name("uf"));
  p = t_.add_scalar(t_.unused_name("p"));
  rho = t_.add_scalar(t_.unused_name("rho"));
  eta = t_.add_scalar(t_.unused_name("eta"));
  alpha_ = t_.add_face_vector(t_.unused_name("alpha"));
  accel_ = t_.add_face_vector(t_.unused_name("u.acceleration"));
  rhs_ = t_.add_vector(t_.unused_name("u.rhs"));
  lambda_ = t_.add_scalar(t_.unused_name("u.lambda"));
  for (const auto f : {u.x, u.y, g.x, g.y, p, eta}) std::fill(t_.data(f).begin(), t_.data(f).end(), 0.0);
  std::fill(t_.data(rho).begin(), t_.data(rho).end(), 1.0);
  std::fill(t_.data(uf).begin(), t_.data(uf).end(), 0.0);
  advection_ = std::make_unique<Advection>(t_, uf);
}

NavierStokes::~NavierStokes() = default;

// Whether field f differs, anywhere on the leaves, from the copy `seen` (which then takes
// its values). Bitwise: a property that comes back to the same value is not a change.
bool NavierStokes::changed(Scalar f, Array& seen) {
  const auto& now = t_.data(f);
  if (seen.size() == now.size() && std::memcmp(seen.data(), now.data(), now.size() * sizeof(double)) == 0)
    return false;
  seen = now;
  return true;
}

void NavierStokes::add_hook(Stage stage, std::string name, Hook hook) {
  hooks_[static_cast<std::size_t>(stage)].emplace_back(std::move(name), std::move(hook));
}

void NavierStokes::refresh() {
  rho_seen_.clear(); // the tree's shape may have changed: every solver is made again below
  eta_seen_.clear();
  lambda_seen_.clear();
  changed(rho, rho_seen_);
  set_alpha();
  set_acceleration();
  if (!projection_)
    projection_ = std::make_unique<Projection>(t_, uf, p, alpha_);
  else
    projection_->refresh();
  if (!viscosity_) viscosity_ = std::make_unique<Viscosity>(t_, u, rhs_, eta, lambda_);
  face_velocity(0.0); // the face velocity of u as it is (its boundary faces from u's conditions)
}

// alpha = 1 / rho on the faces: the mean of the two cells' 1 / rho (a ghost's across a
// resolution jump or beyond a side), synchronised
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
  });
  t_.sync_faces(uf);
}

StepStats NavierStokes::step() {
  if (!projection_) throw std::logic_error("NavierStokes::step: call refresh() first");
  StepStats st;
  // the time step
  const double cfl_dt = advection_->max_dt(params_.cfl);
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
    // built again only when the step really changes, not at every wobble of the CFL limit
    if (previous_dt_ <= dt_ && previous_dt_ >= params_.hold * dt_) {
      dt_ = previous_dt_;
      st.dt_limit = "held";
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

  run(Stage::properties);

  advection_->advect(u.x, dt_);
  advection_->advect(u.y, dt_);
  run(Stage::advection);

  const double viscous = max_over_leaves(t_, scratch, [&](std::int32_t b) {
    const double* e = t_.cells(eta, b);
    double m = 0.0;
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) m = std::max(m, std::abs(e[i + j * P]));
    return m;
  });
  if (viscous > 0.0) {
    for_each_leaf(t_, [&](std::int32_t b) {
      const double* r = t_.cells(rho, b);
      double* lam = t_.cells(lambda_, b);
      for (int m = 0; m < 2; ++m) {
        double* v = t_.cells(m ? u.y : u.x, b);
        const double* gg = t_.cells(m ? g.y : g.x, b);
        double* f = t_.cells(m ? rhs_.y : rhs_.x, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) {
            const int c = i + j * static_cast<int>(P);
            v[c] += dt_ * gg[c];
            f[c] = -r[c] * v[c] / dt_;
            lam[c] = -r[c] / dt_;
          }
      }
    });
    // eta and lambda = -rho / dt: the coefficients, the coarsest level and the Galerkin
    // stencils again only when they changed (a flow of constant properties and steady dt
    // builds them once)
    if (changed(eta, eta_seen_) || changed(lambda_, lambda_seen_)) viscosity_->refresh();
    st.viscous = viscosity_->solve_bicgstab(params_.viscous);
    for_each_leaf(t_, [&](std::int32_t b) {
      for (int m = 0; m < 2; ++m) {
        double* v = t_.cells(m ? u.y : u.x, b);
        const double* gg = t_.cells(m ? g.y : g.x, b);
        for (int j = 0; j < B; ++j)
          for (int i = 0; i < B; ++i) v[i + j * P] -= dt_ * gg[i + j * P];
      }
    });
  }
  run(Stage::viscosity);

  if (changed(rho, rho_seen_)) {
    set_alpha();
    projection_->refresh();
  }
  face_velocity(dt_);
  st.pressure = projection_->project(dt_, params_.pressure, u);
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
