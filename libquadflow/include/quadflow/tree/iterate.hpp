// Loops over a tree's cells, in a form the solvers run on several threads.
//
// Work is split by block: each thread owns whole blocks, so a kernel writing the cells of
// its block never races, and a block has the same thread in every loop (owned.hpp).
// Reductions are deterministic: each block's partial result is computed alone (in a fixed
// order inside the block) into its own slot, and the slots are then combined by one thread
// in Z order, so a norm or a sum has the same bits for any number of threads (restarts and
// regression tests rely on it).
#pragma once

#include "quadflow/tree/owned.hpp"
#include "quadflow/tree/tree.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace qf {

/// f(block) for every leaf block, in parallel.
template <class F> void for_each_leaf(const Tree& tree, F&& f) {
  const auto leaves = tree.leaves();
  for_each_owned_block(tree.topology(), leaves.data(), static_cast<std::int64_t>(leaves.size()), f);
}

/// f(block) for every block of tree level k, in parallel.
template <class F> void for_each_level(const Tree& tree, int k, F&& f) {
  const auto& t = tree.topology();
  for_each_owned_range(t, t.level_begin(k), t.level_begin(k + 1), f);
}

/// f(block) for the leaves of the tree cut at level k (`leaves`: the cut's, in block order),
/// in parallel; with coarser false, only those of level k itself. Blocks are stored by
/// level, so those are the list's tail.
template <class F>
void for_each_cut_leaf(const Tree& tree, const std::vector<std::int32_t>& leaves, int k, bool coarser,
                       F&& f) {
  const auto first = coarser ? leaves.begin()
                             : std::lower_bound(leaves.begin(), leaves.end(), tree.topology().level_begin(k));
  const std::int32_t* list = leaves.data() + (first - leaves.begin());
  for_each_owned_block(tree.topology(), list, static_cast<std::int64_t>(leaves.end() - first), f);
}

/// f(block, i, j) for every x-face of the leaf tiling, each once (tree.owned_faces): face i
/// of row j is the west side of cell (i, j); at a resolution jump the fine faces are visited.
template <class F> void for_each_face_x(const Tree& tree, F&& f) {
  const int B = tree.block_size();
  for_each_leaf(tree, [&](std::int32_t b) {
    const auto o = tree.owned_faces(b);
    for (int j = 0; j < B; ++j)
      for (int i = o.xbegin; i < o.xend; ++i) f(b, i, j);
  });
}

/// f(block, i, j) for every y-face of the leaf tiling, each once: face j of column i is the
/// south side of cell (i, j).
template <class F> void for_each_face_y(const Tree& tree, F&& f) {
  const int B = tree.block_size();
  for_each_leaf(tree, [&](std::int32_t b) {
    const auto o = tree.owned_faces(b);
    for (int j = o.ybegin; j < o.yend; ++j)
      for (int i = 0; i < B; ++i) f(b, i, j);
  });
}

/// Sum over leaf blocks of f(block) (a double), the same bits for any thread count.
/// `scratch` holds one slot per leaf (kept by the caller so that loops do not allocate).
template <class F> double sum_over_leaves(const Tree& tree, std::vector<double>& scratch, F&& f) {
  const auto leaves = tree.leaves();
  const auto n = static_cast<std::int64_t>(leaves.size());
  scratch.resize(static_cast<std::size_t>(n));
  for_each_owned(
      tree.topology(), n, [&](std::int64_t k) { return leaves[k]; },
      [&](std::int64_t k) { scratch[k] = f(leaves[k]); });
  double s = 0.0;
  for (std::int64_t k = 0; k < n; ++k) s += scratch[k];
  return s;
}

/// Maximum over leaf blocks of f(block); NaN propagates (a NaN anywhere gives NaN).
template <class F> double max_over_leaves(const Tree& tree, std::vector<double>& scratch, F&& f) {
  const auto leaves = tree.leaves();
  const auto n = static_cast<std::int64_t>(leaves.size());
  scratch.resize(static_cast<std::size_t>(n));
  for_each_owned(
      tree.topology(), n, [&](std::int64_t k) { return leaves[k]; },
      [&](std::int64_t k) { scratch[k] = f(leaves[k]); });
  double m = -INFINITY;
  for (std::int64_t k = 0; k < n; ++k) m = (std::isnan(scratch[k]) || scratch[k] > m) ? scratch[k] : m;
  return m;
}

/// Integral of a cell field over the leaves (sum of value x cell area).
inline double integral(const Tree& tree, Scalar f, std::vector<double>& scratch) {
  const int B = tree.block_size();
  const auto P = tree.stride();
  return sum_over_leaves(tree, scratch, [&](std::int32_t b) {
    const double* a = tree.cells(f, b);
    double s = 0.0;
    for (int j = 0; j < B; ++j)
      for (int i = 0; i < B; ++i) s += a[i + j * P];
    return s * tree.h(b) * tree.h(b);
  });
}

} // namespace qf
