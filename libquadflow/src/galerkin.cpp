// Galerkin multigrid on the tree's levels; the method and its choices are in
// solvers/galerkin.hpp.
#include "quadflow/solvers/galerkin.hpp"

#include "quadflow/tree/owned.hpp"

#include "quadflow/solvers/coarse.hpp"
#include "quadflow/solvers/level0_lu.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace qf {

namespace {
using Topo = Tree::Topo;

/// Which sides of a block are sides of the domain.
struct Sides {
  bool w, e, s, n;
};
Sides domain_sides(const Topo& topo, std::int32_t b) {
  return {topo.neighbour(b, Topo::direction({-1, 0})) == Topo::outside,
          topo.neighbour(b, Topo::direction({1, 0})) == Topo::outside,
          topo.neighbour(b, Topo::direction({0, -1})) == Topo::outside,
          topo.neighbour(b, Topo::direction({0, 1})) == Topo::outside};
}

/// Calls add(Px, Py, w) for the bilinear coarse cells of fine cell (X, Y) (fine and coarse
/// coordinates relative to block p and its children), a coarse ghost beyond a side moved
/// onto the cell it mirrors with the ghost's factor from `fold` (p's ring).
template <class Add>
inline void bilinear_cells(int X, int Y, int B, std::ptrdiff_t P, const Sides& side, const double* fold,
                           Add&& add) {
  const int px0 = X >> 1, py0 = Y >> 1;
  const int px1 = px0 + ((X & 1) ? 1 : -1), py1 = py0 + ((Y & 1) ? 1 : -1);
  for (int cy = 0; cy < 2; ++cy)
    for (int cx = 0; cx < 2; ++cx) {
      int Px = cx ? px1 : px0, Py = cy ? py1 : py0;
      double w = (cx ? 0.25 : 0.75) * (cy ? 0.25 : 0.75);
      const bool bx = (Px < 0 && side.w) || (Px >= B && side.e);
      const bool by = (Py < 0 && side.s) || (Py >= B && side.n);
      if (bx || by) {
        w *= fold[Px + Py * P];
        if (bx) Px = Px < 0 ? 0 : B - 1;
        if (by) Py = Py < 0 ? 0 : B - 1;
      }
      add(Px, Py, w);
    }
}

/// One fine cell's row of A P before any fold: its stencil s (radius R, (2R + 1)^2
/// couplings), spread by the bilinear P onto the W x W coarse cells from (x0, y0), ghosts
/// beyond a side included, into out. P is a product of 1D weights (3/4 on the cell's coarse
/// cell, 1/4 on the next one towards it), so A P = Wy^T (s Wx): two small products, each
/// output a short sum, where spreading coupling by coupling chains its updates through the
/// same few memory words. Near a side the row's ghosts are then folded (add_fine_row):
/// the fold is linear, so folding the row equals folding each coupling's cells, at the cost
/// of one pass over the row (most of the silo's coarse blocks touch a side).
template <int R> constexpr int spread_width() { return R + 3; }
/// floor(v / 2)
constexpr int half_floor(int v) { return v >= 0 ? v / 2 : -((1 - v) / 2); }
/// P's 1D weights for the fine cell at offset o of a fine cell of parity Par (its row's
/// window starting at ((X - R) >> 1) - 1): 3/4 on window column near_column, 1/4 on
/// far_column. They depend on the parity alone, so they are constants of the compiled
/// product, and each product term that a zero weight would make is never formed.
template <int R, int Par> constexpr int near_column(int o) {
  return half_floor(Par + o) - half_floor(Par - R) + 1;
}
template <int R, int Par> constexpr int far_column(int o) {
  return near_column<R, Par>(o) + (((Par + o) & 1) ? 1 : -1);
}
/// The row for a fine cell of parities (PX, PY): every output the sum of its nonzero terms
/// in the order of the dense products Wy^T (s Wx).
template <int R, int PX, int PY> inline void spread_row(const double* s, double* out) {
  constexpr int D = 2 * R + 1, W = spread_width<R>();
  double t[D][W] = {};
#pragma GCC unroll 8
  for (int oy = 0; oy < D; ++oy)
#pragma GCC unroll 8
    for (int ox = 0; ox < D; ++ox) {
      const double v = s[oy * D + ox];
      t[oy][near_column<R, PX>(ox - R)] += v * 0.75;
      t[oy][far_column<R, PX>(ox - R)] += v * 0.25;
    }
  for (int k = 0; k < W * W; ++k) out[k] = 0.0;
#pragma GCC unroll 8
  for (int oy = 0; oy < D; ++oy)
#pragma GCC unroll 8
    for (int c = 0; c < W; ++c) {
      out[near_column<R, PY>(oy - R) * W + c] += 0.75 * t[oy][c];
      out[far_column<R, PY>(oy - R) * W + c] += 0.25 * t[oy][c];
    }
}
template <int R> inline void spread_row(const double* s, int X, int Y, double* out) {
  switch ((X & 1) + 2 * (Y & 1)) {
  case 0:
    spread_row<R, 0, 0>(s, out);
    break;
  case 1:
    spread_row<R, 1, 0>(s, out);
    break;
  case 2:
    spread_row<R, 0, 1>(s, out);
    break;
  default:
    spread_row<R, 1, 1>(s, out);
    break;
  }
}

/// Full weighting, the row of R = P^T / 4 for coarse cell (I, J): fine cell (X, Y)'s weight.
inline double restriction_weight(int X, int Y, int I, int J, int B, std::ptrdiff_t P, const Sides& side,
                                 const double* fold) {
  double w = 0.0;
  bilinear_cells(X, Y, B, P, side, fold, [&](int Px, int Py, double v) {
    if (Px == I && Py == J) w += v;
  });
  return 0.25 * w;
}
} // namespace

