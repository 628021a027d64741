// Topology: which blocks exist, at every level, and how they touch.
//
// The tree is a forest of N^D root boxes (N given per direction); a block is either a leaf or
// refined into its 2^D children, and every level is kept, so a refined block still holds
// data (restricted from its children) that the multigrid uses. Blocks are stored level by
// level, each level in Z order (Key::morton), so siblings are consecutive and a level is a
// contiguous range. For every block the topology keeps its parent, its first child and its
// 3^D - 1 same-level neighbours (faces, edges and corners), each either a block index,
// `missing` (inside the domain, but that region is not refined to this level) or `outside`
// (beyond a non-periodic side).
//
// Balance is 2:1 across faces and corners: every block's parent has all its in-domain
// neighbours. Then a block that is refined has all its neighbours, and a leaf's missing
// neighbour is always covered by a leaf exactly one level coarser, which is what ghost
// filling relies on.
//
// Adaptation is two verbs with the user's policy as flags (p4est's refine / coarsen /
// balance): refine the flagged leaves, balance by refining more (never by refusing a
// refinement), then remove the flagged families that balance allows. Only one level is
// coarsened per call, so no data has to be restricted twice in one adaptation.
//
// This layer knows nothing about cells or fields and is written for any dimension D.
#pragma once

#include "quadflow/tree/key.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace qf {

