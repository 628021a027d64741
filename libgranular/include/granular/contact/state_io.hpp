// A binary stream of a run's state, for checkpoints that continue to the same bits.
//
// Values are written as their bytes (trivially copyable types only), vectors and strings
// with their length before them. The layout is this build's: a checkpoint is read back by
// the program that wrote it (the caller adds a magic and a version). A reader that runs
// out of bytes, or meets a length beyond `max_length`, throws std::runtime_error: a
// truncated or foreign file is refused, never half read.
#pragma once

#include <cstdint>
#include <istream>
#include <ostream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace granular::contact {

class StateWriter {
public:
  explicit StateWriter(std::ostream& out) : out_(out) {}
  template <class T> void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.write(reinterpret_cast<const char*>(&v), sizeof v);
  }
  template <class T> void put(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put(static_cast<std::uint64_t>(v.size()));
    out_.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  }
  void put(const std::vector<bool>&) = delete;
  void put(const std::string& s) {
    put(static_cast<std::uint64_t>(s.size()));
    out_.write(s.data(), static_cast<std::streamsize>(s.size()));
  }
  bool good() const { return static_cast<bool>(out_); }

private:
  std::ostream& out_;
};

class StateReader {
public:
  static constexpr std::uint64_t max_length = std::uint64_t{1} << 32;
  explicit StateReader(std::istream& in) : in_(in) {}
  template <class T> void get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (!in_.read(reinterpret_cast<char*>(&v), sizeof v)) throw std::runtime_error("the state ends early");
  }
  template <class T> T get() {
    T v{};
    get(v);
    return v;
  }
  template <class T> void get(std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    v.resize(length());
    if (!in_.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T))))
      throw std::runtime_error("the state ends early");
  }
  void get(std::vector<bool>&) = delete;
  void get(std::string& s) {
    s.resize(length());
    if (!in_.read(s.data(), static_cast<std::streamsize>(s.size())))
      throw std::runtime_error("the state ends early");
  }

private:
  std::size_t length() {
    const auto n = get<std::uint64_t>();
    if (n > max_length) throw std::runtime_error("the state holds a length beyond any run's");
    return static_cast<std::size_t>(n);
  }
  std::istream& in_;
};

} // namespace granular::contact