struct GalerkinMG::Coarse {
  LevelZeroLU lu;
  RootGrid grid;
  std::vector<double> x;
  std::vector<LevelZeroLU::Entry> entries; // the assembly's, kept: its capacity is reused
};

GalerkinMG::GalerkinMG(Tree& tree, Fields e, Fields f, Fields work)
    : t_(tree), C_(static_cast<int>(e.size())), e_(std::move(e)), f_(std::move(f)), w_(std::move(work)) {
  if (C_ < 1 || C_ > 2 || f_.size() != e_.size() || w_.size() != e_.size())
    throw std::invalid_argument("GalerkinMG: e, f and work need one field per component (1 or 2 components)");
  for (int n = 0; n < C_; ++n) {
    const Scalar s = t_.add_scalar(t_.unused_name(t_.name(e_[static_cast<std::size_t>(n)]) + ".fold"));
    t_.copy_bc(s, e_[static_cast<std::size_t>(n)], true);
    fold_.push_back(s);
  }
}

GalerkinMG::~GalerkinMG() = default;

void GalerkinMG::fill(int k) {
  for (const auto f : e_) t_.fill_ghosts_level(f, k, Halo{2, true});
}

// Couplings of the cells of leaf block b to ghosts beyond a side move onto the cells those
// ghosts mirror, times the ghost's factor (what the tree's fill gives a ghost when the
// interior is 1 everywhere).
void GalerkinMG::fold_boundaries(std::int32_t b, double* st) const {
  const auto& topo = t_.topology();
  const int B = t_.block_size(), C = C_;
  const auto P = t_.stride();
  const Sides side = domain_sides(topo, b);
  if (!(side.w || side.e || side.s || side.n)) return;
  for (int j = 0; j < B; ++j)
    for (int i = 0; i < B; ++i) {
      if (i > 0 && i < B - 1 && j > 0 && j < B - 1) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int gx = i + dx, gy = j + dy;
          const bool bx = (gx < 0 && side.w) || (gx >= B && side.e);
          const bool by = (gy < 0 && side.s) || (gy >= B && side.n);
          if (!bx && !by) continue;
          const int mx = bx ? (gx < 0 ? 0 : B - 1) : gx, my = by ? (gy < 0 ? 0 : B - 1) : gy;
          for (int n = 0; n < C; ++n) {
            const double factor = t_.cells(fold_[static_cast<std::size_t>(n)], b)[gx + gy * P];
            for (int m = 0; m < C; ++m) {
              double* s = st + ((std::size_t(i + j * B) * C + m) * C + n) * 9;
              s[(my - j + 1) * 3 + (mx - i + 1)] += factor * s[(dy + 1) * 3 + dx + 1];
              s[(dy + 1) * 3 + dx + 1] = 0.0;
            }
          }
        }
    }
}

