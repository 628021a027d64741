// Storage for field arrays.
//
// 64-byte aligned, so that padded blocks start on cache lines; large arrays (4 MiB and more)
// are 2 MiB aligned and ask the kernel for transparent huge pages, so that a first touch after
// an adaptation costs one page fault per 2 MiB instead of one per 4 KiB (page faults were
// most of the time of building a large tree). resize() leaves new elements uninitialised:
// an adaptation writes every block it keeps or creates, and zeroing first would only double
// the memory traffic.
#pragma once

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace qf {

void* allocate_field_storage(std::size_t bytes);
void free_field_storage(void* p, std::size_t bytes) noexcept;

template <class T> struct AlignedAllocator {
  using value_type = T;
  template <class U> struct rebind { using other = AlignedAllocator<U>; };
  AlignedAllocator() = default;
  template <class U> AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(allocate_field_storage(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { free_field_storage(p, n * sizeof(T)); }
  template <class U> void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U; // default-initialisation: no zeroing
  }
  template <class U, class... Args> void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  friend bool operator==(const AlignedAllocator&, const AlignedAllocator&) { return true; }
};

} // namespace qf
