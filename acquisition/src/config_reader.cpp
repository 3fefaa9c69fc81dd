#include "config_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>

namespace sb::acq::detail {

SourceText::SourceText(std::string_view text) {
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      lines_.push_back(text.substr(start));
      break;
    }
    lines_.push_back(text.substr(start, end - start));
    start = end + 1;
  }
}

std::string SourceText::quote(const toml::node& node) const {
  const auto& src = node.source();
  const auto line = static_cast<std::size_t>(src.begin.line);
  if (line >= 1 && line <= lines_.size() && src.end.line == src.begin.line &&
      src.end.column > src.begin.column) {
    const std::string_view text = lines_[line - 1];
    const auto from = static_cast<std::size_t>(src.begin.column - 1);
    const auto count = static_cast<std::size_t>(src.end.column - src.begin.column);
    // Columns count code points; on a line with non-ASCII text the byte offsets may differ, so the
    // quote is only used when it stays inside the line.
    if (from < text.size()) return shorten(text.substr(from, count));
  }
  if (node.is_table()) return "{...}";
  if (node.is_array()) return "[...]";
  return "(value)";
}

std::string shorten(std::string_view text, std::size_t maxBytes) {
  if (text.size() <= maxBytes) return std::string(text);
  std::size_t cut = maxBytes;
  // Back off UTF-8 continuation bytes so the cut falls between two characters.
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0U) == 0x80U) --cut;
  return std::string(text.substr(0, cut)) + "...";
}

namespace {

// Walks the text the way a TOML lexer would, far enough to know what is a key (top-level lines,
// table headers, the keys of inline tables) and what is inside a string or a comment. It never
// recurses and never builds anything; malformed text is left for toml++ to describe.
class BoundsScanner {
 public:
  BoundsScanner(std::string_view text, ConfigIssues& issues, const TomlBounds& bounds)
      : text_(text), issues_(issues), bounds_(bounds) {}

  bool run() {
    while (!atEnd()) {
      skipBlanks();
      if (atEnd()) break;
      const char c = peek();
      if (c == '\n' || c == '\r') {
        advance();
        continue;
      }
      if (c == '#') {
        skipComment();
        continue;
      }
      if (c == '[') {
        ++pos_;
        if (!atEnd() && peek() == '[') ++pos_;
      }
      if (!readKey() || !scanToEndOfLine()) return false;
    }
    return true;
  }

 private:
  bool atEnd() const { return pos_ >= text_.size(); }
  char peek(std::size_t ahead = 0) const { return pos_ + ahead < text_.size() ? text_[pos_ + ahead] : '\0'; }
  void advance() {
    if (text_[pos_] == '\n') ++line_;
    ++pos_;
  }
  void skipBlanks() {
    while (!atEnd() && (peek() == ' ' || peek() == '\t')) ++pos_;
  }
  void skipComment() {
    while (!atEnd() && peek() != '\n') ++pos_;
  }
  static bool isBareKeyChar(char c) {
    const auto u = static_cast<unsigned char>(c);
    return std::isalnum(u) != 0 || c == '_' || c == '-' || u >= 0x80U;
  }
  // The key from `start` as a message quotes it: its own line only, cut to a readable length.
  std::string echoFrom(std::size_t start) const {
    const std::string_view rest = text_.substr(start);
    return shorten(rest.substr(0, rest.find_first_of("\r\n")));
  }
  bool refuse(int line, std::string message) {
    issues_.add(line, 0, "", std::move(message));
    return false;
  }

  // A string at pos_ (on its opening quote), single- or multi-line; returns its length in bytes.
  std::size_t skipString() {
    const char quote = peek();
    const bool basic = quote == '"';
    if (peek(1) == quote && peek(2) == quote) {
      pos_ += 3;
      const std::size_t start = pos_;
      while (!atEnd()) {
        if (peek() == quote && peek(1) == quote && peek(2) == quote) {
          const std::size_t length = pos_ - start;
          pos_ += 3;
          return length;
        }
        if (basic && peek() == '\\') advance();
        if (!atEnd()) advance();
      }
      return pos_ - start;
    }
    ++pos_;
    const std::size_t start = pos_;
    while (!atEnd() && peek() != quote && peek() != '\n') {
      if (basic && peek() == '\\' && peek(1) != '\n') ++pos_;
      if (!atEnd()) ++pos_;
    }
    const std::size_t length = pos_ - start;
    if (!atEnd() && peek() == quote) ++pos_;
    return length;
  }

