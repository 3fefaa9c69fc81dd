// `starbench sessions`, `show SESSION`, `events SESSION`, `export SESSION --csv DIR`: reading the
// store only. The first three print text, or JSON with --json (docs/program.md has the keys).

#include <fmt/core.h>

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "commands.h"
#include "db/csv_export.h"
#include "db/store.h"
#include "session_source.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct SessionArgs {
  CommonArgs common;
  db::SessionId session = 0;
  std::string csvDir;
  bool force = false;  // export: write into a non-empty directory
  bool json = false;
  // sessions: filters (empty: any)
  std::string sensor;
  std::string bench;
  std::string since;  // ISO-8601 date or time: sessions started then or later
};

// A JSON text the store holds (options, results): embedded as JSON, or as the string it is when
// it does not parse (a damaged row is shown, not hidden).
nlohmann::json storedJson(const std::string& text) {
  auto j = nlohmann::json::parse(text, nullptr, false);
  return j.is_discarded() ? nlohmann::json(text) : j;
}

nlohmann::json sessionJson(const db::SessionRecord& s) {
  nlohmann::json j;
  j["session"] = s.id;
  j["uuid"] = s.uuid;
  j["bench_name"] = s.info.benchName;
  j["host"] = s.info.host;
  j["status"] = std::string(db::toString(s.status));
  j["status_reason"] = s.statusReason;
  j["started_utc"] = s.info.startedUtc;
  j["ended_utc"] = s.endedUtc ? nlohmann::json(*s.endedUtc) : nlohmann::json();
  j["campaign_file"] = s.info.campaignFileName;
  j["campaign_sha256"] = s.campaignSha256;
  j["bench_file"] = s.info.benchFileName;
  j["bench_sha256"] = s.benchSha256;
  j["software"] = s.info.softwareVersion;
  j["operator"] = s.info.operatorName;
  j["notes"] = s.info.notes;
  j["turntable"] = s.info.turntableIdn;
  j["star_simulator"] = s.info.starSimulatorIdn;
  j["sensor"] = {{"model", s.info.sensor.model},
                 {"serial", s.info.sensor.serial},
                 {"frame_rate_hz", s.info.sensor.frameRateHz},
                 {"exposure_us", s.info.sensor.exposureUs}};
  if (s.lease && !s.writerGone) {
    j["writer"] = {{"pid", s.lease->pid}, {"host", s.lease->host}, {"since_utc", s.lease->startedUtc}};
  }
  return j;
}

Result<db::Store> openForReading(const std::string& path) {
  auto store = db::Store::openReadOnly(path);
  // A missing or foreign file is the user's to fix: a usage / configuration error.
  if (!store) return fail(Errc::Config, "store: " + store.error().message);
  return store;
}

int listSessions(const SessionArgs& args) {
  auto opened = openSessionReader(args.common.dbPath);
  if (!opened) return reportError("sessions", opened.error());
  const db::SessionReader* store = opened->get();
  auto sessions = store->sessions();
  if (!sessions) return reportError("sessions", sessions.error());
  std::erase_if(*sessions, [&](const db::SessionRecord& s) {
    return (!args.sensor.empty() && s.info.sensor.serial != args.sensor) ||
           (!args.bench.empty() && s.info.benchName != args.bench) ||
           (!args.since.empty() && s.info.startedUtc < args.since);
  });
  if (args.json) {
    // One object per session and line, as the progress events: a script reads it line by line.
    for (const auto& s : *sessions) {
      auto summary = store->summary(s.id);
      auto j = sessionJson(s);
      j["positions_complete"] = summary ? summary->positionsComplete : 0;
      j["samples"] = summary ? summary->samples : 0;
      fmt::print("{}\n", j.dump());
    }
    return kExitOk;
  }
  fmt::print("{:>4}  {:<11}  {:<24}  {:<24}  {:>9}  {:>8}  {}\n", "id", "status", "started (UTC)", "campaign",
             "positions", "samples", "bench");
  for (const auto& s : *sessions) {
    auto summary = store->summary(s.id);
    const std::int64_t positions = summary ? summary->positionsComplete : 0;
    const std::int64_t samples = summary ? summary->samples : 0;
    fmt::print("{:>4}  {:<11}  {:<24}  {:<24}  {:>9}  {:>8}  {}\n", s.id, db::toString(s.status),
               s.info.startedUtc, s.info.campaignFileName, positions, samples, s.info.benchFileName);
  }
  return kExitOk;
}

