// One colour's NLGS updates, scalar and four at a time: see contact/colour_sweep.hpp.
#include "granular/contact/colour_sweep.hpp"

#include "local_update.hpp"

#include <cstddef>
#include <stdexcept>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define QF_SWEEP_VECTOR 1
#include <immintrin.h>
#endif

namespace granular::contact {
namespace {

void relax_scalar(std::vector<SolverBody>& bodies, ContactLanes& lanes, std::ptrdiff_t first,
                  std::ptrdiff_t last, double mu, double relax, bool latched, double* change) {
  for (std::ptrdiff_t m = first; m < last; ++m) {
    double p = 0.0;
    const double dp = detail::relax_contact(bodies, detail::lane(lanes, static_cast<std::size_t>(m)), mu,
                                            relax, latched, p);
    if (change) change[2 * m] = dp, change[2 * m + 1] = p;
  }
}

#ifdef QF_SWEEP_VECTOR

// The bodies, which the kernels read as rows of four doubles: their layout is its assumption.
static_assert(sizeof(SolverBody) == 48 && offsetof(SolverBody, vx) == 0 && offsetof(SolverBody, vy) == 8 &&
              offsetof(SolverBody, omega) == 16 && offsetof(SolverBody, inv_m) == 24 &&
              offsetof(SolverBody, inv_I) == 32 && offsetof(SolverBody, r) == 40);

#define QF_VECTOR_TARGET "avx2"
#define QF_VECTOR_NAMESPACE avx2
#include "colour_sweep_vector.inc"
#undef QF_VECTOR_TARGET
#undef QF_VECTOR_NAMESPACE

#define QF_VECTOR_TARGET "avx2,avx512f,avx512vl"
#define QF_VECTOR_NAMESPACE avx512
#include "colour_sweep_vector.inc"
#undef QF_VECTOR_TARGET
#undef QF_VECTOR_NAMESPACE

#endif

} // namespace

SweepKernel best_sweep_kernel() {
  static const SweepKernel best = sweep_kernel_available(SweepKernel::avx512) ? SweepKernel::avx512
                                  : sweep_kernel_available(SweepKernel::avx2) ? SweepKernel::avx2
                                                                              : SweepKernel::scalar;
  return best;
}

bool sweep_kernel_available(SweepKernel kernel) {
  switch (kernel) {
  case SweepKernel::scalar:
    return true;
#ifdef QF_SWEEP_VECTOR
  case SweepKernel::avx2:
    return __builtin_cpu_supports("avx2");
  case SweepKernel::avx512:
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512vl");
#endif
  default:
    return false;
  }
}

const char* sweep_kernel_name(SweepKernel kernel) {
  switch (kernel) {
  case SweepKernel::scalar:
    return "scalar";
  case SweepKernel::avx2:
    return "avx2";
  case SweepKernel::avx512:
    return "avx512";
  }
  return "?";
}

void relax_colour(std::vector<SolverBody>& bodies, ContactLanes& lanes, std::ptrdiff_t first,
                  std::ptrdiff_t last, double mu, double relax, bool latched, double* change,
                  SweepKernel kernel) {
  switch (kernel) {
  case SweepKernel::scalar:
    return relax_scalar(bodies, lanes, first, last, mu, relax, latched, change);
#ifdef QF_SWEEP_VECTOR
  case SweepKernel::avx2:
    return avx2::relax(bodies, lanes, first, last, mu, relax, latched, change);
  case SweepKernel::avx512:
    return avx512::relax(bodies, lanes, first, last, mu, relax, latched, change);
#endif
  default:
    throw std::logic_error("relax_colour: this build has no such kernel");
  }
}

} // namespace granular::contact
