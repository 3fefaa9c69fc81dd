#include "config_reader.h"

#include <fmt/format.h>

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
    if (from < text.size()) return std::string(text.substr(from, count));
  }
  if (node.is_table()) return "{...}";
  if (node.is_array()) return "[...]";
  return "(value)";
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
  std::string message = n->is_table() ? "[" + keyPath(key) + "] " + problem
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
    issues_.add(keyLine, static_cast<int>(src.begin.column), keyPath(key.str()),
                "unknown key " + keyPath(key.str()) + " (allowed here: " + allowed + ")");
  }
}

std::optional<toml::table> parseToml(std::string_view text, ConfigIssues& issues) {
  try {
    return toml::parse(text, std::string_view{issues.file()});
  } catch (const toml::parse_error& error) {
    const auto& src = error.source();
    issues.add(static_cast<int>(src.begin.line), static_cast<int>(src.begin.column), "",
               "TOML syntax error: " + std::string(error.description()));
    return std::nullopt;
  }
}

}  // namespace sb::acq::detail
