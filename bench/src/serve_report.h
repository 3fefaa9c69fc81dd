#pragma once
// A finished session's report as the web server shows it, made by the code `starbench report`
// writes its files with (report_*.h): its data and figures read on the first request and kept
// while the session's stored counts are unchanged, its figures drawn on demand as PNG or SVG in a
// private temporary directory of the server's own (mode 0700, never beside the store) and kept
// in memory once drawn. Only reads the store.
//
// Not thread-safe (PLplot keeps process-wide state): the HTTP layer's one I/O thread calls it.

#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "db/session_reader.h"
#include "report_chart.h"
#include "report_data.h"
#include "report_files.h"

namespace sb::app::serve {

struct SessionReport {
  report::ReportData data;
  std::vector<report::Chart> charts;
  std::map<std::string, std::string> images;  // "<stem>.png" -> bytes, once drawn
  std::string fingerprint;                    // the stored counts the report was made from
};

class ReportCache {
 public:
  static Result<ReportCache> make();

  // The session's report, made again when the session changed since (a new analysis run, more
  // positions or events). Errors as report::loadReportData's.
  Result<SessionReport*> report(const db::SessionReader& reader, db::SessionId session);
  // One of the report's figures by file name ("<stem>.png" or "<stem>.svg"); Errc::NotFound for a
  // name the report has not.
  Result<std::string> image(SessionReport& report, std::string_view file);
  // The report as `report --out` writes it, in one tar file (POSIX ustar) under the directory
  // "session-N-report/": index.html and every figure as PNG and SVG, for downloading.
  Result<std::string> archive(SessionReport& report);

 private:
  explicit ReportCache(report::PrivateDirectory scratch) : scratch_(std::move(scratch)) {}
  report::PrivateDirectory scratch_;
  std::map<db::SessionId, SessionReport> reports_;  // a few sessions at most (kMaxReports)
};

// The Content-Security-Policy of the report's own index.html, served as `report` writes it: its
// one inline style sheet allowed by its hash, images from this server, nothing else.
std::string reportPagePolicy(std::string_view styleSheet);

}  // namespace sb::app::serve
