// The implicit viscous operator on the multigrid cycle; the equations and choices are in
// solvers/viscosity.hpp.
#include "quadflow/solvers/viscosity.hpp"

#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/solvers/galerkin.hpp"
#include "quadflow/solvers/krylov.hpp"
#include "quadflow/tree/block_side.hpp"
#include "quadflow/tree/iterate.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace qf {

namespace {

constexpr Halo stencil_halo{1, true}; // the shear terms read the corner ghosts

/// The shear strain at the lower-left vertex of cell c, times 2h:
///   S = (du/dy + dv/dx) 2h = (u_c + u_w - u_s - u_sw) + (v_c + v_s - v_w - v_sw)
inline double strain(const double* u, const double* v, int c, std::ptrdiff_t P) {
  return (u[c] + u[c - 1] - u[c - P] - u[c - 1 - P]) + (v[c] + v[c - P] - v[c - 1] - v[c - 1 - P]);
}
/// eta at the lower-left vertex of cell c: the harmonic mean of the four cells around it
/// (0 if one of them is 0)
inline double vertex_eta(const double* e, int c, std::ptrdiff_t P) {
  const double a = e[c], b = e[c - 1], d = e[c - P], f = e[c - 1 - P];
  return a > 0.0 && b > 0.0 && d > 0.0 && f > 0.0 ? 4.0 / ((1.0 / a + 1.0 / b) + (1.0 / d + 1.0 / f)) : 0.0;
}
/// 2 eta on the face between cells of viscosities a and b: twice their harmonic mean
inline double face_eta2(double a, double b) { return a + b > 0.0 ? 4.0 * a * b / (a + b) : 0.0; }

/// No slip on the faces of an immobile solid (Viscosity::set_solid): on one block's faces
/// and vertices (the layout below), with s the solid indicator and e the cell viscosity of
/// the block and its ring. A face between a fluid cell and a solid one takes 2 eta = 4
/// eta_fluid: the solid cell's velocity, held at 0, then stands for the mirror ghost -u of a
/// wall on the face (the flux 2 eta (u - 0) / h = eta (u - (-u)) / h); a vertex that touches
/// the solid takes the harmonic mean of its four cells with the solid ones infinitely stiff,
/// 4 / sum over the fluid ones of 1 / eta (on a flat wall, 2 eta: the shear (u - 0) / h
/// across the vertex then stands for the wall's u / (h / 2)); inside the solid both are 0.
inline void solid_no_slip(const double* s, const double* e, double* fx, double* fy, double* V, int B,
                          std::ptrdiff_t P) {
  const auto in = [&](int c) { return s[c] >= 0.5; };
  for (int j = 0; j < B; ++j)
    for (int i = 0; i <= B; ++i) {
      const int c = i + j * static_cast<int>(P);
      const bool a = in(c - 1), b = in(c);
      if (a || b) fx[i + j * (B + 1)] = a && b ? 0.0 : 4.0 * (a ? e[c] : e[c - 1]);
    }
  for (int j = 0; j <= B; ++j)
    for (int i = 0; i < B; ++i) {
      const int c = i + j * static_cast<int>(P);
      const bool a = in(c - static_cast<int>(P)), b = in(c);
      if (a || b) fy[i + j * B] = a && b ? 0.0 : 4.0 * (a ? e[c] : e[c - P]);
    }
  for (int j = 0; j <= B; ++j)
    for (int i = 0; i <= B; ++i) {
      const int c = i + j * static_cast<int>(P);
      const int around[4] = {c, c - 1, c - static_cast<int>(P), c - 1 - static_cast<int>(P)};
      int solid = 0;
      double inverse = 0.0;
      for (const int q : around) {
        if (in(q))
          ++solid;
        else
          inverse += e[q] > 0.0 ? 1.0 / e[q] : std::numeric_limits<double>::infinity();
      }
      if (solid > 0)
        V[c] = solid == 4 || !(inverse < std::numeric_limits<double>::infinity()) ? 0.0 : 4.0 / inverse;
    }
}

/// The viscosity coefficients of one block: 2 eta on its x-faces (face i of row j, the west
/// side of cell (i, j), at i + j (B + 1)) and y-faces (i + j B), eta at the cells' lower-left
/// vertices (vertex of cell c at c, the cells' layout, one beyond the block each way).
struct Coefficients {
  const double* fx;
  const double* fy;
  const double* vertex;
  int B;
};

Coefficients coefficients(const Tree& t, FaceVector faces, Scalar vertices, std::int32_t b) {
  return {t.face_x(faces, b), t.face_y(faces, b), t.cells(vertices, b), t.block_size()};
}

/// The x-equation at cell (i, j) (c = i + j P), times h^2, as off - diag u_c:
///   normal stress 2 eta du/dx on the x-faces, shear stress tau = eta_v S / 2h at the
///   vertices, averaged to the y-faces' ends. The shear is the gradient of sum over
///   vertices of eta_v S^2, so the operator is symmetric and, with the normal stresses,
///   negative definite: Gauss-Seidel converges whatever the contrast.
inline void x_equation(const double* u, const double* v, const Coefficients& k, int i, int j,
                       std::ptrdiff_t P, double& off, double& diag) {
  const int c = i + j * static_cast<int>(P), f = i + j * (k.B + 1);
  const double ew = k.fx[f], ee = k.fx[f + 1];
  // the four vertices of c: lower-left (c), lower-right (c + 1), upper-left (c + P), upper-right
  const double* V = k.vertex;
  const double el = V[c], er = V[c + 1], tl = V[c + P], tr = V[c + 1 + P];
  const double shear = 0.25 * (tl * strain(u, v, c + static_cast<int>(P), P) +
                               tr * strain(u, v, c + 1 + static_cast<int>(P), P) - el * strain(u, v, c, P) -
                               er * strain(u, v, c + 1, P));
  const double shear_diag = 0.25 * (el + er + tl + tr); // u_c's weight in -shear
  off = ee * u[c + 1] + ew * u[c - 1] + shear + shear_diag * u[c];
  diag = ee + ew + shear_diag;
}

/// The y-equation at cell (i, j), times h^2, as off - diag v_c.
inline void y_equation(const double* u, const double* v, const Coefficients& k, int i, int j,
                       std::ptrdiff_t P, double& off, double& diag) {
  const int c = i + j * static_cast<int>(P), f = i + j * k.B;
  const double es = k.fy[f], en = k.fy[f + k.B];
  const double* V = k.vertex;
  const double el = V[c], er = V[c + 1], tl = V[c + P], tr = V[c + 1 + P];
  const double shear =
      0.25 * (er * strain(u, v, c + 1, P) + tr * strain(u, v, c + 1 + static_cast<int>(P), P) -
              el * strain(u, v, c, P) - tl * strain(u, v, c + static_cast<int>(P), P));
  const double shear_diag = 0.25 * (el + er + tl + tr);
  off = en * v[c + P] + es * v[c - P] + shear + shear_diag * v[c];
  diag = en + es + shear_diag;
}

/// One row of the coupled Gauss-Seidel sweep (cells (0 .. B - 1, j), u then v at each cell,
/// left to right). Along the row only three values change under an update: u and v of the
/// cell to the left, and u of the cell itself before its v. Everything else the two
/// equations read is fixed for the row, so it is gathered first, over the whole row at once
/// (no dependence from one cell to the next, so the cells' work overlaps), and the
/// sequential pass carries only
///   u_c = (Kx + ax_u u_w + ax_v v_w) / d_x,   v_c = (Ky + ay_c u_c + ay_u u_w + ay_v v_w) / d_y
/// a few operations deep, where the full equations put their whole stencil and a division
/// on the chain from one cell to the next (1.75 times slower, measured in the silo). The same
/// sweep, in the same order: the weights are those of x_equation and y_equation (the terms
/// in u_c of the x-equation and v_c of the y-equation cancel, and are left out).
// BT > 0: the block side known at compile time (the default layout's 8, its loops unrolled);
// 0: k.B and P at run time.
template <int BT>
inline void relax_row(double* u, double* v, const double* ru, const double* rv, const double* inv_dx,
                      const double* inv_dy, const Coefficients& k, int j, std::ptrdiff_t P_rt, double h2) {
  constexpr int most = 64; // Tree's largest block side
  const int B = block_side<BT>(k.B);
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  double Kx[most], ax_u[most], ax_v[most], Ky[most], ay_c[most], ay_u[most], ay_v[most];
  const int row = j * static_cast<int>(P);
  const double* ix = inv_dx + row;
  const double* iy = inv_dy + row;
  const double* V = k.vertex;
  for (int i = 0; i < B; ++i) {
    const int c = i + row, S = static_cast<int>(P);
    const double ew = k.fx[i + j * (B + 1)], ee = k.fx[i + 1 + j * (B + 1)];
    const double es = k.fy[i + j * B], en = k.fy[i + (j + 1) * B];
    const double el = V[c], er = V[c + 1], tl = V[c + S], tr = V[c + 1 + S];
    // the strains at the lower-left, lower-right, upper-left and upper-right vertices
    // without u_c, u_w and v_w; with v_c for the x-equation (added below), without for the y
    const double s0 = -u[c - S] - u[c - 1 - S] + v[c - S] - v[c - 1 - S];
    const double s1 = u[c + 1] - u[c + 1 - S] - u[c - S] + v[c + 1] + v[c + 1 - S] - v[c - S];
    const double s2 = u[c + S] + u[c + S - 1] + v[c + S] - v[c + S - 1];
    const double s3 = u[c + 1 + S] + u[c + S] - u[c + 1] + v[c + 1 + S] + v[c + 1] - v[c + S];
    const double vc = v[c];
    Kx[i] = ee * u[c + 1] + 0.25 * (tl * (s2 + vc) + tr * (s3 - vc) - el * (s0 + vc) - er * (s1 - vc)) -
            h2 * ru[c];
    ax_u[i] = ew - 0.25 * (tl + el);
    ax_v[i] = 0.25 * (el - tl);
    Ky[i] = en * v[c + S] + es * v[c - S] + 0.25 * (er * s1 + tr * s3 - el * s0 - tl * s2) - h2 * rv[c];
    ay_c[i] = 0.25 * (er - tr - el + tl);
    ay_u[i] = 0.25 * (tl - el);
    ay_v[i] = 0.25 * (el + tl);
  }
  double uw = u[row - 1], vw = v[row - 1];
  for (int i = 0; i < B; ++i) {
    const double uc = (Kx[i] + ax_u[i] * uw + ax_v[i] * vw) * ix[i];
    const double vc = (Ky[i] + ay_c[i] * uc + ay_u[i] * uw + ay_v[i] * vw) * iy[i];
    u[i + row] = uc;
    v[i + row] = vc;
    uw = uc;
    vw = vc;
  }
}

} // namespace

