// A Contact Dynamics system: disks, walls (fixed or at a prescribed velocity), gravity, and
// the Moreau-Jean time step.
//
// One step h, n -> n+1 (the theta method on the smooth terms, one nonsmooth problem per step):
//   1. free velocity   v_free = v^n + h g            (gravity is the only smooth force, so the
//                                                    theta weighting of forces is exact)
//   2. detection       the candidate list is rebuilt (grains re-sorted in space order) when
//                      2 max|x - x_ref| + 2 (2 - theta) h v_max >= alert, x_ref the positions
//                      at the last rebuild (walls' displacements counted alike): a pair
//                      outside the list then cannot be activated (v_max over v^n, v_free
//                      and the walls; relative speeds add)
//   3. geometry        n, gap g^n, u^n and W of every candidate, frozen for the step
//   4. contact solve   NLGS from the warm start (contact/solver.hpp) -> v^{n+1}, P
//   5. positions       q^{n+1} = q^n + h (theta v^{n+1} + (1 - theta) v^n); walls move by h v
// With theta = 1/2 the step conserves E_kin + E_pot exactly in free flight, and its energy
// balance is E^{n+1} - E^n = sum_alpha P_alpha . (u_alpha^{n+1} + u_alpha^n)/2 (frozen H),
// which Signorini-Newton with e <= 1 and Coulomb keep <= 0 for an isolated contact; the one
// positive term is a contact separating at the step's start and pressed back within it
// (contact/solver.hpp says why the law accepts it).
//
// Warm start: a contact keeps its impulses while the candidate list lasts; across a rebuild
// they are found again by key (the two grains' ids, or grain and wall), so the grains' new
// order does not lose them. Persisting contacts start from the previous step's solution,
// which makes a pile at rest converge in a few sweeps.
//
// Threads: the free velocities, detection, geometry and position updates run under OpenMP
// with static schedules and per-element writes; the sweep is sequential, or coloured and
// parallel over each colour (SolverParams::coloured, contact/solver.hpp), the colouring made
// again whenever the candidate list changes and the list then put in colour order (each
// colour contiguous in memory). The result is the same to the bit for any number of
// threads.
#pragma once

