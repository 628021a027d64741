// The NLGS update of one colour's contacts (contact/solver.hpp: coloured sweeps), in order:
// the kernel of the coloured solve.
//
// The contacts of a colour touch disjoint grains (a wall, whose velocity no impulse
// changes, may be shared), so their updates are independent and may be computed side by
// side. The coloured solve copies the fields a sweep reads into one array each
// (ContactLanes: a structure of arrays, formed once a solve and its impulses copied back),
// so that four consecutive contacts' field is one vector load. The vector kernels (x86-64,
// chosen at run time: AVX-512VL where the processor has it, else AVX2) update four
// contacts at once: their bodies' velocities are loaded as rows and transposed into
// lanes, the local law is formed without branches (the impulse of a passive contact
// formed, then replaced by zero where the scalar update skips it), and the results are
// stored back, a wall's velocity left as it was. Each lane computes the scalar update's
// operations in its order, and no multiply-add is fused, so every kernel gives the same
// bits (tests/contact/test_contact_colour_sweep.cpp): the checkpoints and the
// thread-count independence do not depend on the processor. Why: a W = 90 d discharge
// spends 95 % of its time in these updates, and the scalar one is bound by its dependent
// chain of about 30 operations, not by memory (docs/contact.md, "Vector kernels").
#pragma once

#include "granular/contact/solver.hpp"

#include <cstddef>
#include <vector>

namespace granular::contact {

/// Which form of the update a sweep uses.
enum class SweepKernel {
  scalar, ///< one contact at a time
  avx2,   ///< four contacts at a time, in AVX2's 16 vector registers
  avx512, ///< four at a time, in AVX-512VL's 32 (the lanes held without spills)
};

/// The fastest kernel this processor runs (checked once).
SweepKernel best_sweep_kernel();

/// Whether this build and processor run `kernel`.
bool sweep_kernel_available(SweepKernel kernel);

/// "scalar", "avx2" or "avx512".
const char* sweep_kernel_name(SweepKernel kernel);

/// Relaxes entries first .. last - 1 of `lanes`, one colour's or part of one, in order,
/// with friction `mu`, relaxation `relax` and the latch (contact/solver.hpp). With `change`
/// non-null, change[2 m] = |dP| and change[2 m + 1] = |P| of entry m after its update.
/// `kernel` must be available.
void relax_colour(std::vector<SolverBody>& bodies, ContactLanes& lanes, std::ptrdiff_t first,
                  std::ptrdiff_t last, double mu, double relax, bool latched, double* change,
                  SweepKernel kernel);

} // namespace granular::contact
