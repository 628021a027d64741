// Tree: block layout, ghost filling, face synchronisation and adaptation with data
// transfer. The equations and choices are in tree/tree.hpp.
#include "quadflow/tree/tree.hpp"

#include "quadflow/tree/block_side.hpp"
#include "quadflow/tree/owned.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace qf {

namespace {
/// The ghost fills and restrictions of at most this many blocks run on the calling thread:
/// a block's fill is a few hundred nanoseconds of copies, too little to share, and on two
/// threads the silo ran 10 % faster with every fill of its trees (a few hundred blocks) on the
/// calling thread than with those above 64 blocks split (docs/silo.md, "Two threads").
constexpr std::int64_t ghost_serial_max = 1024;

constexpr int dir(int dx, int dy) { return Topology<2>::direction({dx, dy}); }
const int west = dir(-1, 0), east = dir(1, 0), south = dir(0, -1), north = dir(0, 1);

/// The ring of depth D of block b (a: its first cell; block n's first cell is a + (n - b) S)
/// from the same-level neighbours nb: d rows (south, north) or d columns (west, east) from
/// each side neighbour's edge, d x d corners from the diagonal ones. BT and D known at
/// compile time (BT = 0, D = 0: the runtime B and d) let the default layout's copies be
/// unrolled into straight moves: the ghost fills run before every relaxation, and these
/// copies were two thirds of their work (docs/tree.md, "What it costs").
template <int BT, int D>
void copy_same_level_rings(double* a, const std::int32_t* nb, std::int32_t b, std::ptrdiff_t S, int B_rt,
                           std::ptrdiff_t P_rt, int d_rt, bool corners) {
  const int B = block_side<BT>(B_rt), d = D > 0 ? D : d_rt;
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  const auto block = [&](std::int32_t n) { return a + (n - b) * S; };
  if (nb[south] >= 0) {
    const double* s = block(nb[south]) + B * P;
    for (int j = -d; j < 0; ++j)
      for (int i = 0; i < B; ++i) a[i + j * P] = s[i + j * P];
  }
  if (nb[north] >= 0) {
    const double* s = block(nb[north]) - B * P;
    for (int j = B; j < B + d; ++j)
      for (int i = 0; i < B; ++i) a[i + j * P] = s[i + j * P];
  }
  if (nb[west] >= 0) {
    const double* s = block(nb[west]) + B;
    for (int j = 0; j < B; ++j)
      for (int i = -d; i < 0; ++i) a[i + j * P] = s[i + j * P];
  }
  if (nb[east] >= 0) {
    const double* s = block(nb[east]) - B;
    for (int j = 0; j < B; ++j)
      for (int i = B; i < B + d; ++i) a[i + j * P] = s[i + j * P];
  }
  if (corners)
    for (int c : {0, 2, 6, 8}) {
      if (nb[c] < 0) continue;
      const int ox = c % 3 - 1, oy = c / 3 - 1;
      const int i0 = ox < 0 ? -d : B, j0 = oy < 0 ? -d : B;
      const double* s = block(nb[c]) - ox * B - oy * B * P;
      for (int j = j0; j < j0 + d; ++j)
        for (int i = i0; i < i0 + d; ++i) a[i + j * P] = s[i + j * P];
    }
}

/// The default restriction of one child block into its quadrant of the parent, inlined:
/// vertical pair sums first (unit stride, vectorised), then the horizontal pairs; the same
/// additions as restrict_average, in the same order. BT as above.
template <int BT>
void restrict_average_quadrant(const double* child, double* dst, int B_rt, std::ptrdiff_t P_rt) {
  const int B = block_side<BT>(B_rt), half = B / 2;
  const std::ptrdiff_t P = block_stride<BT>(P_rt);
  double column[64];
  for (int j = 0; j < half; ++j) {
    const double* r0 = child + 2 * j * P;
    const double* r1 = r0 + P;
    for (int i = 0; i < B; ++i) column[i] = r0[i] + r1[i];
    for (int i = 0; i < half; ++i) dst[i + j * P] = 0.25 * (column[2 * i] + column[2 * i + 1]);
  }
}
} // namespace