// `show --json`: one object with what the text shows.
int showSessionJson(const db::SessionReader& store, const db::SessionSummary& summary) {
  const auto& s = summary.session;
  auto j = sessionJson(s);
  if (auto note = legacyBenchNote(s.info.benchFileName, s.info.benchText)) j["note"] = *note;
  j["counts"] = {{"sequences", summary.sequences},
                 {"positions", summary.positions},
                 {"positions_complete", summary.positionsComplete},
                 {"positions_failed", summary.positionsFailed},
                 {"samples", summary.samples},
                 {"events", summary.events},
                 {"analysis_runs", summary.analysisRuns},
                 {"analysis_results", summary.analysisResults}};
  auto sequences = store.sequences(s.id);
  if (!sequences) return reportError("show", sequences.error());
  j["sequences"] = nlohmann::json::array();
  for (const auto& seq : *sequences) {
    nlohmann::json q;
    q["sequence"] = seq.sequence.info.ordinal;
    q["name"] = seq.sequence.info.procedureName;
    q["scanned_axis"] = seq.sequence.info.scannedAxis;
    q["positions"] = seq.positions.size();
    if (!seq.positions.empty()) {
      const auto& first = seq.positions.front().position.record;
      const auto& last = seq.positions.back().position.record;
      q["outer_deg"] = {first.commandedOuterDeg, last.commandedOuterDeg};
      q["inner_deg"] = {first.commandedInnerDeg, last.commandedInnerDeg};
    }
    j["sequences"].push_back(std::move(q));
  }
  auto results = store.analysisResults(s.id);
  if (!results) return reportError("show", results.error());
  j["analysis_results"] = nlohmann::json::array();
  for (const auto& r : *results) {
    j["analysis_results"].push_back(
        {{"id", r.id},
         {"kind", r.kind},
         {"sequence_row", r.sequenceId ? nlohmann::json(*r.sequenceId) : nlohmann::json()},
         {"result", storedJson(r.resultJson)}});
  }
  auto runs = store.analysisRuns(s.id);
  if (!runs) return reportError("show", runs.error());
  j["analysis_runs"] = nlohmann::json::array();
  for (const auto& r : *runs) {
    j["analysis_runs"].push_back({{"id", r.id},
                                  {"created_utc", r.createdUtc},
                                  {"software", r.softwareVersion},
                                  {"options", storedJson(r.optionsJson)},
                                  {"model", r.modelSource},
                                  {"result", storedJson(r.resultJson)}});
  }
  fmt::print("{}\n", j.dump());
  return kExitOk;
}