StressPoints add_stress_points(Tree& t, const std::string& name) {
  StressPoints s{t.add_face_vector(t.unused_name(name + ".faces")),
                 t.add_scalar(t.unused_name(name + ".vertices"))};
  t.set_transient(s.faces);
  t.set_transient(s.vertices);
  return s;
}

Viscosity::Viscosity(Tree& tree, Vector u, Vector b, Scalar eta, Scalar lambda, StressPoints at)
    : t_(tree), u_(u), b_(b), eta_given_(eta), lambda_(lambda), given_(at) {
  if (u.x.id < 0 || u.y.id < 0 || b.x.id < 0 || b.y.id < 0 || eta.id < 0)
    throw std::invalid_argument("Viscosity: the velocity, the right-hand side and eta are required");
  if ((at.faces.id >= 0) != (at.vertices.id >= 0))
    throw std::invalid_argument("Viscosity: stress viscosities need both the faces and the vertices");
  const std::string base = t_.name(u.x);
  // eta's own copy, prolonged by injection: a ghost across a resolution jump takes the
  // coarse cell's viscosity, not a bilinear mix of a stiff and a soft neighbour (which, at
  // contrasts of 1e2 and more, made the cycles diverge when a jump of eta crossed a jump of
  // resolution)
  eta_ = t_.add_scalar(t_.unused_name(base + ".veta"), intergrid_injection());
  t_.copy_bc(eta_, eta, false);
  r_ = t_.add_vector(t_.unused_name(base + ".vresidual"));
  e_ = t_.add_vector(t_.unused_name(base + ".vcorrection"));
  probe_ = t_.add_vector(t_.unused_name(base + ".vprobe"));
  image_ = t_.add_vector(t_.unused_name(base + ".vimage"));
  flux_u_ = t_.add_face_vector(t_.unused_name(base + ".vflux_u"));
  flux_v_ = t_.add_face_vector(t_.unused_name(base + ".vflux_v"));
  face_eta_ = t_.add_face_vector(t_.unused_name(base + ".veta_faces"));
  vertex_eta_ = t_.add_scalar(t_.unused_name(base + ".veta_vertices"));
  inverse_diagonal_ = t_.add_vector(t_.unused_name(base + ".vinverse_diagonal"));
  t_.set_transient(inverse_diagonal_.x); // formed again at every refresh
  t_.set_transient(inverse_diagonal_.y);
  t_.copy_bc(e_.x, u_.x, true);
  t_.copy_bc(e_.y, u_.y, true);
  t_.copy_bc(probe_.x, u_.x, true);
  t_.copy_bc(probe_.y, u_.y, true);
  for (const auto v : {r_, e_, probe_, image_}) { // set before each use
    t_.set_transient(v.x);
    t_.set_transient(v.y);
  }
  t_.set_transient(flux_u_);
  t_.set_transient(flux_v_);
  refresh();
}

