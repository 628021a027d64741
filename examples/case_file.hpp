// Case files: a program's parameters from a TOML case file, `--set key=value` and flags.
//
//   program [case.toml] [--set key=value ...] [--key value ...] [--switch ...]
//
// One table of parameters, each a key (the case file's name: `mu_s`), its flag (`--mu-s`:
// the key with `_` as `-`), a kind and the target it sets. Precedence: the defaults the
// targets hold, then the case file, then `--set` and flags in command-line order (so both
// override the file wherever the file is named on the line).
//
// Kinds and what each accepts:
//   number  a finite number (TOML integer or float; on the command line all of the text)
//   whole   a whole number (TOML integer, or a float with no fraction)
//   word    one of a list of words (TOML string)
//   toggle  true or false (TOML boolean; as a flag `--uniform` alone means true, in
//           `--set uniform=false` the word)
//   times   numbers >= 0 (a TOML array, or one number; on the command line `10,20.5`; an
//           empty array or text: none)
//   text    any text (TOML string), e.g. the output directory
// A number's range, if the program gives one, is checked as the value is read (the message
// then names the flag, the --set or the file); relations between parameters are the
// program's to check after parse(), with origin(key) saying where a value came from.
//
// Errors, each one line on standard error naming the parameter, the value and what is
// allowed, parse() then returns `error` and nothing has been written: an unknown key (in the
// file or --set) or flag, a value of the wrong kind, a missing value, a second case file, an
// unreadable file, a malformed file (file:line:column and the parser's description), a
// table or array of tables where a value belongs.
//
// resolved_text() is every parameter's value as the run used it, as a case file: written
// next to the results (it runs the same case again) and into the snapshots.
#pragma once

#include "cli.hpp"

#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace case_file {

enum class Kind { number, whole, word, toggle, times, text };

/// The values a number may take: [lo, hi], either end open, and the words that say so
/// ("a number in (0, 10]"); checked as the value is read, so the message names where it was.
struct Range {
  double lo = -1e300, hi = 1e300;
  bool lo_open = false, hi_open = false;
  std::string allowed; ///< empty: any number
  bool holds(double v) const { return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi); }
};

struct Parameter {
  std::string key, flag;
  Kind kind;
  void* target;
  std::vector<std::string> words; ///< the allowed words of a word parameter
  std::string origin = "default"; ///< "default", the case file's path, "--set" or the flag
  Range range;                    ///< of a number or a whole number
};

class Parameters {
public:
  enum class Status { ok, help, error };

  /// usage: what --help prints before the keys (the program's own lines)
  explicit Parameters(std::string program, std::string usage = {})
      : program_(std::move(program)), usage_(std::move(usage)) {}

  void number(const std::string& key, double& target, Range range = {}) {
    add(key, Kind::number, &target).range = std::move(range);
  }
  void whole(const std::string& key, int& target, Range range = {}) {
    add(key, Kind::whole, &target).range = std::move(range);
  }
  void word(const std::string& key, std::string& target, std::vector<std::string> words) {
    add(key, Kind::word, &target).words = std::move(words);
  }
  void toggle(const std::string& key, bool& target) { add(key, Kind::toggle, &target); }
  void times(const std::string& key, std::vector<double>& target) { add(key, Kind::times, &target); }
  void text(const std::string& key, std::string& target) { add(key, Kind::text, &target); }

