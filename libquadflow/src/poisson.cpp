// Poisson-Helmholtz multigrid on the tree; the equations and choices are in
// solvers/poisson.hpp.
#include "quadflow/solvers/poisson.hpp"

#include "quadflow/solvers/finite_volume.hpp"
#include "quadflow/solvers/galerkin.hpp"
#include "quadflow/solvers/krylov.hpp"
#include "quadflow/tree/block_side.hpp"
#include "quadflow/tree/iterate.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace qf {

namespace {
const int west = Topology<2>::direction({-1, 0}), east = Topology<2>::direction({1, 0});
const int south = Topology<2>::direction({0, -1}), north = Topology<2>::direction({0, 1});
constexpr Halo five_point{1, false};

/// A row's sequential pass, left to right from the ghost west of it: e_i = (rest_i +
/// west_weight_i e_(i-1)) inverse_i, the row's other terms gathered into rest beforehand.
/// Here and in the block sweeps below, BT > 0 is the block side known at compile time (the
/// default layout's 8, the loops unrolled), 0 the run
/// time's B and P.
template <int BT>
inline void solve_row(double* e, const double* rest, const double* west_weight, const double* inverse,
                      int B_rt) {
  const int B = block_side<BT>(B_rt);
  double left = e[-1];
  for (int i = 0; i < B; ++i) {
    left = (rest[i] + west_weight[i] * left) * inverse[i];
    e[i] = left;
  }
}

/// One Gauss-Seidel sweep of a block without a resolution jump around it, row by row, left
/// to right: e_c = (a_e e_e + a_s e_s + a_n e_n - h^2 r_c + a_w e_w) / diag. Along a row only
/// the west neighbour changes under an update, so the rest is gathered over the whole row
/// first (no dependence from one cell to the next), and the sequential pass carries one
/// multiply-add and a product per cell, where the whole stencil and a division stood on the
/// chain from one cell to the next. The same sweep, in the same order. inverse: the cells'
/// 1 / diag (inverse_diagonal without jumps).
template <int BT>
inline void relax_interior_block(double* e, const double* r, const double* ax, const double* ay,
                                 const double* inverse, int B_rt, std::ptrdiff_t P_rt, double h2) {
  constexpr int most = 64; // Tree's largest block side
  const int B = block_side<BT>(B_rt);
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  double rest[most], west_weight[most];
  for (int j = 0; j < B; ++j) {
    const int row = j * static_cast<int>(P);
    for (int i = 0; i < B; ++i) {
      const int c = i + row;
      const double aw = ax[i + j * (B + 1)], ae = ax[i + 1 + j * (B + 1)];
      const double as = ay[i + j * B], an = ay[i + (j + 1) * B];
      rest[i] = ae * e[c + 1] + as * e[c - P] + an * e[c + P] - h2 * r[c];
      west_weight[i] = aw;
    }
    solve_row<BT>(e + row, rest, west_weight, inverse + row, B);
  }
}

/// The coarse value at a fine cell's position along a coarse face, quadratic through the
/// coarse cell m and its neighbours m[+-step]; sign is the side of the coarse centre the
/// fine cell lies on (the fine centre is a quarter of a coarse cell away).
inline double along_face(const double* m, std::ptrdiff_t step, int sign) {
  return m[0] + sign * (m[step] - m[-step]) * 0.125 + (m[step] - 2.0 * m[0] + m[-step]) * (1.0 / 32.0);
}

/// The ghost of a fine cell across a resolution jump, quadratic along the normal through
/// the fine cells at h/2 (inner) and 3h/2 (next) from the face and the coarse value at h
/// beyond it, taken at h/2 beyond the face: weights -1/5, 2/3, 8/15. A face's coupling
/// alpha (ghost - inner) is thus alpha (jump_next next + jump_coarse coarse) - alpha / 3
/// inner: the cell's own share goes to the diagonal.
constexpr double jump_next = -0.2, jump_inner = 2.0 / 3.0, jump_coarse = 8.0 / 15.0;
inline double jump_ghost(double inner, double next, double coarse) {
  return jump_next * next + jump_inner * inner + jump_coarse * coarse;
}

/// The coarse values a block's jump faces read (along_face), from its parent's cells cp and
/// its offset (ox, oy) in the parent's frame: beside fine row j on the west and east faces,
/// fine column i on the south and north ones.
struct CoarseFaces {
  const double* cp;
  int B, ox, oy;
  std::ptrdiff_t P;
  double west(int j) const { return along_face(cp - 1 + row(j) * P, P, sign(j + oy)); }
  double east(int j) const { return along_face(cp + ((B + ox) >> 1) + row(j) * P, P, sign(j + oy)); }
  double south(int i) const { return along_face(cp + column(i) - P, 1, sign(i + ox)); }
  double north(int i) const { return along_face(cp + column(i) + ((B + oy) >> 1) * P, 1, sign(i + ox)); }

private:
  int row(int j) const { return (j + oy) >> 1; }
  int column(int i) const { return (i + ox) >> 1; }
  static int sign(int g) { return (g & 1) ? 1 : -1; }
};

/// The same Gauss-Seidel sweep for a block beside a coarser neighbour (jw .. jn: which of its
/// faces are resolution jumps, `coarse` what they read). A jump face's coupling (jump_ghost)
/// puts the cell's share on the diagonal, the next cell's into the row's terms (or, at the
/// east face, onto the west neighbour's weight: that cell is the one just updated), and the
/// coarse value into the row's constant part.
template <int BT>
inline void relax_jump_block(double* e, const double* r, const double* ax, const double* ay,
                             const double* inverse, int B_rt, std::ptrdiff_t P_rt, double h2, bool jw,
                             bool je, bool js, bool jn, const CoarseFaces& coarse) {
  constexpr int most = 64; // Tree's largest block side
  const int B = block_side<BT>(B_rt);
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  double rest[most], west_weight[most];
  for (int j = 0; j < B; ++j) {
    const int row = j * static_cast<int>(P);
    for (int i = 0; i < B; ++i) {
      const int c = i + row;
      const double aw = ax[i + j * (B + 1)], ae = ax[i + 1 + j * (B + 1)];
      const double as = ay[i + j * B], an = ay[i + (j + 1) * B];
      double sum = -h2 * r[c], west_coupling = 0.0;
      if (jw && i == 0)
        sum += aw * (jump_next * e[c + 1] + jump_coarse * coarse.west(j));
      else
        west_coupling += aw;
      if (je && i == B - 1) {
        west_coupling += jump_next * ae;
        sum += ae * jump_coarse * coarse.east(j);
      } else
        sum += ae * e[c + 1];
      if (js && j == 0)
        sum += as * (jump_next * e[c + P] + jump_coarse * coarse.south(i));
      else
        sum += as * e[c - P];
      if (jn && j == B - 1)
        sum += an * (jump_next * e[c - P] + jump_coarse * coarse.north(i));
      else
        sum += an * e[c + P];
      rest[i] = sum;
      west_weight[i] = west_coupling;
    }
    solve_row<BT>(e + row, rest, west_weight, inverse + row, B);
  }
}

/// 1 / diag of the sweeps' equations: a jump face's coupling puts a third of its alpha on
/// the diagonal (jump_ghost); without jumps aw + ae + as + an - lambda h^2 (without lambda
/// the same bits in either order: -0 + aw is aw)
inline void inverse_diagonal(double* inverse, const double* ax, const double* ay, const double* lam, int B,
                             std::ptrdiff_t P, double h2, bool jw, bool je, bool js, bool jn) {
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      const auto c = i + j * P;
      const double aw = ax[i + j * (B + 1)], ae = ax[i + 1 + j * (B + 1)];
      const double as = ay[i + j * B], an = ay[i + (j + 1) * B];
      double diag = -(lam ? lam[c] * h2 : 0.0);
      diag += jw && i == 0 ? aw / 3.0 : aw;
      diag += je && i == B - 1 ? ae / 3.0 : ae;
      diag += js && j == 0 ? as / 3.0 : as;
      diag += jn && j == B - 1 ? an / 3.0 : an;
      inverse[c] = 1.0 / diag;
    }
}

} // namespace