void Viscosity::refresh(bool keep_preconditioner) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t blk) {
    const double* from = t_.cells(eta_given_, blk);
    double* to = t_.cells(eta_, blk);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) to[i + j * P] = from[i + j * P];
  });
  t_.restrict_all(eta_);
  if (lambda_.id >= 0) t_.restrict_all(lambda_);
  if (solid_.id >= 0) t_.restrict_all(solid_);
  compute_coefficients();
  if (keep_preconditioner) return;
  // the rediscretised coarsest level is made when a plain cycle first needs it: Galerkin
  // cycles factorise their own
  coarse_built_ = false;
  galerkin_built_ = false;
  galerkin_mode_ = false;
}

// 2 eta on every face and eta at every vertex, of every block, once: the relaxation reads
// them instead of forming harmonic means (divisions) in every sweep; and the inverses of the
// two equations' diagonals (h^2 times), for the same reason. Each block's ring of
// eta is the tree's, level by level (same-level neighbours, restrictions of refined ones,
// the injected parent where the neighbour is coarser), the same for every grid the block
// belongs to. Leaf blocks take the caller's stress viscosities instead, where given.
void Viscosity::compute_coefficients() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  const auto& topo = t_.topology();
  const bool given = given_.given();
  const bool solid = solid_.id >= 0;
  const bool helmholtz = lambda_.id >= 0;
  // 1 / diag of x_equation and y_equation, with lambda h^2 taken off
  const auto inverse_diagonals = [&](std::int32_t b) {
    const double* fx = t_.face_x(face_eta_, b);
    const double* fy = t_.face_y(face_eta_, b);
    const double* V = t_.cells(vertex_eta_, b);
    const double* lam = helmholtz ? t_.cells(lambda_, b) : nullptr;
    double* ix = t_.cells(inverse_diagonal_.x, b);
    double* iy = t_.cells(inverse_diagonal_.y, b);
    const double h2 = t_.h(b) * t_.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const int c = i + j * static_cast<int>(P);
        const double shear_diag = 0.25 * (V[c] + V[c + 1] + V[c + P] + V[c + 1 + P]);
        const double shift = lam ? lam[c] * h2 : 0.0;
        ix[c] = 1.0 / (fx[i + 1 + j * (B + 1)] + fx[i + j * (B + 1)] + shear_diag - shift);
        iy[c] = 1.0 / (fy[i + (j + 1) * B] + fy[i + j * B] + shear_diag - shift);
      }
  };
  for (int k = 0; k <= topo.depth(); ++k) {
    t_.fill_ghosts_level(eta_, k, stencil_halo);
    if (solid) t_.fill_ghosts_level(solid_, k, stencil_halo);
    for_each_level(t_, k, [&](std::int32_t b) {
      double* fx = t_.face_x(face_eta_, b);
      double* fy = t_.face_y(face_eta_, b);
      double* V = t_.cells(vertex_eta_, b);
      const auto no_slip = [&] {
        if (solid) solid_no_slip(t_.cells(solid_, b), t_.cells(eta_, b), fx, fy, V, B, P);
      };
      if (given && topo.is_leaf(b)) {
        const double* gx = t_.face_x(given_.faces, b);
        const double* gy = t_.face_y(given_.faces, b);
        const double* gv = t_.cells(given_.vertices, b);
        for (int f = 0; f < B * (B + 1); ++f) {
          fx[f] = 2.0 * gx[f];
          fy[f] = 2.0 * gy[f];
        }
        for (int j = 0; j <= B; ++j)
          for (int i = 0; i <= B; ++i) V[i + j * P] = gv[i + j * P];
        no_slip();
        inverse_diagonals(b);
        return;
      }
      const double* e = t_.cells(eta_, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i <= B; ++i) fx[i + j * (B + 1)] = face_eta2(e[i - 1 + j * P], e[i + j * P]);
      for (int j = 0; j <= B; ++j)
        for (int i = 0; i < B; ++i) fy[i + j * B] = face_eta2(e[i + (j - 1) * P], e[i + j * P]);
      for (int j = 0; j <= B; ++j)
        for (int i = 0; i <= B; ++i) {
          const int c = i + j * static_cast<int>(P);
          V[c] = vertex_eta(e, c, P);
        }
      no_slip();
      inverse_diagonals(b);
    });
  }
}

