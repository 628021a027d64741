#include "granular/granular.hpp"

namespace granular {
const char* version() { return qf::version(); }
} // namespace granular
