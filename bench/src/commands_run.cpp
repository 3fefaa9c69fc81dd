// `starbench run`, `resume` and `analyse`: a campaign from its files to stored samples and the
// session's analysis. The analysis always reads the session back from the store
// (session_analysis_run.h), for a live run as for `analyse`, so both print the same numbers by
// construction.

#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "acquisition/campaign_config.h"
#include "acquisition/motion_limits.h"
#include "acquisition/plan.h"
#include "acquisition/runner.h"
#include "archive_pusher.h"
#include "commands.h"
#include "db/archive.h"
#include "db/store.h"
#include "progress_render.h"
#include "run_finish.h"
#include "session_analysis_output.h"
#include "session_analysis_run.h"
#include "session_source.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

// The analysis of a finished session: printed (text, or one JSON line: with "event": "analysis"
// when it closes a run's stream of events) and stored as one run.
// Returns the exit code: 2 for a usage error (a bad --model), 1 when the analysis could not be
// made or stored (the message is printed).
int analyseAndStore(std::string_view command, const db::SessionReader& store, db::SessionId session,
                    const AnalysisCliOptions& options, bool json, db::Store* storeInto) {
  auto run =
      analyseStoredSession(store, session, options, storeInto ? ScanPoints::Kept : ScanPoints::Dropped);
  if (!run) {
    return reportError(command, Error{run.error().code, fmt::format("analysis of session {}: {}", session,
                                                                    run.error().message)});
  }
  for (const auto& note : run->notes)
    fmt::print(stderr, "starbench {}: note: session {}: {}\n", command, session, note);
  if (json) {
    auto j = sessionAnalysisJson(session, run->result);
    if (command != "analyse") j["event"] = "analysis";
    fmt::print("{}\n", j.dump());
  } else {
    fmt::print("{}", sessionAnalysisText(session, run->result));
  }
  if (storeInto == nullptr) return kExitOk;
  if (auto id = storeAnalysisRun(*storeInto, *run); !id) {
    fmt::print(stderr, "starbench {}: storing the analysis of session {}: {}\n", command, session,
               id.error().message);
    return kExitFailed;
  }
  return kExitOk;
}

struct RunArgs {
  CommonArgs common;
  std::string campaignPath;
  bool dryRun = false;
  bool json = false;
  bool quiet = false;
  // The session log's level: "info" (a line per sequence, every fault) or "debug" (also a line per
  // position). -v is another matter: it only copies the drivers' messages to stderr.
  std::string logLevel = "info";
  AnalysisCliOptions analysis;
};

spdlog::level::level_enum sessionLogLevel(const RunArgs& args) {
  return args.logLevel == "debug" ? spdlog::level::debug : spdlog::level::info;
}

void addLogLevelOption(CLI::App& command, RunArgs& args) {
  command
      .add_option("--log-level", args.logLevel,
                  "the session log's level: info (per sequence) or debug (per position)")
      ->check(CLI::IsMember({"info", "debug"}))
      ->capture_default_str();
}

ProgressStyle styleOf(bool json, bool quiet) {
  if (json) return ProgressStyle::Json;
  if (quiet) return ProgressStyle::Quiet;
  return ProgressStyle::Auto;
}

double roundedSeconds(acq::Seconds s) {
  return std::round(s.count() * 1000.0) / 1000.0;  // ms resolution, as the progress lines
}

// --dry-run --json: the plan as one line, {"event": "plan", ...}; the text form is describePlan.
nlohmann::json planJson(const acq::Plan& plan, const acq::BenchConfig& bench) {
  const acq::DurationEstimate estimate = acq::estimateDuration(plan, bench);
  nlohmann::json sequences = nlohmann::json::array();
  for (const auto& seq : plan.sequences) {
    long long samples = 0;
    for (const auto& pos : seq.positions) samples += pos.samples;
    nlohmann::json j;
    j["sequence"] = seq.index;
    j["name"] = seq.name;
    j["procedure"] = seq.kind;
    j["analysis"] = seq.analysis;
    j["scanned_axis"] =
        seq.scannedAxis ? nlohmann::json(devices::axisName(*seq.scannedAxis)) : nlohmann::json();
    j["positions"] = seq.measurementCount();
    j["reference_positions"] = seq.referenceCount();
    j["samples"] = samples;
    j["first_deg"] = {seq.positions.front().outerDeg, seq.positions.front().innerDeg};
    j["last_deg"] = {seq.positions.back().outerDeg, seq.positions.back().innerDeg};
    sequences.push_back(std::move(j));
  }
  nlohmann::json j;
  j["event"] = "plan";
  j["campaign"] = plan.campaign.name;
  j["bench"] = bench.name;
  j["clock"] = std::string(acq::toString(bench.clock));
  j["sequences"] = std::move(sequences);
  j["positions_total"] = plan.positionCount();
  j["samples_total"] = plan.sampleCount();
  j["moves"] = estimate.moves;
  j["estimated_s"] = roundedSeconds(estimate.total());
  j["estimate_s"] = {{"moving", roundedSeconds(estimate.moving)},
                     {"dwell", roundedSeconds(estimate.dwell)},
                     {"settling", roundedSeconds(estimate.settling)},
                     {"sampling", roundedSeconds(estimate.sampling)},
                     {"star_simulator", roundedSeconds(estimate.starSimulator)}};
  return j;
}

