// Field storage: cache-line alignment, and huge pages for large arrays (util/aligned.hpp).
#include "quadflow/util/aligned.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace qf {

namespace {
constexpr std::size_t huge = std::size_t(2) << 20;
constexpr std::size_t alignment(std::size_t bytes) { return bytes >= 2 * huge ? huge : 64; }
} // namespace

void* allocate_field_storage(std::size_t bytes) {
  const std::size_t align = alignment(bytes);
  void* p = ::operator new (bytes, std::align_val_t{align});
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (align == huge) madvise(p, bytes, MADV_HUGEPAGE); // advice only: failure is harmless
#endif
  return p;
}

void free_field_storage(void* p, std::size_t bytes) noexcept {
  ::operator delete (p, std::align_val_t{alignment(bytes)});
}

} // namespace qf