Tree::Tree(const Domain& domain, TreeOptions options) : domain_(domain), options_(options) {
  B_ = options.block_size;
  if (B_ < 2 || B_ > 64 || (B_ & (B_ - 1)) != 0)
    throw std::invalid_argument("Tree: block_size " + std::to_string(B_) +
                                " is not a power of two in [2, 64]");
  if (domain.nx < 1 || domain.ny < 1) throw std::invalid_argument("Tree: root box counts must be >= 1");
  if (!(domain.box > 0.0)) throw std::invalid_argument("Tree: box size must be > 0");
  log2B_ = 0;
  while ((1 << log2B_) < B_) ++log2B_;
  if (options.max_level < log2B_ || options.max_level - log2B_ > 24)
    throw std::invalid_argument("Tree: max_level " + std::to_string(options.max_level) +
                                " must be in [log2(block_size) = " + std::to_string(log2B_) + ", " +
                                std::to_string(log2B_ + 24) + "]");
  P_ = B_ + 2 * G;
  S_ = static_cast<std::size_t>(P_ * P_);
  F_ = static_cast<std::size_t>(2 * B_ * (B_ + 1));
  const int top = options.max_level - log2B_;
  topo_ = Topo({domain.nx, domain.ny}, {domain.periodic_x, domain.periodic_y}, top);
  h_.resize(static_cast<std::size_t>(top) + 1);
  for (int k = 0; k <= top; ++k) h_[k] = domain.box / static_cast<double>(std::int64_t(1) << (k + log2B_));
  derive_caches();
}

// ---- fields ------------------------------------------------------------------------------

Scalar Tree::add_scalar(const std::string& name, InterGrid ops) {
  if (find_scalar(name).id >= 0 || find_face_vector(name).id >= 0)
    throw std::invalid_argument("Tree: a field named '" + name + "' exists already");
  CellField f;
  f.name = name;
  f.ops = std::move(ops);
  f.data.assign(S_ * static_cast<std::size_t>(blocks()), 0.0);
  cells_.push_back(std::move(f));
  return Scalar{scalar_count() - 1};
}

Vector Tree::add_vector(const std::string& name, InterGrid ops) {
  Vector v;
  v.x = add_scalar(name + ".x", ops);
  v.y = add_scalar(name + ".y", ops);
  return v;
}

FaceVector Tree::add_face_vector(const std::string& name) {
  if (find_scalar(name).id >= 0 || find_face_vector(name).id >= 0)
    throw std::invalid_argument("Tree: a field named '" + name + "' exists already");
  faces_.push_back({name, Array(F_ * static_cast<std::size_t>(blocks()), 0.0), false});
  return FaceVector{face_count() - 1};
}

std::string Tree::unused_name(const std::string& base) const {
  std::string name = base;
  for (int n = 2; find_scalar(name).id >= 0 || find_face_vector(name).id >= 0; ++n)
    name = base + std::to_string(n);
  return name;
}

Scalar Tree::find_scalar(const std::string& name) const {
  for (int i = 0; i < scalar_count(); ++i)
    if (cells_[i].name == name) return Scalar{i};
  return Scalar{-1};
}

FaceVector Tree::find_face_vector(const std::string& name) const {
  for (int i = 0; i < face_count(); ++i)
    if (faces_[i].name == name) return FaceVector{i};
  return FaceVector{-1};
}

void Tree::retain_fields(const std::vector<std::string>& cell_names,
                         const std::vector<std::string>& face_names) {
  const auto listed = [](const std::vector<std::string>& names, const std::string& name) {
    return std::find(names.begin(), names.end(), name) != names.end();
  };
  std::erase_if(cells_, [&](const CellField& f) { return !listed(cell_names, f.name); });
  std::erase_if(faces_, [&](const FaceField& f) { return !listed(face_names, f.name); });
}

std::size_t Tree::memory_bytes() const {
  std::size_t bytes = sizeof(*this) + topo_.memory_bytes() + h_.capacity() * sizeof(double) +
                      owned_.capacity() * sizeof(OwnedFaces) + plan_.bytes() +
                      spare_.capacity() * sizeof(double);
  for (const auto& p : cut_plans_) bytes += p.bytes();
  for (const auto& p : level_plans_) bytes += p.bytes();
  for (const auto& f : cells_) bytes += sizeof(f) + f.data.capacity() * sizeof(double);
  for (const auto& f : faces_) bytes += sizeof(f) + f.data.capacity() * sizeof(double);
  return bytes;
}

SideBC& Tree::side_bc(Scalar f, Side s) {
  if (f.id < 0 || f.id >= scalar_count()) throw std::invalid_argument("Tree::set_bc: no such field");
  const bool periodic = normal_direction(s) == 0 ? domain_.periodic_x : domain_.periodic_y;
  if (periodic)
    throw std::invalid_argument("Tree::set_bc: field '" + cells_[f.id].name + "': side " +
                                std::to_string(static_cast<int>(s)) + " is periodic and takes no condition");
  return cells_[f.id].bc[static_cast<int>(s)];
}

// ---- caches ------------------------------------------------------------------------------