Poisson::Poisson(Tree& tree, Scalar a, Scalar b, FaceVector alpha, Scalar lambda)
    : t_(tree), a_(a), b_(b), lambda_(lambda), alpha_(alpha) {
  if (a.id < 0 || b.id < 0)
    throw std::invalid_argument("Poisson: the unknown and the right-hand side are required");
  const std::string base = t_.name(a);
  r_ = t_.add_scalar(t_.unused_name(base + ".residual"));
  e_ = t_.add_scalar(t_.unused_name(base + ".correction"));
  probe_ = t_.add_scalar(t_.unused_name(base + ".probe"));
  image_ = t_.add_scalar(t_.unused_name(base + ".image"));
  flux_ = t_.add_face_vector(t_.unused_name(base + ".flux"));
  inverse_diagonal_ = t_.add_scalar(t_.unused_name(base + ".inverse_diagonal"));
  t_.copy_bc(e_, a_, true);
  t_.copy_bc(probe_, a_, true);
  // set before each use (the inverse diagonal by refresh, after every adaptation)
  for (const auto f : {r_, e_, probe_, image_, inverse_diagonal_}) t_.set_transient(f);
  t_.set_transient(flux_);
  if (alpha_.id < 0) {
    alpha_ = t_.add_face_vector(t_.unused_name(base + ".alpha"));
    std::fill(t_.data(alpha_).begin(), t_.data(alpha_).end(), 1.0);
    own_alpha_ = true;
  }
  refresh();
}