  /// The command line; `help` if -h or --help was asked (the usage printed on standard output).
  Status parse(int argc, char** argv) {
    std::string file;
    for (int a = 1; a < argc; ++a) { // the case file first, whatever its place
      const std::string arg = argv[a];
      if (arg == "-h" || arg == "--help") {
        std::printf(
            "%susage: %s [case.toml] [--set key=value ...] [flags]\nkeys (flags: --key, _ as -): %s\n",
            usage_.c_str(), program_.c_str(), keys().c_str());
        return Status::help;
      }
      if (!arg.empty() && arg[0] == '-') {
        if (arg == "--set") {
          ++a;
        } else if (find_flag(arg)) {
          if (!is_switch(arg) && !value_follows(argc, argv, a)) return fail(arg + " needs a value");
          if (!is_switch(arg)) ++a;
        } else {
          return fail("unknown argument '" + arg + "' (flags: --key for the keys " + keys() +
                      ", --set key=value)");
        }
        continue;
      }
      if (!file.empty())
        return fail("a second case file '" + arg + "' (one is allowed, before or among the flags)");
      file = arg;
    }
    if (!file.empty() && !read_file(file)) return Status::error;
    for (int a = 1; a < argc; ++a) {
      const std::string arg = argv[a];
      if (arg.empty() || arg[0] != '-') continue;
      if (arg == "--set") {
        if (!value_follows(argc, argv, a)) return fail("--set needs key=value");
        const std::string kv = argv[++a];
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0) return fail("--set " + kv + ": must be key=value");
        Parameter* p = find_key(kv.substr(0, eq));
        if (!p) return fail("--set " + kv + ": unknown key '" + kv.substr(0, eq) + "' (" + keys() + ")");
        if (!from_text(*p, kv.substr(eq + 1), "--set " + kv)) return Status::error;
        p->origin = "--set";
        continue;
      }
      Parameter* p = find_flag(arg); // known: the first pass refused the others
      if (p->kind == Kind::toggle) {
        *static_cast<bool*>(p->target) = true;
      } else {
        const std::string value = argv[++a];
        if (!from_text(*p, value, arg + " " + value)) return Status::error;
      }
      p->origin = arg;
    }
    return Status::ok;
  }

  /// parse() as a main() wants it: empty to go on, else the code to exit with (0 after
  /// --help, 1 after a message)
  std::optional<int> exit_code(int argc, char** argv) {
    switch (parse(argc, argv)) {
    case Status::help:
      return 0;
    case Status::error:
      return 1;
    case Status::ok:
      break;
    }
    return std::nullopt;
  }

  /// Parameters from TOML text (a checkpoint's resolved parameters, say), as from a case
  /// file named `origin`; false after one line.
  bool read_text(const std::string& text, const std::string& origin) { return read(text, origin, false); }

  /// where key's value came from: "default", the case file's path, "--set" or its flag
  const std::string& origin(const std::string& key) const {
    static const std::string none = "default";
    for (const auto& p : parameters_)
      if (p.key == key) return p.origin;
    return none;
  }

  /// Every parameter's current value as a case file, in the table's order: numbers in the
  /// shortest text that reads back to the same double, so a run from it is the same run.
  std::string resolved_text() const {
    std::string out;
    for (const auto& p : parameters_) {
      out += p.key + " = ";
      switch (p.kind) {
      case Kind::number:
        out += shortest(*static_cast<const double*>(p.target));
        break;
      case Kind::whole:
        out += std::to_string(*static_cast<const int*>(p.target));
        break;
      case Kind::word:
      case Kind::text:
        out += quoted(*static_cast<const std::string*>(p.target));
        break;
      case Kind::toggle:
        out += *static_cast<const bool*>(p.target) ? "true" : "false";
        break;
      case Kind::times: {
        out += "[";
        const auto& list = *static_cast<const std::vector<double>*>(p.target);
        for (std::size_t k = 0; k < list.size(); ++k) out += (k ? ", " : "") + shortest(list[k]);
        out += "]";
        break;
      }
      }
      out += "\n";
    }
    return out;
  }

