#include "serve_report.h"

#include <fmt/format.h>

#include <array>
#include <ctime>

#include "db/sha256.h"
#include "db/store.h"
#include "report_figures.h"
#include "report_page.h"

namespace sb::app::serve {
namespace {

// Reports of this many sessions are kept; a reader looks at one or two at a time.
constexpr std::size_t kMaxReports = 4;

std::string fingerprintOf(const db::SessionSummary& s) {
  return fmt::format("{}|{}|{}|{}|{}|{}|{}|{}", db::toString(s.session.status),
                     s.session.endedUtc.value_or(""), s.positions, s.positionsComplete, s.samples, s.events,
                     s.analysisRuns, s.analysisResults);
}

std::string base64(const db::Sha256::Digest& bytes) {
  constexpr std::string_view kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 3 <= bytes.size(); i += 3) {
    const unsigned v = (unsigned{bytes[i]} << 16) | (unsigned{bytes[i + 1]} << 8) | unsigned{bytes[i + 2]};
    for (int shift : {18, 12, 6, 0}) out += kAlphabet[(v >> shift) & 0x3f];
  }
  if (i < bytes.size()) {  // 32 bytes: two left, one '='
    const unsigned v = (unsigned{bytes[i]} << 16) | (i + 1 < bytes.size() ? unsigned{bytes[i + 1]} << 8 : 0u);
    out += kAlphabet[(v >> 18) & 0x3f];
    out += kAlphabet[(v >> 12) & 0x3f];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 0x3f] : '=';
    out += '=';
  }
  return out;
}

// One file of a POSIX ustar archive: its 512-byte header, then the bytes padded to 512.
void appendTarFile(std::string& tar, const std::string& name, std::string_view bytes, std::int64_t mtime) {
  std::array<char, 512> header{};
  const auto put = [&](std::size_t at, std::size_t width, std::string_view text) {
    text.copy(header.data() + at, std::min(width, text.size()));
  };
  const auto octal = [&](std::size_t at, std::size_t width, std::uint64_t value) {
    put(at, width - 1, fmt::format("{:0{}o}", value, width - 1));
  };
  put(0, 100, name);
  octal(100, 8, 0644);
  octal(108, 8, 0);
  octal(116, 8, 0);
  octal(124, 12, bytes.size());
  octal(136, 12, static_cast<std::uint64_t>(mtime));
  put(148, 8, "        ");  // the checksum counts its own field as spaces
  header[156] = '0';        // a regular file
  put(257, 6, std::string_view("ustar\0", 6));
  put(263, 2, "00");
  unsigned sum = 0;
  for (char c : header) sum += static_cast<unsigned char>(c);
  put(148, 8, fmt::format("{:06o}", sum));
  header[154] = '\0';
  header[155] = ' ';
  tar.append(header.data(), header.size());
  tar.append(bytes);
  tar.append((512 - bytes.size() % 512) % 512, '\0');
}

}  // namespace

Result<ReportCache> ReportCache::make() {
  auto scratch = report::PrivateDirectory::make();
  if (!scratch) return tl::unexpected(scratch.error());
  return ReportCache(std::move(*scratch));
}

Result<SessionReport*> ReportCache::report(const db::SessionReader& reader, db::SessionId session) {
  auto summary = reader.summary(session);
  if (!summary) return tl::unexpected(summary.error());
  const std::string fingerprint = fingerprintOf(*summary);
  if (auto at = reports_.find(session); at != reports_.end()) {
    if (at->second.fingerprint == fingerprint) return &at->second;
    reports_.erase(at);
  }
  auto data = report::loadReportData(reader, session);
  if (!data) return tl::unexpected(data.error());
  if (reports_.size() >= kMaxReports) reports_.erase(reports_.begin());
  SessionReport made;
  made.charts = report::reportCharts(*data);
  made.data = std::move(*data);
  made.fingerprint = fingerprint;
  return &(reports_[session] = std::move(made));
}

Result<std::string> ReportCache::image(SessionReport& report, std::string_view file) {
  const std::string name(file);
  if (auto at = report.images.find(name); at != report.images.end()) return at->second;
  for (const auto& chart : report.charts) {
    for (auto format : {report::ImageFormat::Png, report::ImageFormat::Svg}) {
      if (name != chart.stem + "." + report::extension(format)) continue;
      auto bytes = report::renderChart(chart, format, scratch_);
      if (!bytes) return tl::unexpected(bytes.error());
      return report.images[name] = std::move(*bytes);
    }
  }
  return fail(Errc::NotFound,
              fmt::format("session {}'s report has no figure {}", report.data.summary.session.id, name));
}

Result<std::string> ReportCache::archive(SessionReport& report) {
  const auto page = report::buildReportPage(report.data, report.charts);
  const std::string dir = fmt::format("session-{}-report/", report.data.summary.session.id);
  const auto mtime = static_cast<std::int64_t>(std::time(nullptr));
  std::string tar;
  for (const auto& file : page.imageFiles) {
    auto bytes = image(report, file);
    if (!bytes) return tl::unexpected(bytes.error());
    appendTarFile(tar, dir + file, *bytes, mtime);
  }
  appendTarFile(tar, dir + "index.html", page.html, mtime);
  tar.append(1024, '\0');  // the end: two zero blocks
  return tar;
}

std::string reportPagePolicy(std::string_view styleSheet) {
  db::Sha256 hash;
  hash.update(styleSheet);
  return fmt::format(
      "default-src 'none'; style-src 'sha256-{}'; img-src 'self' data:; base-uri 'none'; form-action 'none'; "
      "frame-ancestors 'none'",
      base64(hash.finish()));
}

}  // namespace sb::app::serve