void Tree::derive_caches() {
  const auto n = static_cast<std::size_t>(blocks());
  owned_.assign(n, OwnedFaces{0, B_, 0, B_});
  for (const auto b : leaves()) {
    auto own = [&](int lo, int hi) {
      const auto l = topo_.neighbour(b, lo), u = topo_.neighbour(b, hi);
      const int begin = (l >= 0 && !topo_.is_leaf(l)) ? 1 : 0;
      const int end = (u == Topo::missing || u == Topo::outside) ? B_ + 1 : B_;
      return std::pair{begin, end};
    };
    const auto [xb, xe] = own(west, east);
    const auto [yb, ye] = own(south, north);
    owned_[b] = {xb, xe, yb, ye};
  }

  plan_ = plan_fill(topo_.depth());
  cut_plans_.clear();
  level_plans_.clear();
}

// The plan for the tree cut at level k (its leaves: the blocks of level k and the leaves
// coarser than k; k = depth gives the tree itself).
//   Which rings to fill: the cut leaves', and the parents' of every block whose ring is
//   prolonged somewhere (a missing neighbour), transitively.
//   Which refined blocks to restrict: refined (below the cut) neighbours of those (copied
//   from) and refined blocks among them (whose interior the prolongation reads). Each is
//   restricted from its children as they stand, without restricting its refined children
//   first: by the 2:1 balance the cells a ring reads lie over children that are leaves (a
//   refined child there would put leaves two levels apart), so deeper restriction would only
//   pay for values nobody reads. Tree.FillGhostsReadsOnlyWhatItRestricts checks this with NaN
//   planted in every unrestricted refined block.
//   With own_level_only, the rings to fill start from the cut's level-k blocks alone.
Tree::FillPlan Tree::plan_fill(int k, bool own_level_only) const {
  const auto n = static_cast<std::size_t>(topo_.level_begin(k + 1));
  FillPlan plan;
  plan.leaf.assign(n, 0);
  for (std::size_t b = 0; b < n; ++b)
    plan.leaf[b] =
        topo_.key(static_cast<std::int32_t>(b)).level == k || topo_.is_leaf(static_cast<std::int32_t>(b));
  std::vector<char> fill(plan.leaf), restrict(n, 0);
  if (own_level_only)
    for (std::size_t b = 0; b < static_cast<std::size_t>(topo_.level_begin(k)); ++b) fill[b] = 0;
  for (auto b = static_cast<std::int32_t>(n) - 1; b >= 0; --b) {
    if (!fill[b]) continue;
    for (int d = 0; d < Topo::neighbourhood; ++d)
      if (d != Topo::self && topo_.neighbour(b, d) == Topo::missing) fill[topo_.parent(b)] = 1;
  }
  for (std::size_t b = 0; b < n; ++b) {
    if (!fill[b]) continue;
    if (!plan.leaf[b]) restrict[b] = 1;
    for (int d = 0; d < Topo::neighbourhood; ++d) {
      const auto nb = topo_.neighbour(static_cast<std::int32_t>(b), d);
      if (nb >= 0 && !plan.leaf[static_cast<std::size_t>(nb)]) restrict[static_cast<std::size_t>(nb)] = 1;
    }
  }
  for (std::size_t b = 0; b < n; ++b) {
    if (fill[b]) plan.fill_order.push_back(static_cast<std::int32_t>(b));
    if (plan.leaf[b]) plan.leaves.push_back(static_cast<std::int32_t>(b));
  }
  for (std::size_t b = n; b-- > 0;)
    if (restrict[b]) plan.restrict_order.push_back(static_cast<std::int32_t>(b));
  // where each level starts in the two orders
  auto levels = [&](const std::vector<std::int32_t>& order, std::vector<std::size_t>& begin) {
    begin.assign(1, 0);
    for (std::size_t m = 1; m < order.size(); ++m)
      if (topo_.key(order[m]).level != topo_.key(order[m - 1]).level) begin.push_back(m);
    begin.push_back(order.size());
    if (order.empty()) begin.assign(1, 0);
  };
  levels(plan.fill_order, plan.fill_levels);
  levels(plan.restrict_order, plan.restrict_levels);
  return plan;
}

const Tree::FillPlan& Tree::cut_plan(int k) const {
  if (k < 0 || k > topo_.depth()) throw std::invalid_argument("Tree::cut_plan: level out of range");
  if (cut_plans_.size() != static_cast<std::size_t>(topo_.depth()) + 1)
    cut_plans_.assign(topo_.depth() + 1, {});
  auto& plan = cut_plans_[static_cast<std::size_t>(k)];
  if (plan.leaf.empty()) plan = plan_fill(k);
  return plan;
}

