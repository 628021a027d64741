// State: the named values a run needs besides its fields to continue bitwise (time, step,
// and whatever each solver stage registers), saved in every snapshot and checkpoint.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace qf {

class State {
public:
  using Value = std::variant<std::int64_t, double, std::string, std::vector<double>>;

  void set(const std::string& name, Value v) { values_[name] = std::move(v); }
  bool has(const std::string& name) const { return values_.count(name) != 0; }
  template <class T> const T& get(const std::string& name) const {
    const auto it = values_.find(name);
    if (it == values_.end()) throw std::out_of_range("State: no entry '" + name + "'");
    if (const T* v = std::get_if<T>(&it->second)) return *v;
    throw std::invalid_argument("State: entry '" + name + "' has another type");
  }
  const std::map<std::string, Value>& values() const { return values_; }
  friend bool operator==(const State&, const State&) = default;

private:
  std::map<std::string, Value> values_; // sorted by name: files list entries in one order
};

} // namespace qf