void Poisson::refresh() {
  if (own_alpha_) std::fill(t_.data(alpha_).begin(), t_.data(alpha_).end(), 1.0);
  t_.sync_faces(alpha_);
  if (lambda_.id >= 0) t_.restrict_all(lambda_);
  set_inverse_diagonal();

  // singular: no Dirichlet piece on any side that takes conditions, and no lambda
  singular_ = true;
  const Domain& dom = t_.domain();
  for (auto side : {Side::left, Side::right, Side::bottom, Side::top}) {
    if (normal_direction(side) == 0 ? dom.periodic_x : dom.periodic_y) continue;
    for (const auto& piece : t_.bc(a_, side).pieces())
      if (piece.bc.type == BCType::dirichlet) singular_ = false;
  }
  if (lambda_.id >= 0 && max_over_leaves(t_, scratch_, [&](std::int32_t blk) {
                           const double* l = t_.cells(lambda_, blk);
                           double m = 0.0;
                           for (int j = 0; j < t_.block_size(); ++j)
                             for (int i = 0; i < t_.block_size(); ++i)
                               m = std::max(m, std::abs(l[i + j * t_.stride()]));
                           return m;
                         }) > 0.0)
    singular_ = false;

  setup_coarse();
  galerkin_built_ = false;
  galerkin_mode_ = false;
}

// Every block's 1 / diag, as relax's sweeps form it (the interior's or the jump's
// equations, by the block's neighbours): once per change of alpha, lambda or the tree's
// shape, where each sweep divided anew.
void Poisson::set_inverse_diagonal() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  const auto& topo = t_.topology();
  for_each_owned_range(topo, 0, t_.blocks(), [&](std::int32_t b) {
    double* inverse = t_.cells(inverse_diagonal_, b);
    const double* ax = t_.face_x(alpha_, b);
    const double* ay = t_.face_y(alpha_, b);
    const double* lam = lambda_.id >= 0 ? t_.cells(lambda_, b) : nullptr;
    const double h2 = t_.h(b) * t_.h(b);
    const std::int32_t* nb = topo.neighbours(b);
    const bool jw = nb[west] == Tree::Topo::missing, je = nb[east] == Tree::Topo::missing;
    const bool js = nb[south] == Tree::Topo::missing, jn = nb[north] == Tree::Topo::missing;
    inverse_diagonal(inverse, ax, ay, lam, B, P, h2, jw, je, js, jn);
  });
}