  // A (dotted) key at pos_: counts its parts and measures each, refusing beyond the bounds as soon
  // as they are crossed. Stops at the first character that is not part of a key.
  bool readKey() {
    const std::size_t keyStart = pos_;
    const int keyLine = line_;
    std::size_t parts = 0;
    for (;;) {
      skipBlanks();
      if (atEnd()) break;
      const char c = peek();
      std::size_t length = 0;
      if (c == '"' || c == '\'') {
        length = skipString();
      } else if (isBareKeyChar(c)) {
        const std::size_t start = pos_;
        while (!atEnd() && isBareKeyChar(peek())) ++pos_;
        length = pos_ - start;
      } else {
        break;
      }
      ++parts;
      if (length > bounds_.maxKeyBytes) {
        return refuse(keyLine, fmt::format("a key of {} bytes, longer than the {} bytes allowed: {}", length,
                                           bounds_.maxKeyBytes, echoFrom(keyStart)));
      }
      if (parts > bounds_.maxKeyParts) {
        return refuse(keyLine, fmt::format("a dotted key or table header with more than {} parts: {}",
                                           bounds_.maxKeyParts, echoFrom(keyStart)));
      }
      skipBlanks();
      if (atEnd() || peek() != '.') break;
      ++pos_;
    }
    return true;
  }

  // The rest of a key / value line, through the arrays and inline tables it opens (which may span
  // lines), up to the newline that ends it at the top level.
  bool scanToEndOfLine() {
    while (!atEnd()) {
      const char c = peek();
      if (c == '\n') {
        if (open_.empty()) return true;
        advance();
      } else if (c == '#') {
        skipComment();
      } else if (c == '"' || c == '\'') {
        skipString();
      } else if (c == '[' || c == '{') {
        open_.push_back(c);
        ++pos_;
        if (open_.size() > bounds_.maxNesting) {
          return refuse(line_,
                        fmt::format("arrays and inline tables nested more than {} deep", bounds_.maxNesting));
        }
        if (c == '{' && !readKey()) return false;
      } else if (c == ']' || c == '}') {
        if (!open_.empty()) open_.pop_back();
        ++pos_;
      } else if (c == ',') {
        ++pos_;
        if (!open_.empty() && open_.back() == '{' && !readKey()) return false;
      } else {
        ++pos_;
      }
    }
    return true;
  }

  std::string_view text_;
  ConfigIssues& issues_;
  const TomlBounds& bounds_;
  std::size_t pos_ = 0;
  int line_ = 1;
  std::vector<char> open_;  // the arrays ('[') and inline tables ('{') open at pos_
};

}  // namespace

bool checkTomlBounds(std::string_view text, ConfigIssues& issues, const TomlBounds& bounds) {
  if (text.size() > bounds.maxFileBytes) {
    const auto line =
        1 + std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(bounds.maxFileBytes), '\n');
    issues.add(static_cast<int>(line), 0, "",
               fmt::format("the file goes on past {} bytes (1 MiB) here; it is {} bytes, too long for a "
                           "configuration file",
                           bounds.maxFileBytes, text.size()));
    return false;
  }
  return BoundsScanner(text, issues, bounds).run();
}

std::string formatNumber(double value) {
  if (!std::isfinite(value)) return fmt::format("{}", value);
  if (value == std::floor(value) && std::fabs(value) < 1e15) return fmt::format("{:.0f}", value);
  std::string text = fmt::format("{:.10f}", value);
  while (!text.empty() && text.back() == '0') text.pop_back();
  if (!text.empty() && text.back() == '.') text.pop_back();
  return text;
}

std::string Range::describe(std::string_view unit) const {
  std::string text;
  if (!loOpen && !hiOpen) {
    text = fmt::format("{} .. {}", formatNumber(lo), formatNumber(hi));
  } else {
    text = fmt::format("{} {} and {} {}", loOpen ? ">" : ">=", formatNumber(lo),
                       hiOpen ? "<" : "<=", formatNumber(hi));
  }
  if (!unit.empty()) {
    text += ' ';
    text += unit;
  }
  return text;
}

TableReader::TableReader(const toml::table& table, std::string path, ConfigIssues& issues,
                         const SourceText& text)
    : table_(table), path_(std::move(path)), issues_(issues), text_(text) {}

std::string TableReader::keyPath(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  return path_ + "." + std::string(key);
}

int TableReader::line() const {
  const auto l = static_cast<int>(table_.source().begin.line);
  return l > 0 ? l : 1;
}

bool TableReader::has(std::string_view key) {
  return node(key) != nullptr;
}

const toml::node* TableReader::node(std::string_view key) {
  known_.insert(std::string(key));
  return table_.get(key);
}

