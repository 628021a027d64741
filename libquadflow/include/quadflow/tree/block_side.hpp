// The block side a hot kernel is compiled for.
//
// A kernel over one block's cells is a template on BT: BT = compiled_block_side fixes the
// side and the row stride B + 2 G at compile time, so that its loops have constant bounds
// and unroll (the default layout's side: docs/tree.md, "What it costs"); BT = 0 runs the
// same code with the tree's sizes at run time. Only the default side is compiled: any
// other runs the BT = 0 code, to the same bits as it would compiled.
#pragma once

#include "quadflow/tree/tree.hpp"

#include <cstddef>
#include <type_traits>

namespace qf {

/// The block side compiled into the kernels (TreeOptions' default).
inline constexpr int compiled_block_side = 8;

/// The side of a block as a kernel compiled for BT sees it (`runtime` when BT = 0).
template <int BT> constexpr int block_side(int runtime) { return BT > 0 ? BT : runtime; }

/// Its row stride, B + 2 G (`runtime` when BT = 0).
template <int BT> constexpr std::ptrdiff_t block_stride(std::ptrdiff_t runtime) {
  return BT > 0 ? BT + 2 * Tree::G : runtime;
}

/// f(std::integral_constant<int, BT>{}) with BT = B if B is the compiled side, else 0: the
/// kernel compiled for the tree's block side (`decltype(side)::value` in f).
template <class F> decltype(auto) with_block_side(int B, F&& f) {
  if (B == compiled_block_side) return f(std::integral_constant<int, compiled_block_side>{});
  return f(std::integral_constant<int, 0>{});
}

} // namespace qf