#include "granular/contact/detection.hpp"
#include "granular/contact/disks.hpp"
#include "granular/contact/solver.hpp"
#include "granular/contact/state_io.hpp"
#include "granular/contact/walls.hpp"

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace granular::contact {

/// Parameters of a System (units are the user's; the tests use d = 1, g = 1).
struct Params {
  double dt = 1e-3;    ///< time step h
  double theta = 0.5;  ///< theta of the position update, in [1/2, 1]
  double gx = 0.0;     ///< gravity, x
  double gy = -1.0;    ///< gravity, y
  double mu = 0.5;     ///< Coulomb friction coefficient (grains and walls)
  double e = 0.5;      ///< Newton's normal restitution (grains and walls)
  double alert = 0.1;  ///< alert distance of the detection (length)
  SolverParams solver; ///< NLGS tolerance, checks, cap, order
  /// loops over fewer items run serially: a parallel region costs microseconds, and far more
  /// when the cores are shared (measured: docs/contact.md)
  std::ptrdiff_t parallel_min = 16384;
  /// the sweep in strips (SolverParams::strips) runs on the threads from this many
  /// contacts: it waits twice a sweep, where the plain coloured sweep waits once a colour
  /// (two threads against one, docs/contact.md: even at 2400 contacts, 17% faster at 4200)
  std::ptrdiff_t strips_parallel_min = 4096;
};

/// A force by the grains on a wall (x, y components).
struct Force {
  double fx = 0.0, fy = 0.0;
};

/// A contact's impulses under its stable key (contact_key or wall_key): the warm start a
/// saved state carries.
struct KeyedImpulse {
  std::uint64_t key;
  double pn, pt;
};

class System {
public:
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();

  explicit System(const Params& p = {});

  /// Add a disk at rest; returns its stable id. The candidate list is rebuilt next step.
  std::uint32_t add_disk(double x, double y, double r, double m);
  /// Add a wall segment, fixed or translating at (vx, vy); returns its index.
  std::size_t add_wall(const Segment& s, WallVelocity v = {});
  /// Change a wall's velocity (from the next step).
  void set_wall_velocity(std::size_t w, WallVelocity v) { wall_v_.at(w) = v; }
  /// Move or reshape wall w (the candidate list is rebuilt next step; the wall's contacts
  /// keep their keys, so a contact that persists keeps its impulse).
  void set_wall(std::size_t w, const Segment& s) {
    walls_.at(w) = s;
    need_rebuild_ = true;
  }

  /// One Moreau-Jean step; the statistics are returned, never printed.
  ContactStats step();

  /// Remove the grains for which `pred(const Grain&)` is true (order of the others kept);
  /// their contacts go, the others keep their impulses. Returns the number removed.
  template <class Pred> std::size_t remove_if(Pred&& pred) {
    keep_.resize(disks_.size());
    std::size_t removed = 0;
    for (std::size_t k = 0; k < disks_.size(); ++k) {
      keep_[k] = pred(disks_.grain(k)) ? 0 : 1;
      removed += keep_[k] ? 0 : 1;
    }
    if (removed > 0) compact();
    return removed;
  }

  /// Force a rebuild of the candidate list at the next step.
  void invalidate() { need_rebuild_ = true; }

  /// The non-zero impulses of the current candidates, by key (sorted by key).
  std::vector<KeyedImpulse> impulses() const;
  /// Rebuild the candidate list now and give each candidate the impulses stored under its
  /// key (zero if absent): the warm start of the next step, as if the state had been
  /// stepped to here (a saved pile reloaded, or walls changed and impulses carried over).
  void set_impulses(std::vector<KeyedImpulse> impulses);

  const Disks& disks() const { return disks_; }
  /// The disks' values may be changed between steps (not their number).
  Disks& disks() { return disks_; }
  const std::vector<Segment>& walls() const { return walls_; }
  /// Candidates of the last step, with their geometry at its start and their impulses.
  const std::vector<Contact>& contacts() const { return contacts_; }
  /// Current index of the disk with this id, or npos when it was removed.
  std::size_t index_of(std::uint32_t id) const {
    return id < index_.size() && index_[id] != none ? index_[id] : npos;
  }
  /// Lock the rotation of a disk (infinite inertia).
  void lock_rotation(std::uint32_t id) { disks_.inv_I.at(index_of(id)) = 0.0; }

  Params& params() { return params_; }
  const Params& params() const { return params_; }
  double time() const { return time_; }
  std::uint64_t steps() const { return steps_; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  /// The statistics of the last step (what step() returned): for observers of a run that
  /// steps the System itself (discharge's).
  const ContactStats& last_stats() const { return last_; }

  /// Write the whole state: parameters, disks in their current order, walls, the candidate
  /// list in its order with its geometry and impulses, the detection's reference
  /// positions, time and step count. A System read back from it (load) steps on to the same bits as
  /// this one (contact/system_state.cpp).
  void save(StateWriter& w) const;
  /// The System `save` wrote; throws std::runtime_error on a truncated or inconsistent state.
  static System load(StateReader& r);

  /// sum 1/2 m v^2 + 1/2 I omega^2
  double kinetic_energy() const;
  /// -sum m g.x (zero at the origin)
  double potential_energy() const;
  /// Force of the grains on wall w over the last step: sum of (P_n n + P_t t)/h.
  Force wall_force(std::size_t w) const;

private:
  static constexpr std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
  struct Saved {
    std::uint64_t key;
    double pn, pt;
  };
  void rebuild();
  void compact();
  /// the strips the grains are sorted in: the coloured sweep's, 0 without
  int strips_wanted() const {
    return params_.solver.coloured && params_.solver.strips >= 2 ? params_.solver.strips : 0;
  }
  void update_index();

  Params params_;
  Disks disks_;
  std::vector<Segment> walls_, walls_ref_;
  std::vector<WallVelocity> wall_v_;
  std::vector<Contact> contacts_;
  Detector detector_;
  std::vector<SolverBody> bodies_;
  std::vector<double> x_ref_, y_ref_;
  std::vector<Saved> saved_;
  std::vector<std::uint32_t> order_;
  Colouring colouring_;                // of contacts_, when the solver's sweeps are coloured
  std::vector<Contact> grouped_;       // scratch: contacts_ put in colour order
  std::vector<std::uint8_t> strip_of_; // each grain's strip at the last rebuild (empty: none)
  int sorted_strips_ = 0;              // the strips of the last rebuild's sort (0: none)
  SweepScratch scratch_;               // the coloured solve's
  bool colouring_stale_ = true;        // contacts_ changed since colouring_ was built
  std::vector<std::uint32_t> index_;   // id -> index
  std::vector<std::uint32_t> remap_;   // old index -> new index (compaction)
  std::vector<unsigned char> keep_;
  bool need_rebuild_ = true;
  double time_ = 0.0;
  std::uint64_t steps_ = 0, rebuilds_ = 0;
  ContactStats last_;
  std::uint32_t next_id_ = 0;
};

} // namespace granular::contact
