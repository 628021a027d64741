// Contact detection: a cell list with an alert distance, and the space order of the grains.
//
// Candidates are the pairs whose gap |x_j - x_i| - r_i - r_j is below the alert distance
// `alert`, and the disk-wall pairs whose gap is below it. The cells are squares of side
// >= 2 r_max + alert, so a candidate pair lies in the same or adjacent cells (nine cells
// searched per grain, j > i kept). At each rebuild the grains are sorted by the Morton code
// of their cell: grains close in space are close in memory (the Gauss-Seidel sweep and the
// search touch fewer cache lines), and the grains of one cell are contiguous, so a cell is a
// range [first, first + count) of the sorted arrays. The grid spans the centres' bounding
// box with at most max(4 n, 4096) cells and 2^16 a side: a sparse set gets coarser cells
// (still complete, only slower). Walls are tested against every grain: a silo has a handful.
//
// In strips (the coloured sweep's SolverParams::strips = S >= 2) the grid's columns are cut
// into S strips of equal column counts, and the grains are sorted by strip first, then by
// Morton code: each strip's grains are contiguous, so two threads sweeping two strips share
// no cache line of the grains (in Morton order alone strip 0's grains came in a dozen runs
// among strip 1's, each run's ends on lines both threads write). A cell lies in one strip,
// so its grains stay contiguous.
//
// When to rebuild is the System's decision (contact/system.hpp): a pair that was not a
// candidate had gap >= alert, so the list stays complete while twice the largest
// displacement since the rebuild, plus the look-ahead of the activation law, stays below
// `alert`.
//
// Determinism: the candidate list is built in two passes (count per grain, then fill at
// offsets from a prefix sum), so its order is the grains' order for any number of threads.
#pragma once

#include "granular/contact/disks.hpp"
#include "granular/contact/solver.hpp"
#include "granular/contact/walls.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace granular::contact {

/// Interleave the bits of two 16-bit cell coordinates: x in the even bits, y in the odd.
inline std::uint32_t morton2(std::uint32_t cx, std::uint32_t cy) {
  auto spread = [](std::uint32_t v) {
    v &= 0xffffu;
    v = (v | (v << 8)) & 0x00ff00ffu;
    v = (v | (v << 4)) & 0x0f0f0f0fu;
    v = (v | (v << 2)) & 0x33333333u;
    v = (v | (v << 1)) & 0x55555555u;
    return v;
  };
  return spread(cx) | (spread(cy) << 1);
}

/// The key of a contact, the same whatever the grains' order: the two ids (smaller first),
/// or the grain's id and the wall's index (walls counted down from 2^32 - 1).
inline std::uint64_t contact_key(std::uint32_t id_a, std::uint32_t id_b) {
  const std::uint64_t lo = id_a < id_b ? id_a : id_b, hi = id_a < id_b ? id_b : id_a;
  return (lo << 32) | hi;
}
inline std::uint64_t wall_key(std::uint32_t id, std::uint32_t wall) {
  return (std::uint64_t{id} << 32) | (0xffffffffu - wall);
}

/// The cell list and its scratch arrays (kept between rebuilds: no allocation once grown).
class Detector {
public:
  /// Sort the disks in space order (all arrays of `d` permuted), in `strips` strips first
  /// when it is 2 or more (at most max_strips), and build the candidate contacts into `out`
  /// (geometry and impulses left to the caller; wall w is body `d.size() + w`).
  void rebuild(Disks& d, const std::vector<Segment>& walls, double alert, std::vector<Contact>& out,
               int strips = 0);
  /// Each sorted grain's strip after a rebuild in strips (empty after one without).
  const std::vector<std::uint8_t>& strip_of() const { return strip_of_; }

  /// Loops over fewer grains than this run serially (a parallel region costs ~ microseconds).
  void set_parallel_min(std::ptrdiff_t n) { parallel_min_ = n; }

  double cell_size() const { return cell_; }
  std::uint32_t cells_x() const { return nx_; }
  std::uint32_t cells_y() const { return ny_; }

private:
  std::pair<std::uint32_t, std::uint32_t> cell_xy(double x, double y) const {
    return {std::min(static_cast<std::uint32_t>((x - x0_) / cell_), nx_ - 1),
            std::min(static_cast<std::uint32_t>((y - y0_) / cell_), ny_ - 1)};
  }
  void sort_in_space_order(Disks& d, int strips);
  std::size_t search(const Disks& d, const std::vector<Segment>& walls, double alert, std::size_t k,
                     Contact* out) const;

  double x0_ = 0, y0_ = 0, cell_ = 1;
  std::uint32_t nx_ = 1, ny_ = 1;
  std::ptrdiff_t parallel_min_ = 16384;
  std::vector<std::uint64_t> codes_;         // (Morton code << 32) | old index
  std::vector<std::uint64_t> by_strip_;      // scratch: codes_ put strip by strip
  std::vector<std::uint8_t> strip_of_;       // per (sorted) grain: its strip
  std::vector<std::uint32_t> cell_of_;       // linear cell index per (sorted) grain
  std::vector<std::uint32_t> first_, count_; // per cell: range of its grains
  std::vector<std::size_t> offset_;          // per grain: where its candidates start
  std::vector<double> tmp_d_;
  std::vector<std::uint32_t> tmp_u_;
};

} // namespace granular::contact
