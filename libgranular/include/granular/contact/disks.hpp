// Rigid disks in the plane: the bodies of the Contact Dynamics module.
//
// Disk k has position q_k = (x_k, y_k, phi_k), velocity v_k = (vx_k, vy_k, omega_k), radius
// r_k and mass m_k; its mass matrix is M_k = diag(m_k, m_k, I_k) with the disk's inertia
// I_k = 1/2 m_k r_k^2 (a solid disk, not the sphere's 2/5 that 3D codes keep in 2D runs).
// The arrays are flat and parallel ("structure of arrays"): the time step streams through
// them, and the contact detection reorders them all by one permutation at each rebuild.
// inv_m and inv_I are stored rather than m and I because the contact law only ever needs
// M^-1; inv_I = 0 locks a disk's rotation (infinite inertia), as an incline test needs.
// Each disk carries a stable id, so a user finds a grain after the reordering.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace granular::contact {

/// A grain's state by value, given to the predicates of `System::remove_if`.
struct Grain {
  std::uint32_t id; ///< stable id, unchanged by reordering and removals
  double x, y, phi; ///< centre and rotation angle
  double vx, vy;    ///< centre velocity
  double omega;     ///< angular velocity (counter-clockwise positive)
  double r;         ///< radius
  double m;         ///< mass
};

/// The disks as parallel arrays. Values may be changed by the user between steps; the
/// number of disks changes only through `System::add_disk` and `System::remove_if`.
struct Disks {
  std::vector<double> x, y, phi;       ///< centre and rotation angle
  std::vector<double> vx, vy, omega;   ///< velocities at the start of the next step
  std::vector<double> r;               ///< radius
  std::vector<double> m, inv_m, inv_I; ///< mass, 1/m, 1/I (0: rotation locked)
  std::vector<std::uint32_t> id;       ///< stable id

  std::size_t size() const { return x.size(); }

  Grain grain(std::size_t k) const { return {id[k], x[k], y[k], phi[k], vx[k], vy[k], omega[k], r[k], m[k]}; }

  /// Append a disk at rest: I = 1/2 m r^2.
  void push_back(std::uint32_t ident, double cx, double cy, double radius, double mass) {
    x.push_back(cx);
    y.push_back(cy);
    phi.push_back(0.0);
    vx.push_back(0.0);
    vy.push_back(0.0);
    omega.push_back(0.0);
    r.push_back(radius);
    m.push_back(mass);
    inv_m.push_back(1.0 / mass);
    inv_I.push_back(2.0 / (mass * radius * radius));
    id.push_back(ident);
  }

  /// Apply `f(std::vector<T>&)` to every array (permutations and compaction use it).
  template <class F> void for_each_array(F&& f) {
    f(x), f(y), f(phi), f(vx), f(vy), f(omega), f(r), f(m), f(inv_m), f(inv_I), f(id);
  }
  template <class F> void for_each_array(F&& f) const {
    f(x), f(y), f(phi), f(vx), f(vy), f(omega), f(r), f(m), f(inv_m), f(inv_I), f(id);
  }
};

} // namespace granular::contact