Viscosity::~Viscosity() = default;

int Viscosity::depth() const { return t_.topology().depth(); }

MGStats Viscosity::solve(const MGParams& params) {
  use_galerkin(params.galerkin);
  return mg_solve(*this, params);
}

double Viscosity::residual() { return residual_of(u_, b_, r_); }

double Viscosity::residual_of(Vector vel, Vector rhs_field, Vector out) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(vel.x, stencil_halo);
  t_.fill_ghosts(vel.y, stencil_halo);
  // the stresses on the faces each leaf owns
  for_each_leaf(t_, [&](std::int32_t b) {
    const auto o = t_.owned_faces(b);
    const double* u = t_.cells(vel.x, b);
    const double* v = t_.cells(vel.y, b);
    const double* ex = t_.face_x(face_eta_, b);
    const double* ey = t_.face_y(face_eta_, b);
    const double* V = t_.cells(vertex_eta_, b);
    double* fux = t_.face_x(flux_u_, b);
    double* fuy = t_.face_y(flux_u_, b);
    double* fvx = t_.face_x(flux_v_, b);
    double* fvy = t_.face_y(flux_v_, b);
    const double inv_h = 1.0 / t_.h(b);
    // eta_v S at the block's (B + 1)^2 vertices once (vertex c: the lower-left one of cell
    // c), where each face formed its two ends' own and a vertex was formed four times
    constexpr int most = (64 + 1) * (64 + 2 * Tree::G); // Tree's largest block, rows of P
    double shear[most];
    for (int j = 0; j <= B; ++j)
      for (int i = 0; i <= B; ++i) {
        const int c = i + j * P;
        shear[c] = V[c] * strain(u, v, c, P);
      }
    // x-face i of row j lies between cells c - 1 and c, its ends at the vertices of c and
    // c + P; y-face j of column i between c - P and c, its ends at the vertices of c and c + 1
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i) {
        const int c = i + j * P, f = i + j * (B + 1);
        fux[f] = ex[f] * (u[c] - u[c - 1]) * inv_h;
        fvx[f] = 0.25 * (shear[c] + shear[c + P]) * inv_h;
      }
    for (int j = o.ybegin; j < o.yend; ++j)
      for (int i = 0; i < B; ++i) {
        const int c = i + j * P, f = i + j * B;
        fuy[f] = 0.25 * (shear[c] + shear[c + 1]) * inv_h;
        fvy[f] = ey[f] * (v[c] - v[c - P]) * inv_h;
      }
  });
  t_.sync_faces(flux_u_);
  t_.sync_faces(flux_v_);
  return max_over_leaves(t_, scratch_, [&](std::int32_t b) {
    const double ru = divergence_residual(t_, b, flux_u_, vel.x, rhs_field.x, lambda_, out.x);
    const double rv = divergence_residual(t_, b, flux_v_, vel.y, rhs_field.y, lambda_, out.y);
    return (rv > ru || std::isnan(rv)) ? rv : ru;
  });
}