void GalerkinMG::build(const LeafStencil& leaf_stencil) {
  const auto& topo = t_.topology();
  const int B = t_.block_size(), C = C_, depth = topo.depth();
  // the ghosts' factors beyond the sides, every level
  for (const auto s : fold_) {
    std::fill(t_.data(s).begin(), t_.data(s).end(), 1.0);
    for (int k = 0; k <= depth; ++k) t_.fill_ghosts_level(s, k, Halo{2, true});
  }
  // where each block's stencils go, and how far they reach
  radius_.assign(static_cast<std::size_t>(t_.blocks()), 1);
  for (std::int32_t b = 0; b < t_.blocks(); ++b)
    if (!topo.is_leaf(b)) radius_[static_cast<std::size_t>(b)] = 2;
  cut_leaves_.assign(static_cast<std::size_t>(depth) + 1, {});
  cut_refined_.assign(static_cast<std::size_t>(depth) + 1, {});
  for (int k = 0; k <= depth; ++k)
    for (const auto b : t_.cut_plan(k).leaves)
      (topo.is_leaf(b) ? cut_leaves_ : cut_refined_)[static_cast<std::size_t>(k)].push_back(b);
  offset_.assign(static_cast<std::size_t>(t_.blocks()), 0);
  std::int64_t size = 0;
  for (std::int32_t b = 0; b < t_.blocks(); ++b) {
    offset_[static_cast<std::size_t>(b)] = size;
    const int D = 2 * radius(b) + 1;
    size += std::int64_t(B) * B * C * C * D * D;
  }
  // each block clears its own stencils where it writes them, on its thread; a larger tree's
  // are made room for without copying the old ones over
  if (static_cast<std::size_t>(size) > coef_.capacity()) {
    coef_ = {};
    coef_.reserve(static_cast<std::size_t>(size + size / 4));
  }
  coef_.resize(static_cast<std::size_t>(size));
  // the leaves' own, then the Galerkin products from the finest level down
  const auto leaves = t_.leaves();
  const auto nleaves = static_cast<std::int64_t>(leaves.size());
  for_each_owned_block(topo, leaves.data(), nleaves, [&](std::int32_t b) {
    double* st = coef_.data() + offset_[static_cast<std::size_t>(b)];
    std::fill(st, st + std::size_t(B) * B * C * C * 9, 0.0);
    leaf_stencil(b, st);
    fold_boundaries(b, st);
  });
  for (int k = depth - 1; k >= 0; --k)
    for_each_owned_range(topo, topo.level_begin(k), topo.level_begin(k + 1), [&](std::int32_t p) {
      if (!topo.is_leaf(p)) galerkin(p);
    });
  // level 0, assembled from its stencils
  if (!coarse_) { // kept across builds (the root blocks never change): a sparse LU's pattern is reused
    coarse_ = std::make_unique<Coarse>();
    coarse_->grid = RootGrid(t_, C);
  }
  const Domain& dom = t_.domain();
  const RootGrid& grid = coarse_->grid;
  const auto nx = grid.nx(), ny = grid.ny();
  const std::int32_t roots = topo.level_begin(1);
  std::vector<LevelZeroLU::Entry>& entries = coarse_->entries;
  entries.clear();
  for (std::int32_t b = 0; b < roots; ++b) {
    const auto& key = topo.key(b);
    const int R = radius(b), D = 2 * R + 1;
    const double* st = stencil(b);
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) {
        const std::int64_t gx = std::int64_t(key.x[0]) * B + i, gy = std::int64_t(key.x[1]) * B + j;
        for (int m = 0; m < C; ++m)
          for (int n = 0; n < C; ++n)
            for (int dy = -R; dy <= R; ++dy)
              for (int dx = -R; dx <= R; ++dx) {
                const double a =
                    st[((std::size_t(i + j * B) * C + m) * C + n) * D * D + (dy + R) * D + dx + R];
                if (a == 0.0) continue;
                std::int64_t x = gx + dx, y = gy + dy;
                if (dom.periodic_x) x = (x + nx) % nx;
                if (dom.periodic_y) y = (y + ny) % ny;
                if (x < 0 || x >= nx || y < 0 || y >= ny)
                  throw std::logic_error("GalerkinMG: a level-0 coupling beyond a side was not folded");
                entries.push_back({grid.unknown(b, i, j, m), grid.unknown(x, y, n), a});
              }
      }
  }
  const std::int64_t n = grid.unknowns();
  if (!coarse_->lu.factorize(n, entries))
    throw std::runtime_error("GalerkinMG: the level-0 operator is singular");
  coarse_->x.resize(std::size_t(n));
}