Poisson::~Poisson() = default;

int Poisson::depth() const { return t_.topology().depth(); }

MGStats Poisson::solve(const MGParams& params) {
  use_galerkin(params.galerkin);
  const auto st = mg_solve(*this, params);
  if (singular_) { // fix the free constant: a has zero mean over the domain
    const double mean = integral(t_, a_, scratch_) / (t_.domain().width() * t_.domain().height());
    const int B = t_.block_size();
    const auto P = t_.stride();
    for_each_leaf(t_, [&](std::int32_t b) {
      double* a = t_.cells(a_, b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) a[i + j * P] -= mean;
    });
  }
  return st;
}

double Poisson::residual() { return residual_of(a_, b_, r_); }

double Poisson::residual_of(Scalar u, Scalar rhs_field, Scalar out) {
  const int B = t_.block_size();
  const auto P = t_.stride();
  t_.fill_ghosts(u, five_point);
  // flux densities on the faces each leaf owns
  for_each_leaf(t_, [&](std::int32_t b) {
    const auto o = t_.owned_faces(b);
    const double* a = t_.cells(u, b);
    const double* ax = t_.face_x(alpha_, b);
    const double* ay = t_.face_y(alpha_, b);
    double* fx = t_.face_x(flux_, b);
    double* fy = t_.face_y(flux_, b);
    const double inv_h = 1.0 / t_.h(b);
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i) {
        const int f = i + j * (B + 1);
        fx[f] = ax[f] * (a[i + j * P] - a[i - 1 + j * P]) * inv_h;
      }
    for (int j = o.ybegin; j < o.yend; ++j)
      for (int i = 0; i < B; ++i) {
        const int f = i + j * B;
        fy[f] = ay[f] * (a[i + j * P] - a[i + (j - 1) * P]) * inv_h;
      }
  });
  // At a resolution jump the fine side's flux uses a ghost that is quadratic along the
  // normal (through the two fine cells and the coarse value) and along the face (three
  // coarse cells): the bilinear ghost of the fill is only first order in the gradient there,
  // which doubles the error next to a jump.
  for_each_leaf(t_, [&](std::int32_t b) {
    const std::int32_t* nb = t_.topology().neighbours(b);
    if (nb[west] != Tree::Topo::missing && nb[east] != Tree::Topo::missing &&
        nb[south] != Tree::Topo::missing && nb[north] != Tree::Topo::missing)
      return;
    const auto& key = t_.topology().key(b);
    const double* a = t_.cells(u, b);
    const double* ax = t_.face_x(alpha_, b);
    const double* ay = t_.face_y(alpha_, b);
    double* fx = t_.face_x(flux_, b);
    double* fy = t_.face_y(flux_, b);
    const double inv_h = 1.0 / t_.h(b);
    const CoarseFaces coarse{t_.cells(u, t_.topology().parent(b)), B, (key.x[0] & 1) * B, (key.x[1] & 1) * B,
                             P};
    if (nb[west] == Tree::Topo::missing || nb[east] == Tree::Topo::missing)
      for (int j = 0; j < B; ++j) {
        if (nb[west] == Tree::Topo::missing) {
          const double g = jump_ghost(a[j * P], a[1 + j * P], coarse.west(j));
          fx[j * (B + 1)] = ax[j * (B + 1)] * (a[j * P] - g) * inv_h;
        }
        if (nb[east] == Tree::Topo::missing) {
          const double g = jump_ghost(a[B - 1 + j * P], a[B - 2 + j * P], coarse.east(j));
          fx[B + j * (B + 1)] = ax[B + j * (B + 1)] * (g - a[B - 1 + j * P]) * inv_h;
        }
      }
    if (nb[south] == Tree::Topo::missing || nb[north] == Tree::Topo::missing)
      for (int i = 0; i < B; ++i) {
        if (nb[south] == Tree::Topo::missing) {
          const double g = jump_ghost(a[i], a[i + P], coarse.south(i));
          fy[i] = ay[i] * (a[i] - g) * inv_h;
        }
        if (nb[north] == Tree::Topo::missing) {
          const double g = jump_ghost(a[i + (B - 1) * P], a[i + (B - 2) * P], coarse.north(i));
          fy[i + B * B] = ay[i + B * B] * (g - a[i + (B - 1) * P]) * inv_h;
        }
      }
  });
  t_.sync_faces(flux_);
  return max_over_leaves(t_, scratch_, [&](std::int32_t b) {
    return divergence_residual(t_, b, flux_, u, rhs_field, lambda_, out);
  });
}