const Tree::FillPlan& Tree::level_plan(int k) const {
  if (k < 0 || k > topo_.depth()) throw std::invalid_argument("Tree::level_plan: level out of range");
  if (level_plans_.size() != static_cast<std::size_t>(topo_.depth()) + 1)
    level_plans_.assign(topo_.depth() + 1, {});
  auto& plan = level_plans_[static_cast<std::size_t>(k)];
  if (plan.leaf.empty()) plan = plan_fill(k, true);
  return plan;
}

// ---- restriction and prolongation --------------------------------------------------------

void Tree::restrict_block(Scalar f, std::int32_t b) {
  const auto& ops = cells_[f.id].ops;
  double* parent = cells(f, b);
  const int half = B_ / 2;
  const auto first = topo_.first_child(b);
  for (int c = 0; c < Topo::children; ++c) {
    const double* child = cells(f, first + c);
    double* dst = parent + (c & 1) * half + (c >> 1) * half * P_;
    if (ops.restriction == restrict_average) {
      with_block_side(
          B_, [&](auto side) { restrict_average_quadrant<decltype(side)::value>(child, dst, B_, P_); });
    } else {
      for (int j = 0; j < half; ++j)
        for (int i = 0; i < half; ++i) dst[i + j * P_] = ops.restriction(child + 2 * i + 2 * j * P_, P_);
    }
  }
}

void Tree::restrict_all(Scalar f) {
  for (int k = topo_.depth() - 1; k >= 0; --k) restrict_level(f, k);
}

void Tree::restrict_level(Scalar f, int k) {
  if (k < 0 || k >= topo_.depth()) return; // the finest level has no children
  const std::int32_t b0 = topo_.level_begin(k), b1 = topo_.level_begin(k + 1);
  for_each_owned_range(
      topo_, b0, b1,
      [&](std::int32_t b) {
        if (!topo_.is_leaf(b)) restrict_block(f, b);
      },
      ghost_serial_max);
}

// Cells [x0, x1) x [y0, y1) of block b (local indices, ghosts allowed) from its parent.
void Tree::prolong_ghosts(CellField& cf, std::int32_t b, int x0, int x1, int y0, int y1) {
  const auto& k = topo_.key(b);
  const std::int32_t p = topo_.parent(b);
  const double* coarse = cf.data.data() + p * S_ + G * P_ + G;
  double* fine = cf.data.data() + b * S_ + G * P_ + G;
  const int ox = (k.x[0] & 1) * B_, oy = (k.x[1] & 1) * B_;
  auto region = [&](auto op) {
    for (int j = y0; j < y1; ++j) {
      const int gy = j + oy;
      const int cj = gy >> 1, sy = (gy & 1) ? 1 : -1;
      for (int i = x0; i < x1; ++i) {
        const int gx = i + ox;
        const int ci = gx >> 1, sx = (gx & 1) ? 1 : -1;
        fine[i + j * P_] = op(coarse + ci + cj * P_, P_, sx, sy);
      }
    }
  };
  // whole families (a region from an even fine cell of the parent's frame, even extents: new
  // blocks, and rings two deep) by the family operator, each coarse cell's work done once
  const bool aligned =
      ((x0 + ox) & 1) == 0 && ((y0 + oy) & 1) == 0 && ((x1 - x0) & 1) == 0 && ((y1 - y0) & 1) == 0;
  if (cf.ops.family && !cf.ops.weighted && aligned) {
    const auto op = cf.ops.family;
    double kids[4];
    for (int j = y0; j < y1; j += 2) {
      const int cj = (j + oy) >> 1;
      for (int i = x0; i < x1; i += 2) {
        op(coarse + ((i + ox) >> 1) + cj * P_, P_, kids);
        double* q = fine + i + j * P_;
        q[0] = kids[0];
        q[1] = kids[1];
        q[P_] = kids[2];
        q[P_ + 1] = kids[3];
      }
    }
  } else if (cf.ops.prolongation == prolong_bilinear && !cf.ops.weighted && aligned) {
    // the default on whole families: each quadrant's formula with its signs constant, the
    // index work done once a coarse cell (the same values as cell by cell)
    for (int j = y0; j < y1; j += 2) {
      const int cj = (j + oy) >> 1;
      for (int i = x0; i < x1; i += 2) {
        const double* c = coarse + ((i + ox) >> 1) + cj * P_;
        double* q = fine + i + j * P_;
        q[0] = prolong_bilinear(c, P_, -1, -1);
        q[1] = prolong_bilinear(c, P_, 1, -1);
        q[P_] = prolong_bilinear(c, P_, -1, 1);
        q[P_ + 1] = prolong_bilinear(c, P_, 1, 1);
      }
    }
  } else if (cf.ops.weighted && cf.ops.weight >= 0) {
    // the weight field's coarse cells at the same place (every field has the same layout)
    const double* weight = cells_[static_cast<std::size_t>(cf.ops.weight)].data.data() + p * S_ + G * P_ + G;
    const auto op = cf.ops.weighted;
    region([&](const double* q, std::ptrdiff_t stride, int sx, int sy) {
      return op(q, weight + (q - coarse), stride, sx, sy);
    });
  } else if (cf.ops.prolongation == prolong_bilinear)
    region(prolong_bilinear); // the default, inlined
  else
    region(cf.ops.prolongation);
}

