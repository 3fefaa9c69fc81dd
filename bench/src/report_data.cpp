#include "report_data.h"

#include <fmt/core.h>

#include "session_analysis_run.h"

namespace sb::app::report {
namespace {

Result<nlohmann::json> parseStoredJson(const std::string& text, std::string_view what, std::int64_t run) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    return fail(Errc::Storage, fmt::format("analysis run {}: the stored {} is not a JSON object", run, what));
  return j;
}

// The run's points computed again, for a source that does not keep them for its readers.
Status recomputePoints(const db::SessionReader& store, db::SessionId session, ReportData& data) {
  const auto cli = cliOptionsOfStoredRun(nlohmann::json::parse(data.run.optionsJson, nullptr, false));
  if (!cli) {
    data.analysisNotes.push_back(fmt::format(
        "{} does not offer the points of analysis run {} and its options cannot be applied again: the "
        "per-position figures are left out",
        store.path(), data.run.id));
    return {};
  }
  auto analysed = analyseStoredSession(store, session, *cli);
  if (!analysed) return tl::unexpected(analysed.error());
  auto rows = analysisRunRows(store, *analysed);
  if (!rows) return tl::unexpected(rows.error());
  data.points.scurve = std::move(rows->scurve);
  data.points.grid = std::move(rows->grid);
  for (auto& note : analysed->notes) data.analysisNotes.push_back(std::move(note));
  return {};
}

}  // namespace

Result<ReportData> loadReportData(const db::SessionReader& store, db::SessionId session) {
  ReportData data;
  data.storePath = store.path();
  data.generatedUtc = db::utcNowIso8601();
  data.softwareVersion = std::string("starbench ") + STARBENCH_VERSION;
  auto summary = store.summary(session);
  if (!summary) return tl::unexpected(summary.error());
  data.summary = std::move(*summary);
  auto sequences = store.sequences(session);
  if (!sequences) return tl::unexpected(sequences.error());
  data.sequences = std::move(*sequences);
  if (store.offersEventsAndRunPoints()) {
    auto events = store.events(session);
    if (!events) return tl::unexpected(events.error());
    data.events = std::move(*events);
  } else {
    // A session with no events needs none read: its (empty) list is known.
    data.eventsNotOffered = data.summary.events > 0;
  }
  auto runs = store.analysisRuns(session);
  if (!runs) return tl::unexpected(runs.error());
  data.storedRuns = static_cast<std::int64_t>(runs->size());
  if (!runs->empty()) {
    data.run = runs->back();
    if (store.offersEventsAndRunPoints()) {
      auto points = store.analysisRunPoints(data.run.id);
      if (!points) return tl::unexpected(points.error());
      data.points = std::move(*points);
    } else if (auto redone = recomputePoints(store, session, data); !redone) {
      return tl::unexpected(redone.error());
    }
  } else {
    auto analysed = analyseStoredSession(store, session, AnalysisCliOptions{});
    if (!analysed) return tl::unexpected(analysed.error());
    auto rows = analysisRunRows(store, *analysed);
    if (!rows) return tl::unexpected(rows.error());
    data.run = std::move(rows->record);
    data.run.sessionId = session;
    data.run.createdUtc = data.generatedUtc;
    data.points.scurve = std::move(rows->scurve);
    data.points.grid = std::move(rows->grid);
    data.analysedForReport = true;
    data.analysisNotes = std::move(analysed->notes);
  }
  auto result = parseStoredJson(data.run.resultJson, "result_json", data.run.id);
  if (!result) return tl::unexpected(result.error());
  data.result = std::move(*result);
  auto options = parseStoredJson(data.run.optionsJson, "options_json", data.run.id);
  if (!options) return tl::unexpected(options.error());
  data.options = std::move(*options);
  return data;
}

std::string sequenceName(const ReportData& data, db::SequenceId id) {
  for (const auto& s : data.sequences) {
    if (s.sequence.id != id) continue;
    // The analysis names a scan of a field procedure per field position ("field-x-1"); its
    // result lists it by the sequence ordinal.
    for (const auto& r : data.result.value("sequences", nlohmann::json::array())) {
      if (r.value("sequence", std::int64_t{-1}) == s.sequence.info.ordinal)
        return r.value("name", std::string{});
    }
    return s.sequence.info.procedureName;
  }
  return {};
}

}  // namespace sb::app::report
