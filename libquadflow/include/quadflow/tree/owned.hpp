// Parallel loops over blocks that give a block to the same thread in every loop.
//
// A multigrid cycle runs dozens of loops over different lists of blocks: a level's blocks,
// the leaves of a cut, the blocks a ghost fill sets or restricts, all the leaves. A static
// split of each list gives a block to whichever thread its place in that list falls to, so
// on an adaptive tree a block's cells (and its ghost ring, which shares their cache lines)
// move between the cores' caches from one loop to the next. Here a block's thread depends on
// the block alone: each level's blocks, stored in Z order, are cut into T runs of equal
// length, and thread t works on the blocks of run t of every level, whatever the list. A
// whole level then splits evenly, and a list holding part of a level splits as that part
// falls (the silo's loops: within 3% of even, counted over a run).
//
// On one thread no parallel region is entered at all: the silo opens about 1100 a step, and
// entering them cost 11% of its run (docs/silo.md).
//
// The work per block does not depend on its thread, and reductions stay with the callers
// (one slot per list entry, combined in list order), so the bits do not depend on the
// number of threads.
#pragma once

#include "quadflow/tree/topology.hpp"

#include <cstdint>

#include <omp.h>

namespace qf {

/// Lists of at most this many blocks run on the calling thread: below it the fork and join
/// cost more than the work.
inline constexpr std::int64_t owned_serial_max = 16;

/// The thread (of `threads`) that works on block b: its run of its level's blocks.
inline int block_owner(const Topology<2>& topo, std::int32_t b, int threads) {
  const int l = topo.key(b).level;
  const std::int64_t first = topo.level_begin(l), count = topo.level_begin(l + 1) - first;
  return static_cast<int>((std::int64_t(b) - first) * threads / count);
}

/// f(m) for m in [0, n), each on the thread that owns block_of(m); on the calling thread if
/// n <= serial_max or inside a parallel region.
template <class BlockOf, class F>
void for_each_owned(const Topology<2>& topo, std::int64_t n, BlockOf&& block_of, F&& f,
                    std::int64_t serial_max = owned_serial_max) {
  if (n <= serial_max || omp_in_parallel() || omp_get_max_threads() == 1) {
    for (std::int64_t m = 0; m < n; ++m) f(m);
    return;
  }
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), me = omp_get_thread_num();
    for (std::int64_t m = 0; m < n; ++m)
      if (threads == 1 || block_owner(topo, block_of(m), threads) == me) f(m);
  }
}

/// f(list[m]) for m in [0, n), each block on its owner.
template <class F>
void for_each_owned_block(const Topology<2>& topo, const std::int32_t* list, std::int64_t n, F&& f,
                          std::int64_t serial_max = owned_serial_max) {
  for_each_owned(
      topo, n, [list](std::int64_t m) { return list[m]; }, [&](std::int64_t m) { f(list[m]); }, serial_max);
}

/// f(b) for b in [b0, b1) (a level, or all blocks), each on its owner.
template <class F>
void for_each_owned_range(const Topology<2>& topo, std::int32_t b0, std::int32_t b1, F&& f,
                          std::int64_t serial_max = owned_serial_max) {
  for_each_owned(
      topo, std::int64_t(b1) - b0, [b0](std::int64_t m) { return b0 + static_cast<std::int32_t>(m); },
      [&](std::int64_t m) { f(b0 + static_cast<std::int32_t>(m)); }, serial_max);
}

} // namespace qf
