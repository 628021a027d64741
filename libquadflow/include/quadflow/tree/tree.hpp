// Tree: the 2D adaptive quadtree of quadflow, as a tree of small dense blocks.
//
// The domain is nx x ny square root boxes of side `box`. Each node of the topology
// (tree/topology.hpp) is a block of B x B cells (B a power of two, 8 by default) with a ring
// of G = 2 ghost cells, so a cell of a block at tree level k has cell level
// l = k + log2(B) and size box / 2^l. The cell levels below log2(B) are not stored: the
// coarsest stored grid is the root blocks' (nx B x ny B cells), which is where the multigrid
// solves exactly.
//
// Why blocks: a cell-by-cell tree pays a neighbour gather per stencil access, which does not
// vectorise (Basilisk's tree costs about 3x per cell what its regular grid costs). Inside a
// block a stencil is a regular-grid loop with unit and row strides (a[i +- 1],
// a[i +- stride]), and the tree's work at resolution jumps is paid once per block face by the
// ghost fill. The price is coarser adaptivity (a block refines as a whole) and the ghost ring
// in memory; benchmarks/bench_tree measures B = 4, 8, 16, 32.
//
// Fields are structure of arrays: each cell field one contiguous array of padded blocks
// (all levels), each face field one array of per-block x- and y-faces. Every field carries
// its inter-grid operators (field/intergrid.hpp) and its boundary conditions
// (bc/boundary.hpp); `fill_ghosts` gives every leaf block's ring the values of its
// same-level neighbours, whatever they are: leaves, refined blocks (holding restricted
// values), prolongation from the parent where the neighbour is coarser, or boundary
// conditions beyond the sides. Kernels then read two cells deep in every direction,
// diagonals included, as on a uniform grid.
//
// Ghost filling, per block, in this order: the 8 neighbour regions from same-level
// neighbours (copies) or, where the neighbour is missing, by the field's prolongation from
// the parent block (whose own ring was filled first: the fill runs from coarse to fine);
// then the x sides' boundary ghosts for the rows inside the domain; then the y sides'
// ghosts for every column, so corner ghosts beyond two sides mirror x ghosts.
#pragma once

#include "quadflow/bc/boundary.hpp"
#include "quadflow/field/intergrid.hpp"
#include "quadflow/tree/topology.hpp"
#include "quadflow/util/aligned.hpp"

#include <cstddef>
#include <cstdint>
#include <memory>
#include <new>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace qf {

/// The rectangle of nx x ny square root boxes.
struct Domain {
  double x0 = 0.0, y0 = 0.0; ///< lower-left corner
  double box = 1.0;          ///< side of a root box
  int nx = 1, ny = 1;        ///< root boxes per direction
  bool periodic_x = false, periodic_y = false;

  double width() const { return box * nx; }
  double height() const { return box * ny; }
};

struct TreeOptions {
  int block_size = 8; ///< cells per block side: a power of two, 2 to 64
  int max_level = 12; ///< finest cell level allowed (cell size box / 2^max_level)
};

/// Handles to fields: small values naming a field of one tree.
struct Scalar {
  int id = -1;
  friend bool operator==(Scalar, Scalar) = default;
};
struct Vector {
  Scalar x, y;
};
struct FaceVector {
  int id = -1;
};
/// A list of cell fields: the components of a solver's unknown, one field each.
using Fields = std::vector<Scalar>;

using Array = std::vector<double, AlignedAllocator<double>>;

/// Which ghosts a kernel reads: `depth` layers (1 or 2) across the faces, and whether the
/// corner regions too. A 5-point operator needs {1, false}, upwind advection {2, false},
/// VOF normals and cross derivatives the whole ring (the default). Filling only what is
/// read is most of the saving on a ghost fill (32 values per 8 x 8 block instead of 80).
struct Halo {
  int depth = 2;
  bool corners = true;
};

/// What an adaptation did.
struct AdaptStats {
  std::int64_t refined = 0;   ///< blocks created
  std::int64_t coarsened = 0; ///< blocks removed
  std::int64_t leaves = 0;    ///< leaf blocks after
};

/// What the user's policy says of a cell (or a block).
enum class Decision : char { keep = 0, refine = 1, coarsen = 2 };

class Tree {
public:
  static constexpr int G = 2; ///< ghost layers
  using Topo = Topology<2>;

  Tree(const Domain& domain, TreeOptions options = {});