bool GalerkinMG::fine_cell(std::int32_t p, int X, int Y, std::int32_t& q, int& i, int& j) const {
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const int sx = X < 0 ? -1 : X >= 2 * B ? 1 : 0, sy = Y < 0 ? -1 : Y >= 2 * B ? 1 : 0;
  const std::int32_t owner = (sx || sy) ? topo.neighbour(p, Topo::direction({sx, sy})) : p;
  if (owner < 0 || topo.is_leaf(owner)) return false;
  const int fx = X - sx * 2 * B, fy = Y - sy * 2 * B;
  q = topo.first_child(owner) + (fx >= B ? 1 : 0) + (fy >= B ? 2 : 0);
  i = fx - (fx >= B ? B : 0);
  j = fy - (fy >= B ? B : 0);
  return true;
}

namespace {
/// Fine cell (X, Y)'s row of A P, its C x C stencils sf of radius R, spread onto the window
/// of coarse cells from (x0, y0) and added, with their restriction weights, to the rows of
/// the coarse cells I0 .. I1, J0 .. J1 of refined block p (into out, p's stencils); `fold`
/// holds each component's ghost factors beyond the sides.
template <int R>
void add_fine_row(const Tree& t, int C, const std::vector<Scalar>& fold_of, std::int32_t p, int X, int Y,
                  const double* sf, int x0, int y0, int I0, int I1, int J0, int J1, const Sides& side,
                  double* out) {
  const int B = t.block_size();
  const auto P = t.stride();
  constexpr int D = 2 * R + 1, W = spread_width<R>();
  const bool folded =
      (x0 < 0 && side.w) || (x0 + W > B && side.e) || (y0 < 0 && side.s) || (y0 + W > B && side.n);
  for (int m = 0; m < C; ++m) {
    const double* fold_m = t.cells(fold_of[static_cast<std::size_t>(m)], p);
    // the restriction weights of the cell for those coarse cells, restriction_weight's
    // sums all formed in one pass over its bilinear cells
    double wr[2][2] = {};
    bilinear_cells(X, Y, B, P, side, fold_m, [&](int Px, int Py, double v) {
      if (Px >= I0 && Px <= I1 && Py >= J0 && Py <= J1) wr[Py - J0][Px - I0] += v;
    });
    bool any = false;
    for (auto& wrow : wr)
      for (double& w : wrow) {
        w *= 0.25;
        any = any || w != 0.0;
      }
    if (!any) continue;
    for (int n = 0; n < C; ++n) {
      const double* s = sf + (std::size_t(m) * C + n) * D * D;
      double row[W * W];
      spread_row<R>(s, X, Y, row);
      if (folded) {
        // the row's coarse ghosts beyond a side moved onto the cells they mirror, times
        // their factors (component n's): the fold of bilinear_cells, applied to the row
        const double* fold = t.cells(fold_of[static_cast<std::size_t>(n)], p);
        for (int r = 0; r < W; ++r)
          for (int c = 0; c < W; ++c) {
            double& v = row[r * W + c];
            int Px = x0 + c, Py = y0 + r;
            const bool bx = (Px < 0 && side.w) || (Px >= B && side.e);
            const bool by = (Py < 0 && side.s) || (Py >= B && side.n);
            if (!(bx || by) || v == 0.0) continue;
            const double moved = v * fold[Px + Py * P];
            v = 0.0;
            if (bx) Px = Px < 0 ? 0 : B - 1;
            if (by) Py = Py < 0 ? 0 : B - 1;
            row[(Py - y0) * W + Px - x0] += moved;
          }
      }
      for (int J = J0; J <= J1; ++J)
        for (int I = I0; I <= I1; ++I) {
          const double w = wr[J - J0][I - I0];
          if (w == 0.0) continue;
          double* a = out + (std::size_t(I + J * B) * C * C + std::size_t(m) * C + n) * 25;
          // the row's entries within the coarse stencil's reach, |dx|, |dy| <= 2
          const int c0 = std::max(0, I - 2 - x0), c1 = std::min(W - 1, I + 2 - x0);
          const int r0 = std::max(0, J - 2 - y0), r1 = std::min(W - 1, J + 2 - y0);
          for (int r = r0; r <= r1; ++r) {
            double* ar = a + (y0 + r - J + 2) * 5 + x0 - I + 2;
            const double* rr = row + r * W;
            for (int c = c0; c <= c1; ++c) ar[c] += w * rr[c];
          }
        }
    }
  }
}
} // namespace

