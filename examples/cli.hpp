// What the example programs' parameters share below the case files (case_file.hpp): numbers
// read in full (a trailing character, an empty text, inf or nan refused), lists of times,
// and the output directory made before anything is written (a failure one line naming the
// option and the value, exit code 1 by the caller).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace cli {

/// text as a finite number, all of it
inline bool number(const char* text, double& out) {
  char* end = nullptr;
  out = std::strtod(text, &end);
  return end != text && *end == '\0' && std::isfinite(out);
}

/// "10,20.5" -> {10, 20.5}; false if a piece is not a number >= 0 or the list is empty
inline bool number_list(const std::string& text, std::vector<double>& out) {
  out.clear();
  std::stringstream in(text);
  std::string piece;
  while (std::getline(in, piece, ',')) {
    double v = 0.0;
    if (!number(piece.c_str(), v) || v < 0.0) return false;
    out.push_back(v);
  }
  return !out.empty();
}

/// `flag VALUE` taken out of `args` (the first one, its value in `value`); false after one
/// line on standard error when the flag is the last argument. Without the flag, `value`
/// stays empty. For options read before the others (a checkpoint's parameters come first).
inline bool take_option(const char* program, std::vector<char*>& args, const std::string& flag,
                        std::string& value, const char* what) {
  for (std::size_t a = 1; a < args.size(); ++a) {
    if (flag != args[a]) continue;
    if (a + 1 >= args.size()) {
      std::fprintf(stderr, "%s: %s needs %s\n", program, flag.c_str(), what);
      return false;
    }
    value = args[a + 1];
    args.erase(args.begin() + static_cast<std::ptrdiff_t>(a),
               args.begin() + static_cast<std::ptrdiff_t>(a) + 2);
    return true;
  }
  return true;
}

/// The directory `dir` of option `option` made (with its parents); false after one line on
/// standard error if it is empty or cannot be made.
inline bool make_directory(const char* program, const char* option, const std::string& dir) {
  if (dir.empty()) {
    std::fprintf(stderr, "%s: %s DIR is required\n", program, option);
    return false;
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    std::fprintf(stderr, "%s: %s %s: cannot make that directory\n", program, option, dir.c_str());
    return false;
  }
  return true;
}

} // namespace cli