  // ---- geometry ----------------------------------------------------------------------
  const Domain& domain() const { return domain_; }
  const Topo& topology() const { return topo_; }
  int block_size() const { return B_; }
  /// distance between rows of a padded block
  std::ptrdiff_t stride() const { return P_; }
  /// doubles per padded block
  std::size_t block_doubles() const { return S_; }
  int log2_block() const { return log2B_; }
  int max_level() const { return options_.max_level; }
  std::int32_t blocks() const { return topo_.size(); }
  std::span<const std::int32_t> leaves() const { return topo_.leaves(); }
  std::int64_t leaf_cells() const { return std::int64_t(topo_.leaves().size()) * B_ * B_; }
  /// cell level of the cells of block b
  int level(std::int32_t b) const { return topo_.key(b).level + log2B_; }
  /// cell size of block b
  double h(std::int32_t b) const { return h_[topo_.key(b).level]; }
  /// centre of cell (i, j) of block b (i, j may be ghosts)
  double x(std::int32_t b, int i) const { return domain_.x0 + (topo_.key(b).x[0] * B_ + i + 0.5) * h(b); }
  double y(std::int32_t b, int j) const { return domain_.y0 + (topo_.key(b).x[1] * B_ + j + 0.5) * h(b); }
  /// block level whose cells have cell level l
  int block_level(int cell_level) const { return cell_level - log2B_; }

  /// bytes held by the tree: topology, caches and every field (all levels, ghosts included)
  std::size_t memory_bytes() const;

  // ---- fields ------------------------------------------------------------------------
  Scalar add_scalar(const std::string& name, InterGrid ops = {});
  Vector add_vector(const std::string& name, InterGrid ops = {});
  FaceVector add_face_vector(const std::string& name);
  int scalar_count() const { return static_cast<int>(cells_.size()); }
  int face_count() const { return static_cast<int>(faces_.size()); }
  const std::string& name(Scalar f) const { return cells_[f.id].name; }
  const std::string& name(FaceVector f) const { return faces_[f.id].name; }
  /// `base`, or `base` with the smallest number appended that no field has taken (for the
  /// work fields solvers add)
  std::string unused_name(const std::string& base) const;
  /// the field of that name, or id -1
  Scalar find_scalar(const std::string& name) const;
  FaceVector find_face_vector(const std::string& name) const;
  /// Remove every field not named in these lists, keeping the order of the others (handles
  /// taken before are then stale: find the fields again by name). A restart uses it to drop
  /// the solvers' work fields that a checkpoint carried, before the solvers add their own.
  void retain_fields(const std::vector<std::string>& cell_names, const std::vector<std::string>& face_names);
  /// A transient field holds work values that its owner sets again before each use (a
  /// solver's per-step indicator or fluxes): adapt and rebuild resize it, keep its kept
  /// blocks' values and give new blocks zeros, but neither restrict nor prolong it, nor fill
  /// its rings, nor synchronise its faces, which is most of an adaptation's cost per field.
  void set_transient(Scalar f, bool transient = true) { cells_[f.id].transient = transient; }
  void set_transient(FaceVector f, bool transient = true) { faces_[f.id].transient = transient; }
  bool transient(Scalar f) const { return cells_[f.id].transient; }
  bool transient(FaceVector f) const { return faces_[f.id].transient; }
  const InterGrid& intergrid(Scalar f) const { return cells_[f.id].ops; }
  void set_intergrid(Scalar f, InterGrid ops) { cells_[f.id].ops = std::move(ops); }

  /// pointer to cell (0, 0) of block b; cell (i, j) is at [i + j * stride()], for
  /// -G <= i, j < B + G
  double* cells(Scalar f, std::int32_t b) { return cells_[f.id].data.data() + b * S_ + G * P_ + G; }
  const double* cells(Scalar f, std::int32_t b) const {
    return cells_[f.id].data.data() + b * S_ + G * P_ + G;
  }
  double& at(Scalar f, std::int32_t b, int i, int j) { return cells(f, b)[i + j * P_]; }
  double at(Scalar f, std::int32_t b, int i, int j) const { return cells(f, b)[i + j * P_]; }
  /// the whole padded array of a cell field (all blocks, ghosts included)
  Array& data(Scalar f) { return cells_[f.id].data; }
  const Array& data(Scalar f) const { return cells_[f.id].data; }