// The Galerkin stencils of refined block p (tree level k) from the level-(k + 1) stencils:
// A_p = R A P with P bilinear and R = P^T / 4. Row I of R reads the fine cells X = 2I - 1
// .. 2I + 2 (those that exist: p's children and its refined neighbours') with the weights
// of P's column I over 4, folds at the sides included. So each fine cell's row of A P (each
// fine coupling to a cell g spread by P over g's bilinear coarse cells, within two of I) is
// formed once and added, with its restriction weights, to the (at most 2 x 2) coarse cells
// whose rows read the cell. For any one coarse coupling the contributions arrive fine cell
// by fine cell in (Y, X) order, as in a gather coarse cell by coarse cell.
void GalerkinMG::galerkin(std::int32_t p) {
  const auto& topo = t_.topology();
  const int B = t_.block_size(), C = C_;
  const Sides side = domain_sides(topo, p);
  double* out = coef_.data() + offset_[static_cast<std::size_t>(p)];
  std::fill(out, out + std::size_t(B) * B * C * C * 25, 0.0);
  for (int Y = -1; Y <= 2 * B; ++Y)
    for (int X = -1; X <= 2 * B; ++X) {
      std::int32_t q;
      int i, j;
      if (!fine_cell(p, X, Y, q, i, j)) continue;
      // the coarse cells (I, J) whose weighting reads (X, Y): 2 I - 1 <= X <= 2 I + 2
      const int I0 = std::max(0, (X - 1) >> 1), I1 = std::min(B - 1, (X + 1) >> 1);
      const int J0 = std::max(0, (Y - 1) >> 1), J1 = std::min(B - 1, (Y + 1) >> 1);
      const int R = radius(q), D = 2 * R + 1;
      const double* sf = stencil(q) + std::size_t(i + j * B) * C * C * D * D;
      // the coarse cells the row reaches (a bound), ghosts beyond a side included
      const int x0 = ((X - R) >> 1) - 1, y0 = ((Y - R) >> 1) - 1;
      // the row's product and fold for the fine stencils' radius (1: leaves, 2: refined)
      R == 1 ? add_fine_row<1>(t_, C, fold_, p, X, Y, sf, x0, y0, I0, I1, J0, J1, side, out)
             : add_fine_row<2>(t_, C, fold_, p, X, Y, sf, x0, y0, I0, I1, J0, J1, side, out);
    }
}

void GalerkinMG::relax(int k, bool reverse) {
  fill(k);
  const auto& topo = t_.topology();
  relax_blocks(nullptr, topo.level_begin(k), topo.level_begin(k + 1) - topo.level_begin(k), reverse);
}

void GalerkinMG::relax_cut(int k, bool refined_only, Halo leaves_halo, bool coarser) {
  const auto& plan = coarser ? t_.cut_plan(k) : t_.level_plan(k);
  const auto& blocks = refined_only ? cut_refined_[static_cast<std::size_t>(k)] : plan.leaves;
  // the refined blocks are of level k; without `coarser`, so are the leaves relaxed
  const auto first = refined_only || coarser
                         ? blocks.begin()
                         : std::lower_bound(blocks.begin(), blocks.end(), t_.topology().level_begin(k));
  // the stencils here reach two cells; a cut with no refined block to relax (the finest)
  // needs only the ring the caller's leaves read
  const Halo halo = refined_only && blocks.empty() ? leaves_halo : Halo{2, true};
  for (const auto f : e_) t_.fill_ghosts(f, plan, halo);
  relax_blocks(blocks.data() + (first - blocks.begin()), 0, static_cast<std::int64_t>(blocks.end() - first),
               false);
}