void Tree::prolong(Scalar f, std::int32_t b) { prolong_ghosts(cells_[f.id], b, 0, B_, 0, B_); }

// ---- ghost filling -----------------------------------------------------------------------

void Tree::fill_block_ghosts(Scalar f, std::int32_t b, Halo halo) {
  auto& cf = cells_[f.id];
  double* a = cells(f, b);
  const int B = B_, d = halo.depth;
  const auto P = P_;
  const std::int32_t* nb = topo_.neighbours(b);
  const auto S = static_cast<std::ptrdiff_t>(S_);
  with_block_side(B, [&](auto side) {
    constexpr int BT = decltype(side)::value;
    if constexpr (BT > 0) { // the depths of the default halos compiled too
      if (d == 1) return copy_same_level_rings<BT, 1>(a, nb, b, S, B, P, d, halo.corners);
      if (d == 2) return copy_same_level_rings<BT, 2>(a, nb, b, S, B, P, d, halo.corners);
    }
    copy_same_level_rings<0, 0>(a, nb, b, S, B, P, d, halo.corners);
  });
  // regions whose neighbour is coarser: prolonged from the parent's ring
  const int lo[3] = {-d, 0, B}, hi[3] = {0, B, B + d};
  for (int c = 0; c < Topo::neighbourhood; ++c) {
    if (nb[c] != Topo::missing) continue;
    const int ox = c % 3, oy = c / 3;
    if (ox != 1 && oy != 1 && !halo.corners) continue;
    prolong_ghosts(cf, b, lo[ox], hi[ox], lo[oy], hi[oy]);
  }
  boundary_ghosts(cf, a, b, halo);
}

void Tree::boundary_ghosts(const CellField& cf, double* a, std::int32_t b, Halo halo) const {
  bool w = topo_.neighbour(b, west) == Topo::outside, e = topo_.neighbour(b, east) == Topo::outside;
  bool s = topo_.neighbour(b, south) == Topo::outside, n = topo_.neighbour(b, north) == Topo::outside;
  if (!(w || e || s || n)) return;
  const int d = halo.depth, corner = halo.corners ? d : 0;
  const double hb = h(b);
  const double xl = domain_.x0, xr = domain_.x0 + domain_.width();
  const double yb = domain_.y0, yt = domain_.y0 + domain_.height();
  // a side under one constant condition: the ghosts without the pieces' lookup
  const auto constant_side = [&](int side, double* first, std::ptrdiff_t along, std::ptrdiff_t out,
                                 int count) {
    const BC* bc = cf.bc[side].constant();
    if (!bc) return false;
    for (int k = 1; k <= d; ++k) {
      const double* mirror = first + (k - 1) * -out;
      double* ghost = first + k * out;
      if (bc->type == BCType::dirichlet)
        for (int m = 0; m < count; ++m) ghost[m * along] = 2.0 * bc->value - mirror[m * along];
      else
        for (int m = 0; m < count; ++m)
          ghost[m * along] = mirror[m * along] + 2.0 * ((k - 0.5) * hb) * bc->value;
    }
    return true;
  };
  // the west and east rings' rows (the corners belong to them unless south or north is a side)
  const int j0 = s ? 0 : -corner, j1 = n ? B_ : B_ + corner;
  // the ring's column beyond the side at distance k is first + k * out, its mirror first - (k - 1) * out
  if (w && constant_side(0, a + j0 * P_, P_, -1, j1 - j0)) w = false;
  if (e && constant_side(1, a + j0 * P_ + B_ - 1, P_, 1, j1 - j0)) e = false;
  if (w || e) {
    for (int j = j0; j < j1; ++j) {
      const double yc = y(b, j), t0 = yc - 0.5 * hb, t1 = yc + 0.5 * hb;
      double* row = a + j * P_;
      for (int k = 1; k <= d; ++k) {
        const double delta = (k - 0.5) * hb;
        if (w)
          row[-k] = cf.bc[0].ghost(t0, t1, row[k - 1], delta, [&](double t) { return std::pair{xl, t}; });
        if (e)
          row[B_ - 1 + k] = cf.bc[1].ghost(t0, t1, row[B_ - k], delta, [&](double t) {
            return std::pair{xr, t};
          });
      }
    }
  }
  if (s && constant_side(2, a - corner, 1, -P_, B_ + 2 * corner)) s = false;
  if (n && constant_side(3, a - corner + (B_ - 1) * P_, 1, P_, B_ + 2 * corner)) n = false;
  if (s || n) {
    for (int i = -corner; i < B_ + corner; ++i) {
      const double xc = x(b, i), t0 = xc - 0.5 * hb, t1 = xc + 0.5 * hb;
      for (int k = 1; k <= d; ++k) {
        const double delta = (k - 0.5) * hb;
        if (s)
          a[i - k * P_] = cf.bc[2].ghost(t0, t1, a[i + (k - 1) * P_], delta, [&](double t) {
            return std::pair{t, yb};
          });
        if (n)
          a[i + (B_ - 1 + k) * P_] = cf.bc[3].ghost(t0, t1, a[i + (B_ - k) * P_], delta, [&](double t) {
            return std::pair{t, yt};
          });
      }
    }
  }
}