std::optional<double> TableReader::number(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* f = n->as_floating_point()) {
    const double v = f->get();
    if (!std::isfinite(v)) {
      bad(key, "must be a finite number");
      return std::nullopt;
    }
    return v;
  }
  if (const auto* i = n->as_integer()) return static_cast<double>(i->get());
  bad(key, "must be a number");
  return std::nullopt;
}

std::optional<std::int64_t> TableReader::integer(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* i = n->as_integer()) return i->get();
  bad(key, "must be an integer");
  return std::nullopt;
}

std::optional<bool> TableReader::boolean(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* b = n->as_boolean()) return b->get();
  bad(key, "must be true or false");
  return std::nullopt;
}

std::optional<std::string> TableReader::string(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return std::nullopt;
  if (const auto* s = n->as_string()) return s->get();
  bad(key, "must be a string");
  return std::nullopt;
}

const toml::table* TableReader::table(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  if (const auto* t = n->as_table()) return t;
  bad(key, "must be a table");
  return nullptr;
}

const toml::array* TableReader::array(std::string_view key) {
  const toml::node* n = node(key);
  if (!n) return nullptr;
  if (const auto* a = n->as_array()) return a;
  bad(key, "must be an array");
  return nullptr;
}

void TableReader::read(std::string_view key, double& out, Range range, std::string_view unit) {
  const auto v = number(key);
  if (!v) return;
  if (!range.contains(*v)) {
    bad(key, "is outside " + range.describe(unit));
    return;
  }
  out = *v;
}

void TableReader::read(std::string_view key, int& out, Range range, std::string_view unit) {
  const auto v = integer(key);
  if (!v) return;
  if (!range.contains(static_cast<double>(*v))) {
    bad(key, "is outside " + range.describe(unit));
    return;
  }
  out = static_cast<int>(*v);
}

void TableReader::read(std::string_view key, bool& out) {
  if (const auto v = boolean(key)) out = *v;
}

void TableReader::read(std::string_view key, std::string& out) {
  if (auto v = string(key)) out = std::move(*v);
}

void TableReader::readMs(std::string_view key, std::chrono::milliseconds& out, Range range) {
  int ms = static_cast<int>(out.count());
  const toml::node* n = table_.get(key);
  read(key, ms, range, "ms");
  if (n) out = std::chrono::milliseconds{ms};
}

void TableReader::bad(std::string_view key, const std::string& problem) {
  const toml::node* n = table_.get(key);
  if (!n) {
    issue(keyPath(key) + " " + problem);
    return;
  }
  const auto& src = n->source();
  // A table's source is its header: quoting it as a value would read "x = [x]".
  // append(), not "[" + std::string&& (GCC 12's -Wrestrict false positive at -O3).
  std::string message = n->is_table() ? std::string("[").append(keyPath(key)).append("] ").append(problem)
                                      : keyPath(key) + " = " + text_.quote(*n) + " " + problem;
  issues_.add(static_cast<int>(src.begin.line), static_cast<int>(src.begin.column), keyPath(key),
              std::move(message));
}

void TableReader::missing(std::string_view key, const std::string& what) {
  std::string where = path_.empty() ? std::string("the file") : "[" + path_ + "]";
  issues_.add(line(), 0, keyPath(key), keyPath(key) + " is required in " + where + " (" + what + ")");
}

void TableReader::issue(const std::string& message) {
  issues_.add(line(), 0, path_, message);
}

void TableReader::finish() {
  for (auto&& [key, value] : table_) {
    if (known_.count(key.str()) != 0) continue;
    std::string allowed;
    for (const auto& k : known_) {
      if (!allowed.empty()) allowed += ", ";
      allowed += k;
    }
    const auto& src = key.source();
    const int keyLine = src.begin.line > 0 ? static_cast<int>(src.begin.line) : line();
    const std::string name = keyPath(shorten(key.str()));
    issues_.add(keyLine, static_cast<int>(src.begin.column), name,
                "unknown key " + name + " (allowed here: " + allowed + ")");
  }
}

std::optional<toml::table> parseToml(std::string_view text, ConfigIssues& issues) {
  if (!checkTomlBounds(text, issues)) return std::nullopt;
  try {
    return toml::parse(text, std::string_view{issues.file()});
  } catch (const toml::parse_error& error) {
    const auto& src = error.source();
    issues.add(static_cast<int>(src.begin.line), static_cast<int>(src.begin.column), "",
               "TOML syntax error: " + shorten(error.description(), 4 * kMaxEchoBytes));
    return std::nullopt;
  }
}

}  // namespace sb::acq::detail
