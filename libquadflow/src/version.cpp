#include "quadflow/version.hpp"

namespace qf {
const char* version() { return QUADFLOW_VERSION; }
} // namespace qf
