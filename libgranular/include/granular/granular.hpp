// libgranular: granular rheologies for libquadflow and the Contact Dynamics reference.
// One include for all of it: the Contact Dynamics module (contact/); the laws (mu(I),
// constant friction, Bingham) are added by their own headers here as they land.
#pragma once

#include <quadflow/quadflow.hpp>

#include "contact/coarse_grain.hpp"
#include "contact/detection.hpp"
#include "contact/disks.hpp"
#include "contact/silo.hpp"
#include "contact/solver.hpp"
#include "contact/system.hpp"
#include "contact/walls.hpp"
#include "discharge.hpp"

namespace granular {
/// the version of the compiled library (the same as quadflow's)
const char* version();
} // namespace granular