template <int D> class Topology {
public:
  static constexpr int children = 1 << D;
  /// number of entries of the 3^D neighbourhood (the centre, entry `self`, included)
  static constexpr int neighbourhood = D == 2 ? 9 : 27;
  static constexpr int self = neighbourhood / 2;
  static constexpr std::int32_t missing = -1;
  static constexpr std::int32_t outside = -2;

  /// index of offset o (each in {-1, 0, 1}) in the neighbourhood
  static constexpr int direction(std::array<int, D> o) {
    int n = 0, w = 1;
    for (int d = 0; d < D; ++d, w *= 3) n += (o[d] + 1) * w;
    return n;
  }
  /// the offset of neighbourhood entry n
  static constexpr std::array<int, D> offset(int n) {
    std::array<int, D> o{};
    for (int d = 0; d < D; ++d, n /= 3) o[d] = n % 3 - 1;
    return o;
  }

  Topology() = default;
  /// A uniform forest of root boxes; max_level bounds the tree level of any block.
  Topology(std::array<int, D> roots, std::array<bool, D> periodic, int max_level)
      : roots_(roots), periodic_(periodic), max_level_(max_level) {
    for (int d = 0; d < D; ++d)
      if (roots[d] < 1) throw std::invalid_argument("Topology: root count must be >= 1");
    if (max_level < 0 || max_level > (D == 2 ? 28 : 18))
      throw std::invalid_argument("Topology: max_level out of range");
    std::vector<Key<D>> keys;
    std::array<std::int32_t, D> x{};
    const auto count = root_count();
    for (std::int64_t n = 0; n < count; ++n) {
      std::int64_t r = n;
      for (int d = 0; d < D; ++d) {
        x[d] = static_cast<std::int32_t>(r % roots[d]);
        r /= roots[d];
      }
      keys.push_back(Key<D>{0, x});
    }
    build(std::move(keys));
  }

  // ---- queries -----------------------------------------------------------------------
  std::int32_t size() const { return static_cast<std::int32_t>(keys_.size()); }
  const Key<D>& key(std::int32_t b) const { return keys_[b]; }
  std::span<const Key<D>> keys() const { return keys_; }
  std::int32_t parent(std::int32_t b) const { return parent_[b]; }
  /// first of the 2^D consecutive children, or -1 for a leaf
  std::int32_t first_child(std::int32_t b) const { return first_child_[b]; }
  bool is_leaf(std::int32_t b) const { return first_child_[b] < 0; }
  /// same-level neighbour in neighbourhood direction n (a block, `missing` or `outside`)
  std::int32_t neighbour(std::int32_t b, int n) const {
    return neighbours_[static_cast<std::size_t>(b) * neighbourhood + n];
  }
  /// the whole neighbourhood of b, indexed by direction()
  const std::int32_t* neighbours(std::int32_t b) const {
    return neighbours_.data() + static_cast<std::size_t>(b) * neighbourhood;
  }
  /// leaves in Z order
  std::span<const std::int32_t> leaves() const { return leaves_; }
  /// deepest level that holds a block
  int depth() const { return static_cast<int>(level_begin_.size()) - 2; }
  int max_level() const { return max_level_; }
  /// the blocks of level l are [level_begin(l), level_begin(l + 1))
  std::int32_t level_begin(int l) const {
    return l > depth() ? size() : level_begin_[static_cast<std::size_t>(l)];
  }
  std::array<int, D> roots() const { return roots_; }
  std::array<bool, D> periodic() const { return periodic_; }
  std::int64_t root_count() const {
    std::int64_t c = 1;
    for (int d = 0; d < D; ++d) c *= roots_[d];
    return c;
  }
  /// number of blocks across the domain at level l in direction d
  std::int64_t extent(int l, int d) const { return std::int64_t(roots_[d]) << l; }

  /// bytes held by the topology (keys, codes, links, leaf list)
  std::size_t memory_bytes() const {
    return keys_.capacity() * sizeof(Key<D>) + morton_.capacity() * sizeof(std::uint64_t) +
           (level_begin_.capacity() + parent_.capacity() + first_child_.capacity() + neighbours_.capacity() +
            leaves_.capacity()) *
               sizeof(std::int32_t);
  }

  /// the block with key k, or -1 (binary search within its level)
  std::int32_t find(const Key<D>& k) const {
    if (k.level < 0 || k.level > depth()) return -1;
    const auto m = k.morton();
    const auto b = morton_.begin() + level_begin_[k.level];
    const auto e = morton_.begin() + level_begin_[k.level + 1];
    const auto it = std::lower_bound(b, e, m);
    return it != e && *it == m ? static_cast<std::int32_t>(it - morton_.begin()) : -1;
  }

  /// The same-level key at offset o from k, wrapped across periodic sides; `inside` is set
  /// to false when it falls beyond a non-periodic side.
  Key<D> shifted(const Key<D>& k, std::array<int, D> o, bool& inside) const {
    Key<D> n = k;
    inside = true;
    for (int d = 0; d < D; ++d) {
      const auto ext = static_cast<std::int32_t>(extent(k.level, d));
      std::int32_t x = k.x[d] + o[d];
      if (x < 0 || x >= ext) {
        if (periodic_[d])
          x = (x + ext) % ext;
        else
          inside = false;
      }
      n.x[d] = x;
    }
    return n;
  }

  // ---- adaptation --------------------------------------------------------------------
  /// The key set after refining the leaves flagged in `refine` (indexed by block), balancing,
  /// and coarsening the families whose leaves are all flagged in `coarsen`.
  std::vector<Key<D>> adapted(std::span<const char> refine, std::span<const char> coarsen) const {
    const int top = std::min(max_level_, depth() + 1);
    std::vector<std::vector<std::uint64_t>> level(static_cast<std::size_t>(top) + 1);
    for (std::int32_t b = 0; b < size(); ++b) level[keys_[b].level].push_back(morton_[b]);
    for (std::int32_t b = 0; b < size(); ++b)
      if (refine[b] && is_leaf(b) && keys_[b].level < max_level_)
        for (int c = 0; c < children; ++c) level[keys_[b].level + 1].push_back(keys_[b].child(c).morton());
    for (auto& l : level) sort_unique(l);
    balance(level);

    // Coarsening: a family of leaves at level l goes if all its members are flagged and
    // none of their same-level neighbours has children (which would need them).
    std::vector<std::uint64_t> removed;
    for (int l = top; l >= 1; --l) {
      if (static_cast<std::size_t>(l) >= level.size()) continue;
      const int first = level_begin(l), last = level_begin(l + 1);
      static const std::vector<std::uint64_t> none;
      const auto& finer = static_cast<std::size_t>(l + 1) < level.size() ? level[l + 1] : none;
      for (std::int32_t b = first; b < last; b += children) {
        // families are consecutive in storage, as `build` checks
        bool all = true;
        for (int c = 0; c < children && all; ++c) {
          const std::int32_t s = b + c;
          all = coarsen[s] && !refine[s] && is_leaf(s) && !has(finer, keys_[s].child(0).morton());
          if (!all) break;
          for (int n = 0; n < neighbourhood && all; ++n) {
            if (n == self) continue;
            bool inside;
            const Key<D> q = shifted(keys_[s], offset(n), inside);
            if (inside && has(finer, q.child(0).morton())) all = false;
          }
        }
        if (all)
          for (int c = 0; c < children; ++c) removed.push_back(morton_[b + c]);
      }
      if (!removed.empty()) {
        sort_unique(removed);
        auto& lv = level[l];
        lv.erase(std::remove_if(lv.begin(), lv.end(), [&](std::uint64_t m) { return has(removed, m); }),
                 lv.end());
        break; // one level per call
      }
    }

    std::vector<Key<D>> keys;
    for (std::size_t l = 0; l < level.size(); ++l)
      for (auto m : level[l]) keys.push_back(key_from_morton<D>(static_cast<int>(l), m));
    return keys;
  }

  /// Replace the block set by `keys` (any order; whole families; every level complete).
  void build(std::vector<Key<D>> keys) {
    keys_ = std::move(keys);
    const auto n = keys_.size();
    morton_.resize(n);
    for (std::size_t b = 0; b < n; ++b) morton_[b] = keys_[b].morton();
    // adapted() hands the keys over in storage order already: sort only when needed, and
    // then on precomputed codes
    bool sorted = true;
    for (std::size_t b = 1; b < n && sorted; ++b)
      sorted = keys_[b - 1].level < keys_[b].level ||
               (keys_[b - 1].level == keys_[b].level && morton_[b - 1] < morton_[b]);
    if (!sorted) {
      std::vector<std::size_t> order(n);
      for (std::size_t b = 0; b < n; ++b) order[b] = b;
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
        return keys_[a].level != keys_[c].level ? keys_[a].level < keys_[c].level : morton_[a] < morton_[c];
      });
      std::vector<Key<D>> k(n);
      std::vector<std::uint64_t> m(n);
      for (std::size_t b = 0; b < n; ++b) k[b] = keys_[order[b]], m[b] = morton_[order[b]];
      keys_.swap(k);
      morton_.swap(m);
    }
    const int deepest = n ? keys_.back().level : 0;
    level_begin_.assign(static_cast<std::size_t>(deepest) + 2, static_cast<std::int32_t>(n));
    for (std::size_t b = n; b-- > 0;) level_begin_[keys_[b].level] = static_cast<std::int32_t>(b);
    for (int l = deepest; l >= 0; --l) level_begin_[l] = std::min(level_begin_[l], level_begin_[l + 1]);

    parent_.assign(n, -1);
    first_child_.assign(n, -1);
    for (std::size_t b = 0; b < n; ++b) {
      const auto& k = keys_[b];
      if (k.level == 0) continue;
      const auto p = find(k.parent());
      if (p < 0) throw std::logic_error("Topology: block without parent");
      parent_[b] = p;
      if (k.child_index() == 0) {
        first_child_[p] = static_cast<std::int32_t>(b);
        for (int c = 1; c < children; ++c)
          if (b + c >= n || !(keys_[b + c] == keys_[p].child(c)))
            throw std::logic_error("Topology: incomplete family");
      }
    }

    // Neighbours, coarse to fine: a block's neighbour is a sibling or a child of one of its
    // parent's neighbours, so only the root level needs a search.
    neighbours_.assign(n * neighbourhood, missing);
    for (std::size_t b = 0; b < n; ++b) {
      const auto& k = keys_[b];
      for (int nb = 0; nb < neighbourhood; ++nb) {
        bool inside;
        const auto o = offset(nb);
        const Key<D> q = shifted(k, o, inside);
        std::int32_t& slot = neighbours_[b * neighbourhood + nb];
        if (!inside) {
          slot = outside;
        } else if (k.level == 0) {
          slot = find(q);
        } else {
          std::array<int, D> up{};
          for (int d = 0; d < D; ++d) up[d] = ((k.x[d] & 1) + o[d]) >> 1; // -1, 0 or 1
          const std::int32_t p = parent_[b];
          const std::int32_t pn = neighbours_[static_cast<std::size_t>(p) * neighbourhood + direction(up)];
          slot = (pn < 0 || first_child_[pn] < 0) ? missing : first_child_[pn] + q.child_index();
        }
      }
    }

    // leaves in Z order across levels: sort (code, block) pairs, codes computed once
    std::vector<std::pair<std::uint64_t, std::int32_t>> z;
    for (std::size_t b = 0; b < n; ++b)
      if (first_child_[b] < 0)
        z.emplace_back(morton_[b] << (D * (deepest - keys_[b].level)), static_cast<std::int32_t>(b));
    std::sort(z.begin(), z.end());
    leaves_.resize(z.size());
    for (std::size_t l = 0; l < z.size(); ++l) leaves_[l] = z[l].second;
  }