void Viscosity::restrict_residual() {
  t_.restrict_all(r_.x);
  t_.restrict_all(r_.y);
}

void Viscosity::relax(int k, bool coarser, bool refined) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  // without the coarser leaves, only the level's own rings: the others are not read
  const auto& plan = coarser ? t_.cut_plan(k) : t_.level_plan(k);
  // on Galerkin coarse levels the refined blocks relax on their stored stencils, the leaves
  // on the equations here (their stencils are the same operator, read from 5 coefficients
  // per cell instead of 36)
  if (galerkin_mode_ && refined) {
    galerkin_->relax_cut(k, true, stencil_halo, coarser);
  } else {
    t_.fill_ghosts(e_.x, plan, stencil_halo);
    t_.fill_ghosts(e_.y, plan, stencil_halo);
  }
  const auto& blocks = galerkin_mode_ ? galerkin_->leaves_of_cut(k) : plan.leaves;
  for_each_cut_leaf(t_, blocks, k, coarser, [&](std::int32_t b) {
    double* u = t_.cells(e_.x, b);
    double* v = t_.cells(e_.y, b);
    const double* ru = t_.cells(r_.x, b);
    const double* rv = t_.cells(r_.y, b);
    const double* inv_dx = t_.cells(inverse_diagonal_.x, b);
    const double* inv_dy = t_.cells(inverse_diagonal_.y, b);
    const Coefficients coef = coefficients(t_, face_eta_, vertex_eta_, b);
    const double h2 = t_.h(b) * t_.h(b);
    with_block_side(B, [&](auto side) {
      constexpr int BT = decltype(side)::value;
      for (int j = 0; j < block_side<BT>(B); ++j) relax_row<BT>(u, v, ru, rv, inv_dx, inv_dy, coef, j, P, h2);
    });
  });
}