// The last line on stdout: `session N`, or with --json the object that closes the stream.
void printSessionLine(db::SessionId session, bool json) {
  if (json) {
    fmt::print("{}\n", nlohmann::json{{"event", "session"}, {"session", session}}.dump());
  } else {
    fmt::print("session {}\n", session);
  }
}

// The common tail of run and resume: analysis, stored results, `session N`.
int finishRun(std::string_view command, db::Store& store, const acq::RunOutcome& outcome,
              const RunArgs& args) {
  int code = outcome.status == db::SessionStatus::Completed ? kExitOk : kExitFailed;
  if (outcome.status == db::SessionStatus::Completed) {
    if (analyseAndStore(command, store, outcome.session, args.analysis, args.json, &store) != kExitOk)
      code = kExitFailed;
  } else {
    fmt::print(stderr, "starbench {}: session {} {}: {}\n", command, outcome.session,
               db::toString(outcome.status), outcome.reason);
  }
  std::fflush(stdout);
  printSessionLine(outcome.session, args.json);
  return code;
}

// The second signal stops now (signals.h); the first waits for the position boundary.
acq::RunnerOptions stopOptions() {
  acq::RunnerOptions options;
  options.stopNow = &stopNowFlag();
  return options;
}

// The session's lease goes back once its status is final; a failure to give it back only means
// the next `resume` finds a dead holder and takes over.
int releaseLease(std::string_view command, db::Store& store, db::SessionId session, int code) {
  if (auto released = store.releaseSession(session); !released) {
    fmt::print(stderr, "starbench {}: giving back the lease of session {}: {}\n", command, session,
               released.error().message);
  }
  return code;
}

int runCampaign(const RunArgs& args) {
  constexpr std::string_view kCommand = "run";
  if (auto method = parseMethod(args.analysis.method); !method) return reportError(kCommand, method.error());
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) return reportError(kCommand, bench.error());
  auto campaignText = acq::readTextFile(args.campaignPath);
  if (!campaignText)
    return reportError(kCommand, Error{Errc::Config, "campaign file " + campaignText.error().message});
  auto campaign = acq::parseCampaignConfig(*campaignText, args.campaignPath, bench->config);
  if (!campaign) return reportError(kCommand, campaign.error());
  auto plan = acq::expandPlan(*campaign, bench->config);
  if (!plan) return reportError(kCommand, Error{Errc::Config, plan.error().message});
  const std::string origin = benchOrigin(bench->fileName);
  if (auto s = acq::checkPlanMotion(*plan, bench->config.turntable, origin); !s)
    return reportError(kCommand, s.error());
  for (const auto& warning : acq::planWarnings(*plan, bench->config))
    fmt::print(stderr, "starbench {}: warning: {}\n", kCommand, warning);
  if (args.dryRun) {
    if (args.json) {
      fmt::print("{}\n", planJson(*plan, bench->config).dump());
    } else {
      fmt::print("{}", acq::describePlan(*plan, bench->config));
    }
    return kExitOk;
  }

  auto store = db::Store::open(args.common.dbPath);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  auto wiring = wireBench(bench->config, origin);
  if (!wiring) return reportError(kCommand, wiring.error());

  db::SessionInfo info;
  info.campaignFileName = args.campaignPath;
  info.campaignText = *campaignText;
  info.benchFileName = bench->fileName;
  info.benchName = bench->config.name;
  info.benchText = bench->text;
  info.softwareVersion = std::string("starbench ") + STARBENCH_VERSION;
  info.sensor.model = bench->config.sensor.model;
  info.sensor.serial = bench->config.sensor.serialNumber;
  info.sensor.frameRateHz = bench->config.sensor.frameRateHz;
  info.sensor.exposureUs = bench->config.sensor.exposure.count();
  info.operatorName = campaign->operatorName;
  info.notes = campaign->notes;

  const auto& stop = installStopHandlers();
  auto renderer =
      makeProgressRenderer(styleOf(args.json, args.quiet), bench->config.clock == acq::ClockKind::Simulated);
  LoggingProgress logging(renderer.get(), args.common.dbPath, sessionLogLevel(args));
  ArchivePusher progress(logging, bench->config.archive, args.common.dbPath);
  // The new session is leased to this process from its first row (Store::createSession).
  acq::CampaignRunner runner(*plan, bench->config, wiring->instruments(), *store, progress, stop,
                             stopOptions());
  auto outcome = runner.run(info);
  if (!outcome) return reportError(kCommand, Error{Errc::Storage, outcome.error().message});
  const int code = finishRun(kCommand, *store, *outcome, args);
  progress.finish(kCommand);
  return releaseLease(kCommand, *store, outcome->session, code);
}