void Poisson::restrict_residual() { t_.restrict_all(r_); }

// ---- the verbs BiCGStab needs (solvers/krylov.hpp) ----------------------------------------

Fields Poisson::work_vector(int k) {
  while (static_cast<int>(krylov_.size()) <= k) {
    const auto f = t_.add_scalar(t_.unused_name(t_.name(a_) + ".krylov" + std::to_string(krylov_.size())));
    t_.copy_bc(f, a_, true);
    t_.set_transient(f);
    krylov_.push_back(f);
  }
  return {krylov_[static_cast<std::size_t>(k)]};
}

void Poisson::apply(const Fields& in, const Fields& out) {
  residual_of(in[0], Scalar{}, out[0]); // -(A in), in with homogeneous conditions
  combine<1>(t_, out, {-1.0}, {&out});
}

// ---- the Galerkin preconditioner (solvers/galerkin.hpp) ---------------------------------

// The 5-point stencils of leaf block b, per unit area: alpha on the faces over h^2, lambda
// on the diagonal. (At a resolution jump the hierarchy's ghosts are the bilinear
// prolongation; the quadratic jump ghost stays in the operator the Krylov solver applies.)
void Poisson::leaf_stencils(std::int32_t b, double* out) const {
  const int B = t_.block_size();
  const double* ax = t_.face_x(alpha_, b);
  const double* ay = t_.face_y(alpha_, b);
  const double* lam = lambda_.id >= 0 ? t_.cells(lambda_, b) : nullptr;
  const double inv_h2 = 1.0 / (t_.h(b) * t_.h(b));
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      double* s = out + std::size_t(i + j * B) * 9;
      const double aw = ax[i + j * (B + 1)] * inv_h2, ae = ax[i + 1 + j * (B + 1)] * inv_h2;
      const double as = ay[i + j * B] * inv_h2, an = ay[i + (j + 1) * B] * inv_h2;
      s[3] += aw;
      s[5] += ae;
      s[1] += as;
      s[7] += an;
      s[4] += -(aw + ae + as + an) + (lam ? lam[i + j * static_cast<int>(t_.stride())] : 0.0);
    }
}

GalerkinMG& Poisson::galerkin() {
  if (singular_)
    throw std::invalid_argument(
        "Poisson: the Galerkin preconditioner needs a Dirichlet piece or a lambda (the "
        "problem is singular)");
  if (!galerkin_) galerkin_ = std::make_unique<GalerkinMG>(t_, Fields{e_}, Fields{r_}, Fields{probe_});
  if (!galerkin_built_) {
    galerkin_->build([this](std::int32_t b, double* out) { leaf_stencils(b, out); });
    galerkin_built_ = true;
  }
  return *galerkin_;
}

void Poisson::use_galerkin(bool on) {
  if (on) galerkin();
  galerkin_mode_ = on;
}

