#include "serve_report.h"

#include <fmt/format.h>

#include "db/sha256.h"
#include "db/store.h"
#include "report_figures.h"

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

std::string reportPagePolicy(std::string_view styleSheet) {
  db::Sha256 hash;
  hash.update(styleSheet);
  return fmt::format(
      "default-src 'none'; style-src 'sha256-{}'; img-src 'self' data:; base-uri 'none'; form-action 'none'; "
      "frame-ancestors 'none'",
      base64(hash.finish()));
}

}  // namespace sb::app::serve
