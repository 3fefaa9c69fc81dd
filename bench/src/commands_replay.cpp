// `starbench replay`: a stored session's own campaign run again on its replayed bench
// (acquisition/replay_bench.h), into a new session that says where it comes from. Its analysis is
// the original's: same positions, same samples, same times.

#include <fmt/core.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "acquisition/campaign_config.h"
#include "acquisition/motion_limits.h"
#include "acquisition/plan.h"
#include "acquisition/runner.h"
#include "commands.h"
#include "db/store.h"
#include "progress_render.h"
#include "run_finish.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

constexpr std::string_view kCommand = "replay";

struct ReplayArgs {
  CommonArgs common;
  db::SessionId session = 0;
  std::string into;  // empty: the source store
  std::optional<double> speed;
  bool maxSpeed = false;
  bool json = false;
  bool quiet = false;
};

// The source's bench with every instrument answering from the record.
acq::BenchConfig replayedBench(acq::BenchConfig bench, const std::string& store, db::SessionId session) {
  for (acq::LinkConfig* link : {&bench.turntable.link, &bench.starSimulator.link, &bench.sensor.link}) {
    acq::LinkConfig replayed;
    replayed.kind = acq::LinkKind::Replay;
    replayed.replayStore = store;
    replayed.replaySession = session;
    *link = replayed;
  }
  bench.clock = acq::ClockKind::Simulated;
  return bench;
}

// What the new session's notes start with: the flag a reader (and `show`) finds it by.
std::string provenanceNote(const db::SessionRecord& source, const std::string& store) {
  std::string note = fmt::format("replay of session {} (UUID {}) of {} (started {}, {})", source.id,
                                 source.uuid.empty() ? "none" : source.uuid, store, source.info.startedUtc,
                                 db::toString(source.status));
  if (!source.info.notes.empty()) note += "; its notes: " + source.info.notes;
  return note;
}

int replaySession(const ReplayArgs& args) {
  if (args.speed && !(*args.speed > 0.0)) {
    return reportError(kCommand,
                       Error{Errc::InvalidArgument, fmt::format("--speed {} must be positive", *args.speed)});
  }
  const std::optional<double> speed =
      args.maxSpeed ? std::nullopt : std::optional<double>(args.speed.value_or(1.0));
  std::error_code ec;
  const std::string sourcePath = std::filesystem::absolute(args.common.dbPath, ec).string();
  auto source = db::Store::openReadOnly(args.common.dbPath);
  if (!source) return reportError(kCommand, Error{Errc::Config, "store: " + source.error().message});
  auto record = source->session(args.session);
  if (!record) return reportError(kCommand, Error{Errc::Config, record.error().message});
  if (record->info.campaignText.empty()) {
    return reportError(kCommand, Error{Errc::InvalidArgument,
                                       fmt::format("session {} in {} stored no campaign text: there is no "
                                                   "campaign to replay",
                                                   args.session, args.common.dbPath)});
  }
  auto bench = storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  if (!bench) return reportError(kCommand, bench.error());
  auto campaign = acq::parseCampaignConfig(record->info.campaignText, record->info.campaignFileName, *bench);
  if (!campaign) return reportError(kCommand, campaign.error());
  auto plan = acq::expandPlan(*campaign, *bench);
  if (!plan) return reportError(kCommand, Error{Errc::Config, plan.error().message});
  const acq::BenchConfig replayBench = replayedBench(*bench, sourcePath, args.session);
  const std::string origin =
      benchOrigin(record->info.benchFileName) + " as stored with session " + std::to_string(args.session);
  if (auto s = acq::checkPlanMotion(*plan, replayBench.turntable, origin); !s)
    return reportError(kCommand, s.error());

  auto summary = source->summary(args.session);
  if (!summary) return reportError(kCommand, summary.error());
  if (record->status != db::SessionStatus::Completed) {
    fmt::print(
        stderr,
        "starbench {}: note: session {} is {} with {} of {} planned position(s) recorded: replaying what "
        "it recorded; the replay stops where the record does\n",
        kCommand, args.session, db::toString(record->status), summary->positionsComplete,
        plan->positionCount());
  }
  auto wiring = wireReplayBench(replayBench, origin, speed);
  if (!wiring) return reportError(kCommand, wiring.error());

  const std::string outPath = args.into.empty() ? args.common.dbPath : args.into;
  auto out = db::Store::open(outPath);
  if (!out) return reportError(kCommand, Error{Errc::Config, "store: " + out.error().message});

  db::SessionInfo info;
  info.campaignFileName = record->info.campaignFileName;
  info.campaignText = record->info.campaignText;
  // The physics and geometry the samples came from, so that the analysis reads them as it read the
  // original's; the text written out in full when the stored one depends on the version reading it.
  info.benchFileName = record->info.benchFileName;
  const bool textStandsAlone =
      !record->info.benchText.empty() && !acq::predatesSensorPresets(record->info.softwareVersion);
  info.benchText = textStandsAlone ? record->info.benchText : storedBenchText(*bench, "");
  info.softwareVersion = std::string("starbench ") + STARBENCH_VERSION;
  info.sensor = record->info.sensor;
  info.operatorName = record->info.operatorName;
  info.notes = provenanceNote(*record, sourcePath);

  const auto& stop = installStopHandlers();
  const ProgressStyle style = args.json    ? ProgressStyle::Json
                              : args.quiet ? ProgressStyle::Quiet
                                           : ProgressStyle::Auto;
  auto renderer = makeProgressRenderer(style, replayBench.clock == acq::ClockKind::Simulated);
  LoggingProgress progress(renderer.get(), outPath);
  acq::RunnerOptions options;
  options.stopNow = &stopNowFlag();
  acq::CampaignRunner runner(*plan, replayBench, wiring->instruments(), *out, progress, stop, options);
  auto outcome = runner.run(info);
  if (!outcome) return reportError(kCommand, Error{Errc::Storage, outcome.error().message});
  return finishSessionRun(kCommand, *out, *outcome, args.json, args.quiet);
}

}  // namespace

void registerReplayCommand(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<ReplayArgs>();
  auto* replay = app.add_subcommand("replay", "run a stored session's campaign again on its recorded data");
  replay->add_option("SESSION", args->session, "session number")->required();
  addDbOption(*replay, args->common);
  replay->add_option("--into", args->into, "store the replayed session here (default: the --db store)");
  auto* speed =
      replay->add_option("--speed", args->speed, "K times the recorded timing on the wall clock (default 1)");
  auto* maxSpeed =
      replay->add_flag("--max-speed", args->maxSpeed, "as fast as it goes, on a simulated clock");
  speed->excludes(maxSpeed);
  replay->add_flag("--json", args->json, "progress and results as one JSON object per line");
  replay->add_flag("--quiet", args->quiet, "print nothing but the results");
  replay->callback([&registry, args] { registry.select([args] { return replaySession(*args); }); });
}

}  // namespace sb::app