private:
  static void sort_unique(std::vector<std::uint64_t>& v) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
  }
  static bool has(const std::vector<std::uint64_t>& v, std::uint64_t m) {
    return std::binary_search(v.begin(), v.end(), m);
  }

  /// Refine until every block's parent has all its in-domain neighbours (2:1 balance across
  /// faces and corners). A block added at level l only asks for blocks at l - 1, so one sweep
  /// from the finest level down closes the set.
  void balance(std::vector<std::vector<std::uint64_t>>& level) const {
    std::vector<std::uint64_t> add;
    for (int l = static_cast<int>(level.size()) - 1; l >= 2; --l) {
      auto& up = level[l - 1];
      add.clear();
      for (auto m : level[l]) {
        if (m & (children - 1)) continue; // one visit per family: siblings share the parent
        const Key<D> p = key_from_morton<D>(l, m).parent();
        for (int n = 0; n < neighbourhood; ++n) {
          bool inside;
          const Key<D> q = shifted(p, offset(n), inside);
          if (!inside || has(up, q.morton())) continue;
          const Key<D> g = q.parent(); // q exists iff its whole family does
          for (int c = 0; c < children; ++c) add.push_back(g.child(c).morton());
        }
      }
      if (add.empty()) continue;
      sort_unique(add);
      const auto middle = static_cast<std::ptrdiff_t>(up.size());
      up.insert(up.end(), add.begin(), add.end());
      std::inplace_merge(up.begin(), up.begin() + middle, up.end());
      up.erase(std::unique(up.begin(), up.end()), up.end());
    }
  }

  std::array<int, D> roots_{};
  std::array<bool, D> periodic_{};
  int max_level_ = 0;
  std::vector<Key<D>> keys_;
  std::vector<std::uint64_t> morton_;
  std::vector<std::int32_t> level_begin_;
  std::vector<std::int32_t> parent_, first_child_, neighbours_, leaves_;
};

} // namespace qf