private:
  /// v as TOML: the shortest round-trip digits, with a decimal point or exponent
  static std::string shortest(double v) {
    char buffer[32];
    const auto end = std::to_chars(buffer, buffer + sizeof buffer, v).ptr;
    std::string text(buffer, end);
    if (text.find_first_of(".eE") == std::string::npos && text.find_first_of("ni") == std::string::npos)
      text += ".0";
    return text;
  }
  /// s as a TOML basic string
  static std::string quoted(const std::string& s) {
    std::string out = "\"";
    for (const char ch : s) {
      if (ch == '"' || ch == '\\') out += '\\';
      out += ch;
    }
    return out + "\"";
  }

  Parameter& add(const std::string& key, Kind kind, void* target) {
    std::string flag = "--" + key;
    for (auto& ch : flag)
      if (ch == '_') ch = '-';
    parameters_.push_back({key, flag, kind, target, {}, "default", {}});
    return parameters_.back();
  }
  Parameter* find_key(const std::string& key) {
    for (auto& p : parameters_)
      if (p.key == key) return &p;
    return nullptr;
  }
  Parameter* find_flag(const std::string& flag) {
    for (auto& p : parameters_)
      if (p.flag == flag) return &p;
    return nullptr;
  }
  /// whether argv[a + 1] is a value (not the next flag: no value starts with "--")
  static bool value_follows(int argc, char** argv, int a) {
    return a + 1 < argc && std::string(argv[a + 1]).rfind("--", 0) != 0;
  }
  bool is_switch(const std::string& flag) {
    const Parameter* p = find_flag(flag);
    return p && p->kind == Kind::toggle;
  }
  std::string keys() const {
    std::string s;
    for (const auto& p : parameters_) s += (s.empty() ? "" : ", ") + p.key;
    return s;
  }
  Status fail(const std::string& line) const {
    std::fprintf(stderr, "%s: %s\n", program_.c_str(), line.c_str());
    return Status::error;
  }
  static std::string allowed(const Parameter& p) {
    if ((p.kind == Kind::number || p.kind == Kind::whole) && !p.range.allowed.empty())
      return "must be " + p.range.allowed;
    switch (p.kind) {
    case Kind::number:
      return "must be a number";
    case Kind::whole:
      return "must be a whole number";
    case Kind::toggle:
      return "must be true or false";
    case Kind::times:
      return "must be times >= 0 (a list: 10,20.5 on the command line, [10, 20.5] in a file)";
    case Kind::text:
      return "must be text";
    case Kind::word: {
      std::string s = "must be ";
      for (std::size_t k = 0; k < p.words.size(); ++k)
        s += (k == 0 ? "" : k + 1 == p.words.size() ? " or " : ", ") + p.words[k];
      return s;
    }
    }
    return {};
  }

  /// p from command-line text; `what` names it in the message
  bool from_text(Parameter& p, const std::string& text, const std::string& what) {
    bool ok = true;
    switch (p.kind) {
    case Kind::number: {
      double v = 0.0;
      ok = cli::number(text.c_str(), v) && p.range.holds(v);
      if (ok) *static_cast<double*>(p.target) = v;
      break;
    }
    case Kind::whole: {
      double v = 0.0;
      ok = cli::number(text.c_str(), v) && v == std::floor(v) && std::abs(v) < 1e9 && p.range.holds(v);
      if (ok) *static_cast<int*>(p.target) = static_cast<int>(v);
      break;
    }
    case Kind::word: {
      ok = false;
      for (const auto& w : p.words) ok = ok || w == text;
      if (ok) *static_cast<std::string*>(p.target) = text;
      break;
    }
    case Kind::toggle:
      ok = text == "true" || text == "false";
      if (ok) *static_cast<bool*>(p.target) = text == "true";
      break;
    case Kind::times: // an empty text: none
      if (text.empty())
        static_cast<std::vector<double>*>(p.target)->clear();
      else
        ok = cli::number_list(text, *static_cast<std::vector<double>*>(p.target));
      break;
    case Kind::text:
      *static_cast<std::string*>(p.target) = text;
      break;
    }
    if (!ok) fail(what + ": " + allowed(p));
    return ok;
  }

  /// p from a TOML value of the file `path`
  bool from_node(Parameter& p, const toml::node& node, const std::string& path) {
    bool ok = false;
    const auto as_number = [](const toml::node& n, double& v) {
      if (const auto i = n.value_exact<std::int64_t>()) return v = static_cast<double>(*i), true;
      if (const auto d = n.value_exact<double>()) return v = *d, std::isfinite(v);
      return false;
    };
    double v = 0.0;
    switch (p.kind) {
    case Kind::number:
      ok = as_number(node, v) && p.range.holds(v);
      if (ok) *static_cast<double*>(p.target) = v;
      break;
    case Kind::whole:
      ok = as_number(node, v) && v == std::floor(v) && std::abs(v) < 1e9 && p.range.holds(v);
      if (ok) *static_cast<int*>(p.target) = static_cast<int>(v);
      break;
    case Kind::word:
      if (const auto w = node.value_exact<std::string>()) {
        for (const auto& allowed_word : p.words) ok = ok || allowed_word == *w;
        if (ok) *static_cast<std::string*>(p.target) = *w;
      }
      break;
    case Kind::toggle:
      if (const auto b = node.value_exact<bool>()) ok = true, *static_cast<bool*>(p.target) = *b;
      break;
    case Kind::times: {
      std::vector<double> list;
      if (const auto* array = node.as_array()) {
        ok = true; // [] is none
        for (const auto& item : *array) {
          ok = ok && as_number(item, v) && v >= 0.0;
          list.push_back(v);
        }
      } else {
        ok = as_number(node, v) && v >= 0.0;
        list.push_back(v);
      }
      if (ok) *static_cast<std::vector<double>*>(p.target) = list;
      break;
    }
    case Kind::text:
      if (const auto s = node.value_exact<std::string>())
        ok = true, *static_cast<std::string*>(p.target) = *s;
      break;
    }
    if (!ok) {
      std::ostringstream shown;
      if (node.is_table() || node.is_array_of_tables())
        shown << "a table";
      else
        node.visit([&](const auto& value) { shown << value; });
      fail(path + ": " + p.key + " = " + shown.str() + ": " + allowed(p));
    }
    return ok;
  }

  bool read_file(const std::string& path) { return read({}, path, true); }
  bool read(const std::string& text, const std::string& path, bool from_file) {
    toml::table table;
    try {
      table = from_file ? toml::parse_file(path) : toml::parse(text, path);
    } catch (const toml::parse_error& e) {
      const auto& where = e.source().begin;
      std::string what(e.description());
      for (auto& ch : what)
        if (ch == '\n') ch = ' ';
      if (!where)
        fail(path + ": cannot read the case file (" + what + ")");
      else
        fail(path + ":" + std::to_string(where.line) + ":" + std::to_string(where.column) + ": " + what);
      return false;
    }
    for (const auto& [key, node] : table) {
      Parameter* p = find_key(std::string(key.str()));
      if (!p) {
        fail(path + ": unknown key '" + std::string(key.str()) + "' (" + keys() + ")");
        return false;
      }
      if (!from_node(*p, node, path)) return false;
      p->origin = path;
    }
    return true;
  }

  std::string program_, usage_;
  std::vector<Parameter> parameters_; // the table, in the order the program declared it
};

} // namespace case_file