void Viscosity::apply_level(int k, Vector in, Vector out) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  const bool helmholtz = lambda_.id >= 0;
  const auto& plan = t_.cut_plan(k);
  t_.fill_ghosts(in.x, plan, stencil_halo);
  t_.fill_ghosts(in.y, plan, stencil_halo);
  for (const auto b : plan.leaves) {
    const double* u = t_.cells(in.x, b);
    const double* v = t_.cells(in.y, b);
    double* ou = t_.cells(out.x, b);
    double* ov = t_.cells(out.y, b);
    const double* lam = helmholtz ? t_.cells(lambda_, b) : nullptr;
    const Coefficients coef = coefficients(t_, face_eta_, vertex_eta_, b);
    const double inv_h2 = 1.0 / (t_.h(b) * t_.h(b));
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const int c = i + j * P;
        double off, diag;
        x_equation(u, v, coef, i, j, P, off, diag);
        ou[c] = (off - diag * u[c]) * inv_h2 + (helmholtz ? lam[c] * u[c] : 0.0);
        y_equation(u, v, coef, i, j, P, off, diag);
        ov[c] = (off - diag * v[c]) * inv_h2 + (helmholtz ? lam[c] * v[c] : 0.0);
      }
  }
}

void Viscosity::prolong_correction(int k) {
  const auto& plan = t_.cut_plan(k - 1);
  t_.fill_ghosts(e_.x, plan, Halo{1, true});
  t_.fill_ghosts(e_.y, plan, Halo{1, true});
  for_each_level(t_, k, [&](std::int32_t b) {
    t_.prolong(e_.x, b);
    t_.prolong(e_.y, b);
  });
}

void Viscosity::apply_correction() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t b) {
    for (int m = 0; m < 2; ++m) {
      double* a = t_.cells(m ? u_.y : u_.x, b);
      const double* e = t_.cells(m ? e_.y : e_.x, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) a[i + j * P] += e[i + j * P];
    }
  });
}

// ---- the verbs BiCGStab needs (solvers/krylov.hpp) ----------------------------------------

Fields Viscosity::work_vector(int k) {
  while (static_cast<int>(krylov_.size()) <= k) {
    const auto v = t_.add_vector(t_.unused_name(t_.name(u_.x) + ".vkrylov" + std::to_string(krylov_.size())));
    t_.copy_bc(v.x, u_.x, true);
    t_.copy_bc(v.y, u_.y, true);
    t_.set_transient(v.x);
    t_.set_transient(v.y);
    krylov_.push_back(v);
  }
  const Vector v = krylov_[static_cast<std::size_t>(k)];
  return {v.x, v.y};
}

void Viscosity::apply(const Fields& in, const Fields& out) {
  residual_of(Vector{in[0], in[1]}, Vector{}, Vector{out[0], out[1]}); // -(A in), homogeneous
  combine<1>(t_, out, {-1.0}, {&out});
}