namespace {
/// Point-coupled Gauss-Seidel over one block's cells (the C unknowns of a cell solved
/// together), its stencils of radius R: compile-time C and R, so that the stencil loops
/// unroll (the sweep reads (2R + 1)^2 C^2 coefficients per cell).
template <int C, int R>
void relax_block(const double* st, double* const* e, const double* const* f, int B, std::ptrdiff_t P,
                 bool reverse) {
  constexpr int D = 2 * R + 1;
  for (int jj = 0; jj < B; ++jj)
    for (int ii = 0; ii < B; ++ii) {
      const int i = reverse ? B - 1 - ii : ii, j = reverse ? B - 1 - jj : jj;
      const std::ptrdiff_t c = i + j * P;
      const double* sc = st + std::size_t(i + j * B) * C * C * D * D;
      // each component's neighbourhood read once for the C rows that couple to it, each
      // coupling's sum formed over the offsets in (oy, ox) order
      double sum[C][C] = {};
      for (int n = 0; n < C; ++n) {
        const double* v = e[n] + c;
        for (int oy = -R; oy <= R; ++oy)
          for (int ox = -R; ox <= R; ++ox) {
            const double value = v[ox + oy * P];
            for (int m = 0; m < C; ++m) sum[m][n] += sc[(m * C + n) * D * D + (oy + R) * D + ox + R] * value;
          }
      }
      double rhs[C], diag[C][C];
      for (int m = 0; m < C; ++m) {
        rhs[m] = f[m][c];
        for (int n = 0; n < C; ++n) {
          diag[m][n] = sc[(m * C + n) * D * D + R * D + R];
          rhs[m] -= sum[m][n] - diag[m][n] * e[n][c];
        }
      }
      if constexpr (C == 1) {
        e[0][c] = rhs[0] / diag[0][0];
      } else {
        const double det = diag[0][0] * diag[1][1] - diag[0][1] * diag[1][0];
        e[0][c] = (rhs[0] * diag[1][1] - diag[0][1] * rhs[1]) / det;
        e[1][c] = (diag[0][0] * rhs[1] - diag[1][0] * rhs[0]) / det;
      }
    }
}
} // namespace

// The blocks (list[0 .. count), or first .. first + count without a list) relaxed in
// parallel, each with its ghosts held.
void GalerkinMG::relax_blocks(const std::int32_t* list, std::int32_t first, std::int64_t count,
                              bool reverse) {
  const int B = t_.block_size(), C = C_;
  const auto P = t_.stride();
  const auto& topo = t_.topology();
  const auto block_of = [&](std::int64_t at) {
    return list ? list[at] : first + static_cast<std::int32_t>(at);
  };
  for_each_owned(topo, count, block_of, [&](std::int64_t at) {
    const std::int32_t b = block_of(at);
    double* e[2] = {t_.cells(e_[0], b), C > 1 ? t_.cells(e_[1], b) : nullptr};
    const double* f[2] = {t_.cells(f_[0], b), C > 1 ? t_.cells(f_[1], b) : nullptr};
    const double* st = stencil(b);
    if (C == 1)
      radius(b) == 1 ? relax_block<1, 1>(st, e, f, B, P, reverse)
                     : relax_block<1, 2>(st, e, f, B, P, reverse);
    else
      radius(b) == 1 ? relax_block<2, 1>(st, e, f, B, P, reverse)
                     : relax_block<2, 2>(st, e, f, B, P, reverse);
  });
}

void GalerkinMG::apply_level(int k, const Fields& in, const Fields& out) {
  const auto& topo = t_.topology();
  const int B = t_.block_size(), C = C_;
  const auto P = t_.stride();
  for (const auto f : in) t_.fill_ghosts_level(f, k, Halo{2, true});
  for_each_owned_range(topo, topo.level_begin(k), topo.level_begin(k + 1), [&](std::int32_t b) {
    const int R = radius(b), D = 2 * R + 1;
    const double* st = stencil(b);
    for (int m = 0; m < C; ++m) {
      double* o = t_.cells(out[static_cast<std::size_t>(m)], b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) {
          const int c = i + j * static_cast<int>(P);
          double sum = 0.0;
          for (int n = 0; n < C; ++n) {
            const double* s = st + ((std::size_t(i + j * B) * C + m) * C + n) * D * D;
            const double* v = t_.cells(in[static_cast<std::size_t>(n)], b);
            for (int oy = -R; oy <= R; ++oy)
              for (int ox = -R; ox <= R; ++ox) sum += s[(oy + R) * D + ox + R] * v[c + ox + oy * P];
          }
          o[c] = sum;
        }
    }
  });
}