struct ResumeArgs {
  RunArgs run;
  db::SessionId session = 0;
};

int resumeSession(const ResumeArgs& args) {
  constexpr std::string_view kCommand = "resume";
  auto store = db::Store::open(args.run.common.dbPath, db::OpenMode::OpenExisting);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  auto record = store->session(args.session);
  if (!record) return reportError(kCommand, Error{Errc::Config, record.error().message});
  if (record->status == db::SessionStatus::Completed) {
    fmt::print(stderr, "starbench resume: session {} is already completed\n", args.session);
    return kExitUsage;
  }
  // One writer per session, before anything moves: a second `resume` stops here.
  auto claim = store->claimSession(args.session);
  if (!claim) return reportError(kCommand, claim.error());
  if (claim->tookOver) fmt::print(stderr, "starbench resume: {}\n", claim->message);
  // Read again under the lease: another `resume` may have completed it just before.
  record = store->session(args.session);
  if (!record) return releaseLease(kCommand, *store, args.session, reportError(kCommand, record.error()));
  if (record->status == db::SessionStatus::Completed) {
    fmt::print(stderr, "starbench resume: session {} is already completed\n", args.session);
    return releaseLease(kCommand, *store, args.session, kExitUsage);
  }
  // From here on the lease is ours: every refusal gives it back, or the next `resume` would record
  // a spurious takeover of this (living, then exited) process's lease.
  auto refuse = [&](const Error& error) {
    return releaseLease(kCommand, *store, args.session, reportError(kCommand, error));
  };
  // The stored bench decides the physics and the plan; --bench only changes how the instruments
  // are reached (a served simulated bench, a re-plugged adapter).
  Result<acq::BenchConfig> bench =
      storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  std::string origin =
      benchOrigin(record->info.benchFileName) + " as stored with session " + std::to_string(args.session);
  if (auto note = legacyBenchNote(record->info.benchFileName, record->info.benchText))
    fmt::print(stderr, "starbench {}: note: session {}: {}\n", kCommand, args.session, *note);
  if (!args.run.common.benchPath.empty()) {
    auto source = loadBenchSource(args.run.common.benchPath);
    if (!source) return refuse(source.error());
    bench = source->config;
    origin = benchOrigin(source->fileName);
  }
  if (!bench) return refuse(bench.error());
  auto campaign = acq::parseCampaignConfig(record->info.campaignText, record->info.campaignFileName, *bench);
  if (!campaign) return refuse(campaign.error());
  auto plan = acq::expandPlan(*campaign, *bench);
  if (!plan) return refuse(Error{Errc::Config, plan.error().message});
  if (auto s = acq::checkPlanMotion(*plan, bench->turntable, origin); !s) return refuse(s.error());
  auto wiring = wireBench(*bench, origin);
  if (!wiring) return refuse(wiring.error());

  const auto& stop = installStopHandlers();
  auto renderer =
      makeProgressRenderer(styleOf(args.run.json, args.run.quiet), bench->clock == acq::ClockKind::Simulated);
  LoggingProgress logging(renderer.get(), args.run.common.dbPath, sessionLogLevel(args.run));
  ArchivePusher progress(logging, bench->archive, args.run.common.dbPath);
  acq::CampaignRunner runner(*plan, *bench, wiring->instruments(), *store, progress, stop, stopOptions());
  auto outcome = runner.resume(args.session);
  if (!outcome) {
    const int code = reportError(kCommand, Error{Errc::Storage, outcome.error().message});
    return releaseLease(kCommand, *store, args.session, code);
  }
  const int code = finishRun(kCommand, *store, *outcome, args.run);
  progress.finish(kCommand);
  return releaseLease(kCommand, *store, outcome->session, code);
}

