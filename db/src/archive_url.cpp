#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "db/archive.h"

namespace sb::db::archive {
namespace {

struct Span {
  std::size_t begin = std::string::npos;
  std::size_t end = std::string::npos;
};

// Where the password is: user:PASSWORD@ in a URI's authority, or a password=... parameter (URI
// query or keyword=value string).
std::vector<Span> passwordSpans(std::string_view url) {
  std::vector<Span> spans;
  if (isArchiveUrl(url)) {
    const std::size_t authority = url.find("://") + 3;
    const std::size_t authorityEnd = std::min(url.find_first_of("/?", authority), url.size());
    const std::size_t at = url.rfind('@', authorityEnd - 1);
    if (at != std::string_view::npos && at >= authority) {
      const std::size_t colon = url.find(':', authority);
      if (colon != std::string_view::npos && colon < at) spans.push_back({colon + 1, at});
    }
  }
  for (std::size_t from = 0;;) {
    const std::size_t key = url.find("password=", from);
    if (key == std::string_view::npos) break;
    const bool atStart = key == 0 || url[key - 1] == '?' || url[key - 1] == '&' || url[key - 1] == ' ';
    const std::size_t value = key + 9;
    std::size_t end = url.find_first_of(isArchiveUrl(url) ? "&" : " ", value);
    if (end == std::string_view::npos) end = url.size();
    if (atStart) spans.push_back({value, end});
    from = end;
  }
  return spans;
}

}  // namespace

bool isArchiveUrl(std::string_view text) {
  return text.starts_with("postgresql://") || text.starts_with("postgres://");
}

std::string redactUrl(std::string_view url) {
  std::string out(url);
  auto spans = passwordSpans(url);
  // From the back, so earlier offsets stay valid.
  for (auto it = spans.rbegin(); it != spans.rend(); ++it) out.replace(it->begin, it->end - it->begin, "***");
  return out;
}

std::string urlPassword(std::string_view url) {
  auto spans = passwordSpans(url);
  if (spans.empty() || spans.front().end == spans.front().begin) return "";
  return std::string(url.substr(spans.front().begin, spans.front().end - spans.front().begin));
}

}  // namespace sb::db::archive