void GalerkinMG::residual(int k) {
  apply_level(k, e_, w_);
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_owned_range(topo, topo.level_begin(k), topo.level_begin(k + 1), [&](std::int32_t b) {
    for (std::size_t m = 0; m < e_.size(); ++m) {
      double* w = t_.cells(w_[m], b);
      const double* f = t_.cells(f_[m], b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) w[i + j * P] = f[i + j * P] - w[i + j * P];
    }
  });
}

// Full weighting of the level-k residual (in w) onto level k - 1: the refined blocks' f is
// set; the leaves beside refined blocks gain what the prolongation there would read.
void GalerkinMG::restrict_to(int k) {
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const auto P = t_.stride();
  for_each_owned_range(topo, topo.level_begin(k - 1), topo.level_begin(k), [&](std::int32_t p) {
    const bool leaf = topo.is_leaf(p);
    if (leaf) {
      bool beside = false;
      for (int d = 0; d < Topo::neighbourhood && !beside; ++d) {
        const auto nb = topo.neighbours(p)[d];
        beside = nb >= 0 && nb != p && !topo.is_leaf(nb);
      }
      if (!beside) return;
    }
    const Sides side = domain_sides(topo, p);
    for (std::size_t m = 0; m < e_.size(); ++m) {
      double* f = t_.cells(f_[m], p);
      const double* fold = t_.cells(fold_[m], p);
      for (int J = 0; J < B; ++J)
        for (int I = 0; I < B; ++I) {
          double sum = 0.0;
          for (int Y = 2 * J - 1; Y <= 2 * J + 2; ++Y)
            for (int X = 2 * I - 1; X <= 2 * I + 2; ++X) {
              std::int32_t q;
              int i, j;
              if (!fine_cell(p, X, Y, q, i, j)) continue;
              sum += restriction_weight(X, Y, I, J, B, P, side, fold) * t_.cells(w_[m], q)[i + j * P];
            }
          if (leaf)
            f[I + J * P] += sum;
          else
            f[I + J * P] = sum;
        }
    }
  });
}

void GalerkinMG::prolong_add(int k) {
  const auto& topo = t_.topology();
  const int B = t_.block_size();
  const auto P = t_.stride();
  fill(k - 1); // the coarser level's final correction, its rings included
  for_each_owned_range(topo, topo.level_begin(k), topo.level_begin(k + 1), [&](std::int32_t b) {
    for (std::size_t m = 0; m < e_.size(); ++m) {
      double* e = t_.cells(e_[m], b);
      double* w = t_.cells(w_[m], b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) w[i + j * P] = e[i + j * P];
      t_.prolong(e_[m], b);
      for (int j = 0; j < B; ++j)
        for (int i = 0; i < B; ++i) e[i + j * P] += w[i + j * P];
    }
  });
}

void GalerkinMG::solve_level0() {
  auto& cs = *coarse_;
  cs.grid.gather(t_, f_, cs.x.data());
  cs.lu.solve(cs.x.data());
  cs.grid.scatter(t_, e_, cs.x.data());
}

long GalerkinMG::cycle(int nu) {
  const int depth = t_.topology().depth();
  long relaxations = 0;
  for (const auto f : e_) std::fill(t_.data(f).begin(), t_.data(f).end(), 0.0);
  for (int k = depth; k >= 1; --k) {
    for (int n = 0; n < nu; ++n) relax(k, false);
    relaxations += nu;
    residual(k);
    restrict_to(k);
  }
  solve_level0();
  for (int k = 1; k <= depth; ++k) {
    prolong_add(k);
    for (int n = 0; n < nu; ++n) relax(k, true);
    relaxations += nu;
  }
  return relaxations;
}

} // namespace qf
