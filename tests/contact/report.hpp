// What the contact tests report beside their assertions (gtest's RecordProperty).
#pragma once

#include <cstdio>
#include <string>

/// A measured value for the test report, in scientific notation.
inline std::string sci(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4e", v);
  return buf;
}