// Level by level, each level's blocks in parallel: a block's restriction writes only its own
// cells and reads its children's; its ring fill writes only its ring and reads same-level
// interiors and its parent's ring, finished one level up. No reduction, so the bits do not
// depend on the thread count.
void Tree::fill_ghosts(Scalar f, const FillPlan& plan, Halo halo) {
  if (halo.depth < 1 || halo.depth > G)
    throw std::invalid_argument("Tree::fill_ghosts: halo depth " + std::to_string(halo.depth) +
                                " not in [1, 2]");
  for (std::size_t l = 0; l + 1 < plan.restrict_levels.size(); ++l) {
    const auto b0 = static_cast<std::int64_t>(plan.restrict_levels[l]);
    const auto b1 = static_cast<std::int64_t>(plan.restrict_levels[l + 1]);
    for_each_owned_block(
        topo_, plan.restrict_order.data() + b0, b1 - b0, [&](std::int32_t b) { restrict_block(f, b); },
        ghost_serial_max);
  }
  // blocks of the fill set below the cut are prolonged from: their corners are always read
  const Halo inner{halo.depth, true};
  for (std::size_t l = 0; l + 1 < plan.fill_levels.size(); ++l) {
    const auto b0 = static_cast<std::int64_t>(plan.fill_levels[l]);
    const auto b1 = static_cast<std::int64_t>(plan.fill_levels[l + 1]);
    for_each_owned_block(
        topo_, plan.fill_order.data() + b0, b1 - b0,
        [&](std::int32_t b) {
          fill_block_ghosts(f, b, plan.leaf[static_cast<std::size_t>(b)] ? halo : inner);
        },
        ghost_serial_max);
  }
}

void Tree::fill_ghosts_level(Scalar f, int k, Halo halo) {
  const std::int32_t b0 = topo_.level_begin(k), b1 = topo_.level_begin(k + 1);
  for_each_owned_range(
      topo_, b0, b1, [&](std::int32_t b) { fill_block_ghosts(f, b, halo); }, ghost_serial_max);
}

// ---- faces -------------------------------------------------------------------------------

void Tree::sync_faces(FaceVector f) {
  sync_leaves(f, true, true);
  // refined blocks, finest first: each coarse face the mean of the two fine faces on it
  const int B = B_, half = B_ / 2;
  for (std::int32_t b = blocks() - 1; b >= 0; --b) {
    if (topo_.is_leaf(b)) continue;
    const auto c0 = topo_.first_child(b);
    double* fx = face_x(f, b);
    double* fy = face_y(f, b);
    // coarse row j lies on fine rows 2j - cy B and the next of the children (., cy); the
    // coarse x-face i on fine face 2i - cx B of child (cx, .), the east side's on the east
    // child's face B
    for (int j = 0; j < B; ++j) {
      const int cy = j >= half ? 1 : 0, ly = 2 * j - cy * B;
      const double* w = face_x(f, c0 + 2 * cy) + ly * (B + 1);
      const double* e = face_x(f, c0 + 1 + 2 * cy) + ly * (B + 1) - B;
      double* r = fx + j * (B + 1);
      for (int i = 0; i < half; ++i) r[i] = 0.5 * (w[2 * i] + w[2 * i + (B + 1)]);
      for (int i = half; i <= B; ++i) r[i] = 0.5 * (e[2 * i] + e[2 * i + (B + 1)]);
    }
    for (int j = 0; j <= B; ++j) {
      const int cy = j >= half ? 1 : 0, ly = 2 * j - cy * B;
      const double* w = face_y(f, c0 + 2 * cy) + ly * B;
      const double* e = face_y(f, c0 + 1 + 2 * cy) + ly * B - B;
      double* r = fy + j * B;
      for (int i = 0; i < half; ++i) r[i] = 0.5 * (w[2 * i] + w[2 * i + 1]);
      for (int i = half; i < B; ++i) r[i] = 0.5 * (e[2 * i] + e[2 * i + 1]);
    }
  }
}

