// Key: the address of one block of the tree, a small plain value.
//
// A block at tree level k covers 1 / 2^k of a root box in each direction; its integer
// coordinates x[d] count blocks of that level across the whole domain (root boxes included),
// so the parent is x / 2 and the 2^D children are 2 x + {0, 1}^D. The Morton (Z) code
// interleaves the bits of x; the parent's code is the child's shifted right by D bits, so
// sorting by (level, morton) stores every level in Z order with siblings side by side.
#pragma once

#include <array>
#include <cstdint>

namespace qf {

template <int D> struct Key {
  static_assert(D == 2 || D == 3, "quadtree (D = 2) or octree (D = 3)");
  static constexpr int children = 1 << D;

  int level = 0;                   ///< tree level of the block (0: a root box)
  std::array<std::int32_t, D> x{}; ///< block coordinates at that level

  constexpr Key parent() const {
    Key p{level - 1, {}};
    for (int d = 0; d < D; ++d) p.x[d] = x[d] >> 1;
    return p;
  }
  /// child c, with bit d of c the offset along direction d
  constexpr Key child(int c) const {
    Key k{level + 1, {}};
    for (int d = 0; d < D; ++d) k.x[d] = 2 * x[d] + ((c >> d) & 1);
    return k;
  }
  /// which child of its parent this block is (inverse of child())
  constexpr int child_index() const {
    int c = 0;
    for (int d = 0; d < D; ++d) c |= (x[d] & 1) << d;
    return c;
  }
  /// Z-order code of the coordinates at this level
  constexpr std::uint64_t morton() const {
    std::uint64_t m = 0;
    for (int d = 0; d < D; ++d) m |= spread(static_cast<std::uint32_t>(x[d])) << d;
    return m;
  }
  /// the bits of v moved to every D-th position (bit b goes to bit D b)
  static constexpr std::uint64_t spread(std::uint32_t v) {
    std::uint64_t s = v;
    if constexpr (D == 2) {
      s = (s | (s << 16)) & 0x0000FFFF0000FFFFull;
      s = (s | (s << 8)) & 0x00FF00FF00FF00FFull;
      s = (s | (s << 4)) & 0x0F0F0F0F0F0F0F0Full;
      s = (s | (s << 2)) & 0x3333333333333333ull;
      s = (s | (s << 1)) & 0x5555555555555555ull;
    } else {
      s &= 0x1FFFFFull; // 21 bits per direction in 64
      s = (s | (s << 32)) & 0x001F00000000FFFFull;
      s = (s | (s << 16)) & 0x001F0000FF0000FFull;
      s = (s | (s << 8)) & 0x100F00F00F00F00Full;
      s = (s | (s << 4)) & 0x10C30C30C30C30C3ull;
      s = (s | (s << 2)) & 0x1249249249249249ull;
    }
    return s;
  }
  /// Z-order position among blocks of all levels down to `depth`: a block sorts before
  /// every block it contains, and blocks that do not overlap sort by the Z curve.
  constexpr std::uint64_t zorder(int depth) const { return morton() << (D * (depth - level)); }

  friend constexpr bool operator==(const Key&, const Key&) = default;
};

/// Decode a Morton code back into coordinates (inverse of Key::morton()).
template <int D> constexpr Key<D> key_from_morton(int level, std::uint64_t m) {
  constexpr int bits = 64 / D;
  Key<D> k{level, {}};
  for (int b = 0; b < bits; ++b)
    for (int d = 0; d < D; ++d) k.x[d] |= static_cast<std::int32_t>(((m >> (D * b + d)) & 1u) << b);
  return k;
}

/// Storage order of blocks: level first, Z order within a level.
template <int D> constexpr bool storage_less(const Key<D>& a, const Key<D>& b) {
  return a.level != b.level ? a.level < b.level : a.morton() < b.morton();
}

} // namespace qf
