// Snapshots and checkpoints: one HDF5 file holds a tree, all its fields and the run's State,
// exactly enough to continue a run bitwise, plus a leaf-cell copy of the cell fields that
// ParaView or VisIt open through an XDMF sidecar (`name.xmf` beside `name.h5`).
//
// Layout (format "quadflow-snapshot", version 1). Root attributes: format, version,
// quadflow_version, the Domain (x0, y0, box as float64; nx, ny, periodic_x, periodic_y as
// int32) and the TreeOptions (block_size, max_level, int32). Then
//   /tree/level, /tree/x, /tree/y    int32 per block, in storage order (all levels)
//   /cells/<name>                    float64 nblocks x block_doubles, ghost rings included,
//                                    attribute `intergrid` (the operator pair's name)
//   /faces/<name>                    float64 nblocks x face_block_doubles
//   /state/<name>                    int64 or float64 scalar, a string, or float64 1D (a
//                                    vector, even of length 1 or 0: the rank tells them apart)
//   /xdmf/points                     float64 N x 2: per leaf block its (B + 1)^2 cell corners
//                                    (corners shared between blocks are repeated)
//   /xdmf/quads                      int64 ncells x 4, counter-clockwise, one per leaf cell
//   /xdmf/<name>                     float64 per leaf cell, for each cell field
// Leaf cells are listed leaf block by leaf block in the tree's Z order, row by row inside
// a block. The /cells and /faces groups track link creation order, so fields come back with
// the same ids (Scalar handles of the writer stay valid for the reader).
//
// Whole padded blocks are stored, ghosts and refined blocks too, because a restart must see
// the same bits the writer saw, including values a kernel reads before the next ghost fill.
// No compression: checkpoints are written often and read rarely, and speed matters more.
// No modification times (HDF5 stores them by default): the same tree and State make the
// same bytes, so that two runs' snapshots compare with cmp.
//
// Boundary conditions hold std::function and are not stored: after read_snapshot the
// program sets them again (set_bc), as it did after creating its fields. Inter-grid
// operators are restored by name (intergrid_by_name, or the caller's resolver for its own
// operators).
//
// Writing goes to `path.tmp` (and `.xmf.tmp`), renamed at the end, so an interrupted write
// never leaves a half file under the real name. Every failure is a std::runtime_error naming
// the file and the item; HDF5's own error printing is silenced while these functions run.
#pragma once

#include "quadflow/field/intergrid.hpp"
#include "quadflow/io/state.hpp"
#include "quadflow/tree/tree.hpp"

#include <functional>
#include <string>

namespace qf {

/// The version of the snapshot layout this library writes and reads.
inline constexpr int snapshot_format_version = 1;

/// Write `path` (HDF5) and its XDMF sidecar (`path` with extension .xmf). Field and state
/// names become HDF5 link names, so they must be non-empty, hold no '/' and not be "."; a
/// cell field may not be named "points" or "quads" (the viewer's datasets).
void write_snapshot(const std::string& path, const Tree& tree, const State& state);

/// Which fields a snapshot holds: every one, or those a restart keeps (the State's entries
/// "restart.cells" and "restart.faces", as NavierStokes::checkpoint lists them): a checkpoint
/// without the solvers' work fields is smaller, and two runs that reach the same state write
/// the same bytes whatever their work fields hold.
enum class SnapshotFields { all, restart };
void write_snapshot(const std::string& path, const Tree& tree, const State& state, SnapshotFields fields);

struct Snapshot {
  Tree tree;
  State state;
};

/// Maps a stored inter-grid name to operators; false if the name is unknown.
using InterGridResolver = std::function<bool(const std::string& name, InterGrid& out)>;

/// Read a file written by write_snapshot: the same domain, options, block set, fields (with
/// their inter-grid operators, resolved by name) and state. Boundary conditions are the
/// defaults: set them again.
Snapshot read_snapshot(const std::string& path, const InterGridResolver& resolve = intergrid_by_name);

/// The XDMF sidecar's path for a snapshot path (its extension replaced by .xmf).
std::string xdmf_path(const std::string& path);

} // namespace qf