  /// x-faces of block b: face i (0..B, west side of cell i) of row j at [i + j * (B + 1)]
  double* face_x(FaceVector f, std::int32_t b) { return faces_[f.id].data.data() + b * F_; }
  const double* face_x(FaceVector f, std::int32_t b) const { return faces_[f.id].data.data() + b * F_; }
  /// y-faces of block b: face j (0..B, south side of cell row j) of column i at [i + j * B]
  double* face_y(FaceVector f, std::int32_t b) { return face_x(f, b) + B_ * (B_ + 1); }
  const double* face_y(FaceVector f, std::int32_t b) const { return face_x(f, b) + B_ * (B_ + 1); }
  Array& data(FaceVector f) { return faces_[f.id].data; }
  const Array& data(FaceVector f) const { return faces_[f.id].data; }
  /// doubles per block of a face field
  std::size_t face_block_doubles() const { return F_; }

  /// The faces of leaf b that b owns: x-faces [xbegin, xend), y-faces [ybegin, yend).
  /// Every face of the leaf tiling is owned by exactly one leaf: the finer side at a
  /// resolution jump, the upper side between equals, the inside at the domain's sides.
  struct OwnedFaces {
    int xbegin, xend, ybegin, yend;
  };
  OwnedFaces owned_faces(std::int32_t b) const { return owned_[b]; }

  // ---- boundary conditions -----------------------------------------------------------
  /// The condition on a whole side (a periodic side has none: it is an error to set one).
  void set_bc(Scalar f, Side s, BC bc) { side_bc(f, s).set(std::move(bc)); }
  /// The condition on [begin, end) of a side, in the tangential coordinate (y on the left
  /// and right sides, x on the bottom and top).
  void set_bc(Scalar f, Side s, double begin, double end, BC bc) {
    side_bc(f, s).set(begin, end, std::move(bc));
  }
  const SideBC& bc(Scalar f, Side s) const { return cells_[f.id].bc[static_cast<int>(s)]; }
  /// Give `to` the conditions of `from` (with zero data if `homogeneous`: the conditions of
  /// a correction to `from`).
  void copy_bc(Scalar to, Scalar from, bool homogeneous) {
    for (int s = 0; s < 4; ++s)
      cells_[to.id].bc[s] = homogeneous ? cells_[from.id].bc[s].homogeneous() : cells_[from.id].bc[s];
  }

  // ---- inter-grid --------------------------------------------------------------------
  /// Restrict every refined block from its children, finest first.
  void restrict_all(Scalar f);
  /// Restrict the refined blocks of tree level k from their children (level k + 1).
  void restrict_level(Scalar f, int k);
  /// Give every leaf block's ghost ring its values, restricting and prolonging only what
  /// those values depend on: refined blocks then hold their children's restriction only
  /// where a leaf's ring reads them (restrict_all gives them all of it).
  void fill_ghosts(Scalar f, Halo halo = {}) { fill_ghosts(f, plan_, halo); }
  void fill_ghosts(std::span<const Scalar> fs, Halo halo = {}) {
    for (auto f : fs) fill_ghosts(f, halo);
  }
  /// What a ghost fill does, for the tree cut at some level (the cut's leaves: its blocks
  /// of that level and the leaves coarser, the multigrid's level grid): which rings to fill,
  /// coarse first, and which refined blocks to restrict first, fine first.
  struct FillPlan {
    std::vector<std::int32_t> restrict_order, fill_order;
    std::vector<std::size_t> restrict_levels, fill_levels; // where each level starts in them
    std::vector<char> leaf;                                // per block: a leaf of the cut
    std::vector<std::int32_t> leaves;                      // the cut's leaves, in storage order
    std::size_t bytes() const {
      return (restrict_order.capacity() + fill_order.capacity()) * sizeof(std::int32_t) +
             (restrict_levels.capacity() + fill_levels.capacity()) * sizeof(std::size_t) + leaf.capacity() +
             leaves.capacity() * sizeof(std::int32_t);
    }
  };
  /// The plan of the tree cut at tree level k (made on first use, kept until the next
  /// adaptation; call it from one thread).
  const FillPlan& cut_plan(int k) const;
  /// The plan of the same cut that fills the rings of its level-k blocks only, with the
  /// rings and restrictions they are prolonged from: what a relaxation that leaves the
  /// coarser leaves as they are reads (a leaf's ring is read by that leaf alone).
  const FillPlan& level_plan(int k) const;
  /// Fill the rings of the cut's leaves as `plan` says (fill_ghosts(f) uses the tree's own).
  void fill_ghosts(Scalar f, const FillPlan& plan, Halo halo = {});
  /// Fill the ghost rings of every block of tree level k, assuming the blocks of level k
  /// and the rings of level k - 1 hold their values (the multigrid's per-level fill).
  void fill_ghosts_level(Scalar f, int k, Halo halo = {});
  /// Fill the ghost ring of block b (its neighbours' values and its parent's ring ready).
  void fill_block_ghosts(Scalar f, std::int32_t b, Halo halo = {});
  /// Set the interior of block b from its parent by the field's prolongation (the parent's
  /// ring filled).
  void prolong(Scalar f, std::int32_t b);
  /// Make every leaf's copy of a shared face equal to the owner's (a coarse face takes the
  /// mean of the fine faces on it), and restrict faces to refined blocks.
  void sync_faces(FaceVector f);
  /// The first half of sync_faces for the faces of one direction (0: x-faces, 1: y-faces):
  /// the leaves' copies made equal to the owner's, refined blocks not touched. For a face
  /// field that only leaf kernels read (a flux computed on the owned faces of one direction).
  void sync_leaf_faces(FaceVector f, int direction);