int showSession(const SessionArgs& args) {
  auto opened = openSessionReader(args.common.dbPath);
  if (!opened) return reportError("show", opened.error());
  const db::SessionReader* store = opened->get();
  auto summary = store->summary(args.session);
  if (!summary) return reportError("show", Error{Errc::Config, summary.error().message});
  if (args.json) return showSessionJson(*store, *summary);
  const auto& s = summary->session;
  fmt::print("session {}: {}{}{}\n", s.id, db::toString(s.status), s.statusReason.empty() ? "" : " - ",
             s.statusReason);
  fmt::print("  started {}  ended {}\n", s.info.startedUtc, s.endedUtc.value_or("-"));
  if (!s.uuid.empty())
    fmt::print("  uuid {}  bench {}  host {}\n", s.uuid, s.info.benchName.empty() ? "-" : s.info.benchName,
               s.info.host.empty() ? "-" : s.info.host);
  if (s.lease && !s.writerGone) {
    fmt::print("  being written by PID {} on host {} since {}\n", s.lease->pid, s.lease->host,
               s.lease->startedUtc);
  }
  fmt::print("  campaign {} (sha256 {})\n", s.info.campaignFileName, s.campaignSha256);
  fmt::print("  bench {} (sha256 {})\n", s.info.benchFileName, s.benchSha256);
  if (auto note = legacyBenchNote(s.info.benchFileName, s.info.benchText)) fmt::print("  note: {}\n", *note);
  fmt::print("  software {}; operator {}\n", s.info.softwareVersion, s.info.operatorName);
  fmt::print("  turntable {}\n  star simulator {}\n  sensor {} {} at {} Hz, exposure {} us\n",
             s.info.turntableIdn, s.info.starSimulatorIdn, s.info.sensor.model, s.info.sensor.serial,
             s.info.sensor.frameRateHz, s.info.sensor.exposureUs);
  fmt::print(
      "  {} sequences, {} positions ({} complete, {} failed), {} samples, {} events, {} analysis runs{}\n",
      summary->sequences, summary->positions, summary->positionsComplete, summary->positionsFailed,
      summary->samples, summary->events, summary->analysisRuns,
      summary->analysisResults > 0
          ? fmt::format(" ({} results of earlier versions)", summary->analysisResults)
          : std::string{});
  auto sequences = store->sequences(args.session);
  if (!sequences) return reportError("show", sequences.error());
  for (const auto& seq : *sequences) {
    const auto& p = seq.positions;
    fmt::print("sequence {} '{}' axis {}: {} positions", seq.sequence.info.ordinal,
               seq.sequence.info.procedureName, seq.sequence.info.scannedAxis, p.size());
    if (!p.empty()) {
      fmt::print(", outer {:.5f} .. {:.5f} deg, inner {:.5f} .. {:.5f} deg",
                 p.front().position.record.commandedOuterDeg, p.back().position.record.commandedOuterDeg,
                 p.front().position.record.commandedInnerDeg, p.back().position.record.commandedInnerDeg);
    }
    fmt::print("\n");
  }
  // Results of versions before analysis runs (schema v3) are kept in analysis_results.
  auto results = store->analysisResults(args.session);
  if (!results) return reportError("show", results.error());
  for (const auto& r : *results) {
    fmt::print("result {} ({}{}): {}\n", r.id, r.kind,
               r.sequenceId ? fmt::format(", sequence row {}", *r.sequenceId) : std::string{}, r.resultJson);
  }
  auto runs = store->analysisRuns(args.session);
  if (!runs) return reportError("show", runs.error());
  for (const auto& r : *runs) {
    fmt::print("analysis run {} ({}, {}, options {}{}): {}\n", r.id, r.createdUtc, r.softwareVersion,
               r.optionsJson, r.modelSource.empty() ? std::string{} : ", model " + r.modelSource,
               r.resultJson);
  }
  return kExitOk;
}

// Where each event happened: its position's sequence and position ordinals, by position row id.
Result<std::map<db::PositionId, std::pair<std::int64_t, std::int64_t>>> positionOrdinals(
    const db::Store& store, db::SessionId session) {
  std::map<db::PositionId, std::pair<std::int64_t, std::int64_t>> out;
  auto sequences = store.sequences(session);
  if (!sequences) return tl::unexpected(sequences.error());
  for (const auto& seq : *sequences) {
    for (const auto& p : seq.positions)
      out[p.position.id] = {seq.sequence.info.ordinal, p.position.record.ordinal};
  }
  return out;
}

