#pragma once
// Private to the acquisition library: strict reading of one TOML table.
//
// Every accessor marks its key as known; finish() then reports every key nobody asked for, so a
// typo is an error, never a silently ignored setting. Wrong types and out-of-range values are
// recorded in the file's ConfigIssues with the line of the offending value and its text as
// written, and the caller's default stays in place so reading can go on to the next issue.

#include <toml++/toml.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "acquisition/config_error.h"
#include "analysis/enum_names.h"

namespace sb::acq::detail {

// The document's lines, to quote a value exactly as the user wrote it.
class SourceText {
 public:
  explicit SourceText(std::string_view text);
  std::string quote(const toml::node& node) const;

 private:
  std::vector<std::string_view> lines_;
};

// Shortest plain decimal for messages: 0.00001, not 1e-05.
std::string formatNumber(double value);

// Input echoed in a message is cut to this many bytes (then "..."), so that a hostile 1 MB key
// or value does not flood the terminal.
inline constexpr std::size_t kMaxEchoBytes = 60;
// `text` as is when short, else its first kMaxEchoBytes bytes (never half a UTF-8 character)
// followed by "...".
std::string shorten(std::string_view text, std::size_t maxBytes = kMaxEchoBytes);

// What a configuration file may hold before it reaches the TOML parser: toml++ recurses once per
// dotted-key part and per nesting level, so a file of 35,000 parts overflows the stack. Far above
// anything a bench or campaign file needs (its deepest key has four parts).
struct TomlBounds {
  std::size_t maxFileBytes = 1024 * 1024;
  std::size_t maxKeyParts = 32;   // parts of one dotted key or table header
  std::size_t maxNesting = 32;    // arrays and inline tables inside each other
  std::size_t maxKeyBytes = 256;  // one key part, quotes excluded
};

// A cheap scan of the text, aware of TOML's strings and comments: the first bound exceeded is an
// issue at its line ("file:line: ..."); true when the text is within every bound.
bool checkTomlBounds(std::string_view text, ConfigIssues& issues, const TomlBounds& bounds = {});

struct Range {
  double lo = 0.0;
  double hi = 0.0;
  bool loOpen = false;  // lo itself not allowed
  bool hiOpen = false;
  bool contains(double v) const { return (loOpen ? v > lo : v >= lo) && (hiOpen ? v < hi : v <= hi); }
  std::string describe(std::string_view unit) const;
};

class TableReader {
 public:
  // path: the dotted prefix of this table's keys in messages ("" for the root).
  TableReader(const toml::table& table, std::string path, ConfigIssues& issues, const SourceText& text);

  std::string keyPath(std::string_view key) const;
  int line() const;
  const std::string& path() const { return path_; }

  bool has(std::string_view key);
  const toml::node* node(std::string_view key);

  // Present and of the right type: the value. Absent: nullopt, silently. Wrong type: an issue.
  std::optional<double> number(std::string_view key);
  std::optional<std::int64_t> integer(std::string_view key);
  std::optional<bool> boolean(std::string_view key);
  std::optional<std::string> string(std::string_view key);
  const toml::table* table(std::string_view key);
  const toml::array* array(std::string_view key);

  // Read into `out` when present; an out-of-range value is an issue and leaves `out` alone.
  void read(std::string_view key, double& out, Range range, std::string_view unit);
  void read(std::string_view key, int& out, Range range, std::string_view unit);
  void read(std::string_view key, bool& out);
  void read(std::string_view key, std::string& out);
  void readMs(std::string_view key, std::chrono::milliseconds& out, Range range);

  template <class E>
  void choice(std::string_view key, E& out, std::initializer_list<std::pair<std::string_view, E>> options) {
    const auto text = string(key);
    if (!text) return;
    for (const auto& [name, value] : options) {
      if (*text == name) {
        out = value;
        return;
      }
    }
    std::string allowed;
    for (const auto& option : options) {
      if (!allowed.empty()) allowed += ", ";
      allowed += '"';
      allowed += option.first;
      allowed += '"';
    }
    bad(key, "is not one of " + allowed);
  }
  // One of an enum's names (its table, analysis/enum_names.h), those `allowed` accepts only,
  // listed in the table's order when the value is none of them.
  template <class E, std::size_t N, class Allowed>
  void choice(std::string_view key, E& out, const EnumNames<E, N>& names, Allowed allowed) {
    const auto text = string(key);
    if (!text) return;
    std::string listed;
    for (const EnumName<E>& n : names) {
      if (!allowed(n.value)) continue;
      if (*text == n.name) {
        out = n.value;
        return;
      }
      if (!listed.empty()) listed += ", ";
      listed += '"';
      listed += n.name;
      listed += '"';
    }
    bad(key, "is not one of " + listed);
  }
  template <class E, std::size_t N>
  void choice(std::string_view key, E& out, const EnumNames<E, N>& names) {
    choice(key, out, names, [](E) { return true; });
  }

  // "<path.key> = <value as written> <problem>" at the value's line.
  void bad(std::string_view key, const std::string& problem);
  // "<path.key> is required (<what>)" at this table's line.
  void missing(std::string_view key, const std::string& what);
  // A free-form issue at this table's line.
  void issue(const std::string& message);

  // Reports every key of the table that no accessor asked for.
  void finish();

 private:
  const toml::table& table_;
  std::string path_;
  ConfigIssues& issues_;
  const SourceText& text_;
  std::set<std::string, std::less<>> known_;
};

// Reports a bound exceeded (checkTomlBounds) or a TOML syntax error, or returns the parsed root table.
std::optional<toml::table> parseToml(std::string_view text, ConfigIssues& issues);

}  // namespace sb::acq::detail
