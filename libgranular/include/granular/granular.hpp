// libgranular: granular rheologies for libquadflow and the Contact Dynamics reference.
// One include for all of it. The laws (mu(I), constant friction, Bingham) and the contact
// module are added by their own headers here as they land.
#pragma once

#include <quadflow/quadflow.hpp>

namespace granular {
/// the version of the compiled library (the same as quadflow's)
const char* version();
} // namespace granular
