// `starbench sessions`, `show SESSION`, `export SESSION --csv DIR`: reading the store only.

#include <fmt/core.h>

#include <memory>
#include <string>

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
  // sessions: filters (empty: any)
  std::string sensor;
  std::string bench;
  std::string since;  // ISO-8601 date or time: sessions started then or later
};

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

int showSession(const SessionArgs& args) {
  auto opened = openSessionReader(args.common.dbPath);
  if (!opened) return reportError("show", opened.error());
  const db::SessionReader* store = opened->get();
  auto summary = store->summary(args.session);
  if (!summary) return reportError("show", Error{Errc::Config, summary.error().message});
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

int exportSession(const SessionArgs& args) {
  auto store = openForReading(args.common.dbPath);
  if (!store) return reportError("export", store.error());
  if (auto s = store->session(args.session); !s)
    return reportError("export", Error{Errc::Config, s.error().message});
  db::CsvExportOptions options;
  options.overwrite = args.force;
  auto files = db::exportCsv(*store, args.session, args.csvDir, options);
  if (!files) return reportError("export", files.error());
  for (const auto& f : *files) fmt::print("{}\n", f.string());
  return kExitOk;
}

}  // namespace

void registerSessionCommands(CLI::App& app, CommandRegistry& registry) {
  auto listArgs = std::make_shared<SessionArgs>();
  auto* sessions = app.add_subcommand("sessions", "list the sessions in the store");
  addDbOption(*sessions, listArgs->common);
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
  show->callback([&registry, showArgs] { registry.select([showArgs] { return showSession(*showArgs); }); });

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
