#pragma once
// What a session's report shows, read from the store in one place: the session and its
// provenance, its sequences (with each position's statistics), its events, and the analysis run
// the report presents with its points. The report is built from this alone (report_figures.h,
// report_page.h), so the web server can show the same page from the same data.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "db/store.h"

namespace sb::app::report {

struct ReportData {
  db::SessionSummary summary;  // the session record and its counts
  std::vector<db::SequenceSummary> sequences;
  std::vector<db::StoredEvent> events;
  db::AnalysisRunRecord run;  // the newest stored run, or the one made for the report
  nlohmann::json result;      // run.resultJson parsed (docs/program.md lists its keys)
  nlohmann::json options;     // run.optionsJson parsed
  db::AnalysisRunPoints points;
  // The session had no stored run: the analysis was made in memory for this report with the
  // default options and not stored (the store may be read-only); the page says so.
  bool analysedForReport = false;
  std::int64_t storedRuns = 0;
  std::vector<std::string> analysisNotes;  // what the stored session could not be read as usual with
  // The source keeps no events for its readers (the archive, today): `events` is empty and the
  // page says how many the session has (summary.events) rather than "none".
  bool eventsNotOffered = false;
  std::string storePath;
  std::string generatedUtc;
  std::string softwareVersion;  // of the program making the report
};

// Reads everything the report shows, from the file or the archive; the source is only read.
// Where the source does not offer a run's points (db::SessionReader::offersEventsAndRunPoints),
// they are computed again from the session with the run's own options, which gives the stored
// numbers (the analysis is deterministic); a run those options cannot redo (made with a --model
// file) is shown with its tables and without its per-position figures, and the page says so.
// Errors name the session.
Result<ReportData> loadReportData(const db::SessionReader& store, db::SessionId session);

// The name of a sequence by its row id ("" when it is not the session's).
std::string sequenceName(const ReportData& data, db::SequenceId id);

}  // namespace sb::app::report
