// The W = 30 d discrete silo (`silo_discrete --W 30 --H 30 --dt 0.004`, the pile of seed 1)
// just before its step 616 (t = 2.464), as snapshot() wrote it (data/stalled_step_w30_dt4e-3.bin:
// 852 grains, with their impulses as the warm start), its outlet L = 14.0625 d opened: the
// state the tests of the latch, the focus and the checkpoints start from; and the local
// velocities of a contact at the disks' velocities, which those tests check the law on.
#pragma once

#include <granular/contact/silo.hpp>

#include <optional>
#include <stdexcept>
#include <string>

/// The System of that state, with the silo's law and solver as `adjust(Params&)` leaves them.
template <class Adjust> granular::contact::System stalled_step_silo(Adjust&& adjust) {
  using namespace granular::contact;
  PileSpec spec;
  spec.W = 30.0, spec.H = 30.0, spec.dt = 0.004;
  const std::optional<Pile> pile =
      read_pile(std::string(QF_CONTACT_DATA_DIR) + "/stalled_step_w30_dt4e-3.bin", spec);
  if (!pile) throw std::runtime_error("cannot read the stalled step's state");
  Params p = silo_params(spec, 0.5);
  adjust(p);
  System s = load_pile(*pile, p);
  open_outlet(s, spec.W, 14.0625);
  return s;
}

/// u_n and u_t (contact/solver.hpp) of contact c at the disks' current velocities, its wall
/// (if any) at rest.
struct LocalVelocity {
  double un, ut;
};
inline LocalVelocity local_velocity(const granular::contact::System& s, const granular::contact::Contact& c) {
  const auto& d = s.disks();
  const bool wall = c.is_wall();
  const double vjx = wall ? 0.0 : d.vx[c.j], vjy = wall ? 0.0 : d.vy[c.j];
  const double spin = d.r[c.i] * d.omega[c.i] + (wall ? 0.0 : d.r[c.j] * d.omega[c.j]);
  return {(vjx - d.vx[c.i]) * c.nx + (vjy - d.vy[c.i]) * c.ny,
          -(vjx - d.vx[c.i]) * c.ny + (vjy - d.vy[c.i]) * c.nx - spin};
}