  // ---- adaptation --------------------------------------------------------------------
  /// Refine the leaf blocks flagged `refine`, balance, and coarsen the families whose
  /// leaves are all flagged `coarsen` (one level per call). Every field follows: new blocks
  /// by prolongation, removed families by restriction into their parent (transient fields:
  /// zeros in new blocks, set_transient).
  AdaptStats adapt(std::span<const Decision> per_block);
  /// The same with the policy per cell: a leaf block refines if one of its cells asks,
  /// and may coarsen if all its cells ask. decide(block, i, j) -> Decision.
  template <class F> AdaptStats adapt_cells(F&& decide);

  /// Replace the block set (whole families, complete levels), fields following as in adapt.
  void rebuild(std::vector<Key<2>> keys);

private:
  struct CellField {
    std::string name;
    InterGrid ops;
    SideBC bc[4];
    Array data;
    bool transient = false; // not carried through adaptation (set_transient)
  };
  struct FaceField {
    std::string name;
    Array data;
    bool transient = false;
  };

  void derive_caches();
  FillPlan plan_fill(int k, bool own_level_only = false) const;
  SideBC& side_bc(Scalar f, Side s);
  void sync_leaves(FaceVector f, bool xfaces, bool yfaces);
  void prolong_block_faces(FaceVector f, std::int32_t b);
  void restrict_block(Scalar f, std::int32_t b);
  void boundary_ghosts(const CellField& cf, double* a, std::int32_t b, Halo halo) const;
  void prolong_ghosts(CellField& cf, std::int32_t b, int x0, int x1, int y0, int y1);

  Domain domain_;
  TreeOptions options_;
  int B_ = 8, log2B_ = 3;
  std::ptrdiff_t P_ = 12;
  std::size_t S_ = 144, F_ = 144;
  Topo topo_;
  std::vector<double> h_; // cell size per tree level
  std::vector<CellField> cells_;
  std::vector<FaceField> faces_;
  std::vector<OwnedFaces> owned_;             // per block (meaningful for leaves)
  FillPlan plan_;                             // the fill of the leaves' rings
  mutable std::vector<FillPlan> cut_plans_;   // per cut level, made on demand
  mutable std::vector<FillPlan> level_plans_; // the same, the level's own rings only
  Array spare_;                               // rebuild's transfer target, kept between calls
};

template <class F> AdaptStats Tree::adapt_cells(F&& decide) {
  std::vector<Decision> per_block(static_cast<std::size_t>(blocks()), Decision::keep);
  for (const auto b : leaves()) {
    bool refine = false, coarsen = true;
    for (int j = 0; j < B_ && !refine; ++j)
      for (int i = 0; i < B_; ++i) {
        const Decision d = decide(b, i, j);
        if (d == Decision::refine) {
          refine = true;
          break;
        }
        coarsen = coarsen && d == Decision::coarsen;
      }
    per_block[b] = refine ? Decision::refine : coarsen ? Decision::coarsen : Decision::keep;
  }
  return adapt(per_block);
}

} // namespace qf