int listEvents(const SessionArgs& args) {
  constexpr std::string_view kCommand = "events";
  auto store = openForReading(args.common.dbPath);
  if (!store) return reportError(kCommand, store.error());
  if (auto s = store->session(args.session); !s)
    return reportError(kCommand, Error{Errc::Config, s.error().message});
  auto events = store->events(args.session);
  if (!events) return reportError(kCommand, events.error());
  auto where = positionOrdinals(*store, args.session);
  if (!where) return reportError(kCommand, where.error());
  for (const auto& e : *events) {
    std::optional<std::pair<std::int64_t, std::int64_t>> at;
    if (e.positionId) {
      if (auto it = where->find(*e.positionId); it != where->end()) at = it->second;
    }
    if (args.json) {
      nlohmann::json j;
      j["id"] = e.id;
      j["host_time_ns"] = e.event.hostTimeNs;
      j["severity"] = std::string(db::toString(e.event.severity));
      j["kind"] = e.event.kind;
      j["device"] = e.event.device;
      j["message"] = e.event.message;
      j["action"] = std::string(db::toString(e.event.action));
      j["sequence"] = at ? nlohmann::json(at->first) : nlohmann::json();
      j["position"] = at ? nlohmann::json(at->second) : nlohmann::json();
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("{:>5}  {:>12.3f} s  {:<7}  {:<14}  {:<14}  {:<9}  {}  {}\n", e.id,
                 static_cast<double>(e.event.hostTimeNs) * 1e-9, db::toString(e.event.severity), e.event.kind,
                 e.event.device, db::toString(e.event.action),
                 at ? fmt::format("seq {} pos {}", at->first, at->second) : std::string("-"),
                 e.event.message);
    }
  }
  if (!args.json && events->empty()) fmt::print("session {}: no events\n", args.session);
  return kExitOk;
}

int exportSession(const SessionArgs& args) {
  auto store = openSessionReader(args.common.dbPath);
  if (!store) return reportError("export", store.error());
  if (auto s = (*store)->checkSession(args.session); !s)
    return reportError("export", Error{Errc::Config, s.error().message});
  db::CsvExportOptions options;
  options.overwrite = args.force;
  auto files = (*store)->writeCsv(args.session, args.csvDir, options);
  if (!files) return reportError("export", files.error());
  for (const auto& f : *files) fmt::print("{}\n", f.string());
  return kExitOk;
}

}  // namespace

void registerSessionCommands(CLI::App& app, CommandRegistry& registry) {
  auto listArgs = std::make_shared<SessionArgs>();
  auto* sessions = app.add_subcommand("sessions", "list the sessions in the store");
  addDbOption(*sessions, listArgs->common);
  sessions->add_flag("--json", listArgs->json, "one JSON object per session and line");
  sessions->add_option("--sensor", listArgs->sensor, "only the sessions of this sensor serial number");
  sessions->add_option("--bench", listArgs->bench, "only the sessions of this bench ([bench] name)");
  sessions->add_option("--since", listArgs->since,
                       "only the sessions started then or later (2026-12-01, UTC)");
  sessions->callback(
      [&registry, listArgs] { registry.select([listArgs] { return listSessions(*listArgs); }); });

  auto showArgs = std::make_shared<SessionArgs>();
  auto* show = app.add_subcommand("show", "a session's summary, sequences and analysis results");
  // The store checks the number, naming the sessions it has (db::Store::checkSession).
  show->add_option("SESSION", showArgs->session, "session number")->required();
  addDbOption(*show, showArgs->common);
  show->add_flag("--json", showArgs->json, "the summary as one JSON object");
  show->callback([&registry, showArgs] { registry.select([showArgs] { return showSession(*showArgs); }); });

  auto eventsArgs = std::make_shared<SessionArgs>();
  auto* events =
      app.add_subcommand("events", "a session's events (faults, retries, takeovers), oldest first");
  events->add_option("SESSION", eventsArgs->session, "session number")->required();
  addDbOption(*events, eventsArgs->common);
  events->add_flag("--json", eventsArgs->json, "one JSON object per event and line");
  events->callback(
      [&registry, eventsArgs] { registry.select([eventsArgs] { return listEvents(*eventsArgs); }); });

  auto exportArgs = std::make_shared<SessionArgs>();
  auto* exp = app.add_subcommand("export", "write a session's tables as CSV files");
  exp->add_option("SESSION", exportArgs->session, "session number")->required();
  exp->add_option("--csv", exportArgs->csvDir,
                  "directory for the CSV files (created if needed; must be empty)")
      ->required();
  exp->add_flag("--force", exportArgs->force,
                "write into a directory that is not empty, replacing its CSV files (never through a link)");
  addDbOption(*exp, exportArgs->common);
  exp->callback(
      [&registry, exportArgs] { registry.select([exportArgs] { return exportSession(*exportArgs); }); });
}

}  // namespace sb::app