void Tree::sync_leaf_faces(FaceVector f, int direction) { sync_leaves(f, direction == 0, direction == 1); }

// The leaves' non-owned copies of shared faces, x-faces and / or y-faces.
void Tree::sync_leaves(FaceVector f, bool xfaces, bool yfaces) {
  const int B = B_, half = B_ / 2;
  for (const auto b : leaves()) {
    double* fx = face_x(f, b);
    double* fy = face_y(f, b);
    const std::int32_t* nb = topo_.neighbours(b);
    const auto E = nb[east], W = nb[west], N = nb[north], S = nb[south];
    // a refined neighbour: the mean of its children's faces on the shared side
    auto from_children_x = [&](std::int32_t n, int child_x, int src_i, int dst_i) {
      const auto c0 = topo_.first_child(n);
      for (int j = 0; j < B; ++j) {
        const int cy = j >= half ? 1 : 0, r = 2 * j - cy * B;
        const double* cx = face_x(f, c0 + child_x + 2 * cy);
        fx[dst_i + j * (B + 1)] = 0.5 * (cx[src_i + r * (B + 1)] + cx[src_i + (r + 1) * (B + 1)]);
      }
    };
    auto from_children_y = [&](std::int32_t n, int child_y, int src_j, int dst_j) {
      const auto c0 = topo_.first_child(n);
      for (int i = 0; i < B; ++i) {
        const int cx = i >= half ? 1 : 0, r = 2 * i - cx * B;
        const double* cy = face_y(f, c0 + cx + 2 * child_y);
        fy[i + dst_j * B] = 0.5 * (cy[r + src_j * B] + cy[r + 1 + src_j * B]);
      }
    };
    if (xfaces) {
      if (E >= 0 && topo_.is_leaf(E)) {
        const double* ex = face_x(f, E);
        for (int j = 0; j < B; ++j) fx[B + j * (B + 1)] = ex[j * (B + 1)];
      }
      if (E >= 0 && !topo_.is_leaf(E)) from_children_x(E, 0, 0, B);
      if (W >= 0 && !topo_.is_leaf(W)) from_children_x(W, 1, B, 0);
    }
    if (yfaces) {
      if (N >= 0 && topo_.is_leaf(N)) {
        const double* ny = face_y(f, N);
        for (int i = 0; i < B; ++i) fy[i + B * B] = ny[i];
      }
      if (N >= 0 && !topo_.is_leaf(N)) from_children_y(N, 0, 0, B);
      if (S >= 0 && !topo_.is_leaf(S)) from_children_y(S, 1, B, 0);
    }
  }
}

void Tree::prolong_block_faces(FaceVector f, std::int32_t b) {
  const int B = B_;
  const auto& k = topo_.key(b);
  const double* px = face_x(f, topo_.parent(b));
  const double* py = face_y(f, topo_.parent(b));
  double* fx = face_x(f, b);
  double* fy = face_y(f, b);
  const int ox = (k.x[0] & 1) * B, oy = (k.x[1] & 1) * B;
  // a fine face on a coarse face takes its value; one between two coarse faces their mean
  for (int j = 0; j < B; ++j) {
    const int cj = (j + oy) >> 1;
    for (int i = 0; i <= B; ++i) {
      const int gx = i + ox;
      fx[i + j * (B + 1)] = (gx & 1) ? 0.5 * (px[(gx >> 1) + cj * (B + 1)] + px[(gx >> 1) + 1 + cj * (B + 1)])
                                     : px[(gx >> 1) + cj * (B + 1)];
    }
  }
  for (int j = 0; j <= B; ++j) {
    const int gy = j + oy;
    for (int i = 0; i < B; ++i) {
      const int ci = (i + ox) >> 1;
      fy[i + j * B] =
          (gy & 1) ? 0.5 * (py[ci + (gy >> 1) * B] + py[ci + ((gy >> 1) + 1) * B]) : py[ci + (gy >> 1) * B];
    }
  }
}

// ---- adaptation --------------------------------------------------------------------------

