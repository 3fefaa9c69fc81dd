// `starbench archive init --to URL`, `archive push [SESSION... | --all] --db FILE --to URL` and
// `history --sensor SERIAL [--db FILE|URL]`: the lab's PostgreSQL archive (docs/archive.md).

#include <fmt/core.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.h"
#include "db/archive.h"
#include "db/store.h"
#include "session_source.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct ArchiveArgs {
  CommonArgs common;
  std::string url;
  std::vector<db::SessionId> sessions;
  bool all = false;
  std::string sensor;
};

// A URL that is not an archive URL is a usage error, named without its password.
Status checkUrl(const std::string& url) {
  if (db::archive::isArchiveUrl(url)) return {};
  return fail(Errc::Config,
              fmt::format("--to must be a postgresql:// URL; got '{}'", db::archive::redactUrl(url)));
}

int initArchive(const ArchiveArgs& args) {
  if (auto ok = checkUrl(args.url); !ok) return reportError("archive init", ok.error());
  auto report = db::archive::init(args.url);
  if (!report) return reportError("archive init", report.error());
  if (report->fromVersion == report->toVersion) {
    fmt::print("{}: the archive's schema is at version {}; nothing to do\n", db::archive::redactUrl(args.url),
               report->toVersion);
  } else {
    fmt::print(
        "{}: the archive's schema {} version {}\n", db::archive::redactUrl(args.url),
        report->fromVersion == 0 ? "created at" : fmt::format("upgraded from {} to", report->fromVersion),
        report->toVersion);
  }
  return kExitOk;
}

int pushSessions(const ArchiveArgs& args) {
  if (auto ok = checkUrl(args.url); !ok) return reportError("archive push", ok.error());
  if (args.all == !args.sessions.empty()) {
    return reportError("archive push", Error{Errc::Config, "name the sessions to push, or --all"});
  }
  auto pushed = db::archive::push(args.common.dbPath, args.sessions, args.url);
  if (!pushed) return reportError("archive push", pushed.error());
  for (const auto& s : *pushed) {
    fmt::print("session {} ({}, {}): {}\n", s.localId, s.uuid, db::toString(s.status),
               s.rowsAdded == 0 && !s.statusAdvanced
                   ? std::string("already archived, nothing to add")
                   : fmt::format("{} positions, {} samples, {} rows added{}", s.positionsAdded,
                                 s.samplesAdded, s.rowsAdded, s.statusAdvanced ? ", status updated" : ""));
  }
  return kExitOk;
}

// The figures a re-calibration is compared by, from a run's JSON: each S-curve's sine model and
// the calibration's accuracy.
std::string runFigures(const std::string& resultJson) {
  const auto j = nlohmann::json::parse(resultJson, nullptr, false);
  if (j.is_discarded()) return "  (its stored analysis does not parse)\n";
  std::string out;
  for (const auto& s : j.value("sequences", nlohmann::json::array())) {
    if (!s.contains("amplitude_px")) continue;
    out += fmt::format("  {:<16} axis {}  amplitude {:.5f} px  phase {:.4f} rad  offset {:.5f} px\n",
                       s.value("name", std::string{}), s.value("axis", std::string{}),
                       s.value("amplitude_px", 0.0), s.value("phase_rad", 0.0), s.value("offset_px", 0.0));
  }
  if (j.contains("calibration")) {
    const auto& c = j["calibration"];
    out += fmt::format("  calibration      rms residual {:.5f} px  accuracy {}\n",
                       c.value("rms_residual_px", 0.0),
                       c.contains("accuracy_arcsec") ? c["accuracy_arcsec"].dump() : std::string("-"));
  }
  return out.empty() ? "  (no S-curve or calibration in its analysis)\n" : out;
}

int sensorHistory(const ArchiveArgs& args) {
  auto opened = openSessionReader(args.common.dbPath);
  if (!opened) return reportError("history", opened.error());
  const db::SessionReader& reader = **opened;
  auto sessions = reader.sessions();
  if (!sessions) return reportError("history", sessions.error());
  std::erase_if(*sessions, [&](const db::SessionRecord& s) { return s.info.sensor.serial != args.sensor; });
  std::stable_sort(sessions->begin(), sessions->end(),
                   [](const auto& a, const auto& b) { return a.info.startedUtc < b.info.startedUtc; });
  if (sessions->empty()) {
    fmt::print("no session of sensor {} in {}\n", args.sensor, reader.path());
    return kExitOk;
  }
  for (const auto& s : *sessions) {
    fmt::print("session {}  {}  {}  bench {}  host {}  {}  {}\n", s.id, s.info.startedUtc,
               s.info.sensor.model, s.info.benchName.empty() ? "-" : s.info.benchName,
               s.info.host.empty() ? "-" : s.info.host, db::toString(s.status),
               s.uuid.empty() ? "(no UUID)" : s.uuid);
    auto runs = reader.analysisRuns(s.id);
    if (!runs) return reportError("history", runs.error());
    if (runs->empty()) {
      fmt::print("  (not analysed)\n");
      continue;
    }
    fmt::print("  analysis run {} of {} ({})\n", runs->back().id, runs->back().createdUtc,
               runs->back().softwareVersion);
    fmt::print("{}", runFigures(runs->back().resultJson));
  }
  return kExitOk;
}

}  // namespace

void registerArchiveCommands(CLI::App& app, CommandRegistry& registry) {
  auto* archive = app.add_subcommand("archive", "the lab's PostgreSQL archive of sessions from every bench");
  archive->require_subcommand(1);

  auto initArgs = std::make_shared<ArchiveArgs>();
  auto* init = archive->add_subcommand("init", "create or upgrade the archive's schema on a server");
  init->add_option("--to", initArgs->url,
                   "the archive: postgresql://[user@]host[:port]/database[?sslmode=...]")
      ->required();
  init->callback([&registry, initArgs] { registry.select([initArgs] { return initArchive(*initArgs); }); });

  auto pushArgs = std::make_shared<ArchiveArgs>();
  auto* push = archive->add_subcommand("push", "copy sessions of a store file into the archive");
  push->add_option("SESSION", pushArgs->sessions, "session numbers in the file");
  push->add_flag("--all", pushArgs->all, "every session of the file");
  addDbOption(*push, pushArgs->common);
  push->add_option("--to", pushArgs->url, "the archive (postgresql://...)")->required();
  push->callback([&registry, pushArgs] { registry.select([pushArgs] { return pushSessions(*pushArgs); }); });

  auto historyArgs = std::make_shared<ArchiveArgs>();
  auto* history = app.add_subcommand("history", "every session of one sensor over time, with its models");
  history->add_option("--sensor", historyArgs->sensor, "the sensor's serial number")->required();
  addDbOption(*history, historyArgs->common);
  history->callback(
      [&registry, historyArgs] { registry.select([historyArgs] { return sensorHistory(*historyArgs); }); });
}

}  // namespace sb::app
