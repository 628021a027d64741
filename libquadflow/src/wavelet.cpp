// The wavelet adaptivity criterion. The criterion and its choices are in adapt/wavelet.hpp.
#include "quadflow/adapt/wavelet.hpp"

#include "quadflow/tree/iterate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace qf {

namespace {

// e = |f - prolong(c)| for every cell (i, j) of a block (row stride P), to sink(i, j, e).
// c is cell (0, 0) of the coarser grid (row stride cs) whose cells cover the block's from
// fine cell (ox, oy) of that grid's twice-finer grid on, as in Tree::prolong.
template <class Prolong, class Sink>
inline void details(const double* a, std::ptrdiff_t P, int B, const double* c, std::ptrdiff_t cs, int ox,
                    int oy, Prolong op, Sink& sink) {
  for (int j = 0; j < B; ++j) {
    const int gy = j + oy, cj = gy >> 1, sy = (gy & 1) ? 1 : -1;
    const double* row = a + j * P;
    const double* crow = c + cj * cs;
    for (int i = 0; i < B; ++i) {
      const int gx = i + ox, ci = gx >> 1, sx = (gx & 1) ? 1 : -1;
      sink(i, j, std::abs(row[i] - op(crow + ci, cs, sx, sy)));
    }
  }
}

// details() by a family prolongation (InterGrid::family): the four fine cells of each coarse
// cell at once (ox, oy are even: a block covers whole families).
template <class Sink>
inline void family_details(const double* a, std::ptrdiff_t P, int B, const double* c, std::ptrdiff_t cs,
                           int ox, int oy, InterGrid::ProlongFamily op, Sink& sink) {
  double kids[4];
  for (int j = 0; j < B; j += 2) {
    const double* crow = c + ((j + oy) >> 1) * cs;
    for (int i = 0; i < B; i += 2) {
      op(crow + ((i + ox) >> 1), cs, kids);
      const double* f = a + i + j * P;
      sink(i, j, std::abs(f[0] - kids[0]));
      sink(i + 1, j, std::abs(f[1] - kids[1]));
      sink(i, j + 1, std::abs(f[P] - kids[2]));
      sink(i + 1, j + 1, std::abs(f[P + 1] - kids[3]));
    }
  }
}

constexpr int max_half = 32; // B / 2 for the largest block size (64)

// The detail of every cell of block b of f, to sink(i, j, e): against the parent block (its
// interior restricted, its ring filled) or, for a root, against the 2 x 2 means of the
// block and its two-layer ring.
template <class Sink> void block_details(const Tree& tree, Scalar f, std::int32_t b, Sink& sink) {
  const InterGrid& ops = tree.intergrid(f);
  const int B = tree.block_size();
  const auto P = tree.stride();
  const double* a = tree.cells(f, b);
  const auto& key = tree.topology().key(b);
  auto run = [&](const double* c, std::ptrdiff_t cs, int ox, int oy) {
    if (ops.family && !ops.weighted)
      family_details(a, P, B, c, cs, ox, oy, ops.family, sink);
    else if (ops.prolongation == prolong_bilinear) // the default, inlined
      details(
          a, P, B, c, cs, ox, oy,
          [](const double* q, std::ptrdiff_t s, int sx, int sy) { return prolong_bilinear(q, s, sx, sy); },
          sink);
    else
      details(a, P, B, c, cs, ox, oy, ops.prolongation, sink);
  };
  if (key.level > 0) {
    const std::int32_t p = tree.topology().parent(b);
    run(tree.cells(f, p), P, (key.x[0] & 1) * B, (key.x[1] & 1) * B);
    return;
  }
  // a root: parents (ci, cj), -1 <= ci, cj <= H, at [(ci + 1) + (cj + 1) * Q]
  const int H = B / 2, Q = H + 2;
  double parent[(max_half + 2) * (max_half + 2)];
  const bool average = ops.restriction == restrict_average;
  for (int cj = -1; cj <= H; ++cj)
    for (int ci = -1; ci <= H; ++ci) {
      const double* q = a + 2 * ci + 2 * cj * P;
      parent[(ci + 1) + (cj + 1) * Q] = average ? restrict_average(q, P) : ops.restriction(q, P);
    }
  run(parent + 1 + Q, Q, 0, 0);
}

struct MaxSink {
  double max = 0.0;
  bool nan = false;
  void operator()(int, int, double e) {
    max = e > max ? e : max;
    nan = nan || e != e;
  }
};

// The coarser grids the details read: every refined block restricted, every ring of the
// levels that are parents filled (one layer: a 3 x 3 prolongation reads no deeper), and the
// roots' two layers (their in-block parents read both).
void prepare(Tree& tree, Scalar f) {
  tree.restrict_all(f);
  tree.fill_ghosts_level(f, 0, Halo{2, true});
  for (int k = 1; k < tree.topology().depth(); ++k) tree.fill_ghosts_level(f, k, Halo{1, true});
}

void check_field(const Tree& tree, Scalar f, const char* what) {
  if (f.id < 0 || f.id >= tree.scalar_count())
    throw std::invalid_argument(std::string(what) + ": no such field (id " + std::to_string(f.id) + ")");
}

void check_fields(const Tree& tree, std::span<const WaveletField> fields) {
  for (const auto& wf : fields) {
    check_field(tree, wf.field, "wavelet");
    if (!(wf.tolerance > 0.0) || !std::isfinite(wf.tolerance))
      throw std::invalid_argument("wavelet: field '" + tree.name(wf.field) + "': tolerance " +
                                  std::to_string(wf.tolerance) + " is not a positive number");
  }
}

} // namespace