MGStats Poisson::solve_bicgstab(const MGParams& params) {
  use_galerkin(params.galerkin);
  return bicgstab_solve(*this, params);
}

// CG is preconditioned by the symmetric Galerkin V(nu, nu) cycle (the sawtooth is not
// symmetric).
MGStats Poisson::solve_cg(const MGParams& params) {
  GalerkinMG& mg = galerkin();
  const int nu = symmetric_relaxations(params);
  const Fields rhs{r_}, correction{e_};
  return cg_solve(*this, params, [&](const Fields& in, const Fields& out, MGStats& st) {
    combine<1>(t_, rhs, {1.0}, {&in});
    st.relaxations += mg.cycle(nu);
    ++st.cycles;
    combine<1>(t_, out, {1.0}, {&correction});
  });
}

// The level-k equation of every cell of block b, in lexicographic order:
// op(c, off, diag) with the equation off - diag e_c = h^2 r_c (times h^2: div(alpha grad e)
// + lambda e = r), the neighbours' e as they are when c is reached (Gauss-Seidel reads the
// updated ones). Next to a jump the face's ghost is jump_ghost(inner, next, coarse), its
// weight 2/3 on e_c moved to the diagonal.
template <class Op> void Poisson::for_each_equation(std::int32_t b, Scalar f, Op&& op) const {
  const double* e = t_.cells(f, b);
  const int B = t_.block_size();
  const auto P = t_.stride();
  const bool helmholtz = lambda_.id >= 0;
  const auto& topo = t_.topology();
  const double* lam = helmholtz ? t_.cells(lambda_, b) : nullptr;
  const double* ax = t_.face_x(alpha_, b);
  const double* ay = t_.face_y(alpha_, b);
  const double h2 = t_.h(b) * t_.h(b);
  const std::int32_t* nb = topo.neighbours(b);
  const bool jw = nb[west] == Tree::Topo::missing, je = nb[east] == Tree::Topo::missing;
  const bool js = nb[south] == Tree::Topo::missing, jn = nb[north] == Tree::Topo::missing;
  if (!(jw || je || js || jn)) {
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const int c = i + j * P;
        const double aw = ax[i + j * (B + 1)], ae = ax[i + 1 + j * (B + 1)];
        const double as = ay[i + j * B], an = ay[i + (j + 1) * B];
        op(c, aw * e[c - 1] + ae * e[c + 1] + as * e[c - P] + an * e[c + P],
           aw + ae + as + an - (helmholtz ? lam[c] * h2 : 0.0));
      }
    return;
  }
  const auto& key = topo.key(b);
  const CoarseFaces coarse{t_.cells(f, topo.parent(b)), B, (key.x[0] & 1) * B, (key.x[1] & 1) * B, P};
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      const int c = i + j * P;
      double off = 0.0, diag = -(helmholtz ? lam[c] * h2 : 0.0);
      // a face's coupling: to its neighbour, or at a jump (coarse_value called) its ghost's
      auto face = [&](double alpha, bool jump, double neighbour, double next, auto&& coarse_value) {
        if (!jump) {
          off += alpha * neighbour;
          diag += alpha;
        } else {
          off += alpha * (jump_next * next + jump_coarse * coarse_value());
          diag += alpha / 3.0;
        }
      };
      face(ax[i + j * (B + 1)], jw && i == 0, e[c - 1], e[c + 1], [&] { return coarse.west(j); });
      face(ax[i + 1 + j * (B + 1)], je && i == B - 1, e[c + 1], e[c - 1], [&] { return coarse.east(j); });
      face(ay[i + j * B], js && j == 0, e[c - P], e[c + P], [&] { return coarse.south(i); });
      face(ay[i + (j + 1) * B], jn && j == B - 1, e[c + P], e[c - P], [&] { return coarse.north(i); });
      op(c, off, diag);
    }
}