AdaptStats Tree::adapt(std::span<const Decision> per_block) {
  if (per_block.size() != static_cast<std::size_t>(blocks()))
    throw std::invalid_argument("Tree::adapt: one decision per block expected");
  std::vector<char> refine(per_block.size()), coarsen(per_block.size());
  for (std::size_t b = 0; b < per_block.size(); ++b) {
    refine[b] = per_block[b] == Decision::refine;
    coarsen[b] = per_block[b] == Decision::coarsen;
  }
  auto keys = topo_.adapted(refine, coarsen);
  AdaptStats st;
  const auto old_keys = topo_.keys();
  if (keys.size() == old_keys.size() && std::equal(keys.begin(), keys.end(), old_keys.begin())) {
    st.leaves = static_cast<std::int64_t>(leaves().size());
    return st;
  }
  // blocks kept, created and removed (both key lists are in storage order)
  std::int64_t common = 0;
  for (std::size_t a = 0, c = 0; a < keys.size() && c < old_keys.size();) {
    if (keys[a] == old_keys[c])
      ++common, ++a, ++c;
    else if (storage_less<2>(keys[a], old_keys[c]))
      ++a;
    else
      ++c;
  }
  st.refined = static_cast<std::int64_t>(keys.size()) - common;
  st.coarsened = static_cast<std::int64_t>(old_keys.size()) - common;
  rebuild(std::move(keys));
  st.leaves = static_cast<std::int64_t>(leaves().size());
  return st;
}

void Tree::rebuild(std::vector<Key<2>> keys) {
  // parents of removed families must hold their children's restriction
  // (transient fields are set again before they are read: they only follow the layout)
  for (int f = 0; f < scalar_count(); ++f)
    if (!cells_[f].transient) restrict_all(Scalar{f});
  for (int f = 0; f < face_count(); ++f)
    if (!faces_[f].transient) sync_faces(FaceVector{f});

  const Topo old = topo_;
  topo_.build(std::move(keys));
  const auto n = static_cast<std::size_t>(blocks());
  std::vector<std::int32_t> from(n);
  for (std::size_t b = 0; b < n; ++b) from[b] = old.find(topo_.key(static_cast<std::int32_t>(b)));
  derive_caches();

  // Kept blocks are copied whole; new blocks start as zeros (ghosts included, so that files
  // and checksums never see uninitialised memory) and are prolonged below.
  // Each field is copied into the spare array, which then takes the field's old one: the
  // arrays are reused from one adaptation to the next (a fresh array per field and adaptation
  // was paid in page faults, every step of an adaptive run). Runs of consecutive kept blocks
  // are copied at once.
  auto transfer = [&](Array& data, std::size_t per_block) {
    spare_.clear();
    spare_.resize(per_block * n); // uninitialised (util/aligned.hpp); no copy: size was 0
    for (std::size_t b = 0; b < n;) {
      double* dst = spare_.data() + b * per_block;
      std::size_t e = b + 1;
      if (from[b] >= 0) {
        while (e < n && from[e] == from[e - 1] + 1) ++e;
        std::memcpy(dst, data.data() + static_cast<std::size_t>(from[b]) * per_block,
                    (e - b) * per_block * sizeof(double));
      } else {
        while (e < n && from[e] < 0) ++e;
        std::memset(dst, 0, (e - b) * per_block * sizeof(double));
      }
      b = e;
    }
    data.swap(spare_);
  };
  for (auto& cf : cells_) transfer(cf.data, S_);
  for (auto& ff : faces_) transfer(ff.data, F_);

  // New blocks, coarse to fine: each level's rings are filled before the next level is
  // prolonged from them.
  int deepest_new = 0;
  for (std::size_t b = 0; b < n; ++b)
    if (from[b] < 0) deepest_new = std::max(deepest_new, topo_.key(static_cast<std::int32_t>(b)).level);
  for (int k = 1; k <= deepest_new; ++k) {
    for (int f = 0; f < scalar_count(); ++f)
      if (!cells_[f].transient) fill_ghosts_level(Scalar{f}, k - 1);
    const std::int32_t b0 = topo_.level_begin(k), b1 = topo_.level_begin(k + 1);
    for_each_owned_range(
        topo_, b0, b1,
        [&](std::int32_t b) {
          if (from[b] >= 0) return;
          for (int f = 0; f < scalar_count(); ++f)
            if (!cells_[f].transient) prolong(Scalar{f}, b);
          for (int f = 0; f < face_count(); ++f)
            if (!faces_[f].transient) prolong_block_faces(FaceVector{f}, b);
        },
        ghost_serial_max);
  }
}

} // namespace qf