void wavelet_estimate(Tree& tree, std::span<const WaveletField> fields, std::vector<double>& per_block) {
  check_fields(tree, fields);
  const std::int32_t n = tree.blocks();
  per_block.assign(static_cast<std::size_t>(n), 0.0);
  for (const auto& wf : fields) {
    prepare(tree, wf.field);
    const double tol = wf.tolerance;
    const Scalar f = wf.field;
    for_each_owned_range(tree.topology(), 0, n, [&](std::int32_t b) {
      MaxSink s;
      block_details(tree, f, b, s);
      const double r = s.nan ? std::numeric_limits<double>::quiet_NaN() : s.max / tol;
      double& slot = per_block[static_cast<std::size_t>(b)];
      if (r > slot || r != r) slot = r; // a NaN stays
    });
  }
}

void wavelet_error(Tree& tree, Scalar f, Scalar out) {
  check_field(tree, f, "wavelet_error");
  check_field(tree, out, "wavelet_error");
  if (out == f) throw std::invalid_argument("wavelet_error: the output must be another field");
  prepare(tree, f);
  const auto P = tree.stride();
  for_each_leaf(tree, [&](std::int32_t b) {
    double* o = tree.cells(out, b);
    auto sink = [&](int i, int j, double e) { o[i + j * P] = e; };
    block_details(tree, f, b, sink);
  });
}

void wavelet_decisions(Tree& tree, std::span<const WaveletField> fields, const WaveletParams& params,
                       std::vector<Decision>& per_block) {
  const int max_level = params.max_level < 0 ? tree.max_level() : params.max_level;
  if (max_level < tree.log2_block() || max_level > tree.max_level())
    throw std::invalid_argument("wavelet: max_level " + std::to_string(max_level) + " not in [" +
                                std::to_string(tree.log2_block()) + ", " + std::to_string(tree.max_level()) +
                                "] (the root's and the tree's)");
  if (params.min_level > max_level)
    throw std::invalid_argument("wavelet: min_level " + std::to_string(params.min_level) + " > max_level " +
                                std::to_string(max_level));
  const double fraction = params.coarsen_fraction;
  if (!(fraction >= 0.0 && fraction <= 1.0))
    throw std::invalid_argument("wavelet: coarsen_fraction " + std::to_string(fraction) + " not in [0, 1]");
  const int min_level = std::max(params.min_level, tree.log2_block()); // nothing is coarser than a root

  std::vector<double> r;
  wavelet_estimate(tree, fields, r);
  per_block.assign(static_cast<std::size_t>(tree.blocks()), Decision::keep);
  const auto& topo = tree.topology();
  for (const auto& f : params.forced)
    if (!(f.x0 < f.x1 && f.y0 < f.y1))
      throw std::invalid_argument("wavelet: a forced region must have x0 < x1 and y0 < y1");
  const int B = tree.block_size();
  for_each_leaf(tree, [&](std::int32_t b) {
    const int l = tree.level(b);
    const double e = r[static_cast<std::size_t>(b)];
    const double h = tree.h(b), x0 = tree.x(b, 0) - 0.5 * h, y0 = tree.y(b, 0) - 0.5 * h;
    const double x1 = x0 + B * h, y1 = y0 + B * h;
    int floor_level = min_level;
    for (const auto& f : params.forced)
      if (x0 < f.x1 && f.x0 < x1 && y0 < f.y1 && f.y0 < y1)
        floor_level = std::max(floor_level, std::min(f.level, max_level));
    Decision d = Decision::keep;
    if (l < floor_level)
      d = Decision::refine;
    else if (l > max_level)
      d = Decision::coarsen;
    else if (e > 1.0 && l < max_level)
      d = Decision::refine;
    else if (l > floor_level && e < fraction && r[static_cast<std::size_t>(topo.parent(b))] < fraction)
      d = Decision::coarsen; // l > the root's level: the parent exists
    per_block[static_cast<std::size_t>(b)] = d;
  });
}

AdaptStats adapt_wavelet(Tree& tree, std::span<const WaveletField> fields, const WaveletParams& params) {
  std::vector<Decision> d;
  wavelet_decisions(tree, fields, params, d);
  return tree.adapt(d);
}

} // namespace qf