void Poisson::relax(int k, bool coarser, bool refined) {
  // without the coarser leaves, only the level's own rings: the others are not read
  const auto& plan = coarser ? t_.cut_plan(k) : t_.level_plan(k);
  // on Galerkin coarse levels the refined blocks relax on their stored stencils, the leaves
  // on the 5-point formula here
  if (galerkin_mode_ && refined)
    galerkin_->relax_cut(k, true, five_point, coarser);
  else
    t_.fill_ghosts(e_, plan, five_point);
  const auto& blocks = galerkin_mode_ ? galerkin_->leaves_of_cut(k) : plan.leaves;
  for_each_cut_leaf(t_, blocks, k, coarser, [&](std::int32_t b) {
    double* e = t_.cells(e_, b);
    const double* r = t_.cells(r_, b);
    const double h2 = t_.h(b) * t_.h(b);
    const std::int32_t* nb = t_.topology().neighbours(b);
    if (nb[west] != Tree::Topo::missing && nb[east] != Tree::Topo::missing &&
        nb[south] != Tree::Topo::missing && nb[north] != Tree::Topo::missing) {
      const double* inverse = t_.cells(inverse_diagonal_, b);
      with_block_side(t_.block_size(), [&](auto side) {
        relax_interior_block<decltype(side)::value>(e, r, t_.face_x(alpha_, b), t_.face_y(alpha_, b), inverse,
                                                    t_.block_size(), t_.stride(), h2);
      });
      return;
    }
    const auto& key = t_.topology().key(b);
    const int B = t_.block_size();
    const CoarseFaces coarse{t_.cells(e_, t_.topology().parent(b)), B, (key.x[0] & 1) * B, (key.x[1] & 1) * B,
                             t_.stride()};
    const double* inverse = t_.cells(inverse_diagonal_, b);
    const bool jw = nb[west] == Tree::Topo::missing, je = nb[east] == Tree::Topo::missing;
    const bool js = nb[south] == Tree::Topo::missing, jn = nb[north] == Tree::Topo::missing;
    with_block_side(B, [&](auto side) {
      relax_jump_block<decltype(side)::value>(e, r, t_.face_x(alpha_, b), t_.face_y(alpha_, b), inverse, B,
                                              t_.stride(), h2, jw, je, js, jn, coarse);
    });
  });
}

// out = A_k in on the level-k grid: the operator relax(k) solves, jump ghosts included.
void Poisson::apply_level(int k, Scalar in, Scalar out) {
  const auto& plan = t_.cut_plan(k);
  t_.fill_ghosts(in, plan, five_point);
  for_each_cut_leaf(t_, plan.leaves, k, true, [&](std::int32_t b) {
    const double* e = t_.cells(in, b);
    double* o = t_.cells(out, b);
    const double inv_h2 = 1.0 / (t_.h(b) * t_.h(b));
    for_each_equation(b, in, [&](int c, double off, double diag) { o[c] = (off - diag * e[c]) * inv_h2; });
  });
}

void Poisson::prolong_correction(int k) {
  // the parents' rings, corners included (bilinear reads the diagonal)
  t_.fill_ghosts(e_, t_.cut_plan(k - 1), Halo{1, true});
  for_each_level(t_, k, [&](std::int32_t b) { t_.prolong(e_, b); });
}

void Poisson::apply_correction() {
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_leaf(t_, [&](std::int32_t b) {
    double* a = t_.cells(a_, b);
    const double* e = t_.cells(e_, b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) a[i + j * P] += e[i + j * P];
  });
}

// ---- the exact solve on level 0 (solvers/coarse.hpp) ------------------------------------

void Poisson::setup_coarse() {
  coarse_ = std::make_unique<CoarseSolver>(
      t_, std::vector<Scalar>{probe_}, std::vector<Scalar>{image_},
      [this] { apply_level(0, probe_, image_); }, singular_);
}

void Poisson::coarse_solve() {
  if (galerkin_mode_)
    galerkin_->solve_level0();
  else
    coarse_->solve({r_}, {e_});
}

} // namespace qf