struct AnalyseArgs {
  CommonArgs common;
  db::SessionId session = 0;
  AnalysisCliOptions analysis;
  bool json = false;
  bool store = false;
};

int analyseCommand(const AnalyseArgs& args) {
  constexpr std::string_view kCommand = "analyse";
  if (auto method = parseMethod(args.analysis.method); !method) return reportError(kCommand, method.error());
  // Without --store: the file or the archive, read only (session_source.h).
  std::optional<db::Store> writable;
  std::unique_ptr<db::SessionReader> readOnly;
  if (args.store && db::archive::isArchiveUrl(args.common.dbPath)) {
    return reportError(kCommand, Error{Errc::Config,
                                       "--store writes into a store file; the archive is filled "
                                       "by `starbench archive push`"});
  }
  if (args.store) {
    auto opened = db::Store::open(args.common.dbPath, db::OpenMode::OpenExisting);
    if (!opened) return reportError(kCommand, Error{Errc::Config, "store: " + opened.error().message});
    writable = std::move(*opened);
  } else {
    auto opened = openSessionReader(args.common.dbPath);
    if (!opened) return reportError(kCommand, opened.error());
    readOnly = std::move(*opened);
  }
  const db::SessionReader* store = writable ? &*writable : readOnly.get();
  auto record = store->session(args.session);
  if (!record) return reportError(kCommand, Error{Errc::Config, record.error().message});
  if (auto note = legacyBenchNote(record->info.benchFileName, record->info.benchText))
    fmt::print(stderr, "starbench {}: note: session {}: {}\n", kCommand, args.session, *note);
  return analyseAndStore(kCommand, *store, args.session, args.analysis, args.json,
                         writable ? &*writable : nullptr);
}

}  // namespace

void registerRunCommands(CLI::App& app, CommandRegistry& registry) {
  auto runArgs = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand("run", "run a campaign: validate, measure, store, analyse");
  run->add_option("CAMPAIGN", runArgs->campaignPath, "campaign file (TOML)")->required();
  addDbOption(*run, runArgs->common);
  addBenchOption(*run, runArgs->common);
  run->add_flag("--dry-run", runArgs->dryRun, "print the plan and its estimated duration; move nothing");
  run->add_flag("--json", runArgs->json, "progress and results as one JSON object per line");
  run->add_flag("--quiet", runArgs->quiet, "print nothing but the results");
  addLogLevelOption(*run, *runArgs);
  addAnalysisOptions(*run, runArgs->analysis, false);
  run->callback([&registry, runArgs] { registry.select([runArgs] { return runCampaign(*runArgs); }); });

  auto resumeArgs = std::make_shared<ResumeArgs>();
  auto* resume = app.add_subcommand("resume", "continue an aborted or interrupted session");
  // The store checks the number, naming the sessions it has (db::Store::checkSession).
  resume->add_option("SESSION", resumeArgs->session, "session number")->required();
  addDbOption(*resume, resumeArgs->run.common);
  addBenchOption(*resume, resumeArgs->run.common);
  resume->add_flag("--json", resumeArgs->run.json, "progress and results as one JSON object per line");
  resume->add_flag("--quiet", resumeArgs->run.quiet, "print nothing but the results");
  addLogLevelOption(*resume, resumeArgs->run);
  addAnalysisOptions(*resume, resumeArgs->run.analysis, false);
  resume->callback(
      [&registry, resumeArgs] { registry.select([resumeArgs] { return resumeSession(*resumeArgs); }); });

  auto analyseArgs = std::make_shared<AnalyseArgs>();
  auto* analyse = app.add_subcommand("analyse", "re-run the analysis on a stored session");
  analyse->alias("analyze");
  analyse->add_option("SESSION", analyseArgs->session, "session number")->required();
  addDbOption(*analyse, analyseArgs->common);
  addAnalysisOptions(*analyse, analyseArgs->analysis, true);
  analyse->add_flag("--json", analyseArgs->json, "the analysis as one JSON object");
  analyse->add_flag("--store", analyseArgs->store,
                    "also store this analysis as a new run of the session (analysis_runs)");
  analyse->callback(
      [&registry, analyseArgs] { registry.select([analyseArgs] { return analyseCommand(*analyseArgs); }); });
}

}  // namespace sb::app

namespace sb::app {

int finishSessionRun(std::string_view command, db::Store& store, const acq::RunOutcome& outcome, bool json,
                     bool quiet) {
  RunArgs args;
  args.json = json;
  args.quiet = quiet;
  return releaseLease(command, store, outcome.session, finishRun(command, store, outcome, args));
}

}  // namespace sb::app