// The stencils of leaf block b for the Galerkin hierarchy: the x_equation and y_equation
// above, coefficient by coefficient, per unit area (eta's ring filled for the leaves).
void Viscosity::leaf_stencils(std::int32_t b, double* out) const {
  const int B = t_.block_size();
  const auto P = t_.stride();
  const Coefficients coef = coefficients(t_, face_eta_, vertex_eta_, b);
  const double* V = coef.vertex;
  const double* lam = lambda_.id >= 0 ? t_.cells(lambda_, b) : nullptr;
  const double inv_h2 = 1.0 / (t_.h(b) * t_.h(b));
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      const int c = i + j * static_cast<int>(P);
      double* s = out + std::size_t(i + j * B) * 4 * 9;
      auto add = [&](int m, int n, int dx, int dy, double w) {
        s[(m * 2 + n) * 9 + (dy + 1) * 3 + dx + 1] += w * inv_h2;
      };
      // w times the strain at the vertex (vx, vy) of the cell (strain())
      auto strain_at = [&](int m, int vx, int vy, double w) {
        add(m, 0, vx, vy, w);
        add(m, 0, vx - 1, vy, w);
        add(m, 0, vx, vy - 1, -w);
        add(m, 0, vx - 1, vy - 1, -w);
        add(m, 1, vx, vy, w);
        add(m, 1, vx, vy - 1, w);
        add(m, 1, vx - 1, vy, -w);
        add(m, 1, vx - 1, vy - 1, -w);
      };
      const double el = V[c], er = V[c + 1], tl = V[c + P], tr = V[c + 1 + P];
      const double ew = coef.fx[i + j * (B + 1)], ee = coef.fx[i + 1 + j * (B + 1)];
      const double es = coef.fy[i + j * B], en = coef.fy[i + (j + 1) * B];
      add(0, 0, 1, 0, ee);
      add(0, 0, -1, 0, ew);
      add(0, 0, 0, 0, -(ee + ew));
      strain_at(0, 0, 1, 0.25 * tl);
      strain_at(0, 1, 1, 0.25 * tr);
      strain_at(0, 0, 0, -0.25 * el);
      strain_at(0, 1, 0, -0.25 * er);
      add(1, 1, 0, 1, en);
      add(1, 1, 0, -1, es);
      add(1, 1, 0, 0, -(en + es));
      strain_at(1, 1, 0, 0.25 * er);
      strain_at(1, 1, 1, 0.25 * tr);
      strain_at(1, 0, 0, -0.25 * el);
      strain_at(1, 0, 1, -0.25 * tl);
      if (lam) {
        s[0 * 9 + 4] += lam[c];
        s[3 * 9 + 4] += lam[c];
      }
    }
}

GalerkinMG& Viscosity::galerkin() {
  if (!galerkin_)
    galerkin_ =
        std::make_unique<GalerkinMG>(t_, Fields{e_.x, e_.y}, Fields{r_.x, r_.y}, Fields{probe_.x, probe_.y});
  if (!galerkin_built_) {
    galerkin_->build([this](std::int32_t b, double* out) { leaf_stencils(b, out); });
    galerkin_built_ = true;
  }
  return *galerkin_;
}

MGStats Viscosity::solve_bicgstab(const MGParams& params) {
  use_galerkin(params.galerkin);
  return bicgstab_solve(*this, params);
}

// CG is preconditioned by the symmetric Galerkin V(nu, nu) cycle (the sawtooth is not
// symmetric).
MGStats Viscosity::solve_cg(const MGParams& params) {
  GalerkinMG& mg = galerkin();
  const int nu = symmetric_relaxations(params);
  const Fields rhs{r_.x, r_.y}, correction{e_.x, e_.y};
  return cg_solve(*this, params, [&](const Fields& in, const Fields& out, MGStats& st) {
    combine<1>(t_, rhs, {1.0}, {&in});
    st.relaxations += mg.cycle(nu);
    ++st.cycles;
    combine<1>(t_, out, {1.0}, {&correction});
  });
}

void Viscosity::use_galerkin(bool on) {
  if (on) galerkin();
  galerkin_mode_ = on;
}

// ---- the exact solve on level 0 (solvers/coarse.hpp) ------------------------------------

void Viscosity::setup_coarse() {
  coarse_ = std::make_unique<CoarseSolver>(
      t_, std::vector<Scalar>{probe_.x, probe_.y}, std::vector<Scalar>{image_.x, image_.y},
      [&] { apply_level(0, probe_, image_); }, false);
}

void Viscosity::coarse_solve() {
  if (galerkin_mode_) {
    galerkin_->solve_level0();
    return;
  }
  if (!coarse_built_) {
    setup_coarse();
    coarse_built_ = true;
  }
  coarse_->solve({r_.x, r_.y}, {e_.x, e_.y});
}

} // namespace qf
